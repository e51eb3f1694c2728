//! `dragnet traverse SCENE` and `dragnet run SCENE`.

use std::io::IsTerminal;

use clap::Args;

use super::{CliError, SceneArgs, StoreArgs, create_store, progress_line};
use dragnet::artifact::{DynState, TraverseCheckpoint};
use dragnet::scene::Scene;
use dragnet::stages::traverse::{self, TraverseOutcome};
use dragnet::stages::{StageError, pack};
use dragnet::store::{ObjectId, Store, Stored};

/// Arguments of `traverse`.
#[derive(Args, Debug)]
pub struct TraverseArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    store: StoreArgs,
    /// Start from this packing artefact instead of the scene's own packing, or continue from
    /// this traverse checkpoint (for example with a smaller `integration.dt` after an
    /// instability).
    #[arg(long)]
    from: Option<String>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Arguments of `run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Directory for the analysis tables and figures (default `dragnet-out/<run id prefix>`).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    #[command(flatten)]
    store: StoreArgs,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Drives a traverse with a progress bar on a terminal, plain lines otherwise.
fn drive(store: &Store, scene: &Scene, packing: ObjectId) -> Result<TraverseOutcome, StageError> {
    drive_from(store, scene, packing, None)
}

fn drive_from(
    store: &Store,
    scene: &Scene,
    packing: ObjectId,
    continued: Option<dragnet::artifact::Continuation>,
) -> Result<TraverseOutcome, StageError> {
    let cad = traverse::Cadence::of(scene);
    let dt = scene.integration.dt;
    // A continuation counts its steps from its own start; the line prints the run's clock.
    let t0 = continued.map_or(0.0, |c| c.t0);
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(cad.total);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "[traverse] {bar:30} {percent:>3}% {msg} eta {eta}",
            )
            .expect("valid template"),
        );
        b
    });
    let start = std::time::Instant::now();
    let mut last_line = std::time::Instant::now();
    let mut first_step: Option<u64> = None;
    let mut report = |step: u64, total: u64, x: f64, fd: f64| {
        let s0 = *first_step.get_or_insert(step);
        let rate = (step - s0) as f64 / start.elapsed().as_secs_f64().max(1e-9);
        let msg = format!(
            "t = {:.3} s, x_I = {:+.1} mm, F_D = {fd:.3} N, {rate:.0} steps/s",
            t0 + step as f64 * dt,
            1e3 * x
        );
        match &bar {
            Some(b) => {
                b.set_length(total);
                b.set_position(step);
                b.set_message(msg);
            }
            None => {
                if last_line.elapsed().as_secs_f64() > 10.0 {
                    last_line = std::time::Instant::now();
                    let eta = (total - step) as f64 / rate.max(1e-9);
                    progress_line(
                        "traverse",
                        &format!("step {step}/{total} {msg}, eta {eta:.0} s"),
                    );
                }
            }
        }
    };
    let out = traverse::run_from(store, scene, packing, continued, &mut report);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    out
}

fn print(out: &TraverseOutcome, json: bool, extra: serde_json::Value, wall: f64) {
    let s = &out.run.summary;
    let in_roi = |v: f64| (s.roi_steps > 0).then_some(v);
    if json {
        let mut v = serde_json::json!({
            "stage": "traverse",
            "key": out.key,
            "artifact": out.artifact.hex(),
            "cached": out.cached,
            "steps": out.run.steps,
            "snapshots": out.run.snapshots.len(),
            "series_rows": out.run.series.len(),
            "roi_window": s.roi_window,
            "roi_steps": s.roi_steps,
            // A run that never enters the ROI has no ROI averages: null, not 0.
            "mean_fd_contact": in_roi(s.mean_fd_contact),
            "mean_fd_total": in_roi(s.mean_fd_total),
            "std_fd_total": in_roi(s.std_fd_total),
            "peak_to_mean_total": in_roi(s.peak_to_mean_total),
            "mean_fd_contact_all": s.mean_fd_contact_all,
            "mean_fd_total_all": s.mean_fd_total_all,
            "final_state": out.run.final_state.hex(),
            "wall_s": wall,
        });
        if let (Some(o), Some(e)) = (v.as_object_mut(), extra.as_object()) {
            o.extend(e.clone());
        }
        println!("{v}");
    } else if out.run.scene.intruder.is_none() {
        println!(
            "traverse {}: run {}\n  stage key {}\n  {} steps, {} series rows, {} stored states \
             (no intruder: no drag)",
            if out.cached { "cached" } else { "done" },
            out.artifact,
            out.key,
            out.run.steps,
            out.run.series.len(),
            out.run.snapshots.len(),
        );
    } else if s.roi_steps == 0 {
        println!(
            "traverse {}: run {}\n  stage key {}\n  {} steps, {} series rows, {} stored states\n  \
             the intruder never entered the ROI; whole run: ⟨F_D,contact⟩ = {:.4} N, \
             ⟨F_D,total⟩ = {:.4} N",
            if out.cached { "cached" } else { "done" },
            out.artifact,
            out.key,
            out.run.steps,
            out.run.series.len(),
            out.run.snapshots.len(),
            s.mean_fd_contact_all,
            s.mean_fd_total_all,
        );
    } else {
        println!(
            "traverse {}: run {}\n  stage key {}\n  {} steps, {} series rows, {} stored states\n  \
             ROI window {:.2}–{:.2} s: ⟨F_D,contact⟩ = {:.4} N, ⟨F_D,total⟩ = {:.4} N \
             (σ = {:.4} N per step, peak/mean {:.2})",
            if out.cached { "cached" } else { "done" },
            out.artifact,
            out.key,
            out.run.steps,
            out.run.series.len(),
            out.run.snapshots.len(),
            s.roi_window[0],
            s.roi_window[1],
            s.mean_fd_contact,
            s.mean_fd_total,
            s.std_fd_total,
            s.peak_to_mean_total,
        );
    }
}

/// Runs `traverse`.
pub fn cmd_traverse(args: TraverseArgs) -> Result<(), CliError> {
    let scene = args.scene.load()?;
    let store = create_store(&args.store)?;
    let start = std::time::Instant::now();
    let (packing, continued) = match &args.from {
        Some(text) => {
            let id = store.resolve(text)?;
            let (kind, _) = store.read_raw(&id)?;
            if kind == TraverseCheckpoint::KIND {
                let (packing, c) = traverse::continuation_of(&store, &id)?;
                (packing, Some(c))
            } else {
                store.load::<dragnet::artifact::Packing>(&id)?;
                (id, None)
            }
        }
        None => (
            pack::run(&store, &scene, &mut |_, _, _, _| {})?.artifact,
            None,
        ),
    };
    let out = drive_from(&store, &scene, packing, continued)?;
    print(
        &out,
        args.json,
        serde_json::json!({}),
        start.elapsed().as_secs_f64(),
    );
    Ok(())
}

/// Runs `run`: pack → traverse (→ analyze, as far as it exists), each cached.
pub fn cmd_run(args: RunArgs) -> Result<(), CliError> {
    let scene = args.scene.load()?;
    let store = create_store(&args.store)?;
    let start = std::time::Instant::now();
    let packed = pack::run(&store, &scene, &mut |phase, t, ke, stuck| {
        progress_line(
            "pack",
            &format!(
                "{phase} t = {t:.3} s, kinetic energy {ke:.3e} J, stuck {:.1} %",
                100.0 * stuck
            ),
        )
    })?;
    if !args.json {
        println!(
            "pack {}: packing {}\n  stage key {}",
            if packed.cached { "cached" } else { "done" },
            packed.artifact,
            packed.key
        );
    }
    let out = drive(&store, &scene, packed.artifact)?;
    if scene.intruder.is_none() {
        // Nothing to analyse without an intruder (no drag, no ROI): the result is the
        // grains' final state, printed here and exportable with `dragnet export`.
        let state: DynState = store.load::<dragnet::artifact::DynState>(&out.run.final_state)?;
        let grains: Vec<serde_json::Value> = (0..state.x.len())
            .map(|k| {
                serde_json::json!({
                    "x": state.x[k], "y": state.y[k], "vx": state.vx[k], "vy": state.vy[k],
                    "omega": state.omega[k], "stuck": state.stuck[k],
                })
            })
            .collect();
        let extra = serde_json::json!({
            "stage": "run",
            "pack": { "key": packed.key, "artifact": packed.artifact.hex(), "cached": packed.cached },
            "traverse": { "key": out.key, "artifact": out.artifact.hex(), "cached": out.cached },
            "analyze": null,
            "final_grains": grains,
        });
        print(&out, args.json, extra, start.elapsed().as_secs_f64());
        if !args.json {
            println!(
                "final state {} (t = {:.6} s; no intruder, so no analysis; \
                 `dragnet export {}` writes it as a table)",
                out.run.final_state,
                out.run.steps as f64 * scene.integration.dt,
                &out.run.final_state.hex()[..12]
            );
            for (k, g) in grains.iter().take(20).enumerate() {
                println!("  grain {k}: {g}");
            }
        }
        return Ok(());
    }
    let (analysis, dir) = super::analyze::analyze_and_write(
        &store,
        out.artifact,
        dragnet::artifact::AnalyzeParams::default(),
        args.out.clone(),
    )?;
    dragnet::output::analysis_figures::write_figures(&store, &out.run, &analysis.analysis, &dir)?;
    let page = super::report::run_report(&store, out.artifact, &analysis, &dir, None)?;
    let summary = super::analyze::summary_json(&analysis, &dir);
    let extra = serde_json::json!({
        "stage": "run",
        "pack": { "key": packed.key, "artifact": packed.artifact.hex(), "cached": packed.cached },
        "traverse": { "key": out.key, "artifact": out.artifact.hex(), "cached": out.cached },
        "analyze": summary,
        "report": page.display().to_string(),
    });
    print(&out, args.json, extra, start.elapsed().as_secs_f64());
    if !args.json {
        println!("{}", super::analyze::summary_text(&analysis, &dir));
        println!("report: {}", page.display());
    }
    Ok(())
}
