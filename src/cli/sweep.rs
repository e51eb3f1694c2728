//! `dragnet sweep FILE`: every point of a study through pack → traverse → analyze, several at
//! once, resumable; `--status` reports without running; `--plan` prints the points as JSON
//! (the Snakemake workflow reads it).

use std::path::PathBuf;

use clap::Args;

use super::{CliError, StoreArgs, create_store, progress_line};
use dragnet::stages::StageError;
use dragnet::store::Store;
use dragnet::study::run::{Outcome, results, run_points, write_study};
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
    /// Directory for the study tables (default `dragnet-out/sweep-<file stem>`, or
    /// `…-only-<patterns>` with --only).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Only the points whose label matches one of these patterns (comma-separated; `*` any
    /// characters, `?` one; labels as --plan prints them, e.g. `speed-v00.0001-*`): they run
    /// with the same stage keys as in the whole sweep, and the tables, figures and report
    /// cover them alone.
    #[arg(long, value_delimiter = ',', value_name = "PATTERNS")]
    only: Vec<String>,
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

/// The default output directory of a sweep run with `--only`: the whole sweep's, then
/// `-only-` and the patterns (`*` written `x`, `?` written `q`, so the name is a plain one).
fn only_out(file: &std::path::Path, only: &[String]) -> PathBuf {
    let base = default_out("sweep", file);
    let tag = only.join("+").replace('*', "x").replace('?', "q").replace(
        |c: char| !(c.is_ascii_alphanumeric() || "-_.+".contains(c)),
        "_",
    );
    let name = format!(
        "{}-only-{tag}",
        base.file_name().and_then(|n| n.to_str()).unwrap_or("sweep")
    );
    base.with_file_name(name)
}

/// Runs `sweep`.
pub fn cmd_sweep(args: SweepArgs) -> Result<(), CliError> {
    let whole = sweep::load(&args.file)?;
    let all_points = whole.points.len();
    let sw = if args.only.is_empty() {
        whole
    } else {
        whole.only(&args.only, &args.file.display().to_string())?
    };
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
    let dir = args.out.clone().unwrap_or_else(|| {
        if args.only.is_empty() {
            default_out("sweep", &args.file)
        } else {
            only_out(&args.file, &args.only)
        }
    });
    let rows = results(&store, &sw, &outcomes)?;
    let report = write_study(&rows, &sw.scene_text, &dir)?;
    dragnet::study::run::study_panels(&store, &rows, &dir)?;
    let subset = (!args.only.is_empty()).then(|| {
        format!(
            "only {}: {} of {all_points} points",
            args.only.join(", "),
            sw.points.len()
        )
    });
    let page = super::report::study_report(&store, &args.file, &rows, &dir, None, None, subset)?;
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

fn print_status(args: &SweepArgs, sw: &sweep::Sweep) -> Result<(), CliError> {
    let store = match Store::open(&args.store.store) {
        Ok(s) => Some(s),
        Err(dragnet::store::StoreError::Missing(_)) => None,
        Err(e) => return Err(e.into()),
    };
    let st = progress::sweep_status(store.as_ref(), sw)?;
    let (steps_left, eta_h, basis) = (st.particle_steps_left, st.hours_left(), st.basis());
    let ns = st
        .rate
        .map_or(progress::FALLBACK_NS, |r| r.ns_per_particle_step);
    let count = |k: &str| st.count(k);
    if args.json {
        let points: Vec<serde_json::Value> = st
            .points
            .iter()
            .map(|p| {
                let s = p.stages;
                serde_json::json!({
                    "label": p.label, "pack": s[0], "traverse": s[1], "analyze": s[2],
                    "state": p.overall, "run": p.run, "analysis": p.analysis,
                    "traverse_progress": p.traverse_progress,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "stage": "sweep-status", "points": points, "done": count("done"),
                "running": count("running"), "failed": count("failed"), "left": count("left"),
                "particle_steps_left": steps_left, "ns_per_particle_step": ns,
                "particle_steps_per_s": st.particle_steps_per_s(),
                "points_at_once": st.rate.map_or(1.0, |r| r.points_at_once),
                "speed_basis": basis, "hours_left": eta_h,
            })
        );
        return Ok(());
    }
    println!(
        "{:<40} {:<12} {:<17} {:<12} run",
        "point", "pack", "traverse", "analyze"
    );
    for p in &st.points {
        let (s, run) = (p.stages, p.run.as_deref().map_or("-", |r| &r[..12]));
        // A traverse under way shows how far its last checkpoint is along the path.
        let traverse = match p.traverse_progress {
            Some(f) if s[1] != "done" && f > 0.0 => format!("{} {:.1} %", s[1], 100.0 * f),
            _ => s[1].to_string(),
        };
        println!(
            "{:<40} {:<12} {traverse:<17} {:<12} {run}",
            p.label, s[0], s[2]
        );
    }
    println!(
        "{} points: {} done, {} running, {} failed, {} left; traverse work left {:.2e} \
         particle-steps ≈ {} ({basis})",
        st.points.len(),
        count("done"),
        count("running"),
        count("failed"),
        count("left"),
        steps_left,
        st.time_left(),
    );
    Ok(())
}
