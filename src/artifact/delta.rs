//! Analysis snapshots, stored as exact deltas against the full state of the latest checkpoint.
//!
//! In quasi-static drag most grains are bitwise at rest between snapshots, so each grain
//! column is stored as the XOR of its bits with the base state's: unchanged grains become
//! zero words that zstd makes nearly free. Contacts are stored as the sorted set difference
//! against the base (removed keys, new or changed histories). Decoding is exact: a decoded
//! snapshot is bit for bit the state the run had, and a full checkpoint in its own right.

use serde::{Deserialize, Serialize};

use crate::physics::world::{BodyHistory, DynState, PairHistory};
use crate::store::ObjectId;

/// A state stored relative to a base state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateDelta {
    /// The base state object (kind `state`).
    pub base: ObjectId,
    /// Step of this state.
    pub step: u64,
    /// x, y, vx, vy, ω bits XOR the base's.
    pub columns: [Vec<u64>; 5],
    /// Stuck flags that differ from the base.
    pub stuck_flipped: Vec<u32>,
    /// Pair keys of the base absent here.
    pub pairs_removed: Vec<(u32, u32)>,
    /// Pairs new here, or whose history differs from the base's.
    pub pairs_set: Vec<PairHistory>,
    /// Intruder contacts (few: stored whole).
    pub intruder: Vec<BodyHistory>,
    /// Wall contacts (stored whole).
    pub walls: Vec<BodyHistory>,
}

fn columns(s: &DynState) -> [&Vec<f64>; 5] {
    [&s.x, &s.y, &s.vx, &s.vy, &s.omega]
}

/// Encodes `state` against `base` (stored as `base_id`).
pub fn encode(state: &DynState, base: &DynState, base_id: ObjectId) -> StateDelta {
    let cols = columns(state);
    let bcols = columns(base);
    let xor = |k: usize| -> Vec<u64> {
        cols[k]
            .iter()
            .zip(bcols[k])
            .map(|(a, b)| a.to_bits() ^ b.to_bits())
            .collect()
    };
    let mut removed = Vec::new();
    let mut set = Vec::new();
    let (mut a, mut b) = (0, 0);
    let (cur, old) = (&state.pairs, &base.pairs);
    while a < cur.len() || b < old.len() {
        let ka = cur.get(a).map(|p| (p.i, p.j));
        let kb = old.get(b).map(|p| (p.i, p.j));
        match (ka, kb) {
            (Some(x), Some(y)) if x == y => {
                if cur[a].xi[0].to_bits() != old[b].xi[0].to_bits()
                    || cur[a].xi[1].to_bits() != old[b].xi[1].to_bits()
                {
                    set.push(cur[a]);
                }
                a += 1;
                b += 1;
            }
            (Some(x), Some(y)) if x < y => {
                set.push(cur[a]);
                a += 1;
            }
            (Some(_), None) => {
                set.push(cur[a]);
                a += 1;
            }
            (_, Some(y)) => {
                removed.push(y);
                b += 1;
            }
            (None, None) => unreachable!(),
        }
    }
    StateDelta {
        base: base_id,
        step: state.step,
        columns: [xor(0), xor(1), xor(2), xor(3), xor(4)],
        stuck_flipped: state
            .stuck
            .iter()
            .zip(&base.stuck)
            .enumerate()
            .filter(|(_, (a, b))| a != b)
            .map(|(k, _)| k as u32)
            .collect(),
        pairs_removed: removed,
        pairs_set: set,
        intruder: state.intruder.clone(),
        walls: state.walls.clone(),
    }
}

/// Why a delta does not apply to a base state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeltaError {
    /// Its columns are not one value per grain of the base.
    #[error("delta has columns of the wrong length for {grains} grains")]
    WrongLength {
        /// Grains of the base.
        grains: usize,
    },
    /// It flips the stuck flag of a grain the base does not have.
    #[error("stuck index {index} out of range")]
    OutOfRange {
        /// The grain index.
        index: u32,
    },
    /// It removes contacts the base does not have.
    #[error("delta removes pairs its base does not have")]
    AbsentPairs,
}

/// Rebuilds the state from its delta and base.
pub fn decode(delta: &StateDelta, base: &DynState) -> Result<DynState, DeltaError> {
    let n = base.x.len();
    if delta.columns.iter().any(|c| c.len() != n) {
        return Err(DeltaError::WrongLength { grains: n });
    }
    let bcols = columns(base);
    let col = |k: usize| -> Vec<f64> {
        delta.columns[k]
            .iter()
            .zip(bcols[k])
            .map(|(d, b)| f64::from_bits(d ^ b.to_bits()))
            .collect()
    };
    let mut stuck = base.stuck.clone();
    for &k in &delta.stuck_flipped {
        let s = stuck
            .get_mut(k as usize)
            .ok_or(DeltaError::OutOfRange { index: k })?;
        *s = !*s;
    }
    let mut pairs = Vec::with_capacity(base.pairs.len() + delta.pairs_set.len());
    let (mut b, mut r, mut s) = (0, 0, 0);
    let old = &base.pairs;
    loop {
        let kb = old.get(b).map(|p| (p.i, p.j));
        let ks = delta.pairs_set.get(s).map(|p| (p.i, p.j));
        match (kb, ks) {
            (None, None) => break,
            (Some(x), Some(y)) if y <= x => {
                pairs.push(delta.pairs_set[s]);
                s += 1;
                if y == x {
                    b += 1;
                }
            }
            (Some(x), _) => {
                if delta.pairs_removed.get(r) == Some(&x) {
                    r += 1;
                } else {
                    pairs.push(old[b]);
                }
                b += 1;
            }
            (None, Some(_)) => {
                pairs.push(delta.pairs_set[s]);
                s += 1;
            }
        }
    }
    if r != delta.pairs_removed.len() {
        return Err(DeltaError::AbsentPairs);
    }
    Ok(DynState {
        step: delta.step,
        x: col(0),
        y: col(1),
        vx: col(2),
        vy: col(3),
        omega: col(4),
        stuck,
        pairs,
        intruder: delta.intruder.clone(),
        walls: delta.walls.clone(),
    })
}
