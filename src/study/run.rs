//! Running a sweep and writing its study: every point through pack → traverse → analyze,
//! several at once with one retry for a failure that is not physics, then the study tables
//! (`study.parquet`/`.csv`, `aggregate.csv`), the cross-run figures and `validate.md`.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::sweep::{self, Point};
use super::validate;
use super::{self as study, METRICS, PointResult};
use crate::output::table::{Column, Table};
use crate::output::{OutputError, figures};
use crate::scene::SceneError;
use crate::stages::{StageError, Statuses, analyze, pack, status, traverse};
use crate::store::{ObjectId, Store, StoreError};

/// Why a study could not be collected or written.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A point's scene does not load.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl From<crate::output::WriteError> for StudyError {
    fn from(e: crate::output::WriteError) -> Self {
        match e {
            crate::output::WriteError::Store(e) => StudyError::Store(e),
            crate::output::WriteError::Output(e) => StudyError::Output(e),
        }
    }
}

/// The stage outputs of one finished point.
#[derive(Debug, Clone)]
pub struct PointIds {
    /// The run.
    pub run: ObjectId,
    /// Its analysis.
    pub analysis: ObjectId,
    /// The traverse stage key.
    pub traverse_key: String,
    /// The analyze stage key.
    pub analyze_key: String,
}

/// What happened to one point.
#[derive(Debug)]
pub struct Outcome {
    /// Index into the sweep's points.
    pub point: usize,
    /// The point's ids, or why it failed.
    pub result: Result<PointIds, StageError>,
}

/// Runs one point through pack → traverse → analyze (each stage cached and resumable).
pub fn run_point(
    store: &Store,
    scene_path: &std::path::Path,
    p: &Point,
) -> Result<PointIds, StageError> {
    let failed = |e: crate::scene::SceneError| StageError::Failed {
        stage: "sweep".into(),
        message: e.to_string(),
    };
    let scene = crate::scene::load(scene_path, &p.overrides).map_err(failed)?;
    let params = sweep::analyze_params(p).map_err(failed)?;
    let packed = pack::run(store, &scene, &mut |_, _, _, _| {})?;
    let run = traverse::run(store, &scene, packed.artifact, &mut |_, _, _, _| {})?;
    let a = analyze::run(store, run.artifact, params)?;
    Ok(PointIds {
        run: run.artifact,
        analysis: a.artifact,
        traverse_key: run.key,
        analyze_key: a.key,
    })
}

/// The stage keys of a point as far as its finished stages determine them (a traverse key
/// needs the packing, an analyze key the run), with the artefact of each finished stage.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointStages {
    /// The pack key and, once it finished, the packing.
    pub pack: (String, Option<ObjectId>),
    /// The traverse key (known once the packing is) and, once it finished, the run.
    pub traverse: Option<(String, Option<ObjectId>)>,
    /// The analyze key (known once the run is) and, once it finished, the analysis.
    pub analyze: Option<(String, Option<ObjectId>)>,
}

/// Walks the stage-key chain of point `p` of the sweep whose scene is `scene_path` through
/// the folded `journal` (read once for all the points a caller walks); runs nothing.
pub fn point_stages(
    journal: &Statuses,
    scene_path: &std::path::Path,
    p: &Point,
) -> Result<PointStages, StudyError> {
    let scene = crate::scene::load(scene_path, &p.overrides)?;
    let done = |key: &str| -> Result<Option<ObjectId>, StoreError> {
        match &journal.get(key).finished {
            Some(out) => Ok(Some(crate::stages::output_id(out, "artifact", key)?)),
            None => Ok(None),
        }
    };
    let pack_key = pack::key(&scene);
    let packing = done(&pack_key)?;
    let mut stages = PointStages {
        pack: (pack_key, packing),
        ..PointStages::default()
    };
    let Some(packing) = packing else {
        return Ok(stages);
    };
    let traverse_key = traverse::key(&scene, packing);
    let run = done(&traverse_key)?;
    stages.traverse = Some((traverse_key, run));
    let Some(run) = run else {
        return Ok(stages);
    };
    let analyze_key = analyze::key(run, &sweep::analyze_params(p)?);
    let analysis = done(&analyze_key)?;
    stages.analyze = Some((analyze_key, analysis));
    Ok(stages)
}

/// The ids of point `p` if all three of its stages have finished in the folded `journal`;
/// runs nothing.
pub fn finished_point(
    journal: &Statuses,
    scene_path: &std::path::Path,
    p: &Point,
) -> Result<Option<PointIds>, StudyError> {
    let stages = point_stages(journal, scene_path, p)?;
    let (Some((traverse_key, Some(run))), Some((analyze_key, Some(analysis)))) =
        (stages.traverse, stages.analyze)
    else {
        return Ok(None);
    };
    Ok(Some(PointIds {
        run,
        analysis,
        traverse_key,
        analyze_key,
    }))
}

/// Runs every point, `jobs` at once with `threads` each; returns the outcomes in point order
/// (fewer than the points if interrupted).
pub fn run_points(
    store: &Store,
    sw: &sweep::Sweep,
    jobs: usize,
    threads: usize,
    progress: &(dyn Fn(&str) + Sync),
) -> Vec<Outcome> {
    progress(&format!(
        "{} points, {jobs} at once × {threads} thread(s)",
        sw.points.len()
    ));
    let next = AtomicUsize::new(0);
    let outcomes = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("a thread pool");
                loop {
                    if crate::stages::interrupted() {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(p) = sw.points.get(k) else { break };
                    let start = std::time::Instant::now();
                    // One retry for failures that are not interruptions (a transient I/O
                    // error, say); a physics failure fails the same way twice and is reported.
                    let mut result = pool.install(|| run_point(store, &sw.scene, p));
                    if matches!(
                        result,
                        Err(StageError::Failed { .. }) | Err(StageError::Store(_))
                    ) {
                        result = pool.install(|| run_point(store, &sw.scene, p));
                    }
                    // Where the sweep stands, as `sweep --status` would say it (left out if
                    // the journal cannot be read just now).
                    let standing = super::progress::sweep_status(Some(store), sw)
                        .map(|st| format!("; {}", st.standing()))
                        .unwrap_or_default();
                    progress(&format!(
                        "{} {} ({:.0} s){standing}",
                        p.label,
                        match &result {
                            Ok(_) => "done",
                            Err(StageError::Interrupted { .. }) => "interrupted",
                            Err(_) => "FAILED",
                        },
                        start.elapsed().as_secs_f64()
                    ));
                    outcomes
                        .lock()
                        .expect("no panics hold it")
                        .push(Outcome { point: k, result });
                }
            });
        }
    });
    let mut outcomes = outcomes.into_inner().expect("threads joined");
    outcomes.sort_by_key(|o| o.point);
    outcomes
}

/// The wall time of a stage that ran in one go from its start; `None` if it was resumed or
/// took over another run's checkpoint (its recorded time is then only a share of the work).
pub fn single_run_wall(store: &Store, key: &str) -> Result<Option<f64>, StoreError> {
    let st = status(store, key)?;
    let from_start = st.checkpoints.first().is_none_or(|(step, _)| *step == 0);
    Ok(st.wall_s.filter(|_| st.starts == 1 && from_start))
}

/// The headline results of every point of the file (a point run for two groups appears in
/// both), in file order.
pub fn results(
    store: &Store,
    sw: &sweep::Sweep,
    outcomes: &[Outcome],
) -> Result<Vec<PointResult>, StudyError> {
    let mut rows = Vec::new();
    for (p, k) in &sw.members {
        let Some(Ok(ids)) = outcomes.iter().find(|o| o.point == *k).map(|o| &o.result) else {
            continue;
        };
        let scene = crate::scene::load(&sw.scene, &p.overrides)?;
        let a: crate::artifact::Analysis =
            store.load::<crate::artifact::Analysis>(&ids.analysis)?;
        let run: crate::artifact::Run = store.load::<crate::artifact::Run>(&ids.run)?;
        let grains = {
            let c = pack::grain_counts(&scene);
            (c.small + c.large) as f64
        };
        let d_g = scene.grains.mean_diameter();
        let values = [
            a.drag_total.mean,
            a.drag_contact.mean,
            a.roi_average[0].z,
            a.roi_average[0].rho,
            a.roi_average[1].z,
            a.roi_average[1].rho,
            a.roi_average[2].z,
            a.roi_average[2].rho,
            a.reach[0] / d_g,
            a.cavity_area[0],
        ];
        rows.push(PointResult {
            label: p.label.clone(),
            group: p.group.clone(),
            varied: p.varied.clone(),
            seed: p.seed,
            phi: scene.pack.phi,
            v0: scene.traverse.v0,
            basal_scale: scene.basal.scale,
            dt: scene.integration.dt,
            young: scene.grain_material.young,
            run: ids.run.hex(),
            analysis: ids.analysis.hex(),
            values,
            reach_cell_over_dg: crate::stages::analyze::window_cell_reach(&a, &scene) / d_g,
            walls_share: crate::stages::analyze::walls_share(
                store,
                &run,
                study::WALLS_SHARE_EVERY,
            )?,
            drag_block_se: [a.drag_total.block_se, a.drag_contact.block_se],
            particle_steps: run.steps as f64 * grains,
            stability: study::Stability::of(&run.series),
            wall_s: [
                single_run_wall(store, &ids.traverse_key)?,
                single_run_wall(store, &ids.analyze_key)?,
            ],
        });
    }
    Ok(rows)
}

/// Writes the study: `study.parquet`/`.csv` (one row per point), `aggregate.csv` (seeds
/// averaged), the cross-run figures and `validate.md`; returns the validation table.
pub fn write_study(
    rows: &[PointResult],
    origin: &str,
    dir: &std::path::Path,
) -> Result<String, StudyError> {
    let io = |e: std::io::Error| OutputError::new(dir, e);
    std::fs::create_dir_all(dir).map_err(io)?;
    let col = |f: &dyn Fn(&PointResult) -> f64| Column::F64(rows.iter().map(f).collect());
    let mut t = Table::default();
    t.push(
        "label",
        "point label",
        Column::Str(rows.iter().map(|r| r.label.clone()).collect()),
    )
    .push(
        "group",
        "sweep group",
        Column::Str(rows.iter().map(|r| r.group.clone()).collect()),
    )
    .push(
        "varied",
        "the varied keys and values",
        Column::Str(
            rows.iter()
                .map(|r| {
                    r.varied
                        .iter()
                        .map(|(k, v)| format!("{k}={v}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                })
                .collect(),
        ),
    )
    .push(
        "run",
        "run artefact id",
        Column::Str(rows.iter().map(|r| r.run.clone()).collect()),
    )
    .push("phi", "target packing fraction", col(&|r| r.phi))
    .push("v0", "intruder speed (m/s)", col(&|r| r.v0))
    .push("basal_scale", "Table III factor", col(&|r| r.basal_scale))
    .push("dt", "time step (s)", col(&|r| r.dt))
    .push("young", "grain Young's modulus (Pa)", col(&|r| r.young))
    .push(
        "seed",
        "seed",
        Column::U64(rows.iter().map(|r| r.seed).collect()),
    );
    for (m, metric) in METRICS.iter().enumerate() {
        t.push(metric.name, metric.doc, col(&|r| r.values[m]));
    }
    t.push(
        "reach_cell_over_dg",
        "<L_cell>/d_g: the intruder's distance to the cell's farthest corner over the \
         averaging window, the largest <L>/d_g the cell allows",
        col(&|r| r.reach_cell_over_dg),
    )
    .push(
        "walls_share",
        "the walls' net load along the motion over the contact drag, averaging window",
        col(&|r| r.walls_share),
    )
    .push(
        "fd_total_block_se",
        "block-averaged standard error of fd_total (N)",
        col(&|r| r.drag_block_se[0]),
    )
    .push(
        "fd_contact_block_se",
        "block-averaged standard error of fd_contact (N)",
        col(&|r| r.drag_block_se[1]),
    )
    .push(
        "particle_steps",
        "traverse steps x grains",
        // Integers, written as such (a product of two integers, exact in an f64).
        Column::U64(
            rows.iter()
                .map(|r| r.particle_steps.round() as u64)
                .collect(),
        ),
    )
    .push(
        "work",
        "work done on the grains by the intruder and walls (J)",
        col(&|r| r.stability.work),
    )
    .push(
        "energy_residual_end",
        "energy budget residual at the end over the work: W + H - D - dE, / W",
        col(&|r| r.stability.residual_end),
    )
    .push(
        "energy_residual_max",
        "largest |residual|/W once W >= 5 % of its final value",
        col(&|r| r.stability.residual_max),
    )
    .push(
        "max_overlap",
        "largest overlap at any series sample (m)",
        col(&|r| r.stability.max_overlap),
    );
    // No wall times here: the study tables are byte-identical however the sweep was run
    // (interrupted, resumed, on a cluster); `tradeoff` reports the timings.
    t.write_parquet(&dir.join("study.parquet"), origin)?;
    t.write_csv(&dir.join("study.csv")).map_err(io)?;

    let aggs = study::aggregate(rows);
    let acol = |f: &dyn Fn(&study::Aggregate) -> f64| Column::F64(aggs.iter().map(f).collect());
    let mut at = Table::default();
    at.push(
        "group",
        "sweep group",
        Column::Str(aggs.iter().map(|a| a.group.clone()).collect()),
    )
    .push(
        "varied",
        "the varied keys and values",
        Column::Str(aggs.iter().map(|a| a.varied_text()).collect()),
    )
    .push(
        "seeds",
        "seeds averaged",
        Column::U64(aggs.iter().map(|a| a.seeds as u64).collect()),
    );
    for (m, metric) in METRICS.iter().enumerate() {
        at.push(metric.name, metric.doc, acol(&|a| a.mean[m]));
        at.push(
            &format!("{}_se", metric.name),
            "standard error (seed-to-seed with several seeds, block SE of the drag with one)",
            acol(&|a| a.se[m]),
        );
    }
    at.push(
        "reach_cell_over_dg",
        "<L_cell>/d_g, the largest <L>/d_g the cell allows (seed mean)",
        acol(&|a| a.reach_cell_over_dg),
    )
    .push(
        "walls_share",
        "the walls' share of the intruder's push (seed mean)",
        acol(&|a| a.walls_share),
    );
    at.write_csv(&dir.join("aggregate.csv")).map_err(io)?;
    study_figures(&aggs, dir)?;
    let checks = study::checks(&aggs);
    let md = validate::markdown_titled(
        &format!("Validation of the study `{origin}` against the paper (docs/PHYSICS.md §8)"),
        None,
        "this study",
        &checks,
    );
    std::fs::write(dir.join("validate.md"), &md).map_err(io)?;
    Ok(md)
}

/// The cross-run figures: for every group that varies one scene key, ⟨F_D⟩ (total and
/// contact), ⟨L⟩/d_g and the cavity area against that key (log axis for a key spanning 20× or
/// more), with the error bars of [`study::aggregate`].
pub fn study_figures(aggs: &[study::Aggregate], dir: &std::path::Path) -> Result<(), OutputError> {
    let mut groups: Vec<&str> = aggs.iter().map(|a| a.group.as_str()).collect();
    groups.dedup();
    for g in groups {
        let sel: Vec<&study::Aggregate> = aggs.iter().filter(|a| a.group == g).collect();
        let Some((key, _)) = sel[0].axis() else {
            continue;
        };
        let key = key.to_string();
        let mut pts: Vec<(f64, &study::Aggregate)> = sel
            .iter()
            .filter_map(|a| a.axis().filter(|(k, _)| *k == key).map(|(_, x)| (x, *a)))
            .collect();
        if pts.len() < 2 {
            continue;
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (lo, hi) = (pts[0].0, pts[pts.len() - 1].0);
        let log_x = lo > 0.0 && hi / lo >= 20.0;
        let series = |m: usize, label: &str, scale: f64| figures::ErrorSeries {
            joined: true,
            label: label.into(),
            points: pts
                .iter()
                .map(|(x, a)| (*x, a.mean[m] * scale, a.se[m] * scale))
                .collect(),
        };
        let fd = study::metric("fd_total");
        let fc = study::metric("fd_contact");
        let reach = study::metric("reach_over_dg");
        let cav = study::metric("cavity_area");
        let mut drag = vec![
            series(fd, "total (with the intruder's basal friction)", 1.0),
            series(fc, "contact", 1.0),
        ];
        drag.extend(paper_drag(&key));
        figures::points_chart(
            &dir.join(format!("{g}-drag")),
            &format!("⟨F_D⟩ against {key}"),
            (&key, "⟨F_D⟩ (N)"),
            &drag,
            log_x,
            &[],
        )?;
        figures::points_chart(
            &dir.join(format!("{g}-reach")),
            &format!("⟨L⟩/d_g against {key}"),
            (&key, "⟨L⟩/d_g"),
            &[
                series(reach, "bearing chains from the intruder", 1.0),
                figures::ErrorSeries {
                    joined: true,
                    label: "the cell's bound (the intruder's farthest corner)".into(),
                    points: pts
                        .iter()
                        .map(|(x, a)| (*x, a.reach_cell_over_dg, f64::NAN))
                        .collect(),
                },
            ],
            log_x,
            &[],
        )?;
        figures::points_chart(
            &dir.join(format!("{g}-cavity")),
            &format!("cavity behind the intruder against {key}"),
            (&key, "⟨cavity area⟩ (mm²)"),
            &[series(cav, "1 mm probe", 1e6)],
            log_x,
            &[],
        )?;
    }
    Ok(())
}

/// The paper's drag where it states one against a swept key (docs/PHYSICS.md §8): ≈ 0.21 N
/// over V0 = 0.1–10 mm/s (Fig. 2b), 0.21 N at φ = 0.76 (Fig. 2c; the rest of the curve is
/// drawn, not tabled), and against the basal factor 0.21 N at 100 % and an order of magnitude
/// less at 0.1 % (Fig. 11b).
fn paper_drag(key: &str) -> Option<figures::ErrorSeries> {
    let (label, points): (&str, Vec<(f64, f64, f64)>) = match key {
        "traverse.v0" => (
            "paper: ≈ 0.21 N over 0.1–10 mm/s (Fig. 2b)",
            vec![(1e-4, 0.21, f64::NAN), (1e-2, 0.21, f64::NAN)],
        ),
        "pack.phi" => (
            "paper: 0.21 N at φ = 0.76 (Fig. 2c)",
            vec![(0.76, 0.21, f64::NAN)],
        ),
        "basal.scale" => (
            "paper: 0.21 N at 100 %, ≈ 10× lower at 0.1 % (Fig. 11b)",
            vec![(1e-3, 0.021, f64::NAN), (1.0, 0.21, f64::NAN)],
        ),
        _ => return None,
    };
    Some(figures::ErrorSeries {
        joined: key == "traverse.v0",
        label: label.into(),
        points,
    })
}

/// The groups whose snapshots the paper sets side by side, the figure it draws of each, and
/// the file stem: the cavity against φ (Fig. 1d) and, against the basal factor, the networks
/// at t = 53.54 s (Fig. 10) and the cavity (Fig. 12).
const PANEL_FIGURES: [(&str, bool, &str); 3] = [
    ("pack.phi", false, "fig1d-cavities"),
    ("basal.scale", true, "fig10-networks"),
    ("basal.scale", false, "fig12-cavities"),
];

/// Writes the study's snapshot panels: for each group varying φ or the basal factor (the
/// cavity against φ, Fig. 1d; the networks and the cavity against the basal factor, Figs. 10
/// and 12), one panel per value, from its lowest seed, at [`figure_time`] of the run;
/// `{group}-{stem}.png`/`.svg`. Returns the stems written.
///
/// [`figure_time`]: crate::output::analysis_figures::figure_time
pub fn study_panels(
    store: &Store,
    rows: &[PointResult],
    dir: &std::path::Path,
) -> Result<Vec<String>, StudyError> {
    use crate::output::analysis_figures::{figure_time, snapshot_near};
    use crate::output::panels::{Panel, panels};
    let mut groups: Vec<&str> = rows.iter().map(|r| r.group.as_str()).collect();
    groups.sort_unstable();
    groups.dedup();
    let mut written = Vec::new();
    for g in groups {
        // One row per value, the lowest seed's, in the order of the value.
        let mut picked: Vec<(f64, &PointResult)> = Vec::new();
        for r in rows.iter().filter(|r| r.group == g) {
            let Some(x) = (r.varied.len() == 1)
                .then(|| r.varied.values().next().and_then(|v| v.parse::<f64>().ok()))
                .flatten()
            else {
                continue;
            };
            match picked.iter_mut().find(|(y, _)| *y == x) {
                Some(slot) if slot.1.seed > r.seed => slot.1 = r,
                Some(_) => {}
                None => picked.push((x, r)),
            }
        }
        picked.sort_by(|a, b| b.0.total_cmp(&a.0));
        let Some(key) = picked.first().and_then(|(_, r)| r.varied.keys().next()) else {
            continue;
        };
        let figs: Vec<_> = PANEL_FIGURES.iter().filter(|f| f.0 == key).collect();
        if figs.is_empty() || picked.len() < 2 {
            continue;
        }
        let mut snaps = Vec::new();
        for (x, r) in &picked {
            let run: crate::artifact::Run = store.load(&store.resolve(&r.run)?)?;
            let a: crate::artifact::Analysis = store.load(&store.resolve(&r.analysis)?)?;
            if let Some(s) = snapshot_near(store, &run, &a, figure_time(&run))? {
                snaps.push((*x, r.seed, s));
            }
        }
        for (_, network, stem) in figs {
            let list: Vec<Panel> = snaps
                .iter()
                .map(|(x, seed, s)| {
                    let caption = format!("{key} = {x} (seed {seed}), t = {:.2} s", s.frame.t);
                    if *network {
                        Panel::Network {
                            caption,
                            frame: &s.frame,
                            labels: &s.labels,
                            threshold: s.threshold,
                            view: s.view,
                        }
                    } else {
                        Panel::Cavity {
                            caption: format!("{caption}: {:.0} mm²", s.cavity.area * 1e6),
                            frame: &s.frame,
                            mask: &s.mask,
                        }
                    }
                })
                .collect();
            let name = format!("{g}-{stem}");
            panels(&dir.join(&name), 4, &list)?;
            written.push(name);
        }
    }
    Ok(written)
}

/// The state of one stage key in the folded `journal`: done, running (its lock in `store` is
/// held), failed, interrupted (stopped by a signal, or killed: a rerun resumes it), or left.
pub fn key_state(store: &Store, journal: &Statuses, key: &str) -> &'static str {
    let st = journal.get(key);
    if st.finished.is_some() {
        return "done";
    }
    if store.stage_lock_held(key) {
        return "running";
    }
    // The last failure decides: a stage stopped by a signal resumes from its checkpoint.
    match st.failures.last() {
        Some(e) if e == crate::stages::INTERRUPTED_BY_SIGNAL => "interrupted",
        Some(_) => "failed",
        None if st.starts > 0 => "interrupted",
        None => "left",
    }
}
