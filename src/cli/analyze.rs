//! `dragnet analyze SCENE|RUN_ID`.

use std::path::PathBuf;

use clap::Args;

use super::{CliError, StoreArgs, create_store};
use dragnet::analysis::fabric::SplitMeasure;
use dragnet::artifact::{AnalyzeParams, Run};
use dragnet::stages::analyze::{self, AnalyzeOutcome};
use dragnet::stages::traverse;
use dragnet::store::{ObjectId, Store};

/// Arguments of `analyze`.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// A run artefact id (or unique prefix), or a scene file whose run is made first.
    target: String,
    /// Scene overrides when TARGET is a scene.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    #[command(flatten)]
    analysis: AnalysisOptions,
    /// Directory for the Parquet tables (default `dragnet-out/<run id prefix>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write VTK files (grains and contacts, `.vtp` + `.pvd`) of every N-th stored state into
    /// `OUT/vtk`; 0 for none.
    #[arg(long, default_value_t = 10)]
    vtk_every: usize,
    /// Skip the PNG/SVG figures.
    #[arg(long)]
    no_figures: bool,
    #[command(flatten)]
    store: StoreArgs,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Analysis parameters that can be set on the command line (each is part of the analysis
/// key, so a changed value reruns the analysis alone).
#[derive(Args, Debug, Clone)]
pub struct AnalysisOptions {
    /// Force measure of the bearing/dissipative split: |F| or F_n against its mean over the
    /// whole cell's pair contacts, or over the ROI's (`-roi`).
    #[arg(long, value_parser = ["total", "normal", "total-roi", "normal-roi"], default_value = "total-roi")]
    split: String,
    /// Stored states at which bearing chains are selected and followed by replay (0: no chain
    /// analysis; each selection replays up to 1 s of simulated time).
    #[arg(long, default_value_t = AnalyzeParams::default().chain_frames)]
    chain_frames: u32,
    /// Analyse every K-th stored state only (1: all).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    snapshot_stride: u32,
}

impl AnalysisOptions {
    /// The parameters these options give.
    pub fn params(&self) -> AnalyzeParams {
        AnalyzeParams {
            split: SplitMeasure::ALL
                .into_iter()
                .find(|m| m.name() == self.split)
                .expect("clap checked the value"),
            chain_frames: self.chain_frames,
            snapshot_stride: self.snapshot_stride,
            ..AnalyzeParams::default()
        }
    }
}

/// Resolves TARGET to a run id, running pack and traverse for a scene.
fn run_id(args: &AnalyzeArgs, store: &Store) -> Result<ObjectId, CliError> {
    let path = PathBuf::from(&args.target);
    if path.is_file() {
        let scene = dragnet::scene::load(&path, &args.overrides)?;
        let packed = dragnet::stages::pack::run(store, &scene, &mut |_, _, _, _| {})?;
        let run = traverse::run(store, &scene, packed.artifact, &mut |_, _, _, _| {})?;
        return Ok(run.artifact);
    }
    Ok(store.resolve(&args.target)?)
}

/// Runs `analyze` and writes its tables.
pub fn cmd_analyze(args: AnalyzeArgs) -> Result<(), CliError> {
    let params = args.analysis.params();
    let is_scene = PathBuf::from(&args.target).is_file();
    let store = if is_scene {
        // Validate before anything is written.
        dragnet::scene::load(&PathBuf::from(&args.target), &args.overrides)?;
        create_store(&args.store)?
    } else {
        Store::open(&args.store.store)?
    };
    let id = run_id(&args, &store)?;
    let out = analyze_and_write(&store, id, params, args.out.clone())?;
    let run: Run = store.load::<dragnet::artifact::Run>(&id)?;
    if args.vtk_every > 0 {
        dragnet::output::analysis_tables::write_vtk(&store, &run, &out.1, args.vtk_every, params)?;
    }
    if !args.no_figures {
        dragnet::output::analysis_figures::write_figures(&store, &run, &out.0.analysis, &out.1)?;
    }
    report(&out, args.json);
    Ok(())
}

/// Analyses run `id` and writes the tables; shared with `run`.
pub fn analyze_and_write(
    store: &Store,
    id: ObjectId,
    params: AnalyzeParams,
    out: Option<PathBuf>,
) -> Result<(AnalyzeOutcome, PathBuf), CliError> {
    let run: Run = store.load::<dragnet::artifact::Run>(&id)?;
    no_intruder_refused(&run, &id)?;
    let outcome = analyze::run(store, id, params)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("dragnet-out").join(&id.hex()[..12]));
    dragnet::output::analysis_tables::write_tables(
        &run,
        &outcome.analysis,
        &dir,
        &outcome.artifact.hex(),
    )?;
    Ok((outcome, dir))
}

/// The analysis measures the intruder's drag and networks around it: a run without one is
/// bad input for it (its states are exported instead).
fn no_intruder_refused(run: &Run, id: &ObjectId) -> Result<(), CliError> {
    if run.scene.intruder.is_none() {
        return Err(CliError::Usage(format!(
            "run {} has no intruder, so nothing to analyse or validate (drag, networks and \
             cavity are measured around the intruder); `dragnet export {}` writes its final \
             state as a table",
            &id.hex()[..12],
            &run.final_state.hex()[..12]
        )));
    }
    Ok(())
}

/// The analysis summary as JSON.
pub fn summary_json(out: &AnalyzeOutcome, dir: &std::path::Path) -> serde_json::Value {
    let a = &out.analysis;
    let d_g = out.grain_diameter;
    serde_json::json!({
        "stage": "analyze",
        "key": out.key,
        "artifact": out.artifact.hex(),
        "cached": out.cached,
        "tables": dir.display().to_string(),
        "window": a.window,
        "fd_contact": { "mean": a.drag_contact.mean, "block_se": a.drag_contact.block_se, "naive_se": a.drag_contact.naive_se, "peak_to_mean": a.drag_contact.peak_to_mean },
        "fd_total": { "mean": a.drag_total.mean, "block_se": a.drag_total.block_se, "naive_se": a.drag_total.naive_se, "peak_to_mean": a.drag_total.peak_to_mean },
        "roi": {
            "all": { "z": a.roi_average[0].z, "rho": a.roi_average[0].rho, "frames": a.roi_average[0].frames },
            "bearing": { "z": a.roi_average[1].z, "rho": a.roi_average[1].rho },
            "dissipative": { "z": a.roi_average[2].z, "rho": a.roi_average[2].rho },
        },
        "reach_over_dg": { "mean": a.reach[0] / d_g, "std": a.reach[1] / d_g },
        "reach_cell_over_dg": out.cell_reach / d_g,
        "cavity_area": a.cavity_area,
    })
}

fn report(out: &(AnalyzeOutcome, PathBuf), json: bool) {
    if json {
        println!("{}", summary_json(&out.0, &out.1));
    } else {
        println!("{}", summary_text(&out.0, &out.1));
    }
}

/// The analysis summary for a reader: labelled ids, the window, drag and fabric, reach and
/// cavity, where the tables went.
pub fn summary_text(out: &AnalyzeOutcome, dir: &std::path::Path) -> String {
    let a = &out.analysis;
    let [all, bearing, dissipative] = a.roi_average;
    format!(
        "analyze {}: analysis {}\n  stage key {}\n  window t = {:.2}–{:.2} s (the ROI window, \
         or the whole run if it never enters the ROI)\n  ⟨F_D,total⟩ = {:.4} ± {:.4} N (block \
         SE), ⟨F_D,contact⟩ = {:.4} N\n  ROI ⟨Z⟩, ⟨ρ⟩: all {:.3}, {:.3}; bearing {:.3}, {:.3}; \
         dissipative {:.3}, {:.3} (split: {})\n  ⟨L⟩/d_g = {:.1} ± {:.1} (the cell allows {:.1}); cavity {:.0} mm² (1 mm \
         probe), {:.0} mm² (2 mm); {} chains tracked\n  tables and figures in {}",
        if out.cached { "cached" } else { "done" },
        out.artifact,
        out.key,
        a.window[0],
        a.window[1],
        a.drag_total.mean,
        a.drag_total.block_se,
        a.drag_contact.mean,
        all.z,
        all.rho,
        bearing.z,
        bearing.rho,
        dissipative.z,
        dissipative.rho,
        a.params.split.name(),
        a.reach[0] / out.grain_diameter,
        a.reach[1] / out.grain_diameter,
        out.cell_reach / out.grain_diameter,
        a.cavity_area[0] * 1e6,
        a.cavity_area[1] * 1e6,
        a.chains.len(),
        dir.display()
    )
}

/// Arguments of `validate`.
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  dragnet validate 3f2a9c01be77\n  \
    dragnet validate RUN_SEED1 RUN_SEED2 RUN_SEED3 --out base-case/validate.md")]
pub struct ValidateArgs {
    /// Run artefact ids (or unique prefixes). Several runs must differ only by seed: each value
    /// is then their mean with its seed-to-seed standard error.
    #[arg(required = true, num_args = 1..)]
    runs: Vec<String>,
    /// Markdown file to write (default `dragnet-out/<first run id prefix>/validate.md`).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    analysis: AnalysisOptions,
    #[command(flatten)]
    store: StoreArgs,
    /// Print one JSON object (runs and rows) on stdout instead of the Markdown.
    #[arg(long)]
    json: bool,
}

/// Runs `validate`: analyses the runs (cached) and prints the paper's targets beside them.
pub fn cmd_validate(args: ValidateArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let mut runs = Vec::new();
    for r in &args.runs {
        let id = store.resolve(r)?;
        let run: Run = store.load::<dragnet::artifact::Run>(&id)?;
        no_intruder_refused(&run, &id)?;
        runs.push((id, run));
    }
    // Runs validated together must be one scene up to the seed.
    let unseeded = |run: &Run| {
        let mut s = run.scene.clone();
        s.seed = 0;
        serde_json::to_string(&s).expect("scene serialises")
    };
    let first = unseeded(&runs[0].1);
    if let Some((id, _)) = runs.iter().find(|(_, r)| unseeded(r) != first) {
        return Err(CliError::Usage(format!(
            "validate: run {} differs from run {} in more than its seed; \
             validate runs of one scene and several seeds together, or each run alone",
            &id.hex()[..12],
            &runs[0].0.hex()[..12]
        )));
    }
    // … and distinct realisations: the same run twice, or two runs of one seed (a
    // continuation, say), would pass for independent seeds with a spuriously small error.
    let mut seen = std::collections::BTreeMap::new();
    for (id, run) in &runs {
        if let Some(other) = seen.insert(run.scene.seed, *id) {
            return Err(CliError::Usage(format!(
                "validate: runs {} and {} have the same seed {}; the seed-to-seed error needs \
                 one run per seed",
                &other.hex()[..12],
                &id.hex()[..12],
                run.scene.seed
            )));
        }
    }
    let mut analyses = Vec::new();
    for (id, _) in &runs {
        analyses.push(analyze::run(&store, *id, args.analysis.params())?.analysis);
    }
    let pairs: Vec<(&Run, &dragnet::artifact::Analysis)> =
        runs.iter().map(|(_, r)| r).zip(&analyses).collect();
    let checks = dragnet::study::validate::checks_over_seeds(&pairs);
    let ids: Vec<String> = runs
        .iter()
        .map(|(id, _)| id.hex()[..12].to_string())
        .collect();
    let md = if ids.len() == 1 {
        dragnet::study::validate::markdown(&runs[0].0.hex(), &runs[0].1.scene, &checks)
    } else {
        let seeds: Vec<String> = runs.iter().map(|(_, r)| r.scene.seed.to_string()).collect();
        dragnet::study::validate::markdown_titled(
            &format!(
                "Validation of runs `{}` (seeds {}) against the paper (docs/PHYSICS.md §8)",
                ids.join("`, `"),
                seeds.join(", ")
            ),
            Some(&runs[0].1.scene),
            "these runs",
            &checks,
        )
    };
    let out = args.out.unwrap_or_else(|| {
        PathBuf::from("dragnet-out")
            .join(&ids[0])
            .join("validate.md")
    });
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Other(format!("{}: {e}", dir.display())))?;
    }
    std::fs::write(&out, &md).map_err(|e| CliError::Other(format!("{}: {e}", out.display())))?;
    if args.json {
        let rows: Vec<serde_json::Value> = checks
            .iter()
            .map(|c| {
                serde_json::json!({
                    "target": c.target, "quantity": c.quantity, "paper": c.paper,
                    "ours": c.ours, "criterion": c.tolerance,
                    "result": match c.pass {
                        Some(true) => "pass",
                        Some(false) => "miss",
                        None => "not measured",
                    },
                })
            })
            .collect();
        let runs: Vec<String> = runs.iter().map(|(id, _)| id.hex()).collect();
        println!(
            "{}",
            serde_json::json!({ "stage": "validate", "runs": runs, "rows": rows,
                                "markdown": out.display().to_string() })
        );
    } else {
        print!("{md}");
    }
    eprintln!("written to {}", out.display());
    Ok(())
}
