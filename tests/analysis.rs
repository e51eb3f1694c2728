//! Analysis on constructed configurations with known answers (lattices, chains, an empty
//! disk, synthetic correlated noise), and the analyze stage's reproducibility.

use crate::util;
use dragnet::analysis::drag::mean_error;
use dragnet::analysis::fabric::{self, Body, Frame, FrameContact, Network, Region, SplitMeasure};
use dragnet::analysis::reach::{self, CavityParams};

const R: f64 = 0.002;

fn frame(x: Vec<[f64; 2]>, contacts: Vec<FrameContact>) -> Frame {
    let n = x.len();
    Frame {
        t: 0.0,
        x,
        radius: vec![R; n],
        intruder: [1.0, 1.0],
        intruder_radius: 0.008,
        contacts,
    }
}

/// Contacts between every pair of grains closer than `cut`, with force `f` along the normal.
fn contacts_within(x: &[[f64; 2]], cut: f64, f: f64) -> Vec<FrameContact> {
    let mut out = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let d = [x[i][0] - x[j][0], x[i][1] - x[j][1]];
            let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if r < cut {
                let n = [d[0] / r, d[1] / r];
                out.push(FrameContact {
                    i: i as u32,
                    partner: Body::Grain(j as u32),
                    n,
                    force: [f * n[0], f * n[1]],
                });
            }
        }
    }
    out
}

fn all(_: usize) -> bool {
    true
}

fn interior(half: f64) -> Region {
    Region {
        name: "interior",
        x: [-half, half],
        y: [-half, half],
    }
}

#[test]
fn square_lattice_has_z4_and_no_anisotropy() {
    let a = 2.0 * R;
    let x: Vec<[f64; 2]> = (-5..=5)
        .flat_map(|i| (-5..=5).map(move |j| [i as f64 * a, j as f64 * a]))
        .collect();
    let f = frame(x.clone(), contacts_within(&x, 1.01 * a, 0.1));
    let fab = fabric::fabric(&f, &all, &interior(3.5 * a));
    assert_eq!(fab.n, 49);
    assert!((fab.z - 4.0).abs() < 1e-12, "Z = {}", fab.z);
    assert!(fab.rho.abs() < 1e-12, "ρ = {}", fab.rho);
}

#[test]
fn triangular_lattice_has_z6_and_no_anisotropy() {
    let a = 2.0 * R;
    let mut x = Vec::new();
    for j in -6i32..=6 {
        for i in -6i32..=6 {
            let off = if j.rem_euclid(2) == 1 { 0.5 * a } else { 0.0 };
            x.push([i as f64 * a + off, j as f64 * a * 3f64.sqrt() / 2.0]);
        }
    }
    let f = frame(x.clone(), contacts_within(&x, 1.01 * a, 0.1));
    let fab = fabric::fabric(&f, &all, &interior(3.0 * a));
    assert!(fab.n > 20);
    assert!((fab.z - 6.0).abs() < 1e-12, "Z = {}", fab.z);
    assert!(fab.rho.abs() < 1e-12, "ρ = {}", fab.rho);
}

/// A straight chain along x: interior grains have two contacts both along x, so
/// R = [[2, 0], [0, 0]] and ρ = Z = 2; the two end grains have one contact each and are
/// rattlers (the fewer-than-two rule), and so is an isolated grain.
#[test]
fn straight_chain_has_rho_equal_z_and_ends_are_rattlers() {
    let a = 2.0 * R;
    let mut x: Vec<[f64; 2]> = (0..10).map(|i| [i as f64 * a, 0.0]).collect();
    x.push([0.0, 0.05]); // isolated
    let f = frame(x.clone(), contacts_within(&x, 1.01 * a, 0.1));
    let fab = fabric::fabric(&f, &all, &interior(1.0));
    assert_eq!(
        fab.n, 8,
        "10 grains minus 2 ends; the isolated grain is out"
    );
    assert!((fab.z - 2.0).abs() < 1e-12);
    assert!((fab.rho - fab.z).abs() < 1e-12);
    assert!(fab.angle.abs() < 1e-12, "principal direction along x");
    // Along y the same chain has its principal direction at ±π/2.
    let xy: Vec<[f64; 2]> = (0..10).map(|i| [0.0, i as f64 * a]).collect();
    let fy = frame(xy.clone(), contacts_within(&xy, 1.01 * a, 0.1));
    let fab = fabric::fabric(&fy, &all, &interior(1.0));
    assert!((fab.angle.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}

/// The split uses the mean |F| over pair contacts only; walls are in neither network.
#[test]
fn bearing_dissipative_split_on_hand_made_forces() {
    let x = vec![[0.0, 0.0], [0.004, 0.0], [0.008, 0.0], [0.012, 0.0]];
    let c = |i: u32, partner: Body, f: f64| FrameContact {
        i,
        partner,
        n: [1.0, 0.0],
        force: [f, 0.0],
    };
    let contacts = vec![
        c(0, Body::Grain(1), 1.0),
        c(1, Body::Grain(2), 2.0),
        c(2, Body::Grain(3), 3.0),
        c(3, Body::Intruder, -6.0), // |F| = 6
        c(0, Body::Wall(0), 100.0),
    ];
    let f = frame(x, contacts);
    let (labels, mean) = fabric::split(&f, SplitMeasure::Total, &interior(1.0));
    assert_eq!(mean, 3.0);
    use Network::*;
    assert_eq!(
        labels,
        vec![Dissipative, Dissipative, Dissipative, Bearing, Wall]
    );
    // With the normal measure the intruder contact's F_n = −6 is the smallest.
    let (labels, mean) = fabric::split(&f, SplitMeasure::Normal, &interior(1.0));
    assert_eq!(mean, 0.0);
    assert_eq!(labels, vec![Bearing, Bearing, Bearing, Dissipative, Wall]);
    // With the ROI's mean: a region holding grains 2 and 3 only (x ≥ 6 mm) gives the mean of
    // their pair contacts, (3 + 6)/2 = 4.5, and labels every contact against it.
    let roi = fabric::Region {
        name: "roi",
        x: [0.006, 1.0],
        y: [-1.0, 1.0],
    };
    let (labels, mean) = fabric::split(&f, SplitMeasure::TotalRoi, &roi);
    assert_eq!(mean, 4.5);
    assert_eq!(
        labels,
        vec![Dissipative, Dissipative, Dissipative, Bearing, Wall]
    );
    let (_, mean) = fabric::split(&f, SplitMeasure::NormalRoi, &roi);
    assert_eq!(mean, -1.5);
}

/// L of a straight bearing chain from the intruder is the distance to its last grain centre;
/// weak side branches and bearing contacts not connected to the intruder do not count.
#[test]
fn chain_reach_of_a_constructed_chain() {
    let ri = 0.008;
    let a = 2.0 * R;
    let mut x: Vec<[f64; 2]> = (0..12).map(|k| [ri + R + k as f64 * a, 0.0]).collect();
    x.push([ri + R, a]); // a weak side contact of grain 0
    x.push([0.2, 0.2]); // far away, in a strong pair with the next one
    x.push([0.2 + a, 0.2]);
    let mut contacts = Vec::new();
    let mk = |i: u32, j: Body, n: [f64; 2], f: f64| FrameContact {
        i,
        partner: j,
        n,
        force: [f * n[0], f * n[1]],
    };
    // Chain forces 1 N, a 1 mN side contact, a detached strong pair at 1.5 N: the mean is
    // 0.96 N, so the chain and the detached pair are bearing and the side contact is not.
    contacts.push(mk(0, Body::Intruder, [1.0, 0.0], 1.0));
    for k in 1..12u32 {
        contacts.push(mk(k, Body::Grain(k - 1), [1.0, 0.0], 1.0));
    }
    contacts.push(mk(12, Body::Grain(0), [0.0, 1.0], 0.001));
    contacts.push(mk(14, Body::Grain(13), [1.0, 0.0], 1.5));
    let mut f = frame(x, contacts);
    f.intruder = [0.0, 0.0];
    f.intruder_radius = ri;
    let (labels, _) = fabric::split(&f, SplitMeasure::Total, &interior(1.0));
    let reach = reach::chain_reach(&f, &labels, false);
    let expect = ri + R + 11.0 * a;
    assert!(
        (reach - expect).abs() < 1e-15,
        "L = {reach}, expected {expect}"
    );
    assert!((reach::chain_reach(&f, &labels, true) - (expect + R)).abs() < 1e-15);
    assert_eq!(reach::bearing_component(&f, &labels).len(), 12);
}

/// The walls' push and the intruder's, by their signs: a chain from the intruder to the wall
/// ahead hands the wall the intruder's whole push (+x on the wall); a grain pressed against
/// the wall behind loads it along −x; grain pairs count for neither.
#[test]
fn pushes_on_the_walls_and_from_the_intruder() {
    use dragnet::analysis::walls::pushes;
    let mk = |i: u32, partner: Body, n: [f64; 2], f: f64| FrameContact {
        i,
        partner,
        n,
        force: [f * n[0], f * n[1]],
    };
    // The intruder pushes grain 0 along +x with 0.7 N (n from the intruder to the grain),
    // grain 0 pushes grain 1, and the right wall (1) pushes grain 1 back along −x.
    let x = vec![[0.0, 0.0], [2.0 * R, 0.0]];
    let chain = vec![
        mk(0, Body::Intruder, [1.0, 0.0], 0.7),
        mk(1, Body::Grain(0), [1.0, 0.0], 0.7),
        mk(1, Body::Wall(1), [-1.0, 0.0], 0.7),
    ];
    let p = pushes(&frame(x.clone(), chain.clone()));
    assert_eq!((p.intruder, p.walls), (0.7, 0.7));
    // Without the wall contact (the basal friction holds grain 1), the walls take nothing.
    let p = pushes(&frame(x.clone(), chain[..2].to_vec()));
    assert_eq!((p.intruder, p.walls), (0.7, 0.0));
    // The left wall (0) pressed by a grain: its load is along −x.
    let p = pushes(&frame(x, vec![mk(0, Body::Wall(0), [1.0, 0.0], 0.2)]));
    assert_eq!((p.intruder, p.walls), (0.0, -0.2));
}

/// The cell's bound on L is the distance to the farthest corner of the box grain centres can
/// occupy (the cell inset by the smallest radius): no centre inside that box is farther, and
/// its corner opposite the intruder is exactly that far.
#[test]
fn cell_reach_is_the_farthest_corner_of_the_centres_box() {
    let (half, r) = ([0.05, 0.03], 0.002);
    let intruder = [0.01, -0.005];
    let bound = reach::cell_reach(half, intruder, r);
    // By hand: the corner (−0.048, +0.028), 0.058 m and 0.033 m away along x and y.
    let expect = (0.058f64 * 0.058 + 0.033 * 0.033).sqrt();
    assert!((bound - expect).abs() < 1e-15, "{bound} vs {expect}");
    let (mut farthest, n) = (0.0f64, 40);
    for a in 0..=n {
        for b in 0..=n {
            let x = -(half[0] - r) + 2.0 * (half[0] - r) * a as f64 / n as f64;
            let y = -(half[1] - r) + 2.0 * (half[1] - r) * b as f64 / n as f64;
            let d = (x - intruder[0]).hypot(y - intruder[1]);
            assert!(
                d <= bound * (1.0 + 1e-15),
                "({x}, {y}) is {d} m away, past {bound}"
            );
            farthest = farthest.max(d);
        }
    }
    assert!(
        (farthest - bound).abs() < 1e-15,
        "the grid's corner {farthest} vs {bound}"
    );
    // Symmetric in the intruder's quadrant.
    let mirrored = reach::cell_reach(half, [-intruder[0], -intruder[1]], r);
    assert_eq!(mirrored.to_bits(), bound.to_bits());
}

/// An empty disk of radius R_c behind the intruder, bounded by a closed ring of overlapping
/// grains: the measured cavity is the disk minus the intruder's lens, within 2 %.
#[test]
fn cavity_of_an_empty_disk() {
    let ri = 0.008;
    let rc = 0.014;
    let d = 0.020; // centre of the empty disk at x = −d
    let rg = 0.001;
    let mut x = Vec::new();
    let ring = rc + rg;
    let count = (2.0 * std::f64::consts::PI * ring / (0.5 * rg)).ceil() as usize;
    for k in 0..count {
        let th = 2.0 * std::f64::consts::PI * k as f64 / count as f64;
        x.push([-d + ring * th.cos(), ring * th.sin()]);
    }
    // Outside the ring, a touching triangular lattice (its interstices are far smaller than
    // any probe); lattice grains may overlap the intruder, so nothing leaks along its sides.
    let a = 2.0 * rg;
    for j in -30i32..=30 {
        for i in -60i32..=5 {
            let off = if j.rem_euclid(2) == 1 { 0.5 * a } else { 0.0 };
            let p = [i as f64 * a + off, j as f64 * a * 3f64.sqrt() / 2.0];
            let to_disk = ((p[0] + d).powi(2) + p[1].powi(2)).sqrt();
            let to_intruder = (p[0].powi(2) + p[1].powi(2)).sqrt();
            if to_disk > rc + rg && to_intruder > ri {
                x.push(p);
            }
        }
    }
    let n = x.len();
    let f = Frame {
        t: 0.0,
        x,
        radius: vec![rg; n],
        intruder: [0.0, 0.0],
        intruder_radius: ri,
        contacts: Vec::new(),
    };
    // Lens of the two circles (radii rc, ri, centres d apart).
    let lens = rc * rc * ((d * d + rc * rc - ri * ri) / (2.0 * d * rc)).acos()
        + ri * ri * ((d * d + ri * ri - rc * rc) / (2.0 * d * ri)).acos()
        - 0.5 * ((-d + rc + ri) * (d + rc - ri) * (d - rc + ri) * (d + rc + ri)).sqrt();
    let expect = std::f64::consts::PI * rc * rc - lens;
    for probe in [1e-3, 2e-3] {
        let c = reach::cavity(
            &f,
            None,
            &CavityParams {
                probe,
                ..CavityParams::default()
            },
        );
        let err = (c.area - expect).abs() / expect;
        assert!(
            err < 0.02,
            "probe {probe}: area {} vs {expect} ({:.2} %)",
            c.area,
            100.0 * err
        );
        // From the intruder's rear edge (x = −R_I) to the far side of the disk (x = −d − R_c),
        // and the disk's full height, to within two pixels.
        assert!(
            (c.length - (d + rc - ri)).abs() < 5e-4,
            "length {}",
            c.length
        );
        assert!((c.width - 2.0 * rc).abs() < 5e-4, "width {}", c.width);
    }
}

/// Block averaging: on an AR(1) series with coefficient a the true standard error of the mean
/// is σ/√n · √((1 + a)/(1 − a)); the blocked estimate finds it (within 25 %), the naive one
/// does not.
#[test]
fn block_averaging_sees_correlation() {
    let mut rng = dragnet::rng::Rng::new(3);
    let a: f64 = 0.9;
    let n = 1 << 16;
    let mut x = Vec::with_capacity(n);
    let mut v = 0.0;
    for _ in 0..n {
        // Gaussian by Box–Muller.
        let (u1, u2) = (rng.uniform().max(1e-300), rng.uniform());
        let g = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
        v = a * v + (1.0 - a * a).sqrt() * g;
        x.push(v);
    }
    let m = mean_error(&x);
    let truth = (1.0 / n as f64).sqrt() * ((1.0 + a) / (1.0 - a)).sqrt();
    assert!(
        (m.block_se / truth - 1.0).abs() < 0.25,
        "blocked {} vs {truth}",
        m.block_se
    );
    assert!(
        m.naive_se < 0.5 * truth,
        "naive {} should underestimate",
        m.naive_se
    );
}

/// The analyze stage on a stored tiny run: identical tables when run twice (a second call is
/// cached and a fresh store recomputes the same bytes), and the same fabric as the live run.
#[test]
fn analysis_is_reproducible_and_matches_the_live_run() {
    let dir = util::temp_dir("analyze");
    let tiny = util::root().join("data/scenes/tiny.toml");
    let mut ids = Vec::new();
    for k in 0..2 {
        let store = dir.join(format!("s{k}"));
        let out_dir = dir.join(format!("out{k}"));
        let v = util::run_tiny(&store);
        let run_id = v["traverse"]["artifact"].as_str().unwrap().to_string();
        let out = util::run(
            &[
                "analyze",
                &run_id,
                "--json",
                "--out",
                out_dir.to_str().unwrap(),
                "--store",
                store.to_str().unwrap(),
            ],
            &[],
        );
        util::assert_ok(&out);
        let a = util::json(&out);
        assert_eq!(a["cached"], true, "`run` already analysed it");
        ids.push((
            a["artifact"].as_str().unwrap().to_string(),
            run_id,
            store,
            out_dir,
        ));
    }
    assert_eq!(ids[0].0, ids[1].0, "analysis artefacts differ");
    for t in ["drag.parquet", "frames.parquet", "fabric.parquet"] {
        let a = std::fs::read(ids[0].3.join(t)).unwrap();
        let b = std::fs::read(ids[1].3.join(t)).unwrap();
        assert!(a == b, "{t} differs between two analyses");
    }
    // Live: step the same traverse in memory and compute the fabric where the run stored
    // snapshots; it must equal the stored analysis.
    let st = dragnet::store::Store::open(&ids[0].2).unwrap();
    let run: dragnet::artifact::Run = st
        .load::<dragnet::artifact::Run>(&ids[0].1.parse().unwrap())
        .unwrap();
    let analysis: dragnet::artifact::Analysis = st
        .load::<dragnet::artifact::Analysis>(&ids[0].0.parse().unwrap())
        .unwrap();
    let packing: dragnet::artifact::Packing =
        st.load::<dragnet::artifact::Packing>(&run.packing).unwrap();
    let scene = dragnet::scene::load(&tiny, &[]).unwrap();
    let mut w = dragnet::stages::build::traverse_world(&scene, &packing);
    let steps: std::collections::BTreeSet<u64> = run
        .snapshots
        .iter()
        .map(|s| s.step)
        .filter(|&s| s < run.steps)
        .collect();
    let regions = fabric::regions(0.08, 0.08);
    let mut compared = 0;
    while w.step < run.steps {
        let mut live: Option<(u64, fabric::Fabric)> = None;
        w.step_observed(&mut |world| {
            if steps.contains(&world.step) {
                let frame = dragnet::analysis::frame_of(world);
                let (labels, _) = fabric::split(&frame, SplitMeasure::TotalRoi, &regions[1]);
                let member = |k: usize| labels[k] == Network::Bearing;
                live = Some((world.step, fabric::fabric(&frame, &member, &regions[0])));
            }
        });
        if let Some((step, fab)) = live {
            let stored = analysis
                .fabric
                .iter()
                .find(|r| r.step == step && r.network == 1 && r.region == 0)
                .unwrap();
            assert_eq!(stored.fabric.n, fab.n, "step {step}");
            assert!(
                stored.fabric.z.to_bits() == fab.z.to_bits()
                    && stored.fabric.rho.to_bits() == fab.rho.to_bits(),
                "step {step}: stored {:?} live {:?}",
                stored.fabric,
                fab
            );
            compared += 1;
        }
    }
    assert!(compared >= 30, "compared {compared} frames");
}

/// `validate` lists every target of docs/PHYSICS.md §8 that a run or a sweep can check, with a
/// result for each (pass, miss or not measured), and writes the Markdown it prints.
#[test]
fn validate_prints_the_target_table() {
    let dir = util::temp_dir("validate");
    let store = dir.join("s");
    let ran = util::run_tiny(&store);
    let run_id = ran["traverse"]["artifact"].as_str().unwrap().to_string();
    let md = dir.join("v.md");
    let out = util::run(
        &[
            "validate",
            &run_id,
            "--out",
            md.to_str().unwrap(),
            "--store",
            store.to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&out);
    let text = std::fs::read_to_string(&md).unwrap();
    assert_eq!(text, String::from_utf8_lossy(&out.stdout));
    // The settings the numbers depend on, read from the run (the tiny scene's step and rule).
    let tiny = dragnet::scene::load(&util::root().join("data/scenes/tiny.toml"), &[]).unwrap();
    let settings = format!("Δt = {:.2e} s, basal rule `", tiny.integration.dt);
    assert!(
        text.lines()
            .nth(2)
            .is_some_and(|l| l.starts_with("Settings: ") && l.contains(&settings)),
        "{text}"
    );
    // Row 7 twice: the headline F_D,total, then the contact-only reading (D26), each judged
    // by its own mean against 0.21 N ± 15 % (computed here from the analysis, not the table).
    let sevens: Vec<&str> = text.lines().filter(|l| l.starts_with("| 7 |")).collect();
    assert_eq!(sevens.len(), 2, "{text}");
    let a = &ran["analyze"];
    for (line, key) in sevens.iter().zip(["fd_total", "fd_contact"]) {
        let mean = a[key]["mean"].as_f64().unwrap();
        assert!(
            line.contains(&format!("{mean:.4} N")),
            "{key} {mean}: {line}"
        );
        let verdict = if (mean - 0.21).abs() <= 0.15 * 0.21 {
            "| pass |"
        } else {
            "| **miss** |"
        };
        assert!(line.ends_with(verdict), "{key} {mean}: {line}");
    }
    for t in [
        7, 8, 9, 10, 11, 12, 13, 14, 15, 17, 18, 19, 20, 21, 24, 25, 26,
    ] {
        assert!(
            text.contains(&format!("\n| {t} |")),
            "target {t} missing:\n{text}"
        );
    }
    let rows = text
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| #"))
        .count();
    let results = text.matches("| pass |").count()
        + text.matches("| **miss** |").count()
        + text.matches("| not measured |").count();
    assert_eq!(rows, results, "every row has a result");
}

/// Runs `dragnet run` on the tiny scene with `sets` and returns the run id.
fn tiny_run_id(store: &std::path::Path, sets: &[&str]) -> String {
    let tiny = util::root().join("data/scenes/tiny.toml");
    util::run_scene(store, &tiny, sets)["traverse"]["artifact"]
        .as_str()
        .unwrap()
        .to_string()
}

/// The row of target `t` in a validate table.
fn row(text: &str, t: u32) -> &str {
    text.lines()
        .find(|l| l.starts_with(&format!("| {t} |")))
        .unwrap_or_else(|| panic!("no row {t}:\n{text}"))
}

/// A run that never enters the ROI (the tiny intruder stops 2 mm short of it) measures none
/// of the ROI-window rows: they say "not measured" and why, with no NaN, no 0.00× and no
/// number from another window; the transient and end-of-path rows likewise.
#[test]
fn validate_never_overstates_a_short_run() {
    let dir = util::temp_dir("validate-short");
    let store = dir.join("s");
    let id = tiny_run_id(&store, &["traverse.distance=0.002"]);
    let out = util::run(
        &[
            "validate",
            &id,
            "--out",
            dir.join("v.md").to_str().unwrap(),
            "--store",
            store.to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let rows = text.lines().filter(|l| {
        [7, 8, 11, 12, 13, 14, 15, 17, 18]
            .iter()
            .any(|t| l.starts_with(&format!("| {t} |")))
    });
    for r in rows {
        let t = &r[2..4];
        assert!(r.ends_with("| not measured |"), "row {t} judged: {r}");
        assert!(
            !r.contains("NaN") && !r.contains("0.00×") && !r.contains("inf"),
            "row {t}: {r}"
        );
        assert!(r.contains("— ("), "row {t} does not say why: {r}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs of two seeds are validated together: each value is their mean ± the seed-to-seed
/// standard error (checked against the two runs' own numbers), and runs that differ in more
/// than the seed, or one run given twice, are refused as bad input (exit 2).
#[test]
fn validate_over_seeds_reports_the_seed_error() {
    let dir = util::temp_dir("validate-seeds");
    let store = dir.join("s");
    let a = tiny_run_id(&store, &[]);
    let b = tiny_run_id(&store, &["seed=2"]);
    let s = store.to_str().unwrap();
    let out = util::run(
        &[
            "validate",
            &a,
            &b,
            "--out",
            dir.join("v.md").to_str().unwrap(),
            "--store",
            s,
        ],
        &[],
    );
    util::assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let r7 = row(&text, 7);
    assert!(r7.contains("over 2 seeds"), "{r7}");
    // The mean and standard error of two values: (x + y)/2 and |x − y|/2.
    let fd = |id: &str| {
        let v = util::run(
            &[
                "analyze",
                id,
                "--json",
                "--no-figures",
                "--vtk-every",
                "0",
                "--out",
                dir.join(id).to_str().unwrap(),
                "--store",
                s,
            ],
            &[],
        );
        util::json(&v)["fd_total"]["mean"].as_f64().unwrap()
    };
    let (x, y) = (fd(&a), fd(&b));
    let expect = format!("{:.4} ± {:.4} N", 0.5 * (x + y), 0.5 * (x - y).abs());
    assert!(r7.contains(&expect), "row 7 {r7} should hold {expect}");
    let twice = util::run(&["validate", &a, &a, "--store", s], &[]);
    assert_eq!(
        twice.status.code(),
        Some(2),
        "the same run twice passed for two seeds"
    );
    let c = tiny_run_id(&store, &["traverse.v0=0.03"]);
    let out = util::run(&["validate", &a, &c, "--store", s], &[]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("more than its seed"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Chain selection on a constructed network: a 20-grain transverse chain (with a weaker side
/// branch at its 5th grain), a 16-grain parallel chain and a 5-grain stub grow from the
/// intruder among weak contacts. With the paper's 15-grain minimum the first two are found,
/// in full, classified, and the greedy growth follows the stronger branch; a chain is absent
/// as soon as one of its links stops bearing; displacements are in mean diameters.
#[test]
fn chain_selection_presence_and_creep() {
    use dragnet::analysis::chains::{self, Orientation};
    let ri = 0.008;
    let a = 2.0 * R;
    let mut x: Vec<[f64; 2]> = Vec::new();
    let mut contacts = Vec::new();
    let mk = |i: usize, j: Body, f: f64| FrameContact {
        i: i as u32,
        partner: j,
        n: [0.0, 1.0],
        force: [0.0, f],
    };
    let line = |x: &mut Vec<[f64; 2]>,
                contacts: &mut Vec<FrameContact>,
                dir: [f64; 2],
                len: usize,
                f: f64| {
        let start = x.len();
        for k in 0..len {
            let d = ri + R + k as f64 * a;
            x.push([d * dir[0], d * dir[1]]);
            contacts.push(if k == 0 {
                mk(start, Body::Intruder, f)
            } else {
                mk(start + k, Body::Grain((start + k - 1) as u32), f)
            });
        }
        start
    };
    let t0 = line(&mut x, &mut contacts, [0.0, 1.0], 20, 2.0);
    let p0 = line(&mut x, &mut contacts, [1.0, 0.0], 16, 2.0);
    line(&mut x, &mut contacts, [0.0, -1.0], 5, 2.0);
    // A side branch off the 5th transverse grain, bearing but weaker, leading farther away.
    let side = x.len();
    x.push([a, ri + R + 4.0 * a + 0.5 * a]);
    contacts.push(mk(side, Body::Grain((t0 + 4) as u32), 1.5));
    // Weak contacts elsewhere pull the mean force down.
    for k in 0..40 {
        let g = x.len();
        x.push([-0.1 - k as f64 * a, -0.1]);
        x.push([-0.1 - k as f64 * a, -0.1 + a]);
        contacts.push(mk(g + 1, Body::Grain(g as u32), 0.01));
    }
    let n = x.len();
    let f = Frame {
        t: 0.0,
        x,
        radius: vec![R; n],
        intruder: [0.0, 0.0],
        intruder_radius: ri,
        contacts,
    };
    let (labels, _) = fabric::split(&f, SplitMeasure::Total, &interior(1.0));
    let found = chains::select(&f, &labels, 15);
    assert_eq!(found.len(), 2, "{found:?}");
    let tr = found
        .iter()
        .find(|c| c.orientation == Orientation::Transverse)
        .expect("transverse");
    let pa = found
        .iter()
        .find(|c| c.orientation == Orientation::Parallel)
        .expect("parallel");
    assert_eq!(
        tr.grains,
        (t0..t0 + 20).map(|g| g as u32).collect::<Vec<_>>()
    );
    assert_eq!(
        pa.grains,
        (p0..p0 + 16).map(|g| g as u32).collect::<Vec<_>>()
    );
    let links = chains::bearing_links(&f, &labels);
    assert!(chains::present(&links, tr) && chains::present(&links, pa));
    // Break one link of the transverse chain.
    let mut broken = labels.clone();
    let k = f
        .contacts
        .iter()
        .position(|c| c.i == (t0 + 10) as u32)
        .unwrap();
    broken[k] = Network::Dissipative;
    let links = chains::bearing_links(&f, &broken);
    assert!(!chains::present(&links, tr) && chains::present(&links, pa));
    // Creep: grain 1 moved by 0.02 d_g, the rest at rest.
    let before: Vec<[f64; 2]> = tr.grains.iter().map(|&g| f.x[g as usize]).collect();
    let mut later = f.clone();
    later.x[t0][1] += 0.02 * 4.5e-3;
    let ds = chains::displacements(tr, &before, &later, 4.5e-3);
    assert!((ds[0] - 0.02).abs() < 1e-12 && ds[1..].iter().all(|&d| d == 0.0));
}

/// Replaying a stored run from one of its snapshots reproduces the next stored snapshot bit for
/// bit (the replay is the run), and chain tracking on that replay is deterministic.
#[test]
fn replay_reproduces_the_run_and_tracks_chains() {
    let dir = util::temp_dir("replay");
    let store = dir.join("s");
    let run_id = util::run_tiny(&store)["traverse"]["artifact"]
        .as_str()
        .unwrap()
        .to_string();
    let st = dragnet::store::Store::open(&store).unwrap();
    let run: dragnet::artifact::Run = st
        .load::<dragnet::artifact::Run>(&run_id.parse().unwrap())
        .unwrap();
    let (a, b) = (&run.snapshots[20], &run.snapshots[21]);
    let mut w = dragnet::stages::traverse::world_at(&st, &run, a).unwrap();
    for _ in a.step..b.step {
        w.step();
    }
    let stored = dragnet::stages::traverse::load_state(&st, b).unwrap();
    assert!(
        w.dyn_state() == stored,
        "replay diverged from the stored run"
    );

    let track = |k: usize| {
        dragnet::stages::analyze::track_chains(
            &st,
            &run,
            &run.snapshots[k],
            5,
            100,
            20_000,
            SplitMeasure::TotalRoi,
        )
        .unwrap()
    };
    let t1 = track(20);
    assert!(!t1.is_empty(), "no chain of ≥ 5 grains from the intruder");
    assert_eq!(t1, track(20), "chain tracking is not deterministic");
    for t in &t1 {
        assert!(t.times.windows(2).all(|w| w[1] > w[0]));
        assert!(t.t_break >= t.t_select);
        assert!(
            t.displacement
                .iter()
                .flatten()
                .all(|d| *d >= 0.0 && d.is_finite())
        );
        if t.broke {
            assert!(t.t_break < *t.times.last().unwrap());
        }
    }
}

/// `run` ends with one self-contained report page: every figure inline (the PNG file's own
/// bytes), a verdict on every validation row, the artefact chain with the run's ids from the
/// journal, nothing fetched from elsewhere; `report` rewrites the same page.
#[test]
fn run_writes_a_self_contained_report() {
    let dir = util::temp_dir("report");
    let store = dir.join("s");
    let tiny = util::root().join("data/scenes/tiny.toml");
    let v = util::run_scene(&store, &tiny, &[]);
    let page_path = dir.join(v["report"].as_str().unwrap());
    let page = std::fs::read_to_string(&page_path).unwrap();
    let figures: Vec<_> = std::fs::read_dir(page_path.parent().unwrap().join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    assert!(figures.len() >= 8, "{figures:?}");
    for f in &figures {
        let png = dragnet::output::html::base64(&std::fs::read(f).unwrap());
        assert!(page.contains(&png), "{f:?} is not inline in the report");
    }
    assert_eq!(page.matches("<img ").count(), figures.len());
    for outside in ["http://", "https://", "<script", "<link"] {
        assert!(
            !page.contains(outside),
            "the page refers outside itself: {outside}"
        );
    }
    for id in [
        v["pack"]["artifact"].as_str().unwrap(),
        v["traverse"]["artifact"].as_str().unwrap(),
        v["analyze"]["artifact"].as_str().unwrap(),
    ] {
        assert!(page.contains(id), "id {id} missing from the report");
    }
    assert!(page.contains("started on") && page.contains("finished in"));
    let verdicts = page.matches("<td class=\"pass\">pass</td>").count()
        + page.matches("<td class=\"miss\">miss</td>").count()
        + page.matches("<td class=\"\">not measured</td>").count();
    let rows = page
        .split("Validation against the paper")
        .nth(2)
        .unwrap()
        .split("</table>")
        .next()
        .unwrap()
        .matches("<tr><td>")
        .count();
    assert!(
        rows >= 10 && verdicts == rows,
        "{verdicts} verdicts, {rows} rows"
    );
    let again = dir.join("again/report.html");
    let out = util::run(
        &[
            "report",
            v["traverse"]["artifact"].as_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
            "--store",
            store.to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&out);
    assert_eq!(std::fs::read_to_string(&again).unwrap(), page);
}
