//! `dragnet tradeoff FILE`: the speed–accuracy study. FILE is a sweep file (see
//! [`dragnet::study::sweep`]) with a group named `reference`; every other point is a cheaper
//! variant of it (a larger Δt, a faster intruder, softer grains, a coarser snapshot cadence,
//! or combinations). The points run one at a time on every core, so that their wall times
//! compare; each variant's headline results, averaged over its seeds, are set beside the
//! reference's with error bars, and the cost beside the reference's cost. Outputs: `trade.md`,
//! `trade.csv`, `trade.parquet`, the Pareto plot `pareto.png`/`.svg` (cost against the error in
//! ⟨F_D⟩) and the study files of `sweep`.

use std::path::PathBuf;

use clap::Args;

use super::progress_line;
use super::sweep::{check_outcomes, default_out};
use super::{CliError, StoreArgs, create_store};
use dragnet::study;
use dragnet::study::run::{results, run_points, write_study};
use dragnet::study::tradeoff::{markdown, pareto, table};

/// Arguments of `tradeoff`.
#[derive(Args, Debug)]
pub struct TradeoffArgs {
    /// Trade file: a sweep file with a group named `reference` (see `pipeline/tradeoff.toml`).
    file: PathBuf,
    /// Threads for each point (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Relative error in ⟨F_D⟩ a variant may have to count as accurate.
    #[arg(long, default_value_t = 0.03)]
    tolerance: f64,
    /// Directory for the outputs (default `dragnet-out/trade-<file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object on stdout (the reference and every variant) instead of the
    /// Markdown table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    store: StoreArgs,
}

/// The reference's group name in a trade file.
pub const REFERENCE: &str = "reference";

/// Runs `tradeoff`.
pub fn cmd_tradeoff(args: TradeoffArgs) -> Result<(), CliError> {
    let sw = dragnet::study::sweep::load(&args.file)?;
    if !sw.points.iter().any(|p| p.group == REFERENCE) {
        return Err(CliError::Other(format!(
            "{}: no group named \"{REFERENCE}\"; a trade file needs one reference point \
             (one value per key, any number of seeds) to compare the variants with",
            args.file.display()
        )));
    }
    let store = create_store(&args.store)?;
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let threads = args.threads.unwrap_or(cores);
    let outcomes = run_points(&store, &sw, 1, threads, &|m| progress_line("tradeoff", m));
    let failed = check_outcomes(&sw, &outcomes, &args.file)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out("trade", &args.file));
    let rows = results(&store, &sw, &outcomes)?;
    write_study(&rows, &sw.scene_text, &dir)?;
    let Some((reference, trade)) = study::trade(&rows, REFERENCE) else {
        return Err(CliError::Other(format!(
            "{}: the \"{REFERENCE}\" group must be one point (seeds aside); vary nothing in it",
            args.file.display()
        )));
    };
    let md = markdown(&reference, &trade, args.tolerance, &args.file);
    let io = |e: std::io::Error| CliError::Other(format!("{}: {e}", dir.display()));
    std::fs::write(dir.join("trade.md"), &md).map_err(io)?;
    table(&reference, &trade)
        .write_csv(&dir.join("trade.csv"))
        .map_err(io)?;
    table(&reference, &trade)
        .write_parquet(&dir.join("trade.parquet"), &args.file.display().to_string())?;
    pareto(&trade, args.tolerance, &dir)?;
    if args.json {
        println!(
            "{}",
            serde_json::json!({"stage": "tradeoff", "out": dir.display().to_string(),
                "metrics": study::METRICS.iter().map(|m| m.name).collect::<Vec<_>>(),
                "reference": reference, "variants": trade, "failed": failed})
        );
    } else {
        print!("{md}");
    }
    eprintln!("written to {}", dir.display());
    if failed == 0 {
        Ok(())
    } else {
        Err(CliError::Other(format!("{failed} point(s) failed")))
    }
}
