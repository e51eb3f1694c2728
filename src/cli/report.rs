//! `dragnet report RUN|SWEEP`: one self-contained HTML page for a run (its analysis is made
//! first if the store lacks it) or for a study whose points have all finished.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{CliError, StoreArgs};
use dragnet::artifact::{AnalyzeParams, Run};
use dragnet::stages::analyze::AnalyzeOutcome;
use dragnet::store::{ObjectId, Store};
use dragnet::study::{self, report, run, sweep, validate};

/// Arguments of `report`.
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  dragnet report 3f2a9c01be77\n  \
    dragnet report pipeline/paper.toml --out paper-study.html")]
pub struct ReportArgs {
    /// A run id (or unique prefix, or its stage key), or a sweep file whose points have all
    /// finished (or, with `--partial`, some).
    target: String,
    /// For a sweep file: a page of the points finished so far, the others named as missing,
    /// to look at a study while its sweep still runs (default folder
    /// `dragnet-out/sweep-partial-<file stem>`, so that it never stands in for the study's).
    #[arg(long)]
    partial: bool,
    /// The page to write (default `report.html` in the run's or the study's output directory;
    /// a run's tables and figures are written beside it).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    store: StoreArgs,
}

/// Writes the report page of run `id` beside its tables (`dir`), the figures in `dir/figures`;
/// returns its path. Shared with `run`.
pub fn run_report(
    store: &Store,
    id: ObjectId,
    analysis: &AnalyzeOutcome,
    dir: &Path,
    out: Option<PathBuf>,
) -> Result<PathBuf, CliError> {
    let r: Run = store.load(&id)?;
    let checks = validate::checks(&r, &analysis.analysis);
    let page = out.unwrap_or_else(|| dir.join("report.html"));
    report::write_run_report(
        store,
        (id, &r),
        (analysis.artifact, &analysis.analysis),
        &checks,
        &dir.join("figures"),
        &page,
    )?;
    Ok(page)
}

/// Writes the report page of a finished study (its tables and figures in `dir`); returns its
/// path. Shared with `sweep`. `partial` (finished, all) titles a page of a study still
/// running; `subset` describes the points a `sweep --only` ran.
pub fn study_report(
    store: &Store,
    file: &Path,
    rows: &[study::PointResult],
    dir: &Path,
    out: Option<PathBuf>,
    partial: Option<(usize, usize)>,
    subset: Option<String>,
) -> Result<PathBuf, CliError> {
    let aggs = study::aggregate(rows);
    let checks = study::checks(&aggs);
    let page = out.unwrap_or_else(|| dir.join("report.html"));
    let mut title = match partial {
        Some((done, all)) => format!(
            "dragnet study {} (partial: {done} of {all} points finished)",
            file.display()
        ),
        None => format!("dragnet study {}", file.display()),
    };
    if let Some(subset) = subset {
        title.push_str(&format!(" ({subset})"));
    }
    report::write_study_report(store, &title, rows, &aggs, &checks, dir, &page)?;
    Ok(page)
}

/// Runs `report`.
pub fn cmd_report(args: ReportArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let path = PathBuf::from(&args.target);
    let page = if path.is_file() {
        let sw = sweep::load(&path)?;
        let mut outcomes = Vec::new();
        let mut missing = Vec::new();
        let journal = dragnet::stages::Statuses::read(&store)?;
        for (k, p) in sw.points.iter().enumerate() {
            match run::finished_point(&journal, &sw.scene, p)? {
                Some(ids) => outcomes.push(run::Outcome {
                    point: k,
                    result: Ok(ids),
                }),
                None => missing.push(p.label.clone()),
            }
        }
        if outcomes.is_empty() || (!missing.is_empty() && !args.partial) {
            return Err(CliError::Usage(
                format!(
                    "{} of {} points of {} have not finished ({}{}); `dragnet sweep {}` runs them",
                    missing.len(),
                    sw.points.len(),
                    path.display(),
                    missing
                        .iter()
                        .take(3)
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(", "),
                    if missing.len() > 3 { ", …" } else { "" },
                    path.display()
                ) + if args.partial || missing.is_empty() {
                    ""
                } else {
                    " (`--partial` writes a page of those that have)"
                },
            ));
        }
        let partial = (!missing.is_empty()).then_some((outcomes.len(), sw.points.len()));
        if partial.is_some() {
            eprintln!(
                "[report] partial: {} of {} points finished; missing: {}",
                outcomes.len(),
                sw.points.len(),
                missing.join(", ")
            );
        }
        let prefix = if partial.is_some() {
            "sweep-partial"
        } else {
            "sweep"
        };
        let dir =
            beside_page(&args.out).unwrap_or_else(|| super::sweep::default_out(prefix, &path));
        let rows = run::results(&store, &sw, &outcomes)?;
        run::write_study(&rows, &sw.scene_text, &dir)?;
        study_report(&store, &path, &rows, &dir, args.out, partial, None)?
    } else {
        let id = store.resolve(&args.target)?;
        let dir = beside_page(&args.out);
        let (out, dir) =
            super::analyze::analyze_and_write(&store, id, AnalyzeParams::default(), dir)?;
        let r: Run = store.load(&id)?;
        dragnet::output::analysis_figures::write_figures(&store, &r, &out.analysis, &dir)?;
        run_report(&store, id, &out, &dir, args.out)?
    };
    if args.json {
        println!(
            "{}",
            serde_json::json!({"stage": "report", "report": page.display().to_string()})
        );
    } else {
        println!("report: {}", page.display());
    }
    Ok(())
}

/// With `--out PAGE`, the tables and figures go in the page's folder.
fn beside_page(out: &Option<PathBuf>) -> Option<PathBuf> {
    out.as_ref()
        .and_then(|p| p.parent())
        .filter(|d| !d.as_os_str().is_empty())
        .map(Path::to_path_buf)
}
