//! `dragnet sweep FILE`: every point of a study through pack → traverse → analyze, several at
//! once, resumable; `--status` reports without running; `--plan` prints the points as JSON
//! (the Snakemake workflow reads it).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::Args;

use super::{CliError, StoreArgs, create_store, progress_line};
use dragnet::output::figures;
use dragnet::output::table::{Column, Table};
use dragnet::stages::analyze;
use dragnet::stages::study::{self, METRICS, PointResult};
use dragnet::stages::sweep::{self, Point};
use dragnet::stages::validate;
use dragnet::stages::{StageError, pack, stage_key, status, traverse};
use dragnet::store::{ObjectId, Store};

/// Arguments of `sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Sweep file (TOML, see `pipeline/paper.toml`).
    file: PathBuf,
    /// Points run at once (default: one per core, or fewer when there are fewer points).
    #[arg(long)]
    jobs: Option<usize>,
    /// Threads per point (default: the cores divided among the jobs).
    #[arg(long)]
    threads: Option<usize>,
    /// Print what is done, running, failed and left; run nothing.
    #[arg(long)]
    status: bool,
    /// Print the expanded points (a table; one JSON object with --json) and exit.
    #[arg(long)]
    plan: bool,
    /// With --plan: print the points as one JSON object (what pipeline/Snakefile reads).
    #[arg(long)]
    json: bool,
    /// Directory for the study tables (default `dragnet-out/sweep-<file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    store: StoreArgs,
}

/// The stage outputs of one finished point.
#[derive(Debug, Clone)]
pub(super) struct PointIds {
    run: ObjectId,
    analysis: ObjectId,
    traverse_key: String,
    analyze_key: String,
}

/// What happened to one point.
#[derive(Debug, Clone)]
pub(super) struct Outcome {
    point: usize,
    result: Result<PointIds, String>,
}

fn run_point(
    store: &Store,
    scene_path: &std::path::Path,
    p: &Point,
) -> Result<PointIds, StageError> {
    let failed = |e: dragnet::scene::SceneError| StageError::Failed {
        stage: "sweep".into(),
        message: e.to_string(),
    };
    let scene = dragnet::scene::load(scene_path, &p.overrides).map_err(failed)?;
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

/// Runs every point, `jobs` at once with `threads` each; returns the outcomes in point order
/// (fewer than the points if interrupted).
pub(super) fn run_points(
    store: &Store,
    sw: &sweep::Sweep,
    jobs: usize,
    threads: usize,
) -> Vec<Outcome> {
    progress_line(
        "sweep",
        &format!(
            "{} points, {jobs} at once × {threads} thread(s)",
            sw.points.len()
        ),
    );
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
                    if dragnet::stages::interrupted() {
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
                    progress_line(
                        "sweep",
                        &format!(
                            "{} {} ({:.0} s)",
                            p.label,
                            if result.is_ok() { "done" } else { "FAILED" },
                            start.elapsed().as_secs_f64()
                        ),
                    );
                    outcomes.lock().expect("no panics hold it").push(Outcome {
                        point: k,
                        result: result.map_err(|e| e.to_string()),
                    });
                }
            });
        }
    });
    let mut outcomes = outcomes.into_inner().expect("threads joined");
    outcomes.sort_by_key(|o| o.point);
    outcomes
}

/// Reports failed points; an error if any failed or the sweep was interrupted.
pub(super) fn check_outcomes(
    sw: &sweep::Sweep,
    outcomes: &[Outcome],
    file: &std::path::Path,
) -> Result<usize, CliError> {
    let failed: Vec<&Outcome> = outcomes.iter().filter(|o| o.result.is_err()).collect();
    for f in &failed {
        eprintln!(
            "point {} failed: {}",
            sw.points[f.point].label,
            f.result.as_ref().expect_err("failed")
        );
    }
    if dragnet::stages::interrupted() || outcomes.len() < sw.points.len() {
        return Err(CliError::Stage(StageError::Interrupted {
            stage: "sweep".into(),
            key: file.display().to_string(),
            step: outcomes.len() as u64,
        }));
    }
    Ok(failed.len())
}

/// The default output directory of a study file: `dragnet-out/<prefix>-<file stem>`.
pub(super) fn default_out(prefix: &str, file: &std::path::Path) -> PathBuf {
    PathBuf::from("dragnet-out").join(format!(
        "{prefix}-{}",
        file.file_stem().and_then(|s| s.to_str()).unwrap_or("study")
    ))
}

/// Runs `sweep`.
pub fn cmd_sweep(args: SweepArgs) -> Result<(), CliError> {
    let sw = sweep::load(&args.file)?;
    if args.plan {
        let v: Vec<serde_json::Value> = sw
            .points
            .iter()
            .map(|p| serde_json::json!({"label": p.label, "group": p.group, "seed": p.seed, "overrides": p.overrides, "analyze": p.analyze, "varied": p.varied}))
            .collect();
        if args.json {
            println!("{}", serde_json::json!({"scene": sw.scene, "points": v}));
        } else {
            println!(
                "sweep {}: scene {}, {} points",
                args.file.display(),
                sw.scene.display(),
                sw.points.len()
            );
            for p in &sw.points {
                println!(
                    "  {:<40} group {:<12} seed {:<3} {}",
                    p.label,
                    p.group,
                    p.seed,
                    p.overrides.join(" ")
                );
            }
        }
        return Ok(());
    }
    if args.status {
        return print_status(&args, &sw);
    }
    let store = create_store(&args.store)?;
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let jobs = args.jobs.unwrap_or(cores.min(sw.points.len()).max(1));
    let threads = args.threads.unwrap_or((cores / jobs).max(1));
    let outcomes = run_points(&store, &sw, jobs, threads);
    let failed = check_outcomes(&sw, &outcomes, &args.file)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out("sweep", &args.file));
    let rows = results(&store, &sw, &outcomes)?;
    let report = write_study(&rows, &sw.scene_text, &dir)?;
    println!("{report}");
    println!(
        "sweep {}: {} points done, {} failed; study tables, figures and validate.md in {}",
        args.file.display(),
        outcomes.len() - failed,
        failed,
        dir.display()
    );
    if failed == 0 {
        Ok(())
    } else {
        Err(CliError::Other(format!("{failed} point(s) failed")))
    }
}

/// The wall time of a stage that ran in one go from its start; `None` if it was resumed or
/// took over another run's checkpoint (its recorded time is then only a share of the work).
fn single_run_wall(store: &Store, key: &str) -> Result<Option<f64>, CliError> {
    let st = status(store, key)?;
    let from_start = st.checkpoints.first().is_none_or(|(step, _)| *step == 0);
    Ok(st.wall_s.filter(|_| st.starts == 1 && from_start))
}

/// The headline results of every point of the file (a point run for two groups appears in
/// both), in file order.
pub(super) fn results(
    store: &Store,
    sw: &sweep::Sweep,
    outcomes: &[Outcome],
) -> Result<Vec<PointResult>, CliError> {
    let mut rows = Vec::new();
    for (p, k) in &sw.members {
        let Some(Ok(ids)) = outcomes.iter().find(|o| o.point == *k).map(|o| &o.result) else {
            continue;
        };
        let scene = dragnet::scene::load(&sw.scene, &p.overrides)?;
        let a: analyze::Analysis = store.get(analyze::ANALYSIS_KIND, &ids.analysis)?;
        let run: traverse::Run = store.get(traverse::RUN_KIND, &ids.run)?;
        let grains = {
            let c = pack::grain_counts(&scene);
            (c.small + c.large) as f64
        };
        let d_g = 4.5e-3;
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
            values,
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
pub(super) fn write_study(
    rows: &[PointResult],
    origin: &str,
    dir: &std::path::Path,
) -> Result<String, CliError> {
    let io = |e: std::io::Error| CliError::Other(format!("{}: {e}", dir.display()));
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
    .push("seed", "seed", col(&|r| r.seed as f64));
    for (m, metric) in METRICS.iter().enumerate() {
        t.push(metric.name, metric.doc, col(&|r| r.values[m]));
    }
    t.push(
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
        col(&|r| r.particle_steps),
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
    t.write_parquet(&dir.join("study.parquet"), origin)
        .map_err(CliError::Other)?;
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
    .push("seeds", "seeds averaged", acol(&|a| a.seeds as f64));
    for (m, metric) in METRICS.iter().enumerate() {
        at.push(metric.name, metric.doc, acol(&|a| a.mean[m]));
        at.push(
            &format!("{}_se", metric.name),
            "standard error (seed-to-seed with several seeds, block SE of the drag with one)",
            acol(&|a| a.se[m]),
        );
    }
    at.write_csv(&dir.join("aggregate.csv")).map_err(io)?;
    study_figures(&aggs, dir).map_err(CliError::Other)?;
    let checks = study::checks(&aggs);
    let md = validate::markdown_titled(
        &format!("Validation of the study `{origin}` against the paper (PHYSICS.md §8)"),
        "this study",
        &checks,
    );
    std::fs::write(dir.join("validate.md"), &md).map_err(io)?;
    Ok(md)
}

/// The cross-run figures: for every group that varies one scene key, ⟨F_D⟩ (total and
/// contact), ⟨L⟩/d_g and the cavity area against that key (log axis for a key spanning 20× or
/// more), with the error bars of [`study::aggregate`].
fn study_figures(aggs: &[study::Aggregate], dir: &std::path::Path) -> Result<(), String> {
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
        figures::points_chart(
            &dir.join(format!("{g}-drag")),
            &format!("⟨F_D⟩ against {key}"),
            (&key, "⟨F_D⟩ (N)"),
            &[
                series(fd, "total (with the intruder's basal friction)", 1.0),
                series(fc, "contact", 1.0),
            ],
            log_x,
            &[],
        )?;
        figures::points_chart(
            &dir.join(format!("{g}-reach")),
            &format!("⟨L⟩/d_g against {key}"),
            (&key, "⟨L⟩/d_g"),
            &[series(reach, "bearing chains from the intruder", 1.0)],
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

/// The state of one stage key: done, running (its lock is held), failed, or left.
fn key_state(store: &Store, key: &str) -> Result<&'static str, CliError> {
    let st = status(store, key)?;
    if st.finished.is_some() {
        return Ok("done");
    }
    let lock = store.root().join("locks").join(format!("{key}.lock"));
    if let Ok(f) = std::fs::OpenOptions::new().write(true).open(&lock)
        && f.try_lock().is_err()
    {
        return Ok("running");
    }
    Ok(if !st.failures.is_empty() {
        "failed"
    } else if st.starts > 0 {
        "interrupted"
    } else {
        "left"
    })
}

fn print_status(args: &SweepArgs, sw: &sweep::Sweep) -> Result<(), CliError> {
    let store = match Store::open(&args.store.store) {
        Ok(s) => Some(s),
        Err(dragnet::store::StoreError::Missing(_)) => None,
        Err(e) => return Err(e.into()),
    };
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut steps_left = 0.0f64;
    println!(
        "{:<40} {:<12} {:<12} {:<12}",
        "point", "pack", "traverse", "analyze"
    );
    for p in &sw.points {
        let scene = dragnet::scene::load(&sw.scene, &p.overrides)?;
        let grains = {
            let c = pack::grain_counts(&scene);
            (c.small + c.large) as f64
        };
        let cad = traverse::Cadence::of(&scene);
        let pkey = stage_key("pack", &pack::params(&scene), &[]);
        let mut states = ["left"; 3];
        if let Some(store) = &store {
            states[0] = key_state(store, &pkey)?;
            if let Some(out) = status(store, &pkey)?.finished {
                let packing: ObjectId = out["artifact"].parse().map_err(CliError::Other)?;
                let canon = traverse::canonical_scene(&scene);
                let params =
                    dragnet::stages::canonical_params(&(traverse::TRAVERSE_ALGORITHM, &canon));
                let tkey = stage_key("traverse", &params, &[packing]);
                states[1] = key_state(store, &tkey)?;
                if let Some(out) = status(store, &tkey)?.finished {
                    let run: ObjectId = out["artifact"].parse().map_err(CliError::Other)?;
                    let ap = dragnet::stages::canonical_params(&(
                        analyze::ANALYZE_ALGORITHM,
                        &sweep::analyze_params(p)?,
                    ));
                    states[2] = key_state(store, &stage_key("analyze", &ap, &[run]))?;
                }
            }
        }
        if states[1] != "done" {
            steps_left += cad.total as f64 * grains;
        }
        let overall = if states.iter().all(|s| *s == "done") {
            "done"
        } else if states.contains(&"running") {
            "running"
        } else if states.contains(&"failed") {
            "failed"
        } else {
            "left"
        };
        *counts.entry(overall).or_default() += 1;
        println!(
            "{:<40} {:<12} {:<12} {:<12}",
            p.label, states[0], states[1], states[2]
        );
    }
    // 23 ns per particle-step on 2 threads (data/validation/README.md), one point at a time.
    let eta_h = steps_left * 23e-9 / 3600.0;
    println!(
        "{} points: {} done, {} running, {} failed, {} left; traverse work left ≈ {:.1} h on this \
         machine (2 threads, 23 ns per particle-step)",
        sw.points.len(),
        counts.get("done").unwrap_or(&0),
        counts.get("running").unwrap_or(&0),
        counts.get("failed").unwrap_or(&0),
        counts.get("left").unwrap_or(&0),
        eta_h
    );
    Ok(())
}
