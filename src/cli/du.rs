//! `dragnet du RUN`: where a run's stored bytes are, by object kind and, for its delta
//! snapshots, by field, with the compressed size of each field under zstd alone and after a
//! byte-plane shuffle of the XOR columns (the measurement behind the store's encoding).

use clap::Args;

use super::{CliError, StoreArgs};
use dragnet::artifact::{Run, StateDelta};
use dragnet::store::{Store, codec};

/// Arguments of `du`.
#[derive(Args, Debug)]
pub struct DuArgs {
    /// A run artefact id (or unique prefix, or its stage key).
    run: String,
    /// Measure every K-th delta snapshot only (the byte split of a sample).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    every: u32,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    store: StoreArgs,
}

fn zstd3(bytes: &[u8]) -> usize {
    zstd::bulk::compress(bytes, 3).map_or(bytes.len(), |c| c.len())
}

/// The 8 byte planes of a column of u64 words, one after another.
fn shuffled(words: &[u64]) -> Vec<u8> {
    let mut out = vec![0u8; 8 * words.len()];
    for (k, w) in words.iter().enumerate() {
        for (b, byte) in w.to_le_bytes().iter().enumerate() {
            out[b * words.len() + k] = *byte;
        }
    }
    out
}

/// Runs `du`.
pub fn cmd_du(args: DuArgs) -> Result<(), CliError> {
    let store = Store::open(&args.store.store)?;
    let id = store.resolve(&args.run)?;
    let run: Run = store.load::<dragnet::artifact::Run>(&id)?;
    let on_disk = |id: &dragnet::store::ObjectId| {
        let h = id.hex();
        std::fs::metadata(store.root().join("objects").join(&h[..2]).join(&h[2..]))
            .map_or(0, |m| m.len())
    };
    let (mut full, mut deltas, mut full_bytes, mut delta_bytes) = (0u64, 0u64, 0u64, 0u64);
    for s in &run.snapshots {
        if s.full {
            full += 1;
            full_bytes += on_disk(&s.object);
        } else {
            deltas += 1;
            delta_bytes += on_disk(&s.object);
        }
    }
    let grains = store
        .load::<dragnet::physics::world::DynState>(&run.final_state)?
        .x
        .len() as f64;
    let per_state = (full_bytes + delta_bytes) as f64 / grains / (full + deltas).max(1) as f64;
    // Per field of the delta snapshots: zstd alone, and the columns byte-shuffled.
    let names = ["x", "y", "vx", "vy", "omega"];
    let mut plain = [0usize; 10];
    let mut shuffle = [0usize; 5];
    let mut zero_words = [0usize; 5];
    let mut sampled = 0usize;
    let mut pairs_set = 0usize;
    for s in run
        .snapshots
        .iter()
        .filter(|s| !s.full)
        .step_by(args.every as usize)
    {
        let d: StateDelta = store.load(&s.object)?;
        sampled += 1;
        for k in 0..5 {
            plain[k] += zstd3(&codec::encode(&d.columns[k]));
            shuffle[k] += zstd3(&shuffled(&d.columns[k]));
            zero_words[k] += d.columns[k].iter().filter(|&&w| w == 0).count();
        }
        plain[5] += zstd3(&codec::encode(&d.stuck_flipped));
        plain[6] += zstd3(&codec::encode(&d.pairs_removed));
        plain[7] += zstd3(&codec::encode(&d.pairs_set));
        plain[8] += zstd3(&codec::encode(&d.intruder));
        plain[9] += zstd3(&codec::encode(&d.walls));
        pairs_set += d.pairs_set.len();
    }
    let per = |b: usize| b as f64 / sampled.max(1) as f64 / grains;
    const OTHER: [(usize, &str); 5] = [
        (5, "stuck"),
        (6, "pairs gone"),
        (7, "pairs set"),
        (8, "intruder"),
        (9, "walls"),
    ];
    let total: usize = plain.iter().sum();
    let total_shuffled: usize = shuffle.iter().sum::<usize>() + plain[5..].iter().sum::<usize>();
    if args.json {
        let mut fields = serde_json::Map::new();
        for k in 0..5 {
            fields.insert(
                names[k].into(),
                serde_json::json!({
                    "zstd3": per(plain[k]),
                    "shuffled_zstd3": per(shuffle[k]),
                    "unchanged_fraction": zero_words[k] as f64 / (sampled.max(1) as f64 * grains),
                }),
            );
        }
        for (k, name) in OTHER {
            fields.insert(name.into(), serde_json::json!({ "zstd3": per(plain[k]) }));
        }
        println!(
            "{}",
            serde_json::json!({
                "stage": "du", "run": id.hex(), "grains": grains, "stored_states": full + deltas,
                "full_states": full, "full_bytes": full_bytes, "deltas": deltas,
                "delta_bytes": delta_bytes, "bytes_per_grain_per_state": per_state,
                "deltas_measured": sampled,
                "delta_fields_bytes_per_grain": fields,
                "pairs_set_per_snapshot": pairs_set as f64 / sampled.max(1) as f64,
                "all_fields": { "zstd3": per(total), "shuffled_zstd3": per(total_shuffled) },
            })
        );
        return Ok(());
    }
    println!(
        "run {}: {} grains, {} stored states ({} full states {:.1} MB, {} deltas {:.1} MB on disk)",
        &id.hex()[..12],
        grains,
        full + deltas,
        full,
        full_bytes as f64 / 1e6,
        deltas,
        delta_bytes as f64 / 1e6
    );
    println!("  {per_state:.1} bytes per grain per stored state on disk");
    if sampled == 0 {
        return Ok(());
    }
    println!(
        "  delta snapshots, {sampled} measured: bytes per grain per snapshot, each field compressed alone"
    );
    println!("  field        zstd-3   shuffled+zstd-3   words unchanged");
    for k in 0..5 {
        println!(
            "  {:<10} {:>8.2} {:>17.2} {:>16.1} %",
            names[k],
            per(plain[k]),
            per(shuffle[k]),
            100.0 * zero_words[k] as f64 / (sampled as f64 * grains)
        );
    }
    for (k, name) in OTHER {
        println!("  {:<10} {:>8.2}", name, per(plain[k]));
    }
    println!(
        "  pairs set per snapshot: {:.0} ({:.2} per grain)",
        pairs_set as f64 / sampled as f64,
        pairs_set as f64 / sampled as f64 / grains
    );
    println!(
        "  all fields: {:.2} (zstd-3), {:.2} (columns shuffled)",
        per(total),
        per(total_shuffled)
    );
    Ok(())
}
