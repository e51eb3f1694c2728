//! A storage filter before zstd for the two big kinds, `state` and `snapshot`: their encoded
//! values are rearranged field by field into byte planes (the shuffle filter of Blosc and
//! HDF5), with 8-byte words that are zero (an unchanged XOR word, a grain at rest) dropped
//! behind a bitmap and sorted grain ids stored as differences.
//!
//! The filter is a storage detail only: an object's id is the sha256 of its canonical bytes,
//! which the filter reproduces exactly on read before they are re-hashed, so filtered and
//! unfiltered files of the same value have the same id and a reader checks both the same way.
//! What each filter buys was measured on a full base case (data/validation/README.md, "Store
//! size"): the values are dominated by spins and contact springs that change in almost every
//! bit between snapshots, which no rearrangement compresses.
//!
//! A layout describes the bincode encoding ([`super::codec`]) of a value: fixed-width fields,
//! then vectors (a u64 length followed by records of fixed-width fields). It is written here,
//! below the artefact types it describes, and `tests/store.rs` checks it against real values;
//! bytes that do not follow it are stored unfiltered, so a layout out of step with its type
//! costs space, never data.

/// How one field of a record is rearranged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field {
    /// Bytes of this width, one byte plane each.
    Planes(usize),
    /// A u32 that never decreases along the vector (a sorted grain id): stored as the
    /// difference to the previous record's (wrapping), in 4 planes.
    SortedU32,
    /// A u32 stored as its difference to the record's previous field (`j − i` of a pair).
    AfterPreviousU32,
    /// An 8-byte word; the zero words are listed in a bitmap and the others stored in planes.
    SparseU64,
}

/// One part of an encoded value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment {
    /// Fixed bytes, kept as they are.
    Fixed(usize),
    /// A vector: u64 length, then records of these fields.
    Vector(&'static [Field]),
}

use Field::{AfterPreviousU32, Planes, SortedU32, SparseU64};
use Segment::{Fixed, Vector};

const PAIR: &[Field] = &[SortedU32, AfterPreviousU32, SparseU64, SparseU64];
const BODY: &[Field] = &[SortedU32, Planes(1), SparseU64, SparseU64];
const WORDS: &[Field] = &[SparseU64];

/// `artifact::DynState`: step, x, y, vx, vy, ω, stuck, pairs, intruder, walls.
const STATE: &[Segment] = &[
    Fixed(8),
    Vector(WORDS),
    Vector(WORDS),
    Vector(WORDS),
    Vector(WORDS),
    Vector(WORDS),
    Vector(&[Planes(1)]),
    Vector(PAIR),
    Vector(BODY),
    Vector(BODY),
];

/// `artifact::StateDelta`: base id and step, five XOR columns, stuck flips, removed pair
/// keys, set pairs, intruder, walls.
const SNAPSHOT: &[Segment] = &[
    Fixed(40),
    Vector(WORDS),
    Vector(WORDS),
    Vector(WORDS),
    Vector(WORDS),
    Vector(WORDS),
    Vector(&[SortedU32]),
    Vector(&[SortedU32, AfterPreviousU32]),
    Vector(PAIR),
    Vector(BODY),
    Vector(BODY),
];

/// The layout the filter uses for objects of `kind`, if any.
pub fn layout(kind: &str) -> Option<&'static [Segment]> {
    match kind {
        "state" => Some(STATE),
        "snapshot" => Some(SNAPSHOT),
        _ => None,
    }
}

fn width(f: Field) -> usize {
    match f {
        Planes(w) => w,
        SortedU32 | AfterPreviousU32 => 4,
        SparseU64 => 8,
    }
}

fn read_u64(bytes: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"))
}

/// Rearranges `value` (an encoded value of the layout); `None` if it does not follow it.
pub fn pack(layout: &[Segment], value: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(value.len());
    let mut at = 0;
    for segment in layout {
        match *segment {
            Fixed(n) => {
                out.extend_from_slice(value.get(at..at + n)?);
                at += n;
            }
            Vector(fields) => {
                let len = usize::try_from(read_u64(value, at)?).ok()?;
                out.extend_from_slice(&value[at..at + 8]);
                at += 8;
                let record: usize = fields.iter().map(|&f| width(f)).sum();
                let body = value.get(at..at.checked_add(len.checked_mul(record)?)?)?;
                let mut offset = 0;
                for &field in fields {
                    pack_field(field, body, len, record, offset, &mut out);
                    offset += width(field);
                }
                at += body.len();
            }
        }
    }
    (at == value.len()).then_some(out)
}

fn pack_field(
    field: Field,
    body: &[u8],
    len: usize,
    record: usize,
    offset: usize,
    out: &mut Vec<u8>,
) {
    let w = width(field);
    // The field's values as little-endian bytes, one record after another.
    let mut values: Vec<u8> = Vec::with_capacity(len * w);
    match field {
        Planes(_) => {
            (0..len).for_each(|r| values.extend_from_slice(&body[r * record + offset..][..w]))
        }
        SortedU32 => {
            let mut previous = 0u32;
            for r in 0..len {
                let v = u32_at(body, r * record + offset);
                values.extend_from_slice(&v.wrapping_sub(previous).to_le_bytes());
                previous = v;
            }
        }
        AfterPreviousU32 => {
            for r in 0..len {
                let v = u32_at(body, r * record + offset);
                let before = u32_at(body, r * record + offset - 4);
                values.extend_from_slice(&v.wrapping_sub(before).to_le_bytes());
            }
        }
        SparseU64 => {
            let mut bitmap = vec![0u8; len.div_ceil(8)];
            for r in 0..len {
                let word = &body[r * record + offset..][..8];
                if word.iter().any(|&b| b != 0) {
                    bitmap[r / 8] |= 1 << (r % 8);
                    values.extend_from_slice(word);
                }
            }
            out.extend_from_slice(&bitmap);
        }
    }
    let n = values.len() / w;
    for plane in 0..w {
        out.extend((0..n).map(|k| values[k * w + plane]));
    }
}

/// Why packed bytes do not unpack.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("filtered bytes end early or run on ({0})")]
pub struct UnpackError(&'static str);

/// Inverts [`pack`].
pub fn unpack(layout: &[Segment], packed: &[u8]) -> Result<Vec<u8>, UnpackError> {
    let short = UnpackError("truncated");
    let mut out = Vec::with_capacity(packed.len() * 2);
    let mut at = 0;
    for segment in layout {
        match *segment {
            Fixed(n) => {
                out.extend_from_slice(packed.get(at..at + n).ok_or(short.clone())?);
                at += n;
            }
            Vector(fields) => {
                let len64 = read_u64(packed, at).ok_or(short.clone())?;
                out.extend_from_slice(&packed[at..at + 8]);
                at += 8;
                // Each record takes at least one packed byte or bitmap bit: a length beyond
                // that is damage, refused before any allocation.
                let len = usize::try_from(len64)
                    .ok()
                    .filter(|&l| l <= 8 * (packed.len() - at) + 8)
                    .ok_or(UnpackError("impossible vector length"))?;
                let record: usize = fields.iter().map(|&f| width(f)).sum();
                let start = out.len();
                out.resize(start + len * record, 0);
                let mut offset = 0;
                for &field in fields {
                    at = unpack_field(field, packed, at, len, record, offset, &mut out[start..])?;
                    offset += width(field);
                }
            }
        }
    }
    if at != packed.len() {
        return Err(UnpackError("trailing bytes"));
    }
    Ok(out)
}

fn unpack_field(
    field: Field,
    packed: &[u8],
    mut at: usize,
    len: usize,
    record: usize,
    offset: usize,
    body: &mut [u8],
) -> Result<usize, UnpackError> {
    let short = UnpackError("truncated");
    let w = width(field);
    let mut present: Vec<usize> = (0..len).collect();
    if field == SparseU64 {
        let bitmap = packed.get(at..at + len.div_ceil(8)).ok_or(short.clone())?;
        at += bitmap.len();
        present.retain(|&r| bitmap[r / 8] & (1 << (r % 8)) != 0);
    }
    let n = present.len();
    let planes = packed.get(at..at + n * w).ok_or(short)?;
    at += n * w;
    for (k, &r) in present.iter().enumerate() {
        let dst = r * record + offset;
        for plane in 0..w {
            body[dst + plane] = planes[plane * n + k];
        }
    }
    match field {
        SortedU32 => {
            let mut previous = 0u32;
            for r in 0..len {
                let v = u32_at(body, r * record + offset).wrapping_add(previous);
                body[r * record + offset..][..4].copy_from_slice(&v.to_le_bytes());
                previous = v;
            }
        }
        AfterPreviousU32 => {
            for r in 0..len {
                let before = u32_at(body, r * record + offset - 4);
                let v = u32_at(body, r * record + offset).wrapping_add(before);
                body[r * record + offset..][..4].copy_from_slice(&v.to_le_bytes());
            }
        }
        Planes(_) | SparseU64 => {}
    }
    Ok(at)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small xorshift generator (the store imports nothing of the project, not even `rng`).
    struct Rng(u64);

    impl Rng {
        fn new(seed: u64) -> Self {
            Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
        }
        /// Uniform in [0, 1).
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Encoded bytes that follow `layout`, with runs of zeros, sorted ids and random words.
    fn value(layout: &[Segment], rng: &mut Rng) -> Vec<u8> {
        let mut v = Vec::new();
        for segment in layout {
            match *segment {
                Fixed(n) => v.extend((0..n).map(|_| (rng.uniform() * 256.0) as u8)),
                Vector(fields) => {
                    let len = (rng.uniform() * 40.0) as usize;
                    v.extend_from_slice(&(len as u64).to_le_bytes());
                    let mut id = 0u32;
                    for _ in 0..len {
                        for &f in fields {
                            match f {
                                SortedU32 | AfterPreviousU32 => {
                                    id += (rng.uniform() * 5.0) as u32;
                                    v.extend_from_slice(&id.to_le_bytes());
                                }
                                SparseU64 if rng.uniform() < 0.4 => v.extend_from_slice(&[0; 8]),
                                _ => v.extend((0..width(f)).map(|_| (rng.uniform() * 256.0) as u8)),
                            }
                        }
                    }
                }
            }
        }
        v
    }

    /// Packing and unpacking give back the value's bytes for both layouts; bytes that do not
    /// follow the layout are not packed.
    #[test]
    fn round_trip_and_refusal() {
        let mut rng = Rng::new(3);
        for layout in [STATE, SNAPSHOT] {
            for _ in 0..200 {
                let v = value(layout, &mut rng);
                let packed = pack(layout, &v).expect("follows the layout");
                assert_eq!(unpack(layout, &packed).unwrap(), v);
                assert!(pack(layout, &v[..v.len() - 1]).is_none());
                let mut longer = v.clone();
                longer.push(0);
                assert!(pack(layout, &longer).is_none());
            }
        }
    }

    /// Damaged packed bytes give an error or other bytes (which the store's re-hash then
    /// refuses), never a panic or an allocation beyond a few times their size.
    #[test]
    fn damaged_bytes_never_panic() {
        let mut rng = Rng::new(4);
        for layout in [STATE, SNAPSHOT] {
            for _ in 0..300 {
                let packed = pack(layout, &value(layout, &mut rng)).unwrap();
                let cut = (rng.uniform() * packed.len() as f64) as usize;
                assert!(unpack(layout, &packed[..cut]).is_err());
                let mut damaged = packed.clone();
                let flips = 1 + (rng.uniform() * 4.0) as usize;
                for _ in 0..flips {
                    let at = (rng.uniform() * damaged.len() as f64) as usize;
                    damaged[at] ^= 1 << ((rng.uniform() * 8.0) as u32);
                }
                let _ = unpack(layout, &damaged);
                let _ = unpack(layout, &damaged[..cut]);
            }
            let garbage: Vec<u8> = (0..500).map(|_| (rng.uniform() * 256.0) as u8).collect();
            let _ = unpack(layout, &garbage);
        }
    }
}
