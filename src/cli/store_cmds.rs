//! `dragnet log`, `show`, `verify`, `export`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::{CliError, StoreArgs};
use dragnet::stages::analyze;
use dragnet::stages::pack::{self, Packing};
use dragnet::stages::snapshot;
use dragnet::stages::traverse::{self, Run, SnapshotRef};
use dragnet::store::ObjectId;
use dragnet::store::{Event, Store};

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
    /// Object id (or a unique prefix of ≥ 6 hex digits).
    id: String,
    #[command(flatten)]
    store: StoreArgs,
}

/// Describes an object.
pub fn cmd_show(args: ShowArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let id = store.resolve(&args.id)?;
    let (kind, bytes) = store.read_raw(&id)?;
    println!(
        "object {id}\n  kind {kind}\n  {} bytes (canonical encoding)",
        bytes.len()
    );
    if kind == traverse::RUN_KIND {
        let r: Run = store.get(&kind, &id)?;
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
        println!(
            "  packing {}\n  {} steps, {} series rows, {} stored states\n  summary {}",
            r.packing,
            r.steps,
            r.series.len(),
            r.snapshots.len(),
            serde_json::to_string_pretty(&summary).expect("serialises")
        );
        println!(
            "  stored states (`dragnet export ID` writes one as a table; full = a checkpoint):"
        );
        for snap in &r.snapshots {
            println!(
                "    t = {:>9.4} s  step {:>9}  {}  {}",
                snap.t,
                snap.step,
                snap.object,
                if snap.full { "full" } else { "delta" }
            );
        }
        println!("  final state {}", r.final_state);
        if let Some(last) = r.series.last() {
            println!(
                "  last series row {}",
                serde_json::to_string_pretty(last).expect("serialises")
            );
        }
    }
    if kind == pack::PACKING_KIND {
        let p: Packing = store.get(&kind, &id)?;
        println!(
            "  {} grains\n  report {}",
            p.bodies.len(),
            serde_json::to_string_pretty(&p.report).expect("serialises")
        );
    }
    Ok(())
}

/// Arguments of `verify`.
#[derive(Args, Debug)]
pub struct VerifyArgs {
    #[command(flatten)]
    store: StoreArgs,
}

/// Verifies the store.
pub fn cmd_verify(args: VerifyArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let r = store.verify_with(&|kind, body| {
        if kind == analyze::ANALYSIS_KIND {
            dragnet::store::codec::decode::<analyze::Analysis>(body)
                .map_or(Vec::new(), |a| vec![a.run])
        } else {
            traverse::references(kind, body)
        }
    })?;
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
    if r.ok() {
        Ok(())
    } else {
        let first = r
            .corrupt
            .first()
            .map(|(id, why)| format!("object {id} is corrupt: {why}"))
            .or_else(|| r.journal_errors.first().cloned())
            .or_else(|| r.missing.first().map(|m| format!("object {m} is missing")))
            .unwrap_or_default();
        Err(CliError::Damage(format!("store damaged: {first}")))
    }
}

/// Export formats.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Format {
    /// Comma-separated values with a header.
    Csv,
    /// Apache Parquet, zstd.
    Parquet,
    /// A LIGGGHTS/LAMMPS `read_data` file (atom_style granular: id type diameter density x y z;
    /// types 1 small, 2 large, 3 the intruder; density ρh, the areal density that 2D LIGGGHTS
    /// multiplies by πr² to get the disk's mass). Packings only.
    Liggghts,
}

/// Arguments of `export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Object id of a packing or checkpoint (or a unique prefix).
    id: String,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    format: Format,
    /// Output file (default `<id prefix>.<format>`).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    store: StoreArgs,
}

/// Exports a grain table.
pub fn cmd_export(args: ExportArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let id = store.resolve(&args.id)?;
    let (kind, _) = store.read_raw(&id)?;
    if let Format::Liggghts = args.format {
        return export_liggghts(&store, &id, &kind, args.out);
    }
    let table = match kind.as_str() {
        pack::PACKING_KIND => {
            let p: Packing = store.get(&kind, &id)?;
            dragnet::output::grain_table(&p.bodies, &p.state)
        }
        snapshot::STATE_KIND | snapshot::SNAPSHOT_KIND => {
            let (run, snap) = find_run_of(&store, &id)?;
            let packing: Packing = store.get(pack::PACKING_KIND, &run.packing)?;
            let mut world = traverse::world_at(&store, &run, &snap)?;
            let mut table = dragnet::output::grain_table(&packing.bodies, &world.dyn_state());
            world.evaluate_forces();
            dragnet::output::add_forces(&mut table, &world);
            table
        }
        other => {
            return Err(CliError::Usage(format!(
                "object {id} is a `{other}`; export takes a `{}`, `{}` or `{}`",
                pack::PACKING_KIND,
                snapshot::STATE_KIND,
                snapshot::SNAPSHOT_KIND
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
        Format::Parquet => table
            .write_parquet(&out, &id.hex())
            .map_err(CliError::Other)?,
        Format::Liggghts => unreachable!("handled above"),
    }
    println!("{} rows → {}", table.rows(), out.display());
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
            let run: Run = store.get(traverse::RUN_KIND, &run_id)?;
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
) -> Result<(), CliError> {
    use std::fmt::Write as _;
    if kind != pack::PACKING_KIND {
        return Err(CliError::Usage(format!(
            "object {id} is a `{kind}`; --format liggghts takes a `{}`",
            pack::PACKING_KIND
        )));
    }
    let p: Packing = store.get(kind, id)?;
    let defaults = dragnet::scene::defaults::GRAIN;
    let steel = dragnet::scene::defaults::INTRUDER;
    let (hx, hy) = p.walls.map_or((0.2, 0.2), |w| (w[0], w[1]));
    let n = p.bodies.len();
    let mut s = String::new();
    let _ = writeln!(s, "dragnet packing {id}\n");
    let _ = writeln!(
        s,
        "{} atoms\n4 atom types\n",
        n + usize::from(p.intruder.is_some())
    );
    let _ = writeln!(
        s,
        "{:.6} {:.6} xlo xhi\n{:.6} {:.6} ylo yhi\n-0.0025 0.0025 zlo zhi\n\nAtoms\n",
        -hx, hx, -hy, hy
    );
    for g in 0..n {
        let typ = if p.bodies.kind[g] == dragnet::physics::model::kind::LARGE {
            2
        } else {
            1
        };
        let _ = writeln!(
            s,
            "{} {typ} {:?} {:?} {:?} {:?} 0.0",
            g + 1,
            2.0 * p.bodies.radius[g],
            defaults.density * p.bodies.thickness[g],
            p.state.x[g],
            p.state.y[g]
        );
    }
    if let Some(xi) = p.intruder {
        let _ = writeln!(
            s,
            "{} 3 0.016 {:?} {:?} {:?} 0.0",
            n + 1,
            steel.density * 0.0036,
            xi[0],
            xi[1]
        );
    }
    let out = out.unwrap_or_else(|| PathBuf::from(format!("{}.data", &id.hex()[..12])));
    std::fs::write(&out, s).map_err(|e| CliError::Other(format!("{}: {e}", out.display())))?;
    println!("{n} grains → {}", out.display());
    Ok(())
}
