//! `dragnet import`: another store's finished stages copied into this one
//! ([`dragnet::store::import`]).

use std::path::PathBuf;

use clap::Args;

use super::{CliError, StoreArgs};
use dragnet::store::{ImportError, Store};

/// Arguments of `import`.
#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The store to copy from (only read).
    from: PathBuf,
    /// List what would be copied; write nothing.
    #[arg(long)]
    dry_run: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    store: StoreArgs,
}

/// Runs `import`.
pub fn cmd_import(args: ImportArgs) -> Result<(), CliError> {
    let source = Store::open_unswept(&args.from)?;
    // A store this command creates is removed again if the import fails before writing
    // anything into it, so that bad input leaves nothing behind.
    let created = !args.store.store.join("objects").is_dir();
    if created && args.dry_run {
        return Err(CliError::Usage(format!(
            "--store {}: no store there (a dry run creates none)",
            args.store.store.display()
        )));
    }
    let store = super::create_store(&args.store)?;
    let r = store
        .import_from(&source, &dragnet::stages::references, args.dry_run)
        .map_err(|e| {
            if created && store.list_objects().is_ok_and(|o| o.is_empty()) {
                let _ = std::fs::remove_dir_all(store.root());
            }
            match e {
                ImportError::Store(e) => CliError::Store(e),
                ImportError::SourceDamaged { .. } => CliError::Damage(e.to_string()),
                ImportError::SameStore(_) => CliError::Usage(e.to_string()),
            }
        })?;
    let verb = if r.dry_run {
        "would import"
    } else {
        "imported"
    };
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "stage": "import", "dry_run": r.dry_run, "from": args.from,
                "stages": r.stages.iter().map(|(key, stage)| serde_json::json!({"key": key, "stage": stage})).collect::<Vec<_>>(),
                "already": r.already, "running": r.running, "copied": r.copied, "linked": r.linked,
                "bytes": r.bytes, "present": r.present, "events": r.events,
            })
        );
        return Ok(());
    }
    for (key, stage) in &r.stages {
        println!("{verb} {stage} {key}");
    }
    for key in &r.running {
        println!("left alone {key}: a process here runs it");
    }
    println!(
        "{verb} {} stages ({} events), {} objects ({} hard links), {:.2} MB; {} objects were \
         here; {} stages were finished here already",
        r.stages.len(),
        r.events,
        r.copied,
        r.linked,
        r.bytes as f64 / 1e6,
        r.present,
        r.already
    );
    Ok(())
}
