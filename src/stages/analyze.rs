//! `analyze`: drag statistics, networks and fabric by region, chain reach and cavity, per
//! stored snapshot of a run (PHYSICS.md §7). Reads the store only: every frame is a stored
//! state whose forces are re-evaluated exactly as the run did. Cached by its key (the run and
//! the analysis parameters), so changing an analysis parameter reruns only the analysis.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::traverse::{self, Run};
use super::{Begin, StageError, begin, canonical_params, stage_key};
use crate::analysis::drag::{MeanError, mean_error};
use crate::analysis::fabric::{self, Network, SplitMeasure};
use crate::analysis::frame_of;
use crate::analysis::reach::{self, CavityParams};
use crate::output::table::{Column, Table};
use crate::store::{ObjectId, Store};

/// Object kind of an analysis.
pub const ANALYSIS_KIND: &str = "analysis";

/// Version of the analysis, part of its key (2: chain tracking; 3: the averaging window).
pub const ANALYZE_ALGORITHM: u32 = 3;

/// Analysis parameters (PHYSICS.md §9 items 10–13).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnalyzeParams {
    /// Force measure of the bearing/dissipative split.
    pub split: SplitMeasure,
    /// Probe radii of the cavity measurement (m).
    pub probes: [f64; 2],
    /// Raster pixel of the cavity (m).
    pub pixel: f64,
    /// Stored states, spread evenly over the ROI window, at which chains are selected and
    /// followed (0: no chain analysis).
    pub chain_frames: u32,
    /// Shortest chain kept (grains; the paper's example has 23, PHYSICS.md §7.9 keeps ≥ 15).
    pub chain_min: u32,
    /// Replay cadence of chain tracking (s; 2 ms in PHYSICS.md §7.9).
    pub chain_cadence: f64,
    /// Longest replay per selection (s).
    pub chain_window: f64,
    /// Analyse every k-th stored state only (1: all): the effect of a coarser snapshot cadence,
    /// measured without re-simulating (the speed–accuracy study).
    pub snapshot_stride: u32,
}

impl Default for AnalyzeParams {
    fn default() -> Self {
        AnalyzeParams {
            // The threshold from the ROI's own contacts (DECISIONS.md D23).
            split: SplitMeasure::TotalRoi,
            probes: [1.0e-3, 2.0e-3],
            pixel: 0.25e-3,
            chain_frames: 11,
            chain_min: 15,
            chain_cadence: 2e-3,
            chain_window: 1.0,
            snapshot_stride: 1,
        }
    }
}

/// Per-frame results.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrameRow {
    /// Step.
    pub step: u64,
    /// Time (s).
    pub t: f64,
    /// Intruder x (m).
    pub x_intruder: f64,
    /// Mean pair-contact force f̄, the bearing threshold (N).
    pub threshold: f64,
    /// Pair contacts (grain–grain and grain–intruder).
    pub contacts: u32,
    /// Bearing contacts.
    pub bearing: u32,
    /// L: reach of the intruder's bearing component to grain centres (m).
    pub reach: f64,
    /// L to the far edge of the farthest grain (m).
    pub reach_edge: f64,
    /// Cavity area, length, width with the first probe (m², m, m).
    pub cavity_small: [f64; 3],
    /// The same with the second probe.
    pub cavity_large: [f64; 3],
}

/// Per-frame fabric of one network in one region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FabricRow {
    /// Step.
    pub step: u64,
    /// Time (s).
    pub t: f64,
    /// 0 all pair contacts, 1 bearing, 2 dissipative.
    pub network: u8,
    /// Index into [`fabric::regions`] (0 all, 1 roi, 2–10 regions I–IX).
    pub region: u8,
    /// The fabric.
    pub fabric: fabric::Fabric,
}

/// Time averages over the ROI window (spatial ROI region), per network.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NetworkAverage {
    /// ⟨Z⟩.
    pub z: f64,
    /// ⟨ρ⟩.
    pub rho: f64,
    /// Frames averaged.
    pub frames: u32,
}

/// The analysis artefact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    /// The run analysed.
    pub run: ObjectId,
    /// Parameters.
    pub params: AnalyzeParams,
    /// ⟨F_D,contact⟩ over the ROI window, from the per-interval means of every step.
    pub drag_contact: MeanError,
    /// ⟨F_D,total⟩ over the ROI window.
    pub drag_total: MeanError,
    /// Frames.
    pub frames: Vec<FrameRow>,
    /// Fabric rows.
    pub fabric: Vec<FabricRow>,
    /// The time window of every average (s): the ROI window (the intruder centre inside the
    /// ROI, PHYSICS.md §7.2), or the whole run when the run never reaches it.
    pub window: [f64; 2],
    /// Window averages for all, bearing, dissipative (spatial ROI).
    pub roi_average: [NetworkAverage; 3],
    /// ⟨L⟩ over the ROI window (m) and its standard deviation.
    pub reach: [f64; 2],
    /// ⟨cavity area⟩ over the ROI window with each probe (m²).
    pub cavity_area: [f64; 2],
    /// Tracked chains (Figs. 7–9).
    pub chains: Vec<ChainTrack>,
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
}

/// Runs (or returns cached) the analysis of run `run_id`.
pub fn run(
    store: &Store,
    run_id: ObjectId,
    params: AnalyzeParams,
) -> Result<AnalyzeOutcome, StageError> {
    let fail = |message: String| StageError::Failed {
        stage: "analyze".into(),
        message,
    };
    let key_params = canonical_params(&(ANALYZE_ALGORITHM, &params));
    let key = stage_key("analyze", &key_params, &[run_id]);
    let running = match begin(store, "analyze", &key_params, &[run_id])? {
        Begin::Cached(outputs) => {
            let id: ObjectId = outputs["artifact"].parse().map_err(fail)?;
            let analysis = store.get(ANALYSIS_KIND, &id)?;
            return Ok(AnalyzeOutcome {
                key,
                artifact: id,
                cached: true,
                analysis,
            });
        }
        Begin::Run(r) => r,
    };
    let run: Run = store.get(traverse::RUN_KIND, &run_id)?;
    let analysis = analyze(store, run_id, &run, params)?;
    let artifact = store.put(ANALYSIS_KIND, &analysis)?;
    running.finish(BTreeMap::from([("artifact".to_string(), artifact.hex())]))?;
    Ok(AnalyzeOutcome {
        key,
        artifact,
        cached: false,
        analysis,
    })
}

/// The analysis of a run (pure: reads the store, writes nothing).
pub fn analyze(
    store: &Store,
    run_id: ObjectId,
    run: &Run,
    params: AnalyzeParams,
) -> Result<Analysis, StageError> {
    let fail = |message: String| StageError::Failed {
        stage: "analyze".into(),
        message,
    };
    let cell = run.scene.cell.expect("validated");
    let walls = cell.walls.then_some([0.5 * cell.lx, 0.5 * cell.ly]);
    let regions = fabric::regions(cell.lx, cell.ly);
    let [t_in, t_out] = averaging_window(run);
    let in_window = |t: f64| t >= t_in && t <= t_out;

    let pick = |f: fn(&traverse::SeriesRow) -> f64| -> Vec<f64> {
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
                store.get(super::snapshot::STATE_KIND, &snap.object)?;
            base = Some((snap.object, s.clone()));
            s
        } else {
            let delta: super::snapshot::StateDelta =
                store.get(super::snapshot::SNAPSHOT_KIND, &snap.object)?;
            if base.as_ref().is_none_or(|b| b.0 != delta.base) {
                base = Some((
                    delta.base,
                    store.get(super::snapshot::STATE_KIND, &delta.base)?,
                ));
            }
            let b = &base.as_ref().expect("just set").1;
            super::snapshot::decode(&delta, b).map_err(&fail)?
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
    let inside: Vec<&traverse::SnapshotRef> = run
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

/// Writes the analysis tables (`drag.parquet`, `frames.parquet`, `fabric.parquet`) to `dir`.
pub fn write_tables(
    run: &Run,
    analysis: &Analysis,
    dir: &Path,
    source: &str,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let s = &run.series;
    let f = |g: fn(&traverse::SeriesRow) -> f64| Column::F64(s.iter().map(g).collect());
    let mut drag = Table::default();
    drag.push(
        "step",
        "step",
        Column::U64(s.iter().map(|r| r.step).collect()),
    )
    .push("t", "time since the traverse started (s)", f(|r| r.t))
    .push("x_intruder", "intruder centre x (m)", f(|r| r.x_intruder))
    .push(
        "fc_x",
        "contact force on the intruder, x (N)",
        f(|r| r.fc_x),
    )
    .push(
        "fc_y",
        "contact force on the intruder, y (N)",
        f(|r| r.fc_y),
    )
    .push("fd_contact", "|F_D,contact| at this step (N)", f(|r| r.fc))
    .push("fb_x", "intruder basal friction, x (N)", f(|r| r.fb_x))
    .push(
        "fd_total",
        "|F_D,contact + F_basal| at this step (N)",
        f(|r| r.ft),
    )
    .push(
        "fd_contact_mean",
        "mean |F_D,contact| since the previous row, every step (N)",
        f(|r| r.fc_mean),
    )
    .push(
        "fd_total_mean",
        "mean |F_D,total| since the previous row, every step (N)",
        f(|r| r.ft_mean),
    )
    .push(
        "contacts",
        "grain–grain contacts",
        Column::U32(s.iter().map(|r| r.contacts).collect()),
    )
    .push(
        "intruder_contacts",
        "grain–intruder contacts",
        Column::U32(s.iter().map(|r| r.intruder_contacts).collect()),
    )
    .push(
        "stuck_fraction",
        "fraction of grains stuck on the plate",
        f(|r| r.stuck_fraction),
    )
    .push(
        "kinetic_energy",
        "translational kinetic energy (J)",
        f(|r| r.kinetic_energy),
    )
    .push(
        "rotational_energy",
        "rotational kinetic energy (J)",
        f(|r| r.rotational_energy),
    )
    .push("max_overlap", "largest overlap (m)", f(|r| r.max_overlap));
    drag.write_parquet(&dir.join("drag.parquet"), source)?;

    let fr = &analysis.frames;
    let g = |h: fn(&FrameRow) -> f64| Column::F64(fr.iter().map(h).collect());
    let mut frames = Table::default();
    frames
        .push(
            "step",
            "step",
            Column::U64(fr.iter().map(|r| r.step).collect()),
        )
        .push("t", "time (s)", g(|r| r.t))
        .push("x_intruder", "intruder centre x (m)", g(|r| r.x_intruder))
        .push(
            "threshold",
            "mean pair-contact force, the bearing threshold (N)",
            g(|r| r.threshold),
        )
        .push(
            "contacts",
            "pair contacts",
            Column::U32(fr.iter().map(|r| r.contacts).collect()),
        )
        .push(
            "bearing",
            "bearing contacts",
            Column::U32(fr.iter().map(|r| r.bearing).collect()),
        )
        .push(
            "reach",
            "L: intruder centre to the farthest grain centre of its bearing component (m)",
            g(|r| r.reach),
        )
        .push(
            "reach_edge",
            "L to that grain's far edge (m)",
            g(|r| r.reach_edge),
        )
        .push(
            "cavity_area_small",
            "cavity area, first probe (m^2)",
            g(|r| r.cavity_small[0]),
        )
        .push(
            "cavity_length_small",
            "cavity length behind the intruder, first probe (m)",
            g(|r| r.cavity_small[1]),
        )
        .push(
            "cavity_width_small",
            "cavity width, first probe (m)",
            g(|r| r.cavity_small[2]),
        )
        .push(
            "cavity_area_large",
            "cavity area, second probe (m^2)",
            g(|r| r.cavity_large[0]),
        )
        .push(
            "cavity_length_large",
            "cavity length, second probe (m)",
            g(|r| r.cavity_large[1]),
        )
        .push(
            "cavity_width_large",
            "cavity width, second probe (m)",
            g(|r| r.cavity_large[2]),
        );
    frames.write_parquet(&dir.join("frames.parquet"), source)?;

    let cell = run.scene.cell.expect("validated");
    let names: Vec<&str> = fabric::regions(cell.lx, cell.ly)
        .iter()
        .map(|r| r.name)
        .collect();
    let fb = &analysis.fabric;
    let h = |k: fn(&FabricRow) -> f64| Column::F64(fb.iter().map(k).collect());
    let mut fab = Table::default();
    fab.push(
        "step",
        "step",
        Column::U64(fb.iter().map(|r| r.step).collect()),
    )
    .push("t", "time (s)", h(|r| r.t))
    .push(
        "network",
        "all, bearing or dissipative",
        Column::Str(
            fb.iter()
                .map(|r| ["all", "bearing", "dissipative"][r.network as usize].to_string())
                .collect(),
        ),
    )
    .push(
        "region",
        "all, roi or I..IX (Fig. 1b, row-major from the top left)",
        Column::Str(
            fb.iter()
                .map(|r| names[r.region as usize].to_string())
                .collect(),
        ),
    )
    .push(
        "n",
        "non-rattlers (>= 2 contacts of the network)",
        Column::U32(fb.iter().map(|r| r.fabric.n).collect()),
    )
    .push("z", "Z = tr R, contacts per non-rattler", h(|r| r.fabric.z))
    .push(
        "rho",
        "rho = R1 - R2, contact anisotropy",
        h(|r| r.fabric.rho),
    )
    .push(
        "angle",
        "principal direction of R (rad)",
        h(|r| r.fabric.angle),
    );
    fab.write_parquet(&dir.join("fabric.parquet"), source)?;
    write_chain_tables(run, analysis, dir, source)
}

/// Writes VTK series of every `every`-th stored state of `run` into `dir/vtk`: grains
/// (`grains_NNNNN.vtp`) and contacts with their network labels (`contacts_NNNNN.vtp`), each
/// with a `.pvd` collection for ParaView. Returns the number of frames written.
pub fn write_vtk(
    store: &Store,
    run: &Run,
    dir: &Path,
    every: usize,
    params: AnalyzeParams,
) -> Result<usize, StageError> {
    use crate::output::vtk;
    let fail = |message: String| StageError::Failed {
        stage: "analyze".into(),
        message,
    };
    let out = dir.join("vtk");
    std::fs::create_dir_all(&out).map_err(|e| fail(format!("{}: {e}", out.display())))?;
    let packing: super::pack::Packing = store.get(super::pack::PACKING_KIND, &run.packing)?;
    let mut grains_pvd = Vec::new();
    let mut contacts_pvd = Vec::new();
    for (k, snap) in run.snapshots.iter().enumerate().step_by(every.max(1)) {
        let mut world = traverse::world_at(store, run, snap)?;
        world.evaluate_forces();
        let frame = frame_of(&world);
        let (labels, _) = fabric::split(&frame, params.split, &roi_of(run));
        let fields = crate::output::vtk::GrainFields {
            velocity: world.kin.iter().map(|k| k.v).collect(),
            force: world.kin.iter().map(|k| k.f).collect(),
            stuck: world.stuck.clone(),
            kind: packing.bodies.kind.clone(),
        };
        let g = format!("grains_{k:05}.vtp");
        let c = format!("contacts_{k:05}.vtp");
        let io = |e: std::io::Error| fail(format!("{}: {e}", out.display()));
        vtk::write_grains(&frame, &fields, &out.join(&g)).map_err(io)?;
        vtk::write_contacts(&frame, &labels, &out.join(&c)).map_err(io)?;
        grains_pvd.push((snap.t, g));
        contacts_pvd.push((snap.t, c));
    }
    let io = |e: std::io::Error| fail(format!("{}: {e}", out.display()));
    vtk::write_pvd(&grains_pvd, &out.join("grains.pvd")).map_err(io)?;
    vtk::write_pvd(&contacts_pvd, &out.join("contacts.pvd")).map_err(io)?;
    Ok(grains_pvd.len())
}

/// Writes the single-run figures into `dir/figures` (PNG and SVG each): Fig. 2(a) F_D(t),
/// Fig. 3 ρ(t), Z(t) of all contacts, Fig. 4 the same for the bearing and dissipative
/// networks, Figs. 5 and 6 by region, Fig. 1(c) the force network at the stored state closest
/// to the paper's t = 53.54 s (or to the middle of the ROI window for other runs).
pub fn write_figures(
    store: &Store,
    run: &Run,
    analysis: &Analysis,
    dir: &Path,
) -> Result<Vec<String>, StageError> {
    use crate::output::figures::{self, Line};
    let fail = |message: String| StageError::Failed {
        stage: "analyze".into(),
        message,
    };
    let out = dir.join("figures");
    std::fs::create_dir_all(&out).map_err(|e| fail(format!("{}: {e}", out.display())))?;
    let mut written = Vec::new();
    let mut chart =
        |name: &str, title: &str, y: &str, lines: Vec<Line>| -> Result<(), StageError> {
            figures::line_chart(&out.join(name), title, "t (s)", y, &lines).map_err(&fail)?;
            written.push(name.to_string());
            Ok(())
        };
    let s = &run.series;
    chart(
        "fig2a_drag",
        "Fig. 2(a): drag on the intruder",
        "F_D (N)",
        vec![
            Line {
                label: "F_D total".into(),
                points: s.iter().map(|r| (r.t, r.ft)).collect(),
            },
            Line {
                label: "F_D contact".into(),
                points: s.iter().map(|r| (r.t, r.fc)).collect(),
            },
        ],
    )?;
    let series = |net: u8, region: u8, z: bool| -> Vec<(f64, f64)> {
        analysis
            .fabric
            .iter()
            .filter(|r| r.network == net && r.region == region)
            .map(|r| (r.t, if z { r.fabric.z } else { r.fabric.rho }))
            .collect()
    };
    chart(
        "fig3a_rho",
        "Fig. 3(a): contact anisotropy, whole system",
        "rho",
        vec![Line {
            label: "all".into(),
            points: series(0, 0, false),
        }],
    )?;
    chart(
        "fig3b_z",
        "Fig. 3(b): contacts per particle, whole system",
        "Z",
        vec![Line {
            label: "all".into(),
            points: series(0, 0, true),
        }],
    )?;
    for (name, title, z) in [
        (
            "fig4a_rho",
            "Fig. 4(a): anisotropy of the two networks",
            false,
        ),
        (
            "fig4b_z",
            "Fig. 4(b): contacts per particle of the two networks",
            true,
        ),
    ] {
        chart(
            name,
            title,
            if z { "Z" } else { "rho" },
            vec![
                Line {
                    label: "bearing".into(),
                    points: series(1, 0, z),
                },
                Line {
                    label: "dissipative".into(),
                    points: series(2, 0, z),
                },
            ],
        )?;
    }
    const NAMES: [&str; 9] = ["I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX"];
    for (name, title, z) in [
        (
            "fig5_rho_regions",
            "Fig. 5: contact anisotropy by region",
            false,
        ),
        (
            "fig6_z_regions",
            "Fig. 6: contacts per particle by region",
            true,
        ),
    ] {
        let lines = (0..9)
            .map(|k| Line {
                label: NAMES[k].into(),
                points: series(0, k as u8 + 2, z),
            })
            .collect();
        chart(name, title, if z { "Z" } else { "rho" }, lines)?;
    }
    let target_t = if (run.summary.roi_window[0]..=run.summary.roi_window[1]).contains(&53.54) {
        53.54
    } else {
        0.5 * (run.summary.roi_window[0] + run.summary.roi_window[1])
    };
    if let Some(snap) = run
        .snapshots
        .iter()
        .min_by(|a, b| (a.t - target_t).abs().total_cmp(&(b.t - target_t).abs()))
    {
        let mut world = traverse::world_at(store, run, snap)?;
        world.evaluate_forces();
        let frame = frame_of(&world);
        let (labels, threshold) = fabric::split(&frame, analysis.params.split, &roi_of(run));
        let half = run.scene.cell.map_or(0.1, |c| 0.25 * c.lx.min(c.ly));
        figures::network(&out.join("fig1c_network"), &frame, &labels, threshold, half)
            .map_err(&fail)?;
        written.push("fig1c_network".into());
        let cell = run.scene.cell.expect("validated");
        let walls = cell.walls.then_some([0.5 * cell.lx, 0.5 * cell.ly]);
        let params = CavityParams {
            probe: analysis.params.probes[0],
            pixel: analysis.params.pixel,
            ..CavityParams::default()
        };
        let mask = reach::cavity_mask(&frame, walls, &params);
        let c = reach::cavity_of(&frame, &mask);
        figures::cavity(
            &out.join("fig1d_cavity"),
            &frame,
            &mask,
            &format!(
                "cavity behind the intruder, t = {:.2} s, {:.1} mm probe: area {:.0} mm², length {:.1} mm",
                frame.t,
                params.probe * 1e3,
                c.area * 1e6,
                c.length * 1e3
            ),
        )
        .map_err(&fail)?;
        written.push("fig1d_cavity".into());
    }
    written.extend(write_chain_figures(analysis, dir).map_err(&fail)?);
    Ok(written)
}

/// One tracked chain: selected at a stored state, followed by replaying the run from that
/// state at a fine cadence until the chain breaks (PHYSICS.md §7.9, Figs. 7–9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainTrack {
    /// Selection time t_f (s).
    pub t_select: f64,
    /// Orientation.
    pub orientation: crate::analysis::chains::Orientation,
    /// Grains in path order.
    pub grains: Vec<u32>,
    /// Last sampled time at which the chain was present, t_b (s).
    pub t_break: f64,
    /// Whether it broke before the replay window ended.
    pub broke: bool,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// ΔS_k/d_g for each grain at each sample.
    pub displacement: Vec<Vec<f64>>,
    /// |F_D,total| at each sample (N).
    pub drag: Vec<f64>,
}

/// Selects the chains of at least `min_len` grains at stored state `snap` and follows them by
/// replaying the run every `every` steps for at most `max_steps` steps, deterministically
/// (the replay is the run itself: same state, same laws).
pub fn track_chains(
    store: &Store,
    run: &Run,
    snap: &traverse::SnapshotRef,
    min_len: usize,
    every: u64,
    max_steps: u64,
    split: SplitMeasure,
) -> Result<Vec<ChainTrack>, StageError> {
    use crate::analysis::chains;
    let d_g = 0.5 * (run.scene.grains.small_diameter + run.scene.grains.large_diameter);
    let mut world = traverse::world_at(store, run, snap)?;
    let basal = world.laws.basal.map_or(0.0, |b| b.intruder_force);
    // Select on the forces of the stored state itself (a scratch copy evaluates them).
    let mut probe = world.clone();
    probe.evaluate_forces();
    let frame0 = frame_of(&probe);
    let roi = roi_of(run);
    let (labels0, _) = fabric::split(&frame0, split, &roi_of(run));
    let selected = chains::select(&frame0, &labels0, min_len);
    let start: Vec<Vec<[f64; 2]>> = selected
        .iter()
        .map(|c| c.grains.iter().map(|&g| frame0.x[g as usize]).collect())
        .collect();
    let t0 = snap.t;
    let mut tracks: Vec<ChainTrack> = selected
        .iter()
        .map(|c| ChainTrack {
            t_select: t0,
            orientation: c.orientation,
            grains: c.grains.clone(),
            t_break: t0,
            broke: false,
            times: Vec::new(),
            displacement: Vec::new(),
            drag: Vec::new(),
        })
        .collect();
    let offset = t0 - world.time();
    for _ in 0..max_steps {
        if tracks.iter().all(|t| t.broke) {
            break;
        }
        world.step_observed(&mut |w| {
            if !(w.step - snap.step).is_multiple_of(every) {
                return;
            }
            let frame = frame_of(w);
            let (labels, _) = fabric::split(&frame, split, &roi);
            let links = chains::bearing_links(&frame, &labels);
            let fd = {
                let f = w.intruder_force;
                ((f[0] - basal).powi(2) + f[1] * f[1]).sqrt()
            };
            for ((track, chain), p0) in tracks.iter_mut().zip(&selected).zip(&start) {
                if track.broke {
                    continue;
                }
                let t = offset + w.time();
                if chains::present(&links, chain) {
                    track.t_break = t;
                } else {
                    track.broke = true;
                }
                track.times.push(t);
                track
                    .displacement
                    .push(chains::displacements(chain, p0, &frame, d_g));
                track.drag.push(fd);
            }
        });
    }
    Ok(tracks)
}

/// ΔS_k at the sample closest to t_f + `fraction` × (t_b − t_f).
fn creep_at(track: &ChainTrack, fraction: f64) -> Option<&Vec<f64>> {
    let target = track.t_select + fraction * (track.t_break - track.t_select);
    track
        .times
        .iter()
        .zip(&track.displacement)
        .filter(|(t, _)| **t <= track.t_break + 1e-12)
        .min_by(|a, b| (a.0 - target).abs().total_cmp(&(b.0 - target).abs()))
        .map(|(_, d)| d)
}

/// Creep onset: the first sample at which grain 1 has moved 0.01 d_g (PHYSICS.md §7.9 step 7).
fn creep_onset(track: &ChainTrack) -> Option<f64> {
    track
        .times
        .iter()
        .zip(&track.displacement)
        .find(|(_, d)| d.first().is_some_and(|&d1| d1 > 0.01))
        .map(|(t, _)| *t)
}

const FRACTIONS: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// Creep duration t_b − t_on, or NaN when the chain broke before its first grain crept.
fn creep(track: &ChainTrack, onset: f64) -> f64 {
    if onset <= track.t_break {
        track.t_break - onset
    } else {
        f64::NAN
    }
}

fn orientation_name(o: crate::analysis::chains::Orientation) -> &'static str {
    match o {
        crate::analysis::chains::Orientation::Parallel => "parallel",
        crate::analysis::chains::Orientation::Transverse => "transverse",
        crate::analysis::chains::Orientation::Oblique => "oblique",
    }
}

/// Writes `chains.parquet` (one row per tracked chain) and `chain_creep.parquet` (ΔS_k/d_g of
/// every grain of every chain at 25, 50, 75 and 100 % of its life).
pub fn write_chain_tables(
    run: &Run,
    analysis: &Analysis,
    dir: &Path,
    source: &str,
) -> Result<(), String> {
    let c = &analysis.chains;
    let t_c = 0.5 * (run.scene.grains.small_diameter + run.scene.grains.large_diameter)
        / run.scene.traverse.v0;
    let onset: Vec<f64> = c
        .iter()
        .map(|t| creep_onset(t).unwrap_or(f64::NAN))
        .collect();
    let mut t = Table::default();
    t.push(
        "chain",
        "chain index",
        Column::U32((0..c.len() as u32).collect()),
    )
    .push(
        "t_select",
        "selection time t_f (s)",
        Column::F64(c.iter().map(|t| t.t_select).collect()),
    )
    .push(
        "orientation",
        "parallel, transverse or oblique",
        Column::Str(
            c.iter()
                .map(|t| orientation_name(t.orientation).into())
                .collect(),
        ),
    )
    .push(
        "length",
        "grains in the chain",
        Column::U32(c.iter().map(|t| t.grains.len() as u32).collect()),
    )
    .push(
        "t_break",
        "last time the chain was present, t_b (s)",
        Column::F64(c.iter().map(|t| t.t_break).collect()),
    )
    .push(
        "broke",
        "1 if it broke within the replay window",
        Column::U32(c.iter().map(|t| t.broke as u32).collect()),
    )
    .push(
        "t_onset",
        "first time grain 1 moved 0.01 d_g (s; NaN if never)",
        Column::F64(onset.clone()),
    )
    .push(
        "creep_duration",
        "t_b - t_onset (s); NaN if it broke before grain 1 crept",
        Column::F64(c.iter().zip(&onset).map(|(t, o)| creep(t, *o)).collect()),
    )
    .push(
        "creep_over_tc",
        "creep duration over t_c = d_g/V0",
        Column::F64(
            c.iter()
                .zip(&onset)
                .map(|(t, o)| creep(t, *o) / t_c)
                .collect(),
        ),
    );
    t.write_parquet(&dir.join("chains.parquet"), source)?;
    let (mut chain, mut k, mut frac, mut ds) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, track) in c.iter().enumerate() {
        for f in FRACTIONS {
            if let Some(d) = creep_at(track, f) {
                for (g, v) in d.iter().enumerate() {
                    chain.push(i as u32);
                    k.push(g as u32 + 1);
                    frac.push(f);
                    ds.push(*v);
                }
            }
        }
    }
    let mut t = Table::default();
    t.push("chain", "chain index (chains.parquet)", Column::U32(chain))
        .push("k", "grain label, 1 touches the intruder", Column::U32(k))
        .push(
            "fraction",
            "fraction of the chain's life",
            Column::F64(frac),
        )
        .push(
            "ds",
            "displacement since selection over d_g",
            Column::F64(ds),
        );
    t.write_parquet(&dir.join("chain_creep.parquet"), source)
}

/// Figs. 8 and 9: creep along the longest transverse and parallel chains at four instants of
/// their lives, F_D around their lives, and the mean over all transverse chains.
pub fn write_chain_figures(analysis: &Analysis, dir: &Path) -> Result<Vec<String>, String> {
    use crate::analysis::chains::Orientation;
    use crate::output::figures::{self, Line};
    let out = dir.join("figures");
    let mut written = Vec::new();
    let longest = |o: Orientation| {
        analysis
            .chains
            .iter()
            .filter(|c| c.orientation == o && c.broke)
            .max_by_key(|c| c.grains.len())
    };
    for (o, tag) in [
        (Orientation::Transverse, "transverse"),
        (Orientation::Parallel, "parallel"),
    ] {
        let Some(c) = longest(o) else { continue };
        let lines = FRACTIONS
            .iter()
            .filter_map(|&f| {
                creep_at(c, f).map(|d| Line {
                    label: format!("{:.0} % of life", 100.0 * f),
                    points: d
                        .iter()
                        .enumerate()
                        .map(|(k, v)| (k as f64 + 1.0, *v))
                        .collect(),
                })
            })
            .collect::<Vec<_>>();
        let name = format!("fig8_creep_{tag}");
        figures::line_chart(
            &out.join(&name),
            &format!("Fig. 8: creep along a {tag} chain"),
            "grain k",
            "ΔS_k / d_g",
            &lines,
        )?;
        written.push(name);
        let name = format!("fig8_drag_{tag}");
        figures::line_chart(
            &out.join(&name),
            &format!(
                "Fig. 8: F_D while the {tag} chain lives (breaks at {:.3} s)",
                c.t_break
            ),
            "t (s)",
            "F_D (N)",
            &[Line {
                label: "F_D".into(),
                points: c
                    .times
                    .iter()
                    .copied()
                    .zip(c.drag.iter().copied())
                    .collect(),
            }],
        )?;
        written.push(name);
    }
    let transverse: Vec<&ChainTrack> = analysis
        .chains
        .iter()
        .filter(|c| c.orientation == Orientation::Transverse && c.broke)
        .collect();
    if !transverse.is_empty() {
        let n = transverse.iter().map(|c| c.grains.len()).min().unwrap_or(0);
        let lines = FRACTIONS
            .iter()
            .map(|&f| {
                let mean: Vec<(f64, f64)> = (0..n)
                    .map(|k| {
                        let v: Vec<f64> = transverse
                            .iter()
                            .filter_map(|c| creep_at(c, f).map(|d| d[k]))
                            .collect();
                        (
                            k as f64 + 1.0,
                            v.iter().sum::<f64>() / v.len().max(1) as f64,
                        )
                    })
                    .collect();
                Line {
                    label: format!("{:.0} % of life", 100.0 * f),
                    points: mean,
                }
            })
            .collect::<Vec<_>>();
        figures::line_chart(
            &out.join("fig9_creep_ensemble"),
            &format!(
                "Fig. 9: mean creep over {} transverse chains",
                transverse.len()
            ),
            "grain k",
            "ΔS_k / d_g",
            &lines,
        )?;
        written.push("fig9_creep_ensemble".into());
    }
    Ok(written)
}

/// The ROI of `run`'s cell (PHYSICS.md §7.2).
fn roi_of(run: &Run) -> fabric::Region {
    let cell = run.scene.cell.expect("validated");
    fabric::regions(cell.lx, cell.ly)[1]
}
