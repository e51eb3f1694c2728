//! `analyze`: drag statistics, networks and fabric by region, chain reach and cavity, per
//! stored snapshot of a run (docs/PHYSICS.md §7). Reads the store only: every frame is a stored
//! state whose forces are re-evaluated exactly as the run did. Cached by its key (the run and
//! the analysis parameters), so changing an analysis parameter reruns only the analysis.

use std::collections::BTreeMap;

use super::traverse;
use super::{Begin, StageError, begin, canonical_params, stage_key};
use crate::analysis::drag::mean_error;
use crate::analysis::fabric::{self, Network, SplitMeasure};
use crate::analysis::frame_of;
use crate::analysis::reach::{self, CavityParams};
use crate::analysis::tracking::{self, ChainSelection};
use crate::artifact::{
    Analysis, AnalyzeParams, ChainTrack, FabricRow, FrameRow, NetworkAverage, Run, SnapshotRef,
};
use crate::store::{ObjectId, Store, StoreError};

/// Version of the analysis, part of its key (2: chain tracking; 3: the averaging window).
pub const ANALYZE_ALGORITHM: u32 = 3;

/// The stage key of the analysis of run `run_id` with `params`.
pub fn key(run_id: ObjectId, params: &AnalyzeParams) -> String {
    stage_key(
        "analyze",
        &canonical_params(&(ANALYZE_ALGORITHM, params)),
        &[run_id],
    )
}

/// What [`run`] returns.
#[derive(Debug, Clone)]
pub struct AnalyzeOutcome {
    /// Key.
    pub key: String,
    /// Artefact id.
    pub artifact: ObjectId,
    /// From the cache.
    pub cached: bool,
    /// The analysis.
    pub analysis: Analysis,
    /// The mean grain diameter d_g of the run's scene (m), the unit of the chain reach.
    pub grain_diameter: f64,
    /// ⟨L_cell⟩ (m): the largest ⟨L⟩ the cell allows ([`window_cell_reach`]).
    pub cell_reach: f64,
}

/// Runs (or returns cached) the analysis of run `run_id`.
pub fn run(
    store: &Store,
    run_id: ObjectId,
    params: AnalyzeParams,
) -> Result<AnalyzeOutcome, StageError> {
    let key_params = canonical_params(&(ANALYZE_ALGORITHM, &params));
    let key = stage_key("analyze", &key_params, &[run_id]);
    let running = match begin(store, "analyze", &key_params, &[run_id])? {
        Begin::Cached(outputs) => {
            let id = super::output_id(&outputs, "artifact", &key)?;
            let analysis = store.load::<crate::artifact::Analysis>(&id)?;
            let run = store.load::<Run>(&run_id)?;
            return Ok(AnalyzeOutcome {
                key,
                artifact: id,
                cached: true,
                cell_reach: window_cell_reach(&analysis, &run.scene),
                analysis,
                grain_diameter: run.scene.grains.mean_diameter(),
            });
        }
        Begin::Run(r) => r,
    };
    let run: Run = store.load::<crate::artifact::Run>(&run_id)?;
    let analysis = analyze(store, run_id, &run, params)?;
    let artifact = store.save(&analysis)?;
    running.finish(BTreeMap::from([("artifact".to_string(), artifact.hex())]))?;
    Ok(AnalyzeOutcome {
        key,
        artifact,
        cached: false,
        cell_reach: window_cell_reach(&analysis, &run.scene),
        analysis,
        grain_diameter: run.scene.grains.mean_diameter(),
    })
}

/// ⟨L_cell⟩ (m): [`reach::cell_reach`] averaged over the frames that ⟨L⟩ averages (the
/// averaging window), the intruder at each frame's x and its path's y, the centres' box
/// inset by the smaller grain radius. ⟨L⟩ close to it means the bearing component attached
/// to the intruder spans the cell, so the cell, not the chains, sets ⟨L⟩ (docs/PHYSICS.md
/// §7.7). NaN for a scene without a cell or an intruder, or a window without frames.
pub fn window_cell_reach(a: &Analysis, scene: &crate::scene::Scene) -> f64 {
    let (Some(cell), Some(intruder)) = (scene.cell, scene.intruder.as_ref()) else {
        return f64::NAN;
    };
    let half = [0.5 * cell.lx, 0.5 * cell.ly];
    let radius = 0.5 * scene.grains.small_diameter.min(scene.grains.large_diameter);
    let [t_in, t_out] = a.window;
    let (sum, frames) = a
        .frames
        .iter()
        .filter(|f| f.t >= t_in && f.t <= t_out)
        .fold((0.0, 0usize), |(sum, k), f| {
            let bound = reach::cell_reach(half, [f.x_intruder, intruder.start[1]], radius);
            (sum + bound, k + 1)
        });
    sum / frames as f64
}

/// The walls' share of the intruder's push over the averaging window: the mean of the walls'
/// net x-load over the mean contact drag ([`crate::analysis::walls::pushes`]), from every
/// `every`-th stored state of the window re-evaluated as the run computed it. About 0 where
/// the grains' basal friction holds the intruder's load, about 1 where a network spanning the
/// cell hands it to the walls. NaN for a scene without walls or a window without states.
pub fn walls_share(store: &Store, run: &Run, every: usize) -> Result<f64, StoreError> {
    if !run.scene.cell.is_some_and(|c| c.walls) {
        return Ok(f64::NAN);
    }
    let [t_in, t_out] = averaging_window(run);
    let (mut walls, mut intruder) = (0.0, 0.0);
    // One world, built at the first state and restored to each of the others.
    let mut world: Option<crate::physics::world::World> = None;
    for snap in run
        .snapshots
        .iter()
        .filter(|s| s.t >= t_in && s.t <= t_out)
        .step_by(every.max(1))
    {
        let world = match &mut world {
            Some(w) => {
                w.restore(&traverse::load_state(store, snap)?);
                w
            }
            None => world.insert(traverse::world_at(store, run, snap)?),
        };
        world.evaluate_forces();
        let p = crate::analysis::walls::pushes(&frame_of(world));
        walls += p.walls;
        intruder += p.intruder;
    }
    Ok(walls / intruder)
}

/// The analysis of a run (pure: reads the store, writes nothing).
pub fn analyze(
    store: &Store,
    run_id: ObjectId,
    run: &Run,
    params: AnalyzeParams,
) -> Result<Analysis, StageError> {
    let cell = run.scene.cell.expect("validated");
    let walls = cell.walls.then_some([0.5 * cell.lx, 0.5 * cell.ly]);
    let regions = fabric::regions(cell.lx, cell.ly);
    let [t_in, t_out] = averaging_window(run);
    let in_window = |t: f64| t >= t_in && t <= t_out;

    let pick = |f: fn(&crate::artifact::SeriesRow) -> f64| -> Vec<f64> {
        run.series
            .iter()
            .filter(|r| in_window(r.t))
            .map(f)
            .collect()
    };
    let drag_contact = mean_error(&pick(|r| r.fc_mean));
    let drag_total = mean_error(&pick(|r| r.ft_mean));

    let mut frames = Vec::new();
    let mut rows = Vec::new();
    let mut world = traverse::world_at(store, run, &run.snapshots[0])?;
    let mut base: Option<(ObjectId, crate::physics::world::DynState)> = None;
    let stride = params.snapshot_stride.max(1) as usize;
    for snap in run.snapshots.iter().step_by(stride) {
        let state = if snap.full {
            let s: crate::physics::world::DynState =
                store.load::<crate::artifact::DynState>(&snap.object)?;
            base = Some((snap.object, s.clone()));
            s
        } else {
            let delta: crate::artifact::delta::StateDelta =
                store.load::<crate::artifact::StateDelta>(&snap.object)?;
            if base.as_ref().is_none_or(|b| b.0 != delta.base) {
                base = Some((
                    delta.base,
                    store.load::<crate::artifact::DynState>(&delta.base)?,
                ));
            }
            let b = &base.as_ref().expect("just set").1;
            crate::artifact::delta::decode(&delta, b).map_err(|e| StoreError::Corrupt {
                id: snap.object.hex(),
                reason: e.to_string(),
            })?
        };
        world.restore(&state);
        world.evaluate_forces();
        let frame = frame_of(&world);
        let (labels, threshold) = fabric::split(&frame, params.split, &regions[1]);
        for (net, wanted) in [
            (0u8, None),
            (1, Some(Network::Bearing)),
            (2, Some(Network::Dissipative)),
        ] {
            let member = |k: usize| match wanted {
                None => labels[k] != Network::Wall,
                Some(w) => labels[k] == w,
            };
            for (ri, region) in regions.iter().enumerate() {
                rows.push(FabricRow {
                    step: snap.step,
                    t: snap.t,
                    network: net,
                    region: ri as u8,
                    fabric: fabric::fabric(&frame, &member, region),
                });
            }
        }
        let cav = |probe: f64| {
            let c = reach::cavity(
                &frame,
                walls,
                &CavityParams {
                    probe,
                    pixel: params.pixel,
                    ..CavityParams::default()
                },
            );
            [c.area, c.length, c.width]
        };
        frames.push(FrameRow {
            step: snap.step,
            t: snap.t,
            x_intruder: frame.intruder[0],
            threshold,
            contacts: labels.iter().filter(|l| **l != Network::Wall).count() as u32,
            bearing: labels.iter().filter(|l| **l == Network::Bearing).count() as u32,
            reach: reach::chain_reach(&frame, &labels, false),
            reach_edge: reach::chain_reach(&frame, &labels, true),
            cavity_small: cav(params.probes[0]),
            cavity_large: cav(params.probes[1]),
        });
    }
    let roi_average = [0u8, 1, 2].map(|net| {
        let sel: Vec<&fabric::Fabric> = rows
            .iter()
            .filter(|r| r.network == net && r.region == 1 && in_window(r.t) && r.fabric.n > 0)
            .map(|r| &r.fabric)
            .collect();
        let k = sel.len().max(1) as f64;
        NetworkAverage {
            z: sel.iter().map(|f| f.z).sum::<f64>() / k,
            rho: sel.iter().map(|f| f.rho).sum::<f64>() / k,
            frames: sel.len() as u32,
        }
    });
    let window: Vec<&FrameRow> = frames.iter().filter(|f| in_window(f.t)).collect();
    let k = window.len().max(1) as f64;
    let l_mean = window.iter().map(|f| f.reach).sum::<f64>() / k;
    let l_std = (window
        .iter()
        .map(|f| (f.reach - l_mean).powi(2))
        .sum::<f64>()
        / k)
        .sqrt();
    Ok(Analysis {
        run: run_id,
        params,
        window: [t_in, t_out],
        drag_contact,
        drag_total,
        roi_average,
        reach: [l_mean, l_std],
        cavity_area: [
            window.iter().map(|f| f.cavity_small[0]).sum::<f64>() / k,
            window.iter().map(|f| f.cavity_large[0]).sum::<f64>() / k,
        ],
        chains: chain_tracks(store, run, &params)?,
        frames,
        fabric: rows,
    })
}

/// The averaging window: the part of the ROI window the run covers, or the whole run if it
/// never enters the ROI (a shortened traverse).
pub fn averaging_window(run: &Run) -> [f64; 2] {
    let [t_in, t_out] = run.summary.roi_window;
    let start = run.series.first().map_or(0.0, |r| r.t);
    let end = run.series.last().map_or(0.0, |r| r.t);
    if t_in < end {
        [t_in.max(start), t_out.min(end)]
    } else {
        [start, end]
    }
}

/// Chains selected at `params.chain_frames` stored states spread over the ROI window and
/// followed by replay.
fn chain_tracks(
    store: &Store,
    run: &Run,
    params: &AnalyzeParams,
) -> Result<Vec<ChainTrack>, StageError> {
    // Chains are a steady-state measurement (the paper's are in the ROI window): a run that
    // never reaches the ROI has none to follow.
    let end = run.series.last().map_or(0.0, |r| r.t);
    if params.chain_frames == 0 || run.summary.roi_window[0] >= end {
        return Ok(Vec::new());
    }
    let [t_in, t_out] = averaging_window(run);
    let inside: Vec<&crate::artifact::SnapshotRef> = run
        .snapshots
        .iter()
        .filter(|s| s.t >= t_in && s.t <= t_out && s.step < run.steps)
        .collect();
    if inside.is_empty() {
        return Ok(Vec::new());
    }
    let dt = run.scene.integration.dt;
    let every = ((params.chain_cadence / dt).round() as u64).max(1);
    let max_steps = (params.chain_window / dt).round() as u64;
    let k = params.chain_frames as usize;
    let mut picked: Vec<usize> = (0..k)
        .map(|i| (2 * i + 1) * inside.len() / (2 * k))
        .collect();
    picked.dedup();
    let mut out = Vec::new();
    for i in picked {
        out.extend(track_chains(
            store,
            run,
            inside[i],
            params.chain_min as usize,
            every,
            max_steps,
            params.split,
        )?);
    }
    Ok(out)
}

/// The ROI of `run`'s cell (docs/PHYSICS.md §7.2).
pub fn roi_of(run: &Run) -> fabric::Region {
    let cell = run.scene.cell.expect("validated");
    fabric::regions(cell.lx, cell.ly)[1]
}

/// Selects the chains of at least `min_len` grains at stored state `snap` of `run` and follows
/// them by replaying the run every `every` steps for at most `max_steps` steps
/// ([`tracking::track`]).
pub fn track_chains(
    store: &Store,
    run: &Run,
    snap: &SnapshotRef,
    min_len: usize,
    every: u64,
    max_steps: u64,
    split: SplitMeasure,
) -> Result<Vec<ChainTrack>, StageError> {
    let d_g = 0.5 * (run.scene.grains.small_diameter + run.scene.grains.large_diameter);
    let world = traverse::world_at(store, run, snap)?;
    let select = ChainSelection {
        min_len,
        every,
        max_steps,
        split,
    };
    Ok(tracking::track(world, snap.t, &roi_of(run), d_g, select))
}
