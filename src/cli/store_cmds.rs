//! `dragnet log`, `show`, `verify`, `export`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::{CliError, StoreArgs};
use dragnet::artifact::{DynState, Packing, Run, SnapshotRef, StateDelta};
use dragnet::stages::traverse;
use dragnet::store::{Event, ObjectId, Store, Stored};

/// Arguments of `log`.
#[derive(Args, Debug)]
pub struct LogArgs {
    #[command(flatten)]
    store: StoreArgs,
    /// Only events of stage keys starting with this prefix.
    #[arg(long)]
    key: Option<String>,
    /// Only events of this stage (`pack`, …).
    #[arg(long)]
    stage: Option<String>,
    /// Print the raw JSON lines.
    #[arg(long)]
    json: bool,
}

/// Prints the journal.
pub fn cmd_log(args: LogArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let read = store.journal().read_checked();
    for note in &read.notes {
        eprintln!("note: {note}");
    }
    for err in &read.errors {
        eprintln!("damage: {err}");
    }
    let damaged = read.errors.first().map(|first| {
        format!(
            "store journal {} is damaged ({} lines; first: {first}); `dragnet verify` lists it",
            store.journal().path().display(),
            read.errors.len()
        )
    });
    let mut stage_of = std::collections::BTreeMap::new();
    for e in &read.entries {
        if let Event::StageStarted { key, stage, .. } = &e.event {
            stage_of.insert(key.clone(), stage.clone());
        }
    }
    for e in &read.entries {
        let key = e.event.key();
        if args
            .key
            .as_ref()
            .is_some_and(|k| !key.starts_with(k.as_str()))
        {
            continue;
        }
        let stage = stage_of.get(key).map(String::as_str).unwrap_or("?");
        if args.stage.as_ref().is_some_and(|s| s != stage) {
            continue;
        }
        if args.json {
            println!("{}", serde_json::to_string(e).expect("serialises"));
            continue;
        }
        let detail = match &e.event {
            Event::StageStarted { resumed_from, .. } => match resumed_from {
                Some(id) => format!("resumed from checkpoint {}", &id[..12]),
                None => "fresh start".to_string(),
            },
            Event::Checkpoint {
                label,
                step,
                t,
                object,
                ..
            } => format!("{label} step {step} t = {t:.4} s {}", &object[..12]),
            Event::StageFinished {
                outputs, wall_s, ..
            } => format!(
                "outputs {} ({wall_s:.1} s)",
                outputs
                    .iter()
                    .map(|(k, v)| format!("{k}={}", &v[..12]))
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
            Event::StageFailed { error, .. } => error.clone(),
        };
        println!(
            "{:.3} {:<8} {} {:<14} {detail}",
            e.time,
            stage,
            &key[..12],
            e.event.type_name()
        );
    }
    match damaged {
        Some(why) => Err(CliError::Damage(why)),
        None => Ok(()),
    }
}

/// Arguments of `show`.
#[derive(Args, Debug)]
pub struct ShowArgs {
    /// Object id (or a unique prefix of ≥ 6 hex digits, or a stage key).
    id: String,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    store: StoreArgs,
}

/// Describes an object.
pub fn cmd_show(args: ShowArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let id = store.resolve(&args.id)?;
    let (kind, bytes) = store.read_raw(&id)?;
    let mut v = serde_json::json!({
        "stage": "show", "id": id.hex(), "kind": kind, "canonical_bytes": bytes.len(),
    });
    if kind == Run::KIND {
        let r: Run = store.load(&id)?;
        // ROI averages of a run that never entered the ROI are null, as in `traverse --json`.
        let mut summary = serde_json::to_value(&r.summary).expect("serialises");
        if r.summary.roi_steps == 0 {
            for k in [
                "mean_fd_contact",
                "mean_fd_total",
                "std_fd_contact",
                "std_fd_total",
                "peak_to_mean_total",
            ] {
                summary[k] = serde_json::Value::Null;
            }
        }
        v["packing"] = r.packing.hex().into();
        v["steps"] = r.steps.into();
        v["series_rows"] = r.series.len().into();
        v["summary"] = summary;
        v["stored_states"] = r
            .snapshots
            .iter()
            .map(|s| serde_json::json!({"t": s.t, "step": s.step, "object": s.object.hex(), "full": s.full}))
            .collect();
        v["final_state"] = r.final_state.hex().into();
        v["last_series_row"] = serde_json::to_value(r.series.last()).expect("serialises");
    }
    if kind == Packing::KIND {
        let p: Packing = store.load(&id)?;
        v["grains"] = p.bodies.len().into();
        v["report"] = serde_json::to_value(&p.report).expect("serialises");
    }
    if args.json {
        println!("{v}");
        return Ok(());
    }
    println!(
        "object {id}\n  kind {kind}\n  {} bytes (canonical encoding)",
        bytes.len()
    );
    if kind == Run::KIND {
        println!(
            "  packing {}\n  {} steps, {} series rows, {} stored states\n  summary {}",
            v["packing"].as_str().unwrap_or(""),
            v["steps"],
            v["series_rows"],
            v["stored_states"].as_array().map_or(0, Vec::len),
            serde_json::to_string_pretty(&v["summary"]).expect("serialises")
        );
        println!(
            "  stored states (`dragnet export ID` writes one as a table, or `dragnet export RUN \
             --at T`; full = a checkpoint):"
        );
        for snap in v["stored_states"].as_array().into_iter().flatten() {
            println!(
                "    t = {:>9.4} s  step {:>9}  {}  {}",
                snap["t"].as_f64().unwrap_or(f64::NAN),
                snap["step"],
                snap["object"].as_str().unwrap_or(""),
                if snap["full"] == true {
                    "full"
                } else {
                    "delta"
                }
            );
        }
        println!("  final state {}", v["final_state"].as_str().unwrap_or(""));
        println!(
            "  last series row {}",
            serde_json::to_string_pretty(&v["last_series_row"]).expect("serialises")
        );
    }
    if kind == Packing::KIND {
        println!(
            "  {} grains\n  report {}",
            v["grains"],
            serde_json::to_string_pretty(&v["report"]).expect("serialises")
        );
    }
    Ok(())
}

/// Arguments of `verify`.
#[derive(Args, Debug)]
pub struct VerifyArgs {
    /// Print one JSON object on stdout (still exit 3 if the store is damaged).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    store: StoreArgs,
}

/// Verifies the store.
pub fn cmd_verify(args: VerifyArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let r = store.verify_with(&dragnet::stages::references)?;
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "stage": "verify", "ok": r.ok(), "objects": r.objects,
                "corrupt": r.corrupt.iter().map(|(id, why)| serde_json::json!({"id": id, "why": why})).collect::<Vec<_>>(),
                "journal_lines": r.journal_lines, "journal_errors": r.journal_errors,
                "journal_notes": r.journal_notes, "missing": r.missing, "orphans": r.orphans,
                "parts": r.parts,
            })
        );
    } else {
        print_verify(&r);
    }
    if r.ok() {
        Ok(())
    } else {
        let first = r.first_problem().unwrap_or_default();
        Err(CliError::Damage(format!("store damaged: {first}")))
    }
}

fn print_verify(r: &dragnet::store::VerifyReport) {
    for note in &r.journal_notes {
        println!("note: {note}");
    }
    for (id, why) in &r.corrupt {
        println!("CORRUPT {id}: {why}");
    }
    for e in &r.journal_errors {
        println!("JOURNAL {e}");
    }
    for id in &r.missing {
        println!("MISSING {id} (named by the journal)");
    }
    for id in &r.orphans {
        println!("ORPHAN {id} (named by nothing: left by an interrupted stage, never read)");
    }
    let parts: Vec<String> = r.parts.iter().map(|(k, n)| format!("{n} {k}")).collect();
    println!(
        "{} objects, {} corrupt; {} journal lines, {} damaged; {} parts of runs and \
         checkpoints ({}); {} orphans; {} missing",
        r.objects,
        r.corrupt.len(),
        r.journal_lines,
        r.journal_errors.len(),
        r.parts.values().sum::<usize>(),
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join(", ")
        },
        r.orphans.len(),
        r.missing.len()
    );
}

/// Export formats.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Format {
    /// Comma-separated values with a header.
    Csv,
    /// Apache Parquet, zstd.
    Parquet,
    /// A LIGGGHTS/LAMMPS `read_data` file (atom_style granular: id type diameter density x y z;
    /// types 1 small or listed, 2 large, 3 the intruder; density ρh, the areal density that 2D
    /// LIGGGHTS multiplies by πr² to get the disk's mass), and the grains' velocities and
    /// spins. Packings only.
    Liggghts,
}

/// Arguments of `export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// A packing, a stored state (checkpoint or snapshot), or a run with `--at` (an id, a
    /// unique prefix or a stage key).
    id: String,
    /// With a run: export its stored state closest to this time (s), e.g. `--at 53.54`.
    #[arg(long)]
    at: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    format: Format,
    /// Output file (default `<id prefix>.<format>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    store: StoreArgs,
}

/// Exports a grain table.
pub fn cmd_export(args: ExportArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let mut id = store.resolve(&args.id)?;
    let (mut kind, _) = store.read_raw(&id)?;
    if kind == Run::KIND {
        let run: Run = store.load(&id)?;
        let (first, last) = match (run.snapshots.first(), run.snapshots.last()) {
            (Some(a), Some(b)) => (a.t, b.t),
            _ => return Err(CliError::Usage(format!("run {id} stored no states"))),
        };
        let Some(at) = args.at else {
            return Err(CliError::Usage(format!(
                "{id} is a run; pass --at T to export its stored state closest to time T (its \
                 {} stored states span t = {first:.3} … {last:.3} s; `dragnet show {}` lists them)",
                run.snapshots.len(),
                &id.hex()[..12]
            )));
        };
        let snap = run.snapshot_near(at).expect("not empty");
        eprintln!(
            "export: the stored state at t = {:.4} s (step {}), object {}",
            snap.t,
            snap.step,
            &snap.object.hex()[..12]
        );
        id = snap.object;
        kind = store.read_raw(&id)?.0;
    } else if args.at.is_some() {
        return Err(CliError::Usage(format!(
            "--at picks a stored state of a run; {id} is a `{kind}`, not a run"
        )));
    }
    if let Format::Liggghts = args.format {
        return export_liggghts(&store, &id, &kind, args.out, args.json);
    }
    let table = match kind.as_str() {
        Packing::KIND => {
            let p: Packing = store.get(&kind, &id)?;
            dragnet::output::grain_table(&p.bodies, &p.state)
        }
        DynState::KIND | StateDelta::KIND => {
            let (run, snap) = find_run_of(&store, &id)?;
            let packing: Packing = store.load::<dragnet::artifact::Packing>(&run.packing)?;
            let mut world = traverse::world_at(&store, &run, &snap)?;
            let mut table = dragnet::output::grain_table(&packing.bodies, &world.dyn_state());
            world.evaluate_forces();
            dragnet::output::add_forces(&mut table, &world);
            table
        }
        other => {
            return Err(CliError::Usage(format!(
                "object {id} is a `{other}`; export takes a `{}`, `{}` or `{}`",
                Packing::KIND,
                DynState::KIND,
                StateDelta::KIND
            )));
        }
    };
    let ext = match args.format {
        Format::Csv => "csv",
        Format::Parquet => "parquet",
        Format::Liggghts => unreachable!("handled above"),
    };
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from(format!("{}.{ext}", &id.hex()[..12])));
    match args.format {
        Format::Csv => table
            .write_csv(&out)
            .map_err(|e| CliError::Other(format!("{}: {e}", out.display())))?,
        Format::Parquet => table.write_parquet(&out, &id.hex())?,
        Format::Liggghts => unreachable!("handled above"),
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({"stage": "export", "object": id.hex(), "kind": kind,
                "rows": table.rows(), "out": out.display().to_string()})
        );
    } else {
        println!("{} rows → {}", table.rows(), out.display());
    }
    Ok(())
}

/// The finished run that stored snapshot `id`, found through the journal.
fn find_run_of(store: &Store, id: &ObjectId) -> Result<(Run, SnapshotRef), CliError> {
    for e in store.journal().read()?.iter().rev() {
        if let Event::StageFinished { stage, outputs, .. } = &e.event {
            if stage != "traverse" {
                continue;
            }
            let Some(Ok(run_id)) = outputs.get("artifact").map(|s| s.parse::<ObjectId>()) else {
                continue;
            };
            let run: Run = store.load::<dragnet::artifact::Run>(&run_id)?;
            if let Some(snap) = run.snapshots.iter().find(|s| s.object == *id) {
                return Ok((run.clone(), *snap));
            }
        }
    }
    Err(CliError::Usage(format!(
        "no finished traverse in this store lists state {id}; export needs its run for the bodies"
    )))
}

/// Writes a packing as a LIGGGHTS data file, with the paper's densities and thicknesses.
fn export_liggghts(
    store: &Store,
    id: &ObjectId,
    kind: &str,
    out: Option<PathBuf>,
    json: bool,
) -> Result<(), CliError> {
    if kind != Packing::KIND {
        return Err(CliError::Usage(format!(
            "object {id} is a `{kind}`; --format liggghts takes a `{}`",
            Packing::KIND
        )));
    }
    let p: Packing = store.load(id)?;
    let n = p.bodies.len();
    let s = dragnet::output::liggghts::data_file(&p, id);
    let out = out.unwrap_or_else(|| PathBuf::from(format!("{}.data", &id.hex()[..12])));
    std::fs::write(&out, s).map_err(|e| CliError::Other(format!("{}: {e}", out.display())))?;
    if json {
        println!(
            "{}",
            serde_json::json!({"stage": "export", "object": id.hex(), "kind": kind,
                "rows": n, "out": out.display().to_string()})
        );
    } else {
        println!("{n} grains → {}", out.display());
    }
    Ok(())
}
