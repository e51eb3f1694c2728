//! `pack`: the paper's preparation (§III; docs/PHYSICS.md §6). Grain numbers from Eq. (5), random
//! sequential insertion in a larger square, compression to the cell (by default affine: the
//! space and the walls shrink together, D20 and D22; or pushed by the four walls, D3), then
//! relaxation with basal friction until every grain is at rest.
//!
//! The packing depends on the scene's geometry, materials, contact coefficients, the basal
//! coefficients at 100 % and `[pack]`, but **not** on `basal.scale`, `basal.variant`,
//! `traverse.*` or `integration.dt`: a sweep over those shares one packing per (φ, seed). The
//! relaxation always uses the Coulomb-stick rule at 100 % (DECISIONS.md, D3).

use std::collections::BTreeMap;

use serde::Serialize;

use super::{Begin, StageError, begin, canonical_params, interrupted};
use crate::artifact::{Bodies, PackCheckpoint, PackReport, Packing, kind};
use crate::physics::basal::BasalVariant;
use crate::physics::world::{IntruderMotion, Kin, WallMotion, World};
use crate::rng::Rng;
use crate::scene::{Compression, GrainSource, Scene};
use crate::stages::build::{self, LawOptions};
use crate::store::{ObjectId, Store};

pub use crate::scene::{GrainCounts, grain_counts};

/// Packing fraction of Eq. (5) for the given bodies in `scene`'s cell.
pub fn packing_fraction(scene: &Scene, bodies: &Bodies) -> f64 {
    let Some(cell) = scene.cell else { return 0.0 };
    let a_int = scene.intruder.map_or(0.0, |i| {
        std::f64::consts::FRAC_PI_4 * i.diameter * i.diameter
    });
    let grains: f64 = bodies
        .radius
        .iter()
        .map(|r| std::f64::consts::PI * r * r)
        .sum();
    grains / (cell.lx * cell.ly - a_int)
}

/// Version of the packing algorithm, part of the stage key: bump it with any change that
/// changes a packing's bytes (2: grains numbered along bands for locality).
pub const PACK_ALGORITHM: u32 = 2;

/// The parameters that determine a packing (the stage key hashes exactly these).
#[derive(Debug, Clone, PartialEq, Serialize)]
struct PackParams<'a> {
    algorithm: u32,
    seed: u64,
    cell: &'a Option<crate::scene::Cell>,
    grain_material: &'a crate::scene::Material,
    intruder_material: &'a crate::scene::Material,
    wall_material: &'a crate::scene::Material,
    grains: &'a crate::scene::Grains,
    intruder: &'a Option<crate::scene::Intruder>,
    contact: &'a crate::scene::Contact,
    basal_mu_dynamic: f64,
    basal_mu_static: f64,
    basal_v_threshold: f64,
    gravity: f64,
    pack: &'a crate::scene::Pack,
}

/// Canonical parameters of the pack stage of `scene`.
pub fn params(scene: &Scene) -> serde_json::Value {
    canonical_params(&PackParams {
        algorithm: PACK_ALGORITHM,
        seed: scene.seed,
        cell: &scene.cell,
        grain_material: &scene.grain_material,
        intruder_material: &scene.intruder_material,
        wall_material: &scene.wall_material,
        grains: &scene.grains,
        intruder: &scene.intruder,
        contact: &scene.contact,
        basal_mu_dynamic: scene.basal.mu_dynamic,
        basal_mu_static: scene.basal.mu_static,
        basal_v_threshold: scene.basal.v_threshold,
        gravity: scene.basal.gravity,
        pack: &scene.pack,
    })
}

/// The stage key of the packing of `scene`.
pub fn key(scene: &Scene) -> String {
    super::stage_key("pack", &params(scene), &[])
}

/// What [`run`] returns.
#[derive(Debug, Clone)]
pub struct PackOutcome {
    /// Stage key.
    pub key: String,
    /// Packing artefact id.
    pub artifact: ObjectId,
    /// Whether it came from the cache.
    pub cached: bool,
    /// The packing.
    pub packing: Packing,
}

/// Progress callback: (phase, simulated time in phase, kinetic energy, stuck fraction).
pub type Progress<'a> = &'a mut dyn FnMut(&str, f64, f64, f64);

/// Runs (or resumes, or returns cached) the pack stage of `scene`.
pub fn run(
    store: &Store,
    scene: &Scene,
    progress: Progress<'_>,
) -> Result<PackOutcome, StageError> {
    let fail = |message: String| StageError::Failed {
        stage: "pack".into(),
        message,
    };
    let params = params(scene);
    let running = match begin(store, "pack", &params, &[])? {
        Begin::Cached(outputs) => {
            let key = key(scene);
            let id = super::output_id(&outputs, "artifact", &key)?;
            let packing = store.load::<crate::artifact::Packing>(&id)?;
            return Ok(PackOutcome {
                key,
                artifact: id,
                cached: true,
                packing,
            });
        }
        Begin::Run(r) => r,
    };
    if scene.grains.source != GrainSource::Packed {
        return listed(scene, running);
    }

    let dt = scene.pack.dt;
    let target = build::cell_half_widths(scene).expect("validated: packing needs walls");
    let intruder_motion = scene.intruder.map(|i| IntruderMotion {
        origin: i.start,
        velocity: [0.0, 0.0],
    });
    let (bodies, walls, mut world, mut relax_start) = match running.resume {
        Some(id) => {
            let cp: PackCheckpoint = store.load::<crate::artifact::PackCheckpoint>(&id)?;
            let mut w = build::world(
                scene,
                &cp.bodies,
                vec![Kin::default(); cp.bodies.len()],
                dt,
                compress_laws(scene),
                intruder_motion,
                Some(cp.walls),
            );
            w.restore(&cp.state);
            (cp.bodies, cp.walls, w, cp.relax_start)
        }
        None => {
            let (bodies, kin, start) = insert(scene)?;
            let walls = WallMotion {
                start,
                target,
                speed: scene.pack.wall_speed,
            };
            let w = build::world(
                scene,
                &bodies,
                kin,
                dt,
                compress_laws(scene),
                intruder_motion,
                Some(walls),
            );
            (bodies, walls, w, None)
        }
    };
    // A packing stores no energy flow, so its steps book none (the same bits, D32).
    world.energy_ledger = false;
    if relax_start.is_some() {
        world.laws = relax_laws(scene);
    }

    let every = ((scene.pack.checkpoint_interval / dt).round() as u64).max(1);
    let relax_steps = (scene.pack.relax_max_time / dt).ceil() as u64;
    const CHECK: u64 = 100;
    let mut settled = false;
    let save = |world: &World, relax_start: Option<u64>| {
        running.checkpoint(
            "checkpoint",
            world.step,
            world.time(),
            &PackCheckpoint {
                bodies: bodies.clone(),
                walls,
                state: world.dyn_state(),
                relax_start,
            },
        )
    };
    let affine = scene.pack.compression == Compression::Affine;
    loop {
        world.step();
        let n = world.step;
        if affine && relax_start.is_none() {
            // The walls moved from h(t − Δt) to h(t) in this step; the grains follow them.
            let (h0, _) = walls.at((n - 1) as f64 * dt);
            let (h1, _) = walls.at(n as f64 * dt);
            world.remap_positions([h1[0] / h0[0], h1[1] / h0[1]]);
        }
        if relax_start.is_none() && walls.arrived(world.time()) {
            relax_start = Some(n);
            world.laws = relax_laws(scene);
        }
        if n.is_multiple_of(CHECK) {
            if !world.is_finite() {
                let msg = format!(
                    "the packing became non-finite at step {n} (t = {:.4} s): pack.dt = {dt} s \
                     is too large for these contacts; reduce it",
                    world.time()
                );
                running.fail(&msg)?;
                return Err(fail(msg));
            }
            if let Some(r0) = relax_start {
                let all_stuck = world.stuck.iter().all(|&s| s);
                if all_stuck && n > r0 {
                    settled = true;
                    break;
                }
                if n - r0 >= relax_steps {
                    break;
                }
            }
            if n.is_multiple_of(CHECK * 50) {
                let (ke, _) = world.kinetic_energy();
                let phase = if relax_start.is_some() {
                    "relax"
                } else {
                    "compress"
                };
                let t_phase = relax_start.map_or(world.time(), |r0| (n - r0) as f64 * dt);
                progress(
                    phase,
                    t_phase,
                    ke,
                    world.stuck_count() as f64 / world.len() as f64,
                );
            }
        }
        if n.is_multiple_of(every) {
            save(&world, relax_start)?;
        }
        if interrupted() {
            save(&world, relax_start)?;
            running.fail(super::INTERRUPTED_BY_SIGNAL)?;
            return Err(StageError::Interrupted {
                stage: "pack".into(),
                key: running.key.clone(),
                step: n,
            });
        }
    }

    let r0 = relax_start.expect("the loop ends only while relaxing");
    let (n_gg, n_gi, n_gw) = world.contact_counts();
    let (ke, kr) = world.kinetic_energy();
    let counts = grain_counts(scene);
    let n = world.len() as f64;
    let report = PackReport {
        phi: packing_fraction(scene, &bodies),
        n_small: counts.small,
        n_large: counts.large,
        z_grains: 2.0 * n_gg as f64 / n,
        z_all: (2 * n_gg + n_gi + n_gw) as f64 / n,
        n_contacts: n_gg as u64,
        max_overlap: world.max_overlap(),
        kinetic_energy: ke,
        rotational_energy: kr,
        stuck_fraction: world.stuck_count() as f64 / n,
        settled,
        compress_time: r0 as f64 * dt,
        relax_time: (world.step - r0) as f64 * dt,
        steps: world.step,
    };
    let packing = Packing {
        bodies,
        walls: Some(target),
        intruder: scene.intruder.map(|i| i.start),
        state: world.dyn_state(),
        report,
    };
    let artifact = store.save(&packing)?;
    let key = running.key.clone();
    running.finish(BTreeMap::from([("artifact".to_string(), artifact.hex())]))?;
    Ok(PackOutcome {
        key,
        artifact,
        cached: false,
        packing,
    })
}

/// The packing of a scene that lists its grains: the list itself, at rest where it says and
/// moving as it says, with the walls at the cell and the intruder at its start. Nothing is
/// simulated (`steps` = 0 and both phase times 0 record that); the traverse starts from it.
fn listed(scene: &Scene, running: super::Running) -> Result<PackOutcome, StageError> {
    let (bodies, kin) = build::listed_bodies(scene).expect("the scene lists its grains");
    let walls = build::cell_half_widths(scene);
    let intruder_motion = scene.intruder.map(|i| IntruderMotion {
        origin: i.start,
        velocity: [0.0, 0.0],
    });
    let mut world = build::world(
        scene,
        &bodies,
        kin,
        scene.pack.dt,
        build::LawOptions::traverse(scene),
        intruder_motion,
        walls.map(WallMotion::fixed),
    );
    let state = world.dyn_state();
    // The energies of the list as given, before a force evaluation lets the basal rule act.
    let (ke, kr) = world.kinetic_energy();
    world.evaluate_forces();
    let n = world.len().max(1) as f64;
    let small = bodies
        .radius
        .iter()
        .filter(|&&r| (2.0 * r - scene.grains.small_diameter).abs() < 1e-12)
        .count() as u32;
    let (n_gg, n_gi, n_gw) = world.contact_counts();
    let report = PackReport {
        phi: packing_fraction(scene, &bodies),
        n_small: small,
        n_large: bodies.len() as u32 - small,
        z_grains: 2.0 * n_gg as f64 / n,
        z_all: (2 * n_gg + n_gi + n_gw) as f64 / n,
        n_contacts: n_gg as u64,
        max_overlap: world.max_overlap(),
        kinetic_energy: ke,
        rotational_energy: kr,
        stuck_fraction: 0.0,
        settled: true,
        compress_time: 0.0,
        relax_time: 0.0,
        steps: 0,
    };
    let packing = Packing {
        bodies,
        walls,
        intruder: scene.intruder.map(|i| i.start),
        state,
        report,
    };
    let artifact = running.store().save(&packing)?;
    let key = running.key.clone();
    running.finish(BTreeMap::from([("artifact".to_string(), artifact.hex())]))?;
    Ok(PackOutcome {
        key,
        artifact,
        cached: false,
        packing,
    })
}

fn compress_laws(scene: &Scene) -> LawOptions {
    LawOptions {
        friction_factor: scene.pack.compress_friction,
        basal: None,
        viscous: scene.pack.viscous_damping,
    }
}

fn relax_laws(scene: &Scene) -> crate::physics::world::Laws {
    build::laws(
        scene,
        LawOptions {
            friction_factor: 1.0,
            basal: Some((BasalVariant::CoulombStick, 1.0)),
            viscous: 0.0,
        },
    )
}

/// Random sequential insertion (docs/PHYSICS.md §6.2 steps 2–3): large grains first, then small,
/// uniform in a square of side L0 = √(A_grains/φ0 + A_I) scaled to the cell's aspect, kept one
/// radius from the edges, rejecting overlaps with placed grains and the intruder. Returns the
/// bodies, their kinematics and the initial wall half-widths.
fn insert(scene: &Scene) -> Result<(Bodies, Vec<Kin>, [f64; 2]), StageError> {
    let cell = scene.cell.expect("validated");
    let counts = grain_counts(scene);
    let rs = 0.5 * scene.grains.small_diameter;
    let rl = 0.5 * scene.grains.large_diameter;
    let pi = std::f64::consts::PI;
    let a_grains = counts.small as f64 * pi * rs * rs + counts.large as f64 * pi * rl * rl;
    let a_int = scene.intruder.map_or(0.0, |i| {
        std::f64::consts::FRAC_PI_4 * i.diameter * i.diameter
    });
    let stretch = ((a_grains / scene.pack.phi_initial + a_int) / (cell.lx * cell.ly))
        .sqrt()
        .max(1.0);
    let half = [0.5 * cell.lx * stretch, 0.5 * cell.ly * stretch];
    let mut rng = Rng::new(scene.seed);
    let n = (counts.small + counts.large) as usize;
    let mut radius = Vec::with_capacity(n);
    let mut kinds = Vec::with_capacity(n);
    let mut pos: Vec<[f64; 2]> = Vec::with_capacity(n);
    // Acceleration grid for the overlap test: cells of one large diameter.
    let cs = 2.0 * rl;
    let dims = [
        (2.0 * half[0] / cs).ceil() as usize + 1,
        (2.0 * half[1] / cs).ceil() as usize + 1,
    ];
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1]];
    let cell_of = |p: [f64; 2]| -> (usize, usize) {
        (
            (((p[0] + half[0]) / cs) as usize).min(dims[0] - 1),
            (((p[1] + half[1]) / cs) as usize).min(dims[1] - 1),
        )
    };
    const MAX_TRIES: u32 = 100_000;
    let plan = std::iter::repeat_n((rl, kind::LARGE), counts.large as usize).chain(
        std::iter::repeat_n((rs, kind::SMALL), counts.small as usize),
    );
    for (r, k) in plan {
        let mut placed = false;
        for _ in 0..MAX_TRIES {
            let p = [
                rng.range(-half[0] + r, half[0] - r),
                rng.range(-half[1] + r, half[1] - r),
            ];
            if let Some(intr) = scene.intruder {
                let d = 0.5 * intr.diameter + r;
                if (p[0] - intr.start[0]).powi(2) + (p[1] - intr.start[1]).powi(2) < d * d {
                    continue;
                }
            }
            let (cx, cy) = cell_of(p);
            let mut clash = false;
            'outer: for yy in cy.saturating_sub(1)..=(cy + 1).min(dims[1] - 1) {
                for xx in cx.saturating_sub(1)..=(cx + 1).min(dims[0] - 1) {
                    for &j in &grid[yy * dims[0] + xx] {
                        let q = pos[j as usize];
                        let d = r + radius[j as usize];
                        if (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) < d * d {
                            clash = true;
                            break 'outer;
                        }
                    }
                }
            }
            if clash {
                continue;
            }
            grid[cy * dims[0] + cx].push(pos.len() as u32);
            pos.push(p);
            radius.push(r);
            kinds.push(k);
            placed = true;
            break;
        }
        if !placed {
            return Err(StageError::Failed {
                stage: "pack".into(),
                message: format!(
                    "random insertion failed after {MAX_TRIES} tries for grain {} of {n}: lower \
                     pack.phi_initial (now {})",
                    pos.len() + 1,
                    scene.pack.phi_initial
                ),
            });
        }
    }
    // Number the grains along horizontal bands two large diameters high, left to right
    // within a band: neighbours then have nearby ids, so the pair kernel and the per-grain
    // gather work in cache. (Insertion order, large first, would scatter them.)
    let band = 4.0 * rl;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        let ba = ((pos[a][1] + half[1]) / band).floor();
        let bb = ((pos[b][1] + half[1]) / band).floor();
        ba.total_cmp(&bb).then(pos[a][0].total_cmp(&pos[b][0]))
    });
    let pos: Vec<[f64; 2]> = order.iter().map(|&k| pos[k]).collect();
    let bodies = Bodies {
        thickness: vec![scene.grains.thickness; n],
        radius: order.iter().map(|&k| radius[k]).collect(),
        kind: order.iter().map(|&k| kinds[k]).collect(),
        applied: Vec::new(),
    };
    let kin = pos
        .into_iter()
        .map(|x| Kin {
            x,
            ..Kin::default()
        })
        .collect();
    Ok((bodies, kin, half))
}
