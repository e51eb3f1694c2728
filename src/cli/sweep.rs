//! `dragnet sweep FILE`: every point of a study through pack → traverse → analyze, several at
//! once, resumable; `--status` reports without running; `--plan` prints the points as JSON
//! (the Snakemake workflow reads it).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::Args;

use super::{CliError, StoreArgs, create_store, progress_line};
use dragnet::output::table::{Column, Table};
use dragnet::stages::analyze::{self, AnalyzeParams};
use dragnet::stages::sweep::{self, Point};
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
    /// Print the expanded points as JSON and exit.
    #[arg(long)]
    plan: bool,
    /// Directory for the study tables (default `dragnet-out/sweep-<file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    store: StoreArgs,
}

/// What happened to one point.
#[derive(Debug, Clone)]
struct Outcome {
    point: usize,
    result: Result<(ObjectId, ObjectId, ObjectId), String>,
}

fn run_point(
    store: &Store,
    scene_path: &std::path::Path,
    p: &Point,
) -> Result<(ObjectId, ObjectId, ObjectId), StageError> {
    let scene = dragnet::scene::load(scene_path, &p.overrides).map_err(|e| StageError::Failed {
        stage: "sweep".into(),
        message: e.to_string(),
    })?;
    let packed = pack::run(store, &scene, &mut |_, _, _, _| {})?;
    let run = traverse::run(store, &scene, packed.artifact, &mut |_, _, _, _| {})?;
    let a = analyze::run(store, run.artifact, AnalyzeParams::default())?;
    Ok((packed.artifact, run.artifact, a.artifact))
}

/// Runs `sweep`.
pub fn cmd_sweep(args: SweepArgs) -> Result<(), CliError> {
    let sw = sweep::load(&args.file)?;
    if args.plan {
        let v: Vec<serde_json::Value> = sw
            .points
            .iter()
            .map(|p| serde_json::json!({"label": p.label, "group": p.group, "seed": p.seed, "overrides": p.overrides, "varied": p.varied}))
            .collect();
        println!("{}", serde_json::json!({"scene": sw.scene, "points": v}));
        return Ok(());
    }
    if args.status {
        return print_status(&args, &sw);
    }
    let store = create_store(&args.store)?;
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let jobs = args.jobs.unwrap_or(cores.min(sw.points.len()).max(1));
    let threads = args.threads.unwrap_or((cores / jobs).max(1));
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
                    let mut result = pool.install(|| run_point(&store, &sw.scene, p));
                    if matches!(
                        result,
                        Err(StageError::Failed { .. }) | Err(StageError::Store(_))
                    ) {
                        result = pool.install(|| run_point(&store, &sw.scene, p));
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
            key: args.file.display().to_string(),
            step: outcomes.len() as u64,
        }));
    }
    let dir = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("dragnet-out").join(format!(
            "sweep-{}",
            args.file
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("sweep")
        ))
    });
    write_study(&store, &sw, &outcomes, &dir)?;
    println!(
        "sweep {}: {} points done, {} failed; study tables in {}",
        args.file.display(),
        outcomes.len() - failed.len(),
        failed.len(),
        dir.display()
    );
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::Other(format!("{} point(s) failed", failed.len())))
    }
}

/// The study table: one row per point with its varied values and headline results.
fn write_study(
    store: &Store,
    sw: &sweep::Sweep,
    outcomes: &[Outcome],
    dir: &std::path::Path,
) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::Other(format!("{}: {e}", dir.display())))?;
    let mut cols: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let (mut label, mut group, mut run_ids, mut varied) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let d_g = 4.5e-3;
    for o in outcomes {
        let Ok((_, run_id, an_id)) = &o.result else {
            continue;
        };
        let p = &sw.points[o.point];
        let scene = dragnet::scene::load(&sw.scene, &p.overrides)?;
        let a: analyze::Analysis = store.get(analyze::ANALYSIS_KIND, an_id)?;
        label.push(p.label.clone());
        group.push(p.group.clone());
        run_ids.push(run_id.hex());
        varied.push(
            p.varied
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" "),
        );
        let mut put = |k: &'static str, v: f64| cols.entry(k).or_default().push(v);
        put("phi", scene.pack.phi);
        put("v0", scene.traverse.v0);
        put("basal_scale", scene.basal.scale);
        put("seed", p.seed as f64);
        put("fd_total", a.drag_total.mean);
        put("fd_total_block_se", a.drag_total.block_se);
        put("fd_contact", a.drag_contact.mean);
        put("fd_contact_block_se", a.drag_contact.block_se);
        put("z_all", a.roi_average[0].z);
        put("rho_all", a.roi_average[0].rho);
        put("z_bearing", a.roi_average[1].z);
        put("rho_bearing", a.roi_average[1].rho);
        put("z_dissipative", a.roi_average[2].z);
        put("rho_dissipative", a.roi_average[2].rho);
        put("reach_over_dg", a.reach[0] / d_g);
        put("reach_std_over_dg", a.reach[1] / d_g);
        put("cavity_area_small", a.cavity_area[0]);
        put("cavity_area_large", a.cavity_area[1]);
    }
    let mut t = Table::default();
    t.push("label", "point label", Column::Str(label))
        .push("group", "sweep group", Column::Str(group))
        .push("varied", "the varied keys and values", Column::Str(varied))
        .push("run", "run artefact id", Column::Str(run_ids));
    let docs: BTreeMap<&str, &str> = BTreeMap::from([
        ("phi", "target packing fraction"),
        ("v0", "intruder speed (m/s)"),
        ("basal_scale", "Table III factor"),
        ("seed", "seed"),
        ("fd_total", "<F_D,total> over the ROI window (N)"),
        ("fd_total_block_se", "its block-averaged standard error (N)"),
        ("fd_contact", "<F_D,contact> over the ROI window (N)"),
        (
            "fd_contact_block_se",
            "its block-averaged standard error (N)",
        ),
        ("z_all", "<Z>, all pair contacts, ROI"),
        ("rho_all", "<rho>, all pair contacts, ROI"),
        ("z_bearing", "<Z>, bearing network, ROI"),
        ("rho_bearing", "<rho>, bearing network, ROI"),
        ("z_dissipative", "<Z>, dissipative network, ROI"),
        ("rho_dissipative", "<rho>, dissipative network, ROI"),
        ("reach_over_dg", "<L>/d_g over the ROI window"),
        ("reach_std_over_dg", "standard deviation of L/d_g"),
        ("cavity_area_small", "<cavity area>, 1 mm probe (m^2)"),
        ("cavity_area_large", "<cavity area>, 2 mm probe (m^2)"),
    ]);
    for (k, v) in cols {
        t.push(k, docs.get(k).copied().unwrap_or(""), Column::F64(v));
    }
    t.write_parquet(&dir.join("study.parquet"), &sw.scene.display().to_string())
        .map_err(CliError::Other)?;
    t.write_csv(&dir.join("study.csv"))
        .map_err(|e| CliError::Other(format!("{}: {e}", dir.display())))?;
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
                        &AnalyzeParams::default(),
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
