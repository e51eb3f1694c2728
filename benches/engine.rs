//! Criterion benchmarks of the engine's costs, so that a regression shows: the Hertz–Mindlin
//! kernel, the basal rule, the neighbour-list build, and a whole step of a dense scene.
//! `cargo bench` (the end-to-end figure against LIGGGHTS is `pipeline/bench-vs-liggghts.sh`).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use dragnet::physics::contact::{
    ContactInput, ContactLanes, Elastic, PairLaw, hertz_mindlin, hertz_mindlin_x4,
    hertz_mindlin_x4_rooted,
};
use dragnet::physics::lanes::{self, WithLanes};
use dragnet::physics::neighbor::CellList;
use dragnet::rng::Rng;
use dragnet::stages::build::{self, LawOptions};
use wide::f64x4;

/// A jittered triangular lattice of n bidisperse grains whose neighbours overlap slightly.
fn lattice(n: usize, seed: u64) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let side = (n as f64).sqrt().ceil() as usize;
    let a = 0.0045;
    let mut x = Vec::with_capacity(n);
    let mut r = Vec::with_capacity(n);
    for k in 0..n {
        let (i, j) = (k % side, k / side);
        let off = if j % 2 == 1 { 0.5 * a } else { 0.0 };
        x.push([
            i as f64 * a + off + rng.range(-2e-4, 2e-4),
            j as f64 * a * 0.866 + rng.range(-2e-4, 2e-4),
        ]);
        r.push(if rng.uniform() < 0.5 { 0.002 } else { 0.0025 } * 1.001);
    }
    (x, r)
}

fn kernel(c: &mut Criterion) {
    let g = Elastic {
        young: 4.14e6,
        poisson: 0.5,
    };
    let law = PairLaw::new(g, g, 0.3, 1.2, false);
    let mut rng = Rng::new(1);
    let inputs: Vec<ContactInput> = (0..8192)
        .map(|_| {
            let th = rng.range(0.0, std::f64::consts::TAU);
            ContactInput {
                n: [th.cos(), th.sin()],
                delta: rng.range(1e-6, 2e-4),
                sqrt_r_eff: 1.1e-3f64.sqrt(),
                sqrt_m_eff: 3.1e-5f64.sqrt(),
                v_rel: [rng.range(-1e-3, 1e-3), rng.range(-1e-3, 1e-3)],
                spin: rng.range(-1e-4, 1e-4),
            }
        })
        .collect();
    let mut xi = vec![[0.0f64; 2]; inputs.len()];
    c.bench_function("hertz_mindlin × 8192", |b| {
        b.iter(|| {
            let mut f = 0.0;
            for (inp, h) in inputs.iter().zip(xi.iter_mut()) {
                f += hertz_mindlin(&law, black_box(inp), h, 3.2e-6).force[0];
            }
            black_box(f)
        })
    });
    // The same contacts four at a time (the step's kernel, D27), inputs already in lanes: the
    // kernel's own cost, without the gather of the pair data into lanes.
    let lanes: Vec<ContactLanes> = inputs
        .chunks_exact(4)
        .map(|q| ContactLanes::from_inputs([&q[0], &q[1], &q[2], &q[3]]))
        .collect();
    let mut xi4 = vec![[f64x4::splat(0.0); 2]; lanes.len()];
    c.bench_function("hertz_mindlin_x4 × 2048 (8192 contacts)", |b| {
        b.iter(|| {
            let mut f = f64x4::splat(0.0);
            for (inp, h) in lanes.iter().zip(xi4.iter_mut()) {
                f += hertz_mindlin_x4(&law, black_box(inp), h, 3.2e-6).0[0];
            }
            black_box(f)
        })
    });
    // The same contacts laid into lanes and through the kernel, in the portable lanes and in
    // the CPU's best (one AVX register on x86-64-v3; `lanes_in_use` says which): what the
    // step's run-time choice of lanes is worth on the kernel alone.
    let groups: Vec<[ContactInput; 4]> = inputs
        .chunks_exact(4)
        .map(|q| [q[0], q[1], q[2], q[3]])
        .collect();
    let mut springs = vec![[[0.0f64; 2]; 4]; groups.len()];
    c.bench_function("hertz_mindlin_x4 laid into lanes × 2048, portable", |b| {
        b.iter(|| {
            LanesSweep::<true> {
                law: &law,
                groups: black_box(&groups),
                springs: &mut springs,
            }
            .run::<f64x4>(())
        })
    });
    let best = format!(
        "hertz_mindlin_x4 laid into lanes × 2048, {}",
        lanes::lanes_in_use()
    );
    c.bench_function(&best, |b| {
        b.iter(|| {
            lanes::with_best_lanes(LanesSweep::<true> {
                law: &law,
                groups: black_box(&groups),
                springs: &mut springs,
            })
        })
    });
    // The same contacts under a frictionless law (the `walls` compression, a μ = 0 scene):
    // every contact slides, and the lanes take the sliding branch without its root and
    // divisions.
    let frictionless = PairLaw::new(g, g, 0.3, 0.0, false);
    let mut springs = vec![[[0.0f64; 2]; 4]; groups.len()];
    c.bench_function(&format!("{best}, frictionless"), |b| {
        b.iter(|| {
            lanes::with_best_lanes(LanesSweep::<true> {
                law: &frictionless,
                groups: black_box(&groups),
                springs: &mut springs,
            })
        })
    });
    // The kernel without its energy-ledger terms (`integration.energy_ledger = false`, D32),
    // against the same contacts with them above.
    let mut springs = vec![[[0.0f64; 2]; 4]; groups.len()];
    c.bench_function(&format!("{best}, no ledger"), |b| {
        b.iter(|| {
            lanes::with_best_lanes(LanesSweep::<false> {
                law: &law,
                groups: black_box(&groups),
                springs: &mut springs,
            })
        })
    });
}

/// Groups of four contacts laid into lanes and through the four-lane kernel, their springs
/// kept; returns the sum of the forces' x lanes and, with `LEDGER`, of the energy-ledger terms
/// (as the pair pass uses them; before session 27 only the forces were summed, which let the
/// compiler drop the ledger's arithmetic), so that nothing is optimised away.
struct LanesSweep<'a, const LEDGER: bool> {
    law: &'a PairLaw,
    groups: &'a [[ContactInput; 4]],
    springs: &'a mut [[[f64; 2]; 4]],
}

impl<const LEDGER: bool> lanes::WithLanes for LanesSweep<'_, LEDGER> {
    type Output = f64;
    #[inline(always)]
    fn run<L: lanes::Lanes>(self, isa: L::Isa) -> f64 {
        let mut f = L::splat(isa, 0.0);
        for (g, xi) in self.groups.iter().zip(self.springs.iter_mut()) {
            let c = ContactLanes::<L>::from_inputs_in(isa, [&g[0], &g[1], &g[2], &g[3]]);
            let mut xi4 = [
                L::from_array(isa, [xi[0][0], xi[1][0], xi[2][0], xi[3][0]]),
                L::from_array(isa, [xi[0][1], xi[1][1], xi[2][1], xi[3][1]]),
            ];
            let root = c.sqrt_r_eff * c.delta.sqrt();
            let roots = [root, root.sqrt()];
            let (force, _, dissipation, history_work) =
                hertz_mindlin_x4_rooted::<L, LEDGER>(self.law, &c, roots, &mut xi4, 3.2e-6);
            f = f + force[0] + dissipation + history_work;
            let (a, b) = (xi4[0].to_array(), xi4[1].to_array());
            for l in 0..4 {
                xi[l] = [a[l], b[l]];
            }
        }
        f.to_array().iter().sum()
    }
}

fn rebuild(c: &mut Criterion) {
    let (x, r) = lattice(8000, 2);
    let mut cells = CellList::default();
    let mut out = Vec::new();
    c.bench_function("neighbour list, 8000 grains", |b| {
        b.iter(|| {
            cells.pairs_within(black_box(&x), &r, 3e-4, &mut out);
            black_box(out.len())
        })
    });
}

fn step(c: &mut Criterion) {
    let (x, r) = lattice(8000, 3);
    let mut text = String::from(
        "[cell]\nwalls = false\n[intruder]\npresent = false\n[integration]\ndt = 3.2e-6\n",
    );
    for (p, r) in x.iter().zip(&r) {
        text.push_str(&format!(
            "[[grains.list]]\nx = {}\ny = {}\ndiameter = {}\n",
            p[0],
            p[1],
            2.0 * r
        ));
    }
    let scene = dragnet::scene::from_str(&text, "bench", Path::new("."), &[]).expect("scene");
    let (bodies, kin) = build::listed_bodies(&scene).expect("listed");
    let mut w = build::world(
        &scene,
        &bodies,
        kin,
        3.2e-6,
        LawOptions::traverse(&scene),
        None,
        None,
    );
    for _ in 0..200 {
        w.step();
    }
    c.bench_function("step, 8000 grains, basal friction", |b| b.iter(|| w.step()));
}

/// The default basal rule (`literal-mean`) on 8 192 grains spread over its branches (fast,
/// held, creeping, breaking away), one grain at a time and four at a time in the portable
/// lanes and in the CPU's best (the step's second per-grain sweep, D29).
fn basal(c: &mut Criterion) {
    use dragnet::physics::basal::{
        BasalGrain, BasalOutcome, BasalRows, BasalVariant, basal_friction, literal_mean_x4,
    };
    let (mass, reference_dt, v_threshold) = (2.6e-5, 3.2e-6, 1e-4);
    let grain = BasalGrain {
        static_force: 0.4 * mass * 9.81,
        dynamic_force: 0.3 * mass * 9.81,
    };
    let mut rng = Rng::new(3);
    let grains: Vec<([f64; 2], [f64; 2])> = (0..8192)
        .map(|_| {
            let speed = v_threshold * [0.0, 0.3, 3.0][(rng.uniform() * 3.0) as usize];
            let load = grain.static_force * rng.range(0.0, 4.0);
            let (a, b) = (
                rng.range(0.0, std::f64::consts::TAU),
                rng.range(0.0, std::f64::consts::TAU),
            );
            (
                [speed * a.cos(), speed * a.sin()],
                [load * b.cos(), load * b.sin()],
            )
        })
        .collect();
    let variant = BasalVariant::LiteralMean { reference_dt };
    c.bench_function("basal literal-mean × 8192, one at a time", |b| {
        b.iter(|| {
            let mut held = 0;
            for &(u, f) in black_box(&grains) {
                held +=
                    basal_friction(variant, grain, v_threshold, 1.0 / mass, u, f).stuck as usize;
            }
            held
        })
    });
    /// Four grains at a time in lanes `L`; returns how many the rule held.
    struct Sweep<'a> {
        grains: &'a [([f64; 2], [f64; 2])],
        grain: BasalGrain,
        reference_dt: f64,
        v_threshold: f64,
        inv_mass: f64,
    }
    impl WithLanes for Sweep<'_> {
        type Output = usize;
        #[inline(always)]
        fn run<L: lanes::Lanes>(self, isa: L::Isa) -> usize {
            let mut held = 0;
            for q in self.grains.chunks_exact(4) {
                let mut rows = BasalRows::default();
                for (l, &(u, f)) in q.iter().enumerate() {
                    rows.u[0][l] = u[0];
                    rows.u[1][l] = u[1];
                    rows.f_contact[0][l] = f[0];
                    rows.f_contact[1][l] = f[1];
                    rows.static_force[l] = self.grain.static_force;
                    rows.dynamic_force[l] = self.grain.dynamic_force;
                    rows.inv_mass[l] = self.inv_mass;
                }
                let out: [BasalOutcome; 4] =
                    literal_mean_x4::<L>(isa, self.reference_dt, self.v_threshold, &rows);
                held += out.iter().filter(|o| o.stuck).count();
            }
            held
        }
    }
    let sweep = || Sweep {
        grains: black_box(&grains),
        grain,
        reference_dt,
        v_threshold,
        inv_mass: 1.0 / mass,
    };
    c.bench_function(
        "basal literal-mean × 8192, four at a time, portable",
        |b| b.iter(|| sweep().run::<f64x4>(())),
    );
    let best = format!(
        "basal literal-mean × 8192, four at a time, {}",
        lanes::lanes_in_use()
    );
    c.bench_function(&best, |b| b.iter(|| lanes::with_best_lanes(sweep())));
}

criterion_group!(benches, kernel, basal, rebuild, step);
criterion_main!(benches);
