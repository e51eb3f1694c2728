//! Criterion benchmarks of the engine's three costs, so that a regression shows:
//! the Hertz–Mindlin kernel, the neighbour-list build, and a whole step of a dense scene.
//! `cargo bench` (the end-to-end figure against LIGGGHTS is `pipeline/bench-vs-liggghts.sh`).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use dragnet::physics::contact::{
    ContactInput, ContactLanes, Elastic, PairLaw, hertz_mindlin, hertz_mindlin_x4,
};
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

criterion_group!(benches, kernel, rebuild, step);
criterion_main!(benches);
