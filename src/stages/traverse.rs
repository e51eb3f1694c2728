//! `traverse`: the intruder driven at V0 through a packing (paper §III), resumable bit for bit.
//!
//! Every step feeds running drag statistics; a time series is kept at `series_interval`, full
//! checkpoints at `checkpoint_interval` (and on SIGINT/SIGTERM), analysis snapshots at
//! `snapshot_interval` as exact deltas against the latest checkpoint ([`crate::artifact::delta`]).
//! Cadences are rounded to whole steps and nested: a snapshot falls on a series sample and a
//! checkpoint on a snapshot, so every stored state has its drag recorded in the series.
//!
//! A stored state is a pre-force state (see [`World::step_observed`]): re-evaluating its forces
//! gives the very numbers the series recorded for that step.

use std::collections::BTreeMap;

use super::energy_watch::energy_alarm;
use super::{Begin, Running, StageError, begin, canonical_params, interrupted, stage_key};
use crate::artifact::delta as snapshot;
use crate::artifact::{
    Continuation, DragStats, Packing, Run, RunSummary, SeriesRow, SnapshotRef, StateDelta,
    TraverseCheckpoint,
};
use crate::physics::world::{DynState, StepView, World};
use crate::scene::Scene;
use crate::stages::build;
use crate::store::{Event, ObjectId, Store, StoreError, Stored};

/// The ROI is the central 40 % of the cell in each direction (160 × 160 mm of 400 × 400 mm,
/// paper Fig. 1a; docs/PHYSICS.md §7.2).
pub const ROI_FRACTION: f64 = 0.4;

/// Version of the traverse algorithm, part of the stage key: bump it with any change that
/// changes a run's bytes (2: energy budget columns in the series; 3: `Run::continued`; 4: the
/// basal loss of a zeroed grain books the work its contacts did during its last drift; 5: a
/// contact at δ = 0 books no history work, where 0/0 had made the ledger NaN).
pub const TRAVERSE_ALGORITHM: u32 = 5;

/// The scene as it enters a traverse key and artefact: performance-only knobs normalised, and
/// the energy ledger's switch at its default, as a stored scene reads (the key marks it
/// apart, `stage_params`).
pub fn canonical_scene(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.integration.skin = 0.0;
    s.integration.allow_unstable_dt = false;
    s.integration.energy_ledger = true;
    s
}

/// Steps between series samples, snapshots and checkpoints (nested multiples), and in total.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cadence {
    /// Steps between series samples.
    pub series: u64,
    /// Steps between snapshots (a multiple of `series`).
    pub snapshot: u64,
    /// Steps between checkpoints (a multiple of `snapshot`).
    pub checkpoint: u64,
    /// Total steps.
    pub total: u64,
}

impl Cadence {
    /// The cadences of `scene`.
    pub fn of(scene: &Scene) -> Self {
        let dt = scene.integration.dt;
        let tr = &scene.traverse;
        let series = ((tr.series_interval / dt).round() as u64).max(1);
        let snapshot = series * ((tr.snapshot_interval / dt / series as f64).round() as u64).max(1);
        let checkpoint =
            snapshot * ((tr.checkpoint_interval / dt / snapshot as f64).round() as u64).max(1);
        let total = (tr.distance / (tr.v0 * dt)).round() as u64;
        Cadence {
            series,
            snapshot,
            checkpoint,
            total,
        }
    }
}

/// Records an instability and builds the error: what happened, when, and the checkpoint to
/// continue from (its message says what to change), with the likelier cause where the scene
/// overrode a stability check ([`crate::scene::override_hint`]).
fn unstable(
    running: &Running,
    world: &World,
    scene: &Scene,
    t0: f64,
    what: String,
    last_good: (f64, ObjectId),
) -> Result<StageError, StoreError> {
    let err = StageError::Unstable {
        step: world.step,
        t: t0 + world.time(),
        what: what + &crate::scene::override_hint(scene),
        last_good: last_good.1,
        last_good_t: last_good.0,
    };
    running.fail(&err.to_string())?;
    Ok(err)
}

/// Progress report: (step, total steps, intruder x, latest |F_D,total|).
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64, f64, f64);

/// What [`run`] returns.
#[derive(Debug, Clone)]
pub struct TraverseOutcome {
    /// Stage key.
    pub key: String,
    /// Run artefact id.
    pub artifact: ObjectId,
    /// From the cache.
    pub cached: bool,
    /// The run.
    pub run: Run,
}

/// Reads a stored state (full or delta).
pub fn load_state(store: &Store, r: &SnapshotRef) -> Result<DynState, StoreError> {
    if r.full {
        return store.load::<crate::artifact::DynState>(&r.object);
    }
    let delta: StateDelta = store.load::<crate::artifact::StateDelta>(&r.object)?;
    let base: DynState = store.load::<crate::artifact::DynState>(&delta.base)?;
    snapshot::decode(&delta, &base).map_err(|e| StoreError::Corrupt {
        id: r.object.hex(),
        reason: e.to_string(),
    })
}

/// A world in the state of a stored snapshot of `run`, ready to evaluate or continue.
pub fn world_at(store: &Store, run: &Run, r: &SnapshotRef) -> Result<World, StoreError> {
    let packing: Packing = store.load::<crate::artifact::Packing>(&run.packing)?;
    let mut scene = run.scene.clone();
    scene.integration.skin = crate::scene::Integration::DEFAULT_SKIN;
    let mut w = build::traverse_world_at(&scene, &packing, run.continued.map_or(0.0, |c| c.t0));
    w.restore(&load_state(store, r)?);
    Ok(w)
}

/// Runs (or resumes, or returns cached) the traverse of `scene` from `packing`.
pub fn run(
    store: &Store,
    scene: &Scene,
    packing_id: ObjectId,
    progress: Progress<'_>,
) -> Result<TraverseOutcome, StageError> {
    run_from(store, scene, packing_id, None, progress)
}

/// The checkpoint `id` of some traverse as a starting point: its state, time and packing
/// (found through the journal: the key that wrote it, and that key's input).
pub fn continuation_of(
    store: &Store,
    id: &ObjectId,
) -> Result<(ObjectId, Continuation), StageError> {
    let fail = |message: String| StageError::Failed {
        stage: "traverse".into(),
        message,
    };
    let cp: TraverseCheckpoint = store.load::<crate::artifact::TraverseCheckpoint>(id)?;
    let entries = store.journal().read()?;
    let (key, t0) = entries
        .iter()
        .find_map(|e| match &e.event {
            crate::store::Event::Checkpoint { key, object, t, .. } if *object == id.hex() => {
                Some((key.clone(), *t))
            }
            _ => None,
        })
        .ok_or_else(|| fail(format!("checkpoint {id} is not in this store's journal")))?;
    let packing = entries
        .iter()
        .find_map(|e| match &e.event {
            crate::store::Event::StageStarted { key: k, inputs, .. } if *k == key => {
                inputs.first().and_then(|s| s.parse().ok())
            }
            _ => None,
        })
        .ok_or_else(|| fail(format!("no traverse in the journal wrote checkpoint {id}")))?;
    Ok((
        packing,
        Continuation {
            state: cp.state,
            t0,
        },
    ))
}

/// The newest checkpoint of another traverse of the same scene and packing that differs only
/// in `traverse.distance`, at a step this run also passes through, if it is newer than this
/// run's own newest: re-recorded under this run's key. `None` if there is no such checkpoint.
///
/// Up to the shorter distance the two runs are the same computation, step for step (the
/// distance only sets where the run stops), so their checkpoints are interchangeable: a
/// traverse over the first 120 mm finishes from where a full 320 mm run in flight has got to,
/// and ends with the very artefact it would have made from scratch (`tests/traverse.rs`). The
/// one checkpoint that is not shared is a shorter run's last, at its final step, which is a
/// regular checkpoint there only (unless the step is one anyway).
fn adopt_prefix(
    store: &Store,
    running: &Running,
    params: &serde_json::Value,
    inputs: &[ObjectId],
    cad: &Cadence,
) -> Result<Option<ObjectId>, StageError> {
    let without_distance = |p: &serde_json::Value| -> Option<(serde_json::Value, f64, f64, f64)> {
        let mut p = p.clone();
        let scene = p.get_mut(1)?;
        let distance = scene.get("traverse")?.get("distance")?.as_f64()?;
        let v0 = scene.get("traverse")?.get("v0")?.as_f64()?;
        let dt = scene.get("integration")?.get("dt")?.as_f64()?;
        scene["traverse"]["distance"] = serde_json::Value::Null;
        Some((p, distance, v0, dt))
    };
    // Through text, as the journal's copy went, so that equal scenes compare equal.
    let params: serde_json::Value =
        serde_json::from_str(&params.to_string()).map_err(|e| StageError::Failed {
            stage: "traverse".into(),
            message: e.to_string(),
        })?;
    let Some((mine, ..)) = without_distance(&params) else {
        return Ok(None);
    };
    let inputs: Vec<String> = inputs.iter().map(|i| i.hex()).collect();
    let mut best: Option<(u64, f64, ObjectId)> = None;
    let mut seen: Vec<String> = Vec::new();
    for e in store.journal().read()? {
        let Event::StageStarted {
            key,
            stage,
            inputs: their_inputs,
            params: theirs,
            ..
        } = e.event
        else {
            continue;
        };
        if stage != "traverse"
            || key == running.key
            || their_inputs != inputs
            || seen.contains(&key)
        {
            continue;
        }
        seen.push(key.clone());
        let Some((theirs, distance, v0, dt)) = without_distance(&theirs) else {
            continue;
        };
        if theirs != mine {
            continue;
        }
        let their_total = (distance / (v0 * dt)).round() as u64;
        for (step, id) in super::status(store, &key)?.checkpoints {
            // A checkpoint is interchangeable where both runs treat its step alike: regular
            // (a full snapshot, the new delta base) in both, or in neither.
            let regular = step.is_multiple_of(cad.checkpoint);
            let shared = step <= cad.total
                && (regular || step == cad.total) == (regular || step == their_total);
            if shared && best.is_none_or(|b| step > b.0) && store.read_raw(&id).is_ok() {
                best = Some((step, step as f64 * dt, id));
            }
        }
    }
    let Some((step, t, id)) = best else {
        return Ok(None);
    };
    let own = super::status(store, &running.key)?
        .checkpoints
        .iter()
        .filter(|(_, c)| Some(*c) == running.resume)
        .map(|(s, _)| *s)
        .max();
    if own.is_some_and(|own| own >= step) {
        return Ok(None);
    }
    let cp: TraverseCheckpoint = store.load::<crate::artifact::TraverseCheckpoint>(&id)?;
    let same = running.checkpoint("checkpoint", step, t, &cp)?;
    debug_assert_eq!(same, id);
    Ok(Some(id))
}

/// The stage key of the traverse of `scene` from packing `packing_id` (not a continuation).
pub fn key(scene: &Scene, packing_id: ObjectId) -> String {
    stage_key("traverse", &stage_params(scene, None), &[packing_id])
}

/// The traverse stage's parameters: the algorithm, the canonical scene and, for a
/// continuation, its start time; then, only for a scene that turns the energy ledger off, a
/// marker. The switch is not in the scene's bytes (`Integration::energy_ledger`), and a run
/// without its ledger is another artefact (NaN ledger columns), so it needs a key of its own;
/// every other key stays as it was.
fn stage_params(scene: &Scene, t0: Option<f64>) -> serde_json::Value {
    let mut params = vec![
        canonical_params(&TRAVERSE_ALGORITHM),
        canonical_params(&canonical_scene(scene)),
    ];
    params.extend(t0.map(|t0| canonical_params(&t0)));
    if !scene.integration.energy_ledger {
        params.push(canonical_params(&"no energy ledger"));
    }
    serde_json::Value::Array(params)
}

/// Runs a traverse from `packing_id`, or, with `continued`, from another run's state.
pub fn run_from(
    store: &Store,
    scene: &Scene,
    packing_id: ObjectId,
    continued: Option<Continuation>,
    progress: Progress<'_>,
) -> Result<TraverseOutcome, StageError> {
    let t0 = continued.map_or(0.0, |c| c.t0);
    let mut inputs = vec![packing_id];
    inputs.extend(continued.map(|c| c.state));
    let params = stage_params(scene, continued.map(|c| c.t0));
    let key = stage_key("traverse", &params, &inputs);
    let running = match begin(store, "traverse", &params, &inputs)? {
        Begin::Cached(outputs) => {
            let id = super::output_id(&outputs, "artifact", &key)?;
            let run = store.load::<crate::artifact::Run>(&id)?;
            return Ok(TraverseOutcome {
                key,
                artifact: id,
                cached: true,
                run,
            });
        }
        Begin::Run(r) => r,
    };
    let packing: Packing = store.load::<crate::artifact::Packing>(&packing_id)?;
    let mut cad = Cadence::of(scene);
    let mut world = build::traverse_world_at(scene, &packing, t0);
    if let Some(c) = continued {
        let mut state: DynState = store.load::<crate::artifact::DynState>(&c.state)?;
        state.step = 0;
        world.restore(&state);
        let left = scene.traverse.distance - scene.traverse.v0 * t0;
        cad.total = (left / (scene.traverse.v0 * scene.integration.dt))
            .round()
            .max(0.0) as u64;
    }
    let mut last_good = (t0, ObjectId([0; 32]));
    let resume = if continued.is_none() {
        adopt_prefix(store, &running, &params, &inputs, &cad)?.or(running.resume)
    } else {
        running.resume
    };
    let (mut stats, mut chunks, mut snapshots, mut base) = match resume {
        Some(id) => {
            last_good.1 = id;
            let cp: TraverseCheckpoint = store.load::<crate::artifact::TraverseCheckpoint>(&id)?;
            let state: DynState = store.load::<crate::artifact::DynState>(&cp.state)?;
            world.restore(&state);
            let base: DynState = store.load::<crate::artifact::DynState>(&cp.base)?;
            (cp.stats, cp.series, cp.snapshots, (cp.base, base))
        }
        None => {
            let state = world.dyn_state();
            let id = store.save(&state)?;
            let snaps = vec![SnapshotRef {
                step: 0,
                t: t0,
                object: id,
                full: true,
            }];
            let cp = TraverseCheckpoint {
                state: id,
                base: id,
                stats: DragStats::default(),
                series: Vec::new(),
                snapshots: snaps.clone(),
            };
            let cp_id = running.checkpoint("checkpoint", 0, t0, &cp)?;
            last_good = (t0, cp_id);
            (DragStats::default(), Vec::new(), snaps, (id, state))
        }
    };

    let cell = scene.cell.expect("validated: traverse needs a cell");
    let roi = [0.5 * ROI_FRACTION * cell.lx, 0.5 * ROI_FRACTION * cell.ly];
    let basal_intruder = world.laws.basal.map_or(0.0, |b| b.intruder_force);
    let v_dir = 1.0f64.copysign(scene.traverse.v0);
    let mut pending: Vec<SeriesRow> = Vec::new();
    let overlap_limit = 0.5 * scene.grains.small_diameter;
    let mut last_ft = 0.0;
    let ledger = world.energy_ledger;
    // A ledger column of the series: NaN for a run without the ledger.
    let booked = |x: f64| if ledger { x } else { f64::NAN };

    while world.step < cad.total {
        let mut bad: Option<String> = None;
        // Every step books the drag and the energy ledger, which the fused step shows
        // (`World::step_light`); a series row also needs the grains' full-step state.
        if !world.step.is_multiple_of(cad.series) {
            world.step_light(&mut |v| {
                account(&mut stats, v, roi, basal_intruder, v_dir, ledger);
            });
        } else {
            world.step_observed(&mut |w: &World| {
                let n = w.step;
                let (fc, fb_x, ft_mag, fc_mag, xi) =
                    account(&mut stats, &w.view(), roi, basal_intruder, v_dir, ledger);
                let (gg, gi, gw) = w.contact_counts();
                let (ke, kr) = w.kinetic_energy();
                let elastic = w.elastic_energy();
                if n == 0 {
                    stats.energy0 = ke + kr + elastic;
                }
                let k = stats.interval_steps as f64;
                let row = SeriesRow {
                    step: n,
                    t: t0 + w.time(),
                    x_intruder: xi[0],
                    fc_x: fc[0],
                    fc_y: fc[1],
                    fc: fc_mag,
                    fb_x,
                    ft: ft_mag,
                    fc_mean: stats.interval_fc / k,
                    ft_mean: stats.interval_ft / k,
                    contacts: gg as u32,
                    intruder_contacts: gi as u32,
                    wall_contacts: gw as u32,
                    stuck_fraction: w.stuck_count() as f64 / w.len() as f64,
                    kinetic_energy: ke,
                    rotational_energy: kr,
                    max_overlap: w.max_overlap(),
                    elastic_energy: elastic,
                    work_intruder: stats.work,
                    dissipated_contacts: booked(stats.dissipated_contacts),
                    dissipated_basal: booked(stats.dissipated_basal),
                    history_work: booked(stats.history_work),
                    energy_residual: booked(
                        stats.work + stats.history_work
                            - stats.dissipated_contacts
                            - stats.dissipated_basal
                            - (ke + kr + elastic - stats.energy0),
                    ),
                };
                stats.interval_steps = 0;
                stats.interval_fc = 0.0;
                stats.interval_ft = 0.0;
                if !w.is_finite() || !ke.is_finite() {
                    bad = Some(format!(
                        "non-finite state at step {n} (t = {:.5} s)",
                        t0 + w.time()
                    ));
                } else if row.max_overlap > overlap_limit {
                    bad = Some(format!(
                        "overlap {:.3e} m above half a small diameter at step {n} (t = {:.5} s)",
                        row.max_overlap,
                        t0 + w.time()
                    ));
                } else if let Some(what) = energy_alarm(&row, stats.energy0, ledger) {
                    bad = Some(what);
                }
                last_ft = ft_mag;
                pending.push(row);
            });
        }
        if let Some(what) = bad {
            return Err(unstable(&running, &world, scene, t0, what, last_good)?);
        }
        let m = world.step;
        let stop = interrupted();
        let regular = m.is_multiple_of(cad.checkpoint) || m == cad.total;
        if regular || stop {
            if !world.is_finite() || world.max_overlap() > overlap_limit {
                let what = format!(
                    "state at step {m} (t = {:.5} s) is non-finite or overlapping by more \
                     than half a small diameter",
                    t0 + world.time()
                );
                return Err(unstable(&running, &world, scene, t0, what, last_good)?);
            }
            let state = world.dyn_state();
            let id = store.save(&state)?;
            if !pending.is_empty() {
                chunks.push(store.save(&pending)?);
                pending.clear();
            }
            if regular {
                snapshots.push(SnapshotRef {
                    step: m,
                    t: t0 + world.time(),
                    object: id,
                    full: true,
                });
                base = (id, state);
            } else if m.is_multiple_of(cad.snapshot) {
                // A signal on a snapshot step: the snapshot is stored exactly as without it.
                let delta = snapshot::encode(&state, &base.1, base.0);
                snapshots.push(SnapshotRef {
                    step: m,
                    t: t0 + world.time(),
                    object: store.save(&delta)?,
                    full: false,
                });
            }
            let cp = TraverseCheckpoint {
                state: id,
                base: base.0,
                stats,
                series: chunks.clone(),
                snapshots: snapshots.clone(),
            };
            let cp_id = running.checkpoint("checkpoint", m, t0 + world.time(), &cp)?;
            last_good = (t0 + world.time(), cp_id);
            if stop && m < cad.total {
                running.fail(super::INTERRUPTED_BY_SIGNAL)?;
                return Err(StageError::Interrupted {
                    stage: "traverse".into(),
                    key,
                    step: m,
                });
            }
        } else if m.is_multiple_of(cad.snapshot) {
            let delta = snapshot::encode(&world.dyn_state(), &base.1, base.0);
            let id = store.save(&delta)?;
            snapshots.push(SnapshotRef {
                step: m,
                t: t0 + world.time(),
                object: id,
                full: false,
            });
        }
        if m.is_multiple_of(1000) {
            let xi = world.intruder_state().map_or([f64::NAN; 2], |(x, _)| x);
            progress(m, cad.total, xi[0], last_ft);
        }
    }
    let pieces = Pieces {
        packing_id,
        continued,
        stats,
        chunks,
        snapshots,
        final_state: base.0,
    };
    finish(store, running, scene, &world, pieces)
}

/// Books one step's drag (contact force, and the total with the intruder's own basal
/// friction) and energy flows into `stats`; returns F_c, F_b,x, |F_total|, |F_c| and the
/// intruder's position.
fn account(
    stats: &mut DragStats,
    v: &StepView,
    roi: [f64; 2],
    basal_intruder: f64,
    v_dir: f64,
    ledger: bool,
) -> ([f64; 2], f64, f64, f64, [f64; 2]) {
    let fc = v.intruder_force;
    let fb_x = -basal_intruder * v_dir;
    let ft = [fc[0] + fb_x, fc[1]];
    let fc_mag = (fc[0] * fc[0] + fc[1] * fc[1]).sqrt();
    let ft_mag = (ft[0] * ft[0] + ft[1] * ft[1]).sqrt();
    // A scene without an intruder (listed grains, say) has no drag and no ROI window.
    let xi = v.intruder.map_or([f64::NAN; 2], |(x, _)| x);
    stats.steps += 1;
    stats.sum_fc += fc_mag;
    stats.sum_ft += ft_mag;
    if xi[0].abs() <= roi[0] && xi[1].abs() <= roi[1] {
        stats.roi_steps += 1;
        stats.roi_sum_fc += fc_mag;
        stats.roi_sum_fc2 += fc_mag * fc_mag;
        stats.roi_sum_ft += ft_mag;
        stats.roi_sum_ft2 += ft_mag * ft_mag;
        stats.roi_max_ft = stats.roi_max_ft.max(ft_mag);
    }
    stats.interval_steps += 1;
    stats.interval_fc += fc_mag;
    stats.interval_ft += ft_mag;
    let e = v.energy;
    stats.work += e.boundary_work;
    // Without the ledger its terms are NaN and its sums stay at zero (the series shows NaN).
    if ledger {
        stats.dissipated_contacts += e.contact_dissipation;
        stats.dissipated_basal += e.basal_dissipation;
        stats.history_work += e.history_work;
    }
    (fc, fb_x, ft_mag, fc_mag, xi)
}

/// What a finished traverse assembles into its artefact.
struct Pieces {
    packing_id: ObjectId,
    continued: Option<Continuation>,
    stats: DragStats,
    chunks: Vec<ObjectId>,
    snapshots: Vec<SnapshotRef>,
    final_state: ObjectId,
}

fn finish(
    store: &Store,
    running: Running,
    scene: &Scene,
    world: &World,
    pieces: Pieces,
) -> Result<TraverseOutcome, StageError> {
    let Pieces {
        packing_id,
        continued,
        stats,
        chunks,
        snapshots,
        final_state,
    } = pieces;
    let mut series = Vec::new();
    for c in &chunks {
        let rows: Vec<SeriesRow> = store.load::<Vec<crate::artifact::SeriesRow>>(c)?;
        series.extend(rows);
    }
    let cell = scene.cell.expect("validated");
    let v0 = scene.traverse.v0.abs();
    let x0 = scene.intruder.map_or(f64::NAN, |i| i.start[0]);
    let roi = 0.5 * ROI_FRACTION * cell.lx;
    let mean = |s: f64, n: u64| if n > 0 { s / n as f64 } else { 0.0 };
    let std = |s: f64, s2: f64, n: u64| {
        if n > 1 {
            let m = s / n as f64;
            ((s2 / n as f64 - m * m).max(0.0) * n as f64 / (n - 1) as f64).sqrt()
        } else {
            0.0
        }
    };
    let mean_ft = mean(stats.roi_sum_ft, stats.roi_steps);
    let summary = RunSummary {
        roi_window: [(-roi - x0) / v0, (roi - x0) / v0],
        mean_fd_contact: mean(stats.roi_sum_fc, stats.roi_steps),
        mean_fd_total: mean_ft,
        std_fd_contact: std(stats.roi_sum_fc, stats.roi_sum_fc2, stats.roi_steps),
        std_fd_total: std(stats.roi_sum_ft, stats.roi_sum_ft2, stats.roi_steps),
        peak_to_mean_total: if mean_ft > 0.0 {
            stats.roi_max_ft / mean_ft
        } else {
            0.0
        },
        roi_steps: stats.roi_steps,
        mean_fd_contact_all: mean(stats.sum_fc, stats.steps),
        mean_fd_total_all: mean(stats.sum_ft, stats.steps),
    };
    let run = Run {
        packing: packing_id,
        continued,
        scene: canonical_scene(scene),
        steps: world.step,
        series,
        snapshots,
        final_state,
        summary,
    };
    let artifact = store.save(&run)?;
    let key = running.key.clone();
    running.finish(BTreeMap::from([("artifact".to_string(), artifact.hex())]))?;
    Ok(TraverseOutcome {
        key,
        artifact,
        cached: false,
        run,
    })
}

/// The objects a stored traverse object names (for `verify`'s reachability): a run its
/// packing, stored states and final state; a checkpoint its states, series chunks and
/// snapshots. `body` is the encoded value, as `Store::read_raw` returns it.
pub fn references(kind: &str, body: &[u8]) -> Vec<ObjectId> {
    use crate::store::codec::decode;
    let states = |s: &[SnapshotRef]| s.iter().map(|r| r.object).collect::<Vec<_>>();
    match kind {
        Run::KIND => decode::<Run>(body).map_or(Vec::new(), |r| {
            let mut v = states(&r.snapshots);
            v.extend([r.packing, r.final_state]);
            v.extend(r.continued.map(|c| c.state));
            v
        }),
        TraverseCheckpoint::KIND => decode::<TraverseCheckpoint>(body).map_or(Vec::new(), |c| {
            let mut v = states(&c.snapshots);
            v.extend([c.state, c.base]);
            v.extend(c.series);
            v
        }),
        StateDelta::KIND => {
            decode::<snapshot::StateDelta>(body).map_or(Vec::new(), |d| vec![d.base])
        }
        _ => Vec::new(),
    }
}
