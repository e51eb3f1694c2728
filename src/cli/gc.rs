//! `dragnet gc`: removes orphan objects and stray temporary files ([`dragnet::store::gc`]).

use std::time::Duration;

use clap::Args;

use super::{CliError, StoreArgs};
use dragnet::store::{GcError, Store};

/// Arguments of `gc`.
#[derive(Args, Debug)]
pub struct GcArgs {
    /// List what would be removed; remove nothing.
    #[arg(long)]
    dry_run: bool,
    /// Keep orphans and temporary files younger than this many seconds (a writer on another
    /// host sharing the store is invisible to the lock check; it journals within seconds).
    #[arg(long, default_value_t = 3600)]
    min_age: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    store: StoreArgs,
}

/// Runs `gc`.
pub fn cmd_gc(args: GcArgs) -> Result<(), CliError> {
    let store = Store::open_unswept(&args.store.store)?;
    let r = store
        .gc(
            &dragnet::stages::references,
            Duration::from_secs(args.min_age),
            args.dry_run,
        )
        .map_err(|e| match e {
            GcError::Store(e) => CliError::Store(e),
            GcError::Damaged { .. } => CliError::Damage(e.to_string()),
            GcError::Running { .. } => CliError::Other(e.to_string()),
        })?;
    let verb = if r.dry_run { "would remove" } else { "removed" };
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "stage": "gc", "dry_run": r.dry_run, "bytes": r.bytes(),
                "orphans": r.orphans.iter().map(|(id, b)| serde_json::json!({"id": id, "bytes": b})).collect::<Vec<_>>(),
                "temporary": r.temporary.iter().map(|(p, b)| serde_json::json!({"path": p, "bytes": b})).collect::<Vec<_>>(),
                "kept_recent": r.kept_recent,
            })
        );
        return Ok(());
    }
    for (id, bytes) in &r.orphans {
        println!("{verb} orphan {id} ({bytes} bytes)");
    }
    for (path, bytes) in &r.temporary {
        println!("{verb} temporary {} ({bytes} bytes)", path.display());
    }
    println!(
        "{verb} {} orphans and {} temporary files, {:.2} MB; kept {} younger than {} s",
        r.orphans.len(),
        r.temporary.len(),
        r.bytes() as f64 / 1e6,
        r.kept_recent,
        args.min_age
    );
    Ok(())
}
