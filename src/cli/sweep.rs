//! `dragnet sweep FILE`: every point of a study through pack → traverse → analyze, several at
//! once, resumable; `--status` reports without running; `--plan` prints the points as JSON
//! (the Snakemake workflow reads it).

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;

use super::{CliError, StoreArgs, create_store, progress_line};
use dragnet::stages::{StageError, pack, traverse};
use dragnet::store::Store;
use dragnet::study::run::{Outcome, key_state, point_stages, results, run_points, write_study};
use dragnet::study::{progress, sweep};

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
    /// Print one JSON object on stdout: with --plan the points (what pipeline/Snakefile
    /// reads), with --status their states, otherwise the study's outcome.
    #[arg(long)]
    json: bool,
    /// Directory for the study tables (default `dragnet-out/sweep-<file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    store: StoreArgs,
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
    let outcomes = run_points(&store, &sw, jobs, threads, &|m| progress_line("sweep", m));
    let failed = check_outcomes(&sw, &outcomes, &args.file)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out("sweep", &args.file));
    let rows = results(&store, &sw, &outcomes)?;
    let report = write_study(&rows, &sw.scene_text, &dir)?;
    dragnet::study::run::study_panels(&store, &rows, &dir)?;
    let page = super::report::study_report(&store, &args.file, &rows, &dir, None)?;
    if args.json {
        println!(
            "{}",
            serde_json::json!({"stage": "sweep", "file": args.file.display().to_string(),
                "points": sw.points.len(), "done": outcomes.len() - failed, "failed": failed,
                "out": dir.display().to_string(), "report": page.display().to_string(),
                "runs": rows.iter().map(|r| serde_json::json!({"label": r.label, "seed": r.seed, "run": r.run})).collect::<Vec<_>>()})
        );
    } else {
        println!("{report}");
        println!(
            "sweep {}: {} points done, {} failed; study tables, figures and validate.md in {}",
            args.file.display(),
            outcomes.len() - failed,
            failed,
            dir.display()
        );
        println!("report: {}", page.display());
    }
    if failed == 0 {
        Ok(())
    } else {
        Err(CliError::Other(format!("{failed} point(s) failed")))
    }
}

/// Nanoseconds per particle-step assumed when the store holds no checkpointed traverse of the
/// sweep: the paper's base case at the paper's Δt, a whole traverse on 2 threads of this
/// project's 2-core reference machine (data/validation/README.md, session 23: 44 min 16 s,
/// 13 940 steps/s of 7 925 grains, 9.1 ns), rounded up. A slower machine makes the estimate
/// short until the first checkpoints come in.
const FALLBACK_NS: f64 = 10.0;

fn print_status(args: &SweepArgs, sw: &sweep::Sweep) -> Result<(), CliError> {
    let store = match Store::open(&args.store.store) {
        Ok(s) => Some(s),
        Err(dragnet::store::StoreError::Missing(_)) => None,
        Err(e) => return Err(e.into()),
    };
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut steps_left = 0.0f64;
    // Measured speed: the checkpoints of this sweep's traverses in this store.
    let mut progress: Vec<progress::Progress> = Vec::new();
    let mut rows = Vec::new();
    // Points that share a traverse (variants that only analyse differently) count it once.
    let mut counted: std::collections::BTreeSet<String> = std::collections::BTreeSet::new();
    for p in &sw.points {
        let scene = dragnet::scene::load(&sw.scene, &p.overrides)?;
        let grains = {
            let c = pack::grain_counts(&scene);
            (c.small + c.large) as f64
        };
        let cad = traverse::Cadence::of(&scene);
        let mut states = ["left"; 3];
        // The run and its analysis, once finished: what `validate`, `report` and `show` take.
        let (mut run_id, mut analysis_id) = (None, None);
        // The traverse is a function of the scene (and its packing of the scene): points
        // that differ only in their analysis share it.
        let shared = !counted
            .insert(serde_json::to_string(&traverse::canonical_scene(&scene)).expect("serialises"));
        if let Some(store) = &store {
            let stages = point_stages(store, &sw.scene, p)?;
            states[0] = key_state(store, &stages.pack.0)?;
            if let Some((tkey, run)) = &stages.traverse {
                states[1] = key_state(store, tkey)?;
                run_id = run.map(|r| r.hex());
                if !shared {
                    let checkpoints = dragnet::stages::status(store, tkey)?.checkpoint_times;
                    // A traverse stopped part way resumes from its last checkpoint.
                    if states[1] != "done"
                        && let Some((_, step)) = checkpoints.last()
                    {
                        steps_left -= (*step).min(cad.total) as f64 * grains;
                    }
                    progress.push(progress::Progress {
                        grains,
                        checkpoints,
                    });
                }
            }
            if let Some((akey, analysis)) = &stages.analyze {
                states[2] = key_state(store, akey)?;
                analysis_id = analysis.map(|a| a.hex());
            }
        }
        if states[1] != "done" && !shared {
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
        rows.push((p.label.clone(), states, overall, run_id, analysis_id));
    }
    let rate = progress::sweep_rate(&progress);
    let (ns, per_s, basis) = match rate {
        Some(r) => (
            r.ns_per_particle_step,
            r.particle_steps_per_s,
            format!(
                "measured: this sweep's traverses in this store ran {:.3e} particle-steps/s \
                 over {:.2} h of checkpoints, {:.1} points at once, {:.1} ns per \
                 particle-step each; stops left out",
                r.particle_steps_per_s,
                r.busy_s / 3600.0,
                r.points_at_once,
                r.ns_per_particle_step
            ),
        ),
        None => (
            FALLBACK_NS,
            1e9 / FALLBACK_NS,
            format!(
                "assumed: no traverse of this sweep has checkpointed in this store yet \
                 ({FALLBACK_NS} ns per particle-step, the 2-core reference machine's whole \
                 base-case traverse)"
            ),
        ),
    };
    let eta_h = steps_left / per_s / 3600.0;
    let count = |k: &str| *counts.get(k).unwrap_or(&0);
    if args.json {
        let points: Vec<serde_json::Value> = rows
            .iter()
            .map(|(label, s, overall, run, analysis)| {
                serde_json::json!({
                    "label": label, "pack": s[0], "traverse": s[1], "analyze": s[2],
                    "state": overall, "run": run, "analysis": analysis,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "stage": "sweep-status", "points": points, "done": count("done"),
                "running": count("running"), "failed": count("failed"), "left": count("left"),
                "particle_steps_left": steps_left, "ns_per_particle_step": ns,
                "particle_steps_per_s": per_s,
                "points_at_once": rate.map_or(1.0, |r| r.points_at_once),
                "speed_basis": basis, "hours_left": eta_h,
            })
        );
        return Ok(());
    }
    println!(
        "{:<40} {:<12} {:<12} {:<12} run",
        "point", "pack", "traverse", "analyze"
    );
    for (label, s, _, run, _) in &rows {
        let run = run.as_deref().map_or("-", |r| &r[..12]);
        println!("{:<40} {:<12} {:<12} {:<12} {run}", label, s[0], s[1], s[2]);
    }
    println!(
        "{} points: {} done, {} running, {} failed, {} left; traverse work left {:.2e} \
         particle-steps ≈ {:.1} h ({basis})",
        sw.points.len(),
        count("done"),
        count("running"),
        count("failed"),
        count("left"),
        steps_left,
        eta_h,
    );
    Ok(())
}
