//! `dragnet du RUN`: where a run's stored bytes are, by object kind and, for its delta
//! snapshots, by field, with the compressed size of each field under zstd alone and after a
//! byte-plane shuffle of the XOR columns; the size this version writes the run's states at
//! (through the store's filter); and, field by field, what changes between consecutive stored
//! states (the information an exact encoding must keep). The measurements behind the store's
//! encoding (DECISIONS.md D25).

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
    let mut rewritten = 0u64;
    for s in &run.snapshots {
        let (kind, body) = store.read_raw(&s.object)?;
        let mut canonical = Store::prefix(&kind).into_bytes();
        canonical.extend_from_slice(&body);
        rewritten += Store::file_bytes(&kind, &canonical)
            .map_err(|e| CliError::Other(format!("zstd: {e}")))?
            .len() as u64;
    }
    let per_state_now = rewritten as f64 / grains / run.snapshots.len().max(1) as f64;
    let changes = changes_between_states(&store, &run)?;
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
                "bytes_per_grain_per_state_as_written_now": per_state_now,
                "changes_between_states": changes.iter().map(|c| serde_json::json!({
                    "field": c.name, "unchanged_fraction": c.unchanged(),
                    "significant_bits_per_grain": c.bits_per_grain(grains),
                })).collect::<Vec<_>>(),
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
    println!("  {per_state_now:.1} bytes per grain per stored state as this version writes them");
    println!(
        "  between consecutive stored states: share of values bitwise unchanged, and the \
         significant bits (64 − leading zeros of the XOR) of the changed ones, per grain"
    );
    for c in &changes {
        println!(
            "  {:<10} {:>6.1} % unchanged {:>8.2} bits per grain",
            c.name,
            100.0 * c.unchanged(),
            c.bits_per_grain(grains)
        );
    }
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

/// How one field changes between consecutive stored states.
struct FieldChange {
    name: &'static str,
    values: u64,
    unchanged: u64,
    bits: u64,
    states: u64,
}

impl FieldChange {
    fn unchanged(&self) -> f64 {
        self.unchanged as f64 / self.values.max(1) as f64
    }
    fn bits_per_grain(&self, grains: f64) -> f64 {
        self.bits as f64 / self.states.max(1) as f64 / grains
    }
    fn add(&mut self, a: f64, b: f64) {
        let x = a.to_bits() ^ b.to_bits();
        self.values += 1;
        self.unchanged += u64::from(x == 0);
        self.bits += u64::from(64 - x.leading_zeros());
    }
}

/// Per field, what changes from each stored state of `run` to the next: the information an
/// exact encoding must keep (a lower bound for any codec of XOR or difference words).
fn changes_between_states(store: &Store, run: &Run) -> Result<Vec<FieldChange>, CliError> {
    use dragnet::physics::world::DynState;
    let names = ["x", "y", "vx", "vy", "omega", "xi (pairs)"];
    let mut out: Vec<FieldChange> = names
        .iter()
        .map(|&name| FieldChange {
            name,
            values: 0,
            unchanged: 0,
            bits: 0,
            states: 0,
        })
        .collect();
    let mut previous: Option<DynState> = None;
    for s in &run.snapshots {
        let state = dragnet::stages::traverse::load_state(store, s)?;
        if let Some(p) = &previous {
            for (k, (now, before)) in columns(&state).into_iter().zip(columns(p)).enumerate() {
                out[k].states += 1;
                now.iter().zip(before).for_each(|(a, b)| out[k].add(*a, *b));
            }
            out[5].states += 1;
            let mut j = 0;
            for q in &state.pairs {
                while j < p.pairs.len() && (p.pairs[j].i, p.pairs[j].j) < (q.i, q.j) {
                    j += 1;
                }
                match p.pairs.get(j) {
                    Some(o) if (o.i, o.j) == (q.i, q.j) => {
                        out[5].add(q.xi[0], o.xi[0]);
                        out[5].add(q.xi[1], o.xi[1]);
                    }
                    // A new contact: all of its spring is new.
                    _ => {
                        out[5].add(q.xi[0], 0.0);
                        out[5].add(q.xi[1], 0.0);
                    }
                }
            }
        }
        previous = Some(state);
    }
    Ok(out)
}

/// The five per-grain columns of a state.
fn columns(q: &dragnet::physics::world::DynState) -> [&Vec<f64>; 5] {
    [&q.x, &q.y, &q.vx, &q.vy, &q.omega]
}
