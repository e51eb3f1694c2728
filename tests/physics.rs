//! Physics against analytic and independent values: the contact law's check values
//! (docs/PHYSICS.md §3.9), restitution of two-grain and grain–wall collisions, energy conservation
//! at e = 1, the basal law's stopping distance and static threshold; the four-lane contact
//! kernel against the scalar one, bit for bit.

use crate::util::{self, rel};
use dragnet::physics::contact::{ContactInput, Elastic, PairLaw, hertz_mindlin};
use dragnet::physics::world::{DynState, Partner, WALL_NORMALS, WallMotion};
use dragnet::scene::defaults;
use dragnet::store::{Store, Stored};
use proptest::prelude::*;

fn law(a: Elastic, b: Elastic, e: f64) -> PairLaw {
    PairLaw::new(a, b, e, 1.0, false)
}

/// Half a unit of the last printed digit of a decimal string: the precision of a printed value.
fn half_ulp(text: &str) -> f64 {
    let digits = text.split('.').nth(1).map_or(0, |d| d.len());
    0.5 * 10f64.powi(-(digits as i32))
}

/// docs/PHYSICS.md §3.9, computed there by an independent Python check, at δ = 1e-4 m. The table
/// prints six significant figures, so the library must agree with each printed value to within
/// its printing precision: half a unit of the last digit, except that one entry (S_n large–large,
/// printed 1951.62 for 1951.6147, i.e. 1.5 × the rounded k_n) carries a rounding slip, so the
/// bound is 5e-6 relative (largest seen: 4.6e-6). And, to 1e-12, the library must agree with the
/// closed-form formulas of §3.1–3.2 written out again below, independently of its code path.
#[test]
fn contact_coefficients_match_check_values() {
    let g = defaults::GRAIN.elastic();
    let i = defaults::INTRUDER.elastic();
    let w = defaults::WALL.elastic();
    let pi = std::f64::consts::PI;
    let m = |d: f64| 1280.0 * pi * (0.5 * d) * (0.5 * d) * 0.0032;
    let (ms, ml) = (m(0.004), m(0.005));
    let mi = 7800.0 * pi * 0.008 * 0.008 * 0.0036;
    let red = |a: f64, b: f64| a * b / (a + b);
    // (partner E, ν, e, R*, m*, [k_n, F_n, S_n, S_t, γ_n, γ_t] as printed)
    let cases = [
        (
            g,
            0.3,
            1.0e-3,
            red(ms, ms),
            [
                "1163.72", "0.116372", "1745.58", "1163.72", "0.138480", "0.113069",
            ],
        ),
        (
            g,
            0.3,
            red(0.002, 0.0025),
            red(ms, ml),
            [
                "1226.67", "0.122667", "1840.00", "1226.67", "0.157008", "0.128196",
            ],
        ),
        (
            g,
            0.3,
            1.25e-3,
            red(ml, ml),
            [
                "1301.08", "0.130108", "1951.62", "1301.08", "0.183032", "0.149445",
            ],
        ),
        (
            i,
            0.7,
            red(0.002, 0.008),
            red(ms, mi),
            [
                "2936.43",
                "0.293643",
                "4404.64",
                "2937.92",
                "0.0976226",
                "0.0797287",
            ],
        ),
        (
            i,
            0.7,
            red(0.0025, 0.008),
            red(ml, mi),
            [
                "3203.90", "0.320390", "4805.85", "3205.53", "0.127142", "0.103838",
            ],
        ),
        (
            w,
            0.7,
            0.002,
            ms,
            [
                "3291.22",
                "0.329122",
                "4936.84",
                "3291.29",
                "0.103822",
                "0.0847713",
            ],
        ),
        (
            w,
            0.7,
            0.0025,
            ml,
            [
                "3679.70", "0.367970", "5519.55", "3679.77", "0.137223", "0.112043",
            ],
        ),
    ];
    let delta = 1.0e-4;
    for (k, (partner, e, r_eff, m_eff, printed)) in cases.into_iter().enumerate() {
        let l = law(g, partner, e);
        let c = l.coefficients(r_eff, m_eff, delta);
        let got = [c.k_n, c.k_n * delta, c.s_n, c.s_t, c.gamma_n, c.gamma_t];
        // Independent closed forms (docs/PHYSICS.md §3.1–3.2).
        let y = 1.0
            / ((1.0 - g.poisson.powi(2)) / g.young
                + (1.0 - partner.poisson.powi(2)) / partner.young);
        let gs = 1.0
            / (2.0 * (2.0 - g.poisson) * (1.0 + g.poisson) / g.young
                + 2.0 * (2.0 - partner.poisson) * (1.0 + partner.poisson) / partner.young);
        let beta = e.ln() / (e.ln().powi(2) + pi * pi).sqrt();
        let root = (r_eff * delta).sqrt();
        let (sn, st) = (2.0 * y * root, 8.0 * gs * root);
        let closed = [
            4.0 / 3.0 * y * root,
            4.0 / 3.0 * y * root * delta,
            sn,
            st,
            -2.0 * (5.0f64 / 6.0).sqrt() * beta * (sn * m_eff).sqrt(),
            -2.0 * (5.0f64 / 6.0).sqrt() * beta * (st * m_eff).sqrt(),
        ];
        let names = ["k_n", "F_n", "S_n", "S_t", "γ_n", "γ_t"];
        for q in 0..6 {
            let table: f64 = printed[q].parse().unwrap();
            assert!(
                (got[q] - table).abs() <= half_ulp(printed[q]).max(5e-6 * table.abs()),
                "case {k} {}: {} vs printed {}",
                names[q],
                got[q],
                printed[q]
            );
            assert!(
                rel(got[q], closed[q]) < 1e-12,
                "case {k} {}: {} vs {}",
                names[q],
                got[q],
                closed[q]
            );
        }
        // The kernel produces the same normal force: F_n = k_n δ − γ_n v_n.
        let v_n = -0.01;
        let input = ContactInput {
            n: [1.0, 0.0],
            delta,
            sqrt_r_eff: r_eff.sqrt(),
            sqrt_m_eff: m_eff.sqrt(),
            v_rel: [v_n, 0.0],
            spin: 0.0,
        };
        let out = hertz_mindlin(&l, &input, &mut [0.0; 2], 1e-6);
        let expect = c.k_n * delta - c.gamma_n * v_n;
        assert!(
            rel(out.f_n, expect) < 1e-12,
            "case {k}: kernel F_n {} vs {expect}",
            out.f_n
        );
    }
}

/// The tangential law: a stuck contact's elastic force is −k_t ξ − γ_t v_t, a sliding one is
/// capped at μ|F_n| and its history truncated to the cap (docs/PHYSICS.md §3.4).
#[test]
fn tangential_spring_and_coulomb_cap() {
    let g = defaults::GRAIN.elastic();
    let l = PairLaw::new(g, g, 0.3, 0.5, false);
    let (r_eff, m_eff, delta) = (1e-3, 2.5e-5, 1e-4);
    let c = l.coefficients(r_eff, m_eff, delta);
    let input = |vt: f64| ContactInput {
        n: [1.0, 0.0],
        delta,
        sqrt_r_eff: r_eff.sqrt(),
        sqrt_m_eff: m_eff.sqrt(),
        v_rel: [0.0, vt],
        spin: 0.0,
    };
    // Small slip: stick branch.
    let dt = 1e-6;
    let mut xi = [0.0, 1e-7];
    let out = hertz_mindlin(&l, &input(1e-3), &mut xi, dt);
    let xi_y = 1e-7 + 1e-3 * dt;
    assert!(rel(xi[1], xi_y) < 1e-12);
    let ft = -c.k_t * xi_y - c.gamma_t * 1e-3;
    assert!(rel(out.force[1], ft) < 1e-12, "{} vs {ft}", out.force[1]);
    assert!(!out.sliding);
    // Large history: capped at μ F_n, history truncated, no damping.
    let mut xi = [0.0, 1e-3];
    let out = hertz_mindlin(&l, &input(1e-3), &mut xi, dt);
    let cap = 0.5 * c.k_n * delta;
    assert!(out.sliding);
    assert!(rel(out.force[1].abs(), cap) < 1e-12);
    assert!(rel(xi[1], cap / c.k_t) < 1e-12);
    // The spin term: v_tr = v_t − (c_i ω_i + c_j ω_j) t with t = ẑ × n = (0, 1) here.
    let mut xi = [0.0, 0.0];
    let mut spun = input(0.0);
    spun.spin = 2e-3;
    hertz_mindlin(&l, &spun, &mut xi, dt);
    assert!(rel(xi[1], -2e-3 * dt) < 1e-12);
}

fn pair_scene(e: f64, mu: f64, v: f64, dt: f64) -> String {
    format!(
        r#"
        [cell]
        walls = false
        [intruder]
        present = false
        [basal]
        enabled = false
        [contact]
        grain_grain = {{ restitution = {e}, friction = {mu} }}
        [integration]
        dt = {dt}
        [[grains.list]]
        x = -0.0023
        y = 0.0
        vx = {v}
        [[grains.list]]
        x = 0.0023
        y = 0.0
        vx = {mv}
        diameter = 0.005
        "#,
        mv = -v
    )
}

/// Runs two grains into each other until they separate and returns (e_measured, KE ratio).
fn collide(scene_text: &str) -> (f64, f64) {
    let scene = util::scene(scene_text);
    let mut w = util::world(&scene);
    let v_rel0 = w.kin[0].v[0] - w.kin[1].v[0];
    let (ke0, _) = w.kinetic_energy();
    let mut touched = false;
    for _ in 0..20_000_000u64 {
        w.step();
        let (n, _, _) = w.contact_counts();
        if n > 0 {
            touched = true;
        } else if touched {
            break;
        }
    }
    assert!(touched, "the grains never met");
    let v_rel1 = w.kin[0].v[0] - w.kin[1].v[0];
    let (ke1, _) = w.kinetic_energy();
    (-v_rel1 / v_rel0, ke1 / ke0)
}

/// Head-on collisions of a small and a large grain: the measured restitution is the set one
/// within 2 % over two decades of impact speed.
#[test]
fn grain_grain_restitution() {
    for e in [0.3, 0.7] {
        for v in [0.5e-3, 5e-3, 0.05] {
            // Impact (relative) speed 2v: 1 mm/s, 10 mm/s, 0.1 m/s.
            let (got, _) = collide(&pair_scene(e, 0.0, v, 3.2e-6));
            eprintln!(
                "grain-grain e = {e}, impact {} m/s: measured {got:.5}",
                2.0 * v
            );
            assert!(
                rel(got, e) < 0.02,
                "e = {e}, impact speed {} m/s: measured {got}",
                2.0 * v
            );
        }
    }
}

/// With e = 1 and no friction the Hertz contact is conservative: kinetic energy is recovered
/// to 1e-4.
#[test]
fn elastic_collision_conserves_energy() {
    for v in [0.5e-3, 0.05] {
        let (e, ratio) = collide(&pair_scene(1.0, 0.0, v, 3.2e-6));
        eprintln!(
            "e = 1, impact {} m/s: KE ratio − 1 = {:.3e}",
            2.0 * v,
            ratio - 1.0
        );
        assert!(
            (ratio - 1.0).abs() < 1e-4,
            "v = {v}: KE ratio {ratio}, e = {e}"
        );
    }
}

/// A grain thrown at a wall rebounds with the grain–wall restitution.
#[test]
fn grain_wall_restitution() {
    for e in [0.3, 0.7] {
        for v in [1e-3, 1e-2, 0.1] {
            let text = format!(
                r#"
                [cell]
                lx = 0.02
                ly = 0.02
                [intruder]
                present = false
                [basal]
                enabled = false
                [contact]
                grain_wall = {{ restitution = {e}, friction = 0.0 }}
                [integration]
                dt = 3.2e-6
                [[grains.list]]
                x = 0.0075
                y = 0.0
                vx = {v}
                "#
            );
            let scene = util::scene(&text);
            let mut w = util::world(&scene);
            let mut touched = false;
            for _ in 0..20_000_000u64 {
                w.step();
                let (_, _, nw) = w.contact_counts();
                if nw > 0 {
                    touched = true;
                } else if touched {
                    break;
                }
            }
            assert!(touched);
            let got = -w.kin[0].v[0] / v;
            eprintln!("grain-wall e = {e}, impact {v} m/s: measured {got:.5}");
            assert!(rel(got, e) < 0.02, "wall e = {e}, v = {v}: measured {got}");
        }
    }
}

fn single_grain(variant: &str, vx: f64, fx: f64, dt: f64) -> dragnet::physics::world::World {
    let text = format!(
        r#"
        [cell]
        walls = false
        [intruder]
        present = false
        [basal]
        variant = "{variant}"
        [integration]
        dt = {dt}
        [[grains.list]]
        x = 0.0
        y = 0.0
        vx = {vx}
        fx = {fx}
        "#
    );
    util::world(&util::scene(&text))
}

/// A grain launched on the plate stops after v0²/(2 μ_d g) (minus the v'²/(2 μ_d g) left when it
/// sticks, < 0.3 % here) within 1 %.
#[test]
fn sliding_grain_stops_at_the_coulomb_distance() {
    for v0 in [0.01, 0.03, 0.1] {
        let mut w = single_grain("coulomb-stick", v0, 0.0, 3.2e-6);
        let mut steps = 0;
        while !w.stuck[0] {
            w.step();
            steps += 1;
            assert!(steps < 10_000_000, "never stopped");
        }
        // One more step: a stuck grain must not move at all.
        let x_stop = w.kin[0].x[0];
        for _ in 0..1000 {
            w.step();
        }
        assert_eq!(w.kin[0].x[0], x_stop, "a stuck grain crept");
        assert_eq!(w.kin[0].v, [0.0, 0.0]);
        let expect = v0 * v0 / (2.0 * 0.4 * 9.81);
        assert!(
            rel(x_stop, expect) < 0.01,
            "v0 = {v0}: stopped at {x_stop}, expected {expect}"
        );
    }
}

/// A steady push below μ_s m g never moves a grain at rest; above it, the grain slides.
#[test]
fn static_threshold() {
    let m = 1280.0 * std::f64::consts::PI * 0.002 * 0.002 * 0.0032;
    let threshold = 0.7 * m * 9.81;
    let mut below = single_grain("coulomb-stick", 0.0, 0.99 * threshold, 3.2e-6);
    for _ in 0..100_000 {
        below.step();
    }
    assert_eq!(
        below.kin[0].x,
        [0.0, 0.0],
        "moved below the static threshold"
    );
    let mut above = single_grain("coulomb-stick", 0.0, 1.01 * threshold, 3.2e-6);
    for _ in 0..100_000 {
        above.step();
    }
    // Net acceleration (F − μ_d m g)/m once sliding.
    let t = 100_000.0 * 3.2e-6;
    let a = (1.01 * threshold - 0.4 * m * 9.81) / m;
    let expect = 0.5 * a * t * t;
    assert!(above.kin[0].x[0] > 0.0, "did not move above the threshold");
    assert!(
        rel(above.kin[0].x[0], expect) < 0.02,
        "slid {} m, expected {expect} m",
        above.kin[0].x[0]
    );
}

/// Mean speed of a small grain pushed from rest by `push` × μ_s m g over `time` seconds after
/// a settling time of 100 µs, under `variant` at step `dt`; and its largest drift speed.
fn pushed_grain(variant: &str, push: f64, dt: f64, time: f64) -> (f64, f64) {
    let m = 1280.0 * std::f64::consts::PI * 0.002 * 0.002 * 0.0032;
    let mut w = single_grain(variant, 0.0, push * 0.7 * m * 9.81, dt);
    let settle = (1e-4 / dt).round() as usize;
    for _ in 0..settle {
        w.step();
    }
    let x0 = w.kin[0].x[0];
    let steps = (time / dt).round() as usize;
    let mut fastest: f64 = 0.0;
    for _ in 0..steps {
        w.step();
        fastest = fastest.max(w.kin[0].v[0].abs());
    }
    ((w.kin[0].x[0] - x0) / (steps as f64 * dt), fastest)
}

/// The regularized rule (DECISIONS.md D21) is the literal rule's physics at Δt_ref = 3.2 µs at
/// any Δt: a pushed grain creeps at w = Δt_ref (F − μ_s m g)/m — the literal rule's steady
/// drift at its own step, derived in D21 — and breaks away where the literal rule does, at
/// F = μ_s m g + m v'/Δt_ref (23.75 μ_s m g for a small grain). The literal rule at 8× the
/// step creeps 8× faster and holds 8× less: the physics depends on Δt.
#[test]
fn regularized_rule_is_the_literal_rule_at_any_dt() {
    let m = 1280.0 * std::f64::consts::PI * 0.002 * 0.002 * 0.0032;
    let mu_mg = 0.7 * m * 9.81;
    let tau = 3.2e-6;
    let breakaway: f64 = 1.0 + 5e-4 / (tau * 0.7 * 9.81);
    assert!((breakaway - 23.754).abs() < 1e-3, "{breakaway}");
    let time = 2e-3;
    // Pushes the literal rule holds from rest (its first drift, at Δt F/m with no basal
    // force yet, must stay below v': F < m v'/Δt = 22.75 μ_s m g).
    for push in [2.0, 5.0, 10.0, 20.0, 22.0] {
        let creep = tau * (push - 1.0) * mu_mg / m;
        let (literal, _) = pushed_grain("literal", push, tau, time);
        assert!(
            rel(literal, creep) < 1e-6,
            "literal at {push} μ_s m g: {literal} m/s, derived {creep} m/s"
        );
        for dt in [tau, 4.0 * tau, 8.0 * tau] {
            let (v, fastest) = pushed_grain("regularized", push, dt, time);
            assert!(
                rel(v, creep) < 1e-6,
                "regularized at {push} μ_s m g, Δt = {dt}: {v} m/s, literal {creep} m/s"
            );
            assert!(fastest <= 5e-4, "left the slow branch below breakaway");
        }
        let (coarse, fastest) = pushed_grain("literal", push, 8.0 * tau, time);
        if push < 2.5 {
            assert!(
                rel(coarse, 8.0 * creep) < 1e-6,
                "literal at 8 Δt should creep 8× faster: {coarse} vs {creep}"
            );
        } else {
            assert!(fastest > 5e-4, "literal at 8 Δt held {push} μ_s m g");
        }
    }
    // Above breakaway both rules release the grain, which then slides freely: after 2 ms its
    // mean speed is far above v' at every Δt, and the same for both rules within 10 %.
    for push in [24.5, 30.0] {
        let (literal, _) = pushed_grain("literal", push, tau, time);
        assert!(
            literal > 4.0 * 5e-4,
            "literal held at {push} μ_s m g: {literal}"
        );
        for dt in [tau, 4.0 * tau, 8.0 * tau] {
            let (v, _) = pushed_grain("regularized", push, dt, time);
            assert!(
                rel(v, literal) < 0.1,
                "regularized at {push} μ_s m g, Δt = {dt}: {v} m/s vs literal {literal} m/s"
            );
        }
    }
    // Below μ_s m g the regularized rule holds the grain exactly (Coulomb); the literal rule
    // chatters (its basal force flips with the last drift's sign) and creeps at Δt F/m on
    // average, ≤ 2.2e-5 m/s for a small grain (the one place the two rules part, D21).
    let (held, fastest) = pushed_grain("regularized", 0.5, 8.0 * tau, time);
    assert_eq!((held, fastest), (0.0, 0.0));
    let (chatter, _) = pushed_grain("literal", 0.5, tau, time);
    assert!(
        rel(chatter, tau * 0.5 * mu_mg / m) < 0.01,
        "literal below μ_s: {chatter}"
    );
}

/// Mean x speed of a small grain pushed along x by `push` × μ_s m g and set moving sideways at
/// 1 µm/s, over 20 000 steps after 4 000 of settling, under `variant` at step `dt`; and the
/// largest |x velocity| of a drift. The sideways start puts the literal rule off its
/// x-aligned chatter, an unstable cycle that any sideways force in a packing destroys (D28).
fn pushed_sideways(variant: &str, push: f64, dt: f64) -> (f64, f64) {
    let m = 1280.0 * std::f64::consts::PI * 0.002 * 0.002 * 0.0032;
    let mut w = single_grain(variant, 0.0, push * 0.7 * m * 9.81, dt);
    w.kin[0].v = [0.0, 1e-6];
    for _ in 0..4000 {
        w.step();
    }
    let x0 = w.kin[0].x[0];
    let mut fastest: f64 = 0.0;
    for _ in 0..20_000 {
        w.step();
        fastest = fastest.max(w.kin[0].v[0].abs());
    }
    ((w.kin[0].x[0] - x0) / (20_000.0 * dt), fastest)
}

/// `literal-mean` (DECISIONS.md D28) is the literal rule's mean creep at Δt_ref = 3.2 µs
/// at every load, at any Δt. Up to 2 μ_s m g the literal rule chatters in a two-step cycle
/// either side of the push (cos θ = F/(2 μ_s m g)) and creeps on average at Δt F/(2m),
/// measured here to 1 %; above, at Δt (F − μ_s m g)/m. `literal-mean` creeps at
/// Δt_ref max(F/2, F − μ_s m g)/m steadily at Δt_ref, 4 and 8 Δt_ref (to 10⁻⁶; a Δt-dependent
/// creep would be 4–8× off), where `regularized` holds the grain below μ_s m g and creeps at
/// two thirds of the literal rule's speed at 1.5 μ_s m g.
#[test]
fn literal_mean_rule_is_the_literal_rules_mean_creep() {
    let m = 1280.0 * std::f64::consts::PI * 0.002 * 0.002 * 0.0032;
    let mu_mg = 0.7 * m * 9.81;
    let tau = 3.2e-6;
    for push in [0.3f64, 0.5, 0.9, 1.5, 3.0, 10.0] {
        let derived = tau * (0.5 * push).max(push - 1.0) * mu_mg / m;
        let (literal, _) = pushed_sideways("literal", push, tau);
        assert!(
            rel(literal, derived) < 0.01,
            "literal at {push} μ_s m g: {literal} m/s, mean creep {derived} m/s"
        );
        for dt in [tau, 4.0 * tau, 8.0 * tau] {
            let (v, fastest) = pushed_sideways("literal-mean", push, dt);
            assert!(
                rel(v, derived) < 1e-6,
                "literal-mean at {push} μ_s m g, Δt = {dt}: {v} m/s, literal {literal}"
            );
            assert!(
                rel(fastest, derived) < 1e-6,
                "creeps steadily, without the chatter"
            );
        }
    }
    let (held, _) = pushed_sideways("regularized", 0.5, tau);
    assert_eq!(held, 0.0, "regularized holds a grain below μ_s m g");
    let (slow, _) = pushed_sideways("regularized", 1.5, tau);
    let (literal, _) = pushed_sideways("literal", 1.5, tau);
    assert!(
        rel(slow, literal * 2.0 / 3.0) < 0.01,
        "regularized at 1.5 μ_s m g: {slow} against the literal rule's {literal} m/s"
    );
    let (literal, _) = pushed_grain("literal", 30.0, tau, 2e-3);
    let (v, _) = pushed_grain("literal-mean", 30.0, 8.0 * tau, 2e-3);
    assert!(
        literal > 4.0 * 5e-4 && rel(v, literal) < 0.1,
        "above breakaway: {v} vs literal {literal} m/s"
    );
}

/// The creep of `literal-mean` is an explicit overdamped update, stable only below the Δt_ref
/// that `stability::creep_reference_dt_bound` derives: a grain pushed into a fixed wall by
/// 2 μ_s m g (so that near rest the rule moves it at Δt_ref F_c/(2m)) settles at the Hertz
/// overlap with 0.9× that Δt_ref and chatters at about v' with 1.1× (measured: settled up to
/// 0.97×, chattering from 1.03×). The wall's dashpot sets the bound, 2.7 ms for this single
/// soft contact; a grain in a packing is held far stiffer (`scene::timestep::creep_reference_dt_limit`).
#[test]
fn literal_mean_creep_is_stable_below_the_derived_reference_dt() {
    use dragnet::physics::basal::BasalVariant;
    use dragnet::physics::stability::creep_reference_dt_bound;
    let (r, dt) = (0.002, 3.2e-6);
    let m = 1280.0 * std::f64::consts::PI * r * r * 0.0032;
    let push = 2.0 * 0.7 * m * 9.81;
    let text = format!(
        "[cell]\nlx = 0.02\nly = 0.02\n[intruder]\npresent = false\n\
         [basal]\nvariant = \"literal-mean\"\n[integration]\ndt = {dt}\n\
         [[grains.list]]\nx = 0.008\ny = 0.0\ndiameter = 0.004\nfx = {push}\n"
    );
    let scene = util::scene(&text);
    let c = &scene.contact.grain_wall;
    let law = PairLaw::new(
        scene.grain_material.elastic(),
        scene.wall_material.elastic(),
        c.restitution,
        c.friction,
        false,
    );
    // The overlap at which the wall's Hertz force (4/3) Y* √R δ^{3/2} balances the push.
    let delta = (push / (4.0 / 3.0 * law.y_eff * r.sqrt())).powf(2.0 / 3.0);
    let bound = creep_reference_dt_bound(&law, r, m, delta, 1.0, 0.5 / m, dt);
    // By hand: δ ≈ 1.7 µm, S_n ≈ 630 N/m, γ_n ≈ 0.037 N s/m, so 4m/(Δt S_n + 2γ_n) ≈ 2.7 ms.
    assert!(bound > 1e-3 && bound < 1e-2, "bound {bound} s");
    let late_speed = |factor: f64| {
        let mut s = scene.clone();
        s.basal.variant = BasalVariant::LiteralMean {
            reference_dt: factor * bound,
        };
        let mut w = util::world(&s);
        for _ in 0..150_000 {
            w.step();
        }
        let mut fastest: f64 = 0.0;
        for _ in 0..50_000 {
            w.step();
            fastest = fastest.max(w.kin[0].v[0].abs());
        }
        // The wall stands at x = lx/2 = 0.01 m.
        (fastest, w.kin[0].x[0] + r - 0.01)
    };
    let (settled, overlap) = late_speed(0.9);
    assert!(
        settled < 1e-12,
        "0.9× the bound: still moving at {settled} m/s"
    );
    assert!(
        rel(overlap, delta) < 1e-3,
        "0.9× the bound: overlap {overlap} against the Hertz {delta} m"
    );
    let (chatter, _) = late_speed(1.1);
    assert!(
        chatter > 1e-5,
        "1.1× the bound: the creep settled ({chatter} m/s)"
    );
}

/// `dragnet run` on a scene of listed grains, no intruder; its final grains from `--json`.
fn run_listed(scene: &str) -> Vec<serde_json::Value> {
    let dir = util::temp_dir("listed");
    let path = util::root().join("data/scenes").join(scene);
    let v = util::run_scene(&dir.join("s"), &path, &[]);
    assert!(
        v["analyze"].is_null(),
        "a run without intruder was analysed"
    );
    v["final_grains"].as_array().expect("final grains").clone()
}

/// The two single-contact scenes of data/scenes run end to end from the command line: the
/// head-on pair rebounds with the restitution of Table II (e = 0.3, within 2 %: the
/// Hertz–Mindlin damping of D1 is tuned to e at the pair's impact speed), and the sliding
/// grain stops at v0²/(2 μ_d g) (within 1 %) and sticks.
#[test]
fn listed_grain_scenes_run_from_the_cli() {
    let pair = run_listed("two-grains.toml");
    assert_eq!(pair.len(), 2);
    let v = |k: usize| pair[k]["vx"].as_f64().unwrap();
    let e = (v(1) - v(0)) / (0.1 - -0.1);
    assert!(rel(e, 0.3) < 0.02, "restitution {e}");
    assert!(
        pair[0]["x"].as_f64().unwrap() < -0.0023,
        "the small grain did not rebound"
    );
    let slide = run_listed("sliding-grain.toml");
    let x = slide[0]["x"].as_f64().unwrap();
    let expect = 0.1 * 0.1 / (2.0 * 0.4 * 9.81);
    assert!(
        rel(x, expect) < 0.01,
        "stopped at {x} m, expected {expect} m"
    );
    assert_eq!(slide[0]["vx"].as_f64(), Some(0.0));
    assert_eq!(slide[0]["stuck"].as_bool(), Some(true));
}

/// The four-lane kernel on four contacts, in whatever lanes it is run with: forces x and y,
/// the torque lever n × F_t, dissipation, history work and the updated spring, lane k from
/// contact k.
struct KernelInLanes {
    law: PairLaw,
    inputs: [ContactInput; 4],
    xi: [[f64; 2]; 4],
    dt: f64,
}

impl dragnet::physics::lanes::WithLanes for KernelInLanes {
    type Output = [[f64; 4]; 7];
    #[inline(always)]
    fn run<L: dragnet::physics::lanes::Lanes>(self, isa: L::Isa) -> [[f64; 4]; 7] {
        use dragnet::physics::contact::{ContactLanes, hertz_mindlin_x4};
        let i = &self.inputs;
        let lanes = ContactLanes::<L>::from_inputs_in(isa, [&i[0], &i[1], &i[2], &i[3]]);
        let x = self.xi;
        let mut xi4 = [
            L::from_array(isa, [x[0][0], x[1][0], x[2][0], x[3][0]]),
            L::from_array(isa, [x[0][1], x[1][1], x[2][1], x[3][1]]),
        ];
        let (force, n_cross_ft, dissipation, history_work) =
            hertz_mindlin_x4(&self.law, &lanes, &mut xi4, self.dt);
        [
            force[0].to_array(),
            force[1].to_array(),
            n_cross_ft.to_array(),
            dissipation.to_array(),
            history_work.to_array(),
            xi4[0].to_array(),
            xi4[1].to_array(),
        ]
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The four-lane Hertz–Mindlin kernel gives every lane the scalar kernel's bits: forces,
    /// torque lever, dissipation, history work and the updated spring, for sticking and
    /// sliding contacts mixed in one batch, with and without the tensile cut-off, and under a
    /// frictionless law (where the lanes skip the sliding branch's root and divisions); in the
    /// portable lanes and in the CPU's best (one AVX register on x86-64-v3).
    #[test]
    fn four_lane_kernel_is_the_scalar_kernel_bit_for_bit(
        cases in proptest::collection::vec(
            (1e-7f64..2e-4, 0.0f64..std::f64::consts::TAU, -0.05f64..0.05, -0.05f64..0.05, -0.05f64..0.05,
             -1e-4f64..1e-4, -1e-4f64..1e-4, 0.0f64..1.0),
            4,
        ),
        // A frictionless law (its shortcut in the lanes) in about one case in four.
        friction in prop_oneof![1 => Just(0.0f64), 3 => 0.0f64..1.5],
        limit in proptest::bool::ANY,
    ) {
        use dragnet::physics::lanes::{WithLanes, with_best_lanes};
        let grain = Elastic { young: 4.14e6, poisson: 0.5 };
        let law = PairLaw::new(grain, grain, 0.3, friction, limit);
        let dt = 2.56e-5;
        let inputs: Vec<(ContactInput, [f64; 2])> = cases
            .iter()
            .map(|&(delta, angle, vx, vy, spin, x0, x1, zero_spring)| {
                // Some springs exactly zero: the sliding branch's |F_t| = 0 case.
                let xi = if zero_spring < 0.2 { [0.0; 2] } else { [x0, x1] };
                // Some overlaps exactly zero (a listed pair at r = r_i + r_j after rounding).
                let delta = if zero_spring > 0.9 { 0.0 } else { delta };
                (
                    ContactInput {
                        n: [angle.cos(), angle.sin()],
                        delta,
                        sqrt_r_eff: (0.00111f64).sqrt(),
                        sqrt_m_eff: (2.6e-5f64).sqrt(),
                        v_rel: [vx, vy],
                        spin,
                    },
                    xi,
                )
            })
            .collect();
        let job = || KernelInLanes {
            law,
            inputs: [inputs[0].0, inputs[1].0, inputs[2].0, inputs[3].0],
            xi: [inputs[0].1, inputs[1].1, inputs[2].1, inputs[3].1],
            dt,
        };
        let portable = job().run::<wide::f64x4>(());
        let best = with_best_lanes(job());
        for (l, (input, xi)) in inputs.iter().enumerate() {
            let mut xi = *xi;
            let out = hertz_mindlin(&law, input, &mut xi, dt);
            let scalar = [
                out.force[0],
                out.force[1],
                out.n_cross_ft,
                out.dissipation,
                out.history_work,
                xi[0],
                xi[1],
            ];
            for (k, s) in scalar.iter().enumerate() {
                prop_assert_eq!(s.to_bits(), portable[k][l].to_bits(), "portable lane {} quantity {}: {} vs {}", l, k, s, portable[k][l]);
                prop_assert_eq!(s.to_bits(), best[k][l].to_bits(), "best lane {} quantity {}: {} vs {}", l, k, s, best[k][l]);
            }
        }
    }
}

/// A listed pair can touch with δ = 0 exactly: r² just below (r_i + r_j)², whose root rounds
/// to r_i + r_j (seen in the study's V0 = 0.5 mm/s seed-1 traverse at t = 165.88 s, pair
/// 7712–7713). Then k_t = 0 and the history work's k_t/δ is 0/0: its term must be 0, not NaN,
/// or the energy ledger's sum stays NaN for the rest of the run. Scalar and lanes alike.
#[test]
fn a_contact_at_zero_overlap_does_no_history_work() {
    use dragnet::physics::lanes::with_best_lanes;
    let grain = Elastic {
        young: 4.14e6,
        poisson: 0.5,
    };
    let law = PairLaw::new(grain, grain, 0.3, 0.5, false);
    let dt = 1.28e-5;
    let input = ContactInput {
        n: [0.6, 0.8],
        delta: 0.0,
        sqrt_r_eff: (0.00111f64).sqrt(),
        sqrt_m_eff: (2.6e-5f64).sqrt(),
        v_rel: [-1e-4, 2e-4],
        spin: 1e-3,
    };
    let spring = [3e-7, -2e-7];
    let mut xi = spring;
    let out = hertz_mindlin(&law, &input, &mut xi, dt);
    assert_eq!(out.history_work, 0.0, "scalar history work at δ = 0");
    assert!(out.dissipation.is_finite() && out.force.iter().all(|f| *f == 0.0));
    let lanes = with_best_lanes(KernelInLanes {
        law,
        inputs: [input; 4],
        xi: [spring; 4],
        dt,
    });
    assert_eq!(lanes[4], [0.0; 4], "lanes' history work at δ = 0");
}

/// Walls that move inward do work on the grains they push: each step's boundary work is
/// Σ F · v_wall Δt over the touching wall contacts, with F the force on the grain
/// (`World::contacts`) and v_wall the wall's velocity (its inward normal times its speed); and
/// walls at rest do none. Two grains, each pressed by one of two moving walls.
#[test]
fn moving_walls_work_is_force_times_wall_velocity() {
    let text = "[cell]\nlx = 0.02\nly = 0.02\n[intruder]\npresent = false\n\
                [integration]\ndt = 1.0e-6\n\
                [[grains.list]]\nx = 0.00799\ny = 0.0\ndiameter = 0.004\n\
                [[grains.list]]\nx = 0.0\ny = 0.00799\ndiameter = 0.004\n";
    let scene = util::scene(text);
    let speed = 0.01;
    let moving = WallMotion {
        start: [0.01, 0.01],
        target: [0.009, 0.009],
        speed,
    };
    let mut w = util::world_with_walls(&scene, Some(moving));
    let (mut pushed, mut total) = (0, 0.0);
    for _ in 0..3000 {
        w.step_observed(&mut |w| {
            let (_, s) = w.wall_state().expect("walls");
            let mut expected = 0.0;
            for c in w.contacts() {
                if let Partner::Wall(k) = c.partner {
                    let n = WALL_NORMALS[k as usize];
                    let v = [n[0] * s[k as usize / 2], n[1] * s[k as usize / 2]];
                    expected += (c.force[0] * v[0] + c.force[1] * v[1]) * w.dt;
                    pushed += 1;
                }
            }
            let got = w.step_energy.boundary_work;
            assert!(
                (got - expected).abs() <= 1e-12 * expected.abs(),
                "step {}: boundary work {got:e} J, Σ F·v Δt {expected:e} J",
                w.step
            );
            total += got;
        });
    }
    assert!(
        pushed > 1000,
        "the walls touched the grains in {pushed} contact-steps"
    );
    assert!(total > 0.0, "walls moving in did {total:e} J on the grains");

    // Walls at rest, each grain 10 µm into one.
    let mut at_rest = util::world(&util::scene(&text.replace("0.00799", "0.00801")));
    at_rest.step_observed(&mut |_| {});
    assert!(
        !at_rest.contacts().is_empty(),
        "the grains touch the walls at rest"
    );
    assert_eq!(at_rest.step_energy.boundary_work, 0.0);
}

/// The fused step (`World::step`: the next step's first half-kick and drift inside the
/// per-grain pass) computes the bits of the separate passes (`World::step_observed`), on 1 and
/// 2 threads, on a jostled lattice of 2 208 grains (above the size at which the step goes
/// parallel; five blocks of the per-grain pass, so the blocks' ledger sums and their largest
/// displacement are combined across blocks), with
/// enough motion (random velocities and spins, overlaps, basal friction) that the Verlet list
/// is rebuilt on the way, which the fused drift's displacement decides.
#[test]
fn fused_step_is_the_separate_passes_bit_for_bit() {
    let mut text = String::from(
        "[cell]\nlx = 0.2\nly = 0.2\n[intruder]\npresent = false\n[integration]\ndt = 1.0e-5\n",
    );
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for a in 0..48 {
        for b in 0..46 {
            let x = -0.0917 + 0.0039 * a as f64;
            let y = -0.0878 + 0.0039 * b as f64;
            text += &format!(
                "[[grains.list]]\nx = {x}\ny = {y}\nvx = {}\nvy = {}\nomega = {}\ndiameter = 0.004\n",
                0.05 * uniform(),
                0.05 * uniform(),
                20.0 * uniform()
            );
        }
    }
    let scene = util::scene(&text);
    let run = |threads: usize, fused: bool| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut w = util::world(&scene);
            for _ in 0..3000 {
                if fused {
                    w.step();
                } else {
                    w.step_observed(&mut |_| {});
                }
            }
            let e = w.step_energy;
            let ledger = [
                e.boundary_work,
                e.contact_dissipation,
                e.basal_dissipation,
                e.history_work,
            ];
            (
                Store::canonical_bytes(DynState::KIND, &w.dyn_state()),
                ledger.map(f64::to_bits),
                w.rebuilds,
            )
        })
    };
    let reference = run(1, false);
    assert!(
        reference.2 > 1,
        "the list must be rebuilt on the way ({} builds)",
        reference.2
    );
    for (threads, fused) in [(1, true), (2, true), (2, false)] {
        let got = run(threads, fused);
        assert!(
            got == reference,
            "{threads} thread(s), fused = {fused}: not the separate passes' bits"
        );
    }
}

/// The four-lane `literal-mean` rule on four grains, in whatever lanes it is run with.
struct BasalInLanes {
    rows: dragnet::physics::basal::BasalRows,
    reference_dt: f64,
    v_threshold: f64,
}

impl dragnet::physics::lanes::WithLanes for BasalInLanes {
    type Output = [dragnet::physics::basal::BasalOutcome; 4];
    #[inline(always)]
    fn run<L: dragnet::physics::lanes::Lanes>(self, isa: L::Isa) -> Self::Output {
        dragnet::physics::basal::literal_mean_x4::<L>(
            isa,
            self.reference_dt,
            self.v_threshold,
            &self.rows,
        )
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// The four-lane `literal-mean` basal rule gives every lane the scalar rule's outcome bit
    /// for bit (force, the velocity it sets or none, the stuck flag), in the portable lanes and
    /// in the CPU's best, on grains mixed across every branch: fast, at rest with and without
    /// load, held, creeping near the threshold, breaking away, with exact zeros among them.
    #[test]
    fn four_lane_basal_rule_is_the_scalar_rule_bit_for_bit(
        grains in proptest::collection::vec(
            (0u8..4, -1.0f64..1.0, -1.0f64..1.0, 0u8..4, 0.0f64..std::f64::consts::TAU, 0.0f64..6.0),
            4,
        ),
        v_threshold in 1e-5f64..1e-3,
    ) {
        use dragnet::physics::basal::{BasalGrain, BasalRows, BasalVariant, basal_friction};
        use dragnet::physics::lanes::{WithLanes, with_best_lanes};
        let reference_dt = 1.0e-6;
        let (mass, g, mu_s, mu_d) = (2.6e-5, 9.81, 0.4, 0.3);
        let grain = BasalGrain { static_force: mu_s * mass * g, dynamic_force: mu_d * mass * g };
        let mut rows = BasalRows::default();
        for (l, &(speed_kind, ux, uy, force_kind, angle, load)) in grains.iter().enumerate() {
            // Speeds: zero, below v', about v', well above it.
            let scale = [0.0, 0.3 * v_threshold, v_threshold, 30.0 * v_threshold][speed_kind as usize];
            rows.u[0][l] = ux * scale;
            rows.u[1][l] = uy * scale;
            // Loads in units of μ_s m g: zero, up to the creep's threshold, far beyond.
            let f = grain.static_force * [0.0, load, 1.0 + load * 1e-3, 1e3 * load][force_kind as usize];
            rows.f_contact[0][l] = f * angle.cos();
            rows.f_contact[1][l] = f * angle.sin();
            rows.static_force[l] = grain.static_force;
            rows.dynamic_force[l] = grain.dynamic_force;
            rows.inv_mass[l] = 1.0 / mass;
        }
        let job = || BasalInLanes { rows, reference_dt, v_threshold };
        let portable = job().run::<wide::f64x4>(());
        let best = with_best_lanes(job());
        for l in 0..4 {
            let scalar = basal_friction(
                BasalVariant::LiteralMean { reference_dt },
                grain,
                v_threshold,
                rows.inv_mass[l],
                [rows.u[0][l], rows.u[1][l]],
                [rows.f_contact[0][l], rows.f_contact[1][l]],
            );
            let bits = |o: &dragnet::physics::basal::BasalOutcome| {
                (o.force.map(f64::to_bits), o.set_velocity.map(|w| w.map(f64::to_bits)), o.stuck)
            };
            prop_assert_eq!(bits(&scalar), bits(&portable[l]), "portable lane {}: {:?} vs {:?}", l, scalar, portable[l]);
            prop_assert_eq!(bits(&scalar), bits(&best[l]), "best lane {}: {:?} vs {:?}", l, scalar, best[l]);
        }
    }
}

/// A 4 × 4 transpose in whatever lanes it is run with, as plain arrays.
struct TransposeInLanes([[f64; 4]; 4]);

impl dragnet::physics::lanes::WithLanes for TransposeInLanes {
    type Output = [[f64; 4]; 4];
    #[inline(always)]
    fn run<L: dragnet::physics::lanes::Lanes>(self, isa: L::Isa) -> [[f64; 4]; 4] {
        L::transpose(self.0.map(|r| L::from_array(isa, r))).map(L::to_array)
    }
}

/// The lanes' transpose, which the pair pass uses to add four pairs' outputs to their grains'
/// sums as vectors, moves lane l of row k to lane k of row l, bits and all (a NaN's payload, a
/// negative zero), in the portable lanes and in the CPU's best.
#[test]
fn lane_transpose_moves_every_value_bit_for_bit() {
    use dragnet::physics::lanes::{WithLanes, with_best_lanes};
    let rows: [[f64; 4]; 4] = std::array::from_fn(|k| {
        std::array::from_fn(|l| match (k, l) {
            (1, 2) => -0.0,
            (3, 0) => f64::from_bits(0x7ff8_0000_dead_beef),
            _ => (10 * k + l) as f64 + 0.25,
        })
    });
    for out in [
        TransposeInLanes(rows).run::<wide::f64x4>(()),
        with_best_lanes(TransposeInLanes(rows)),
    ] {
        for k in 0..4 {
            for l in 0..4 {
                assert_eq!(
                    out[l][k].to_bits(),
                    rows[k][l].to_bits(),
                    "row {k} lane {l}"
                );
            }
        }
    }
}
