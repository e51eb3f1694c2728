//! The canonical encoding of stored values: bincode's wire format (fixed-width little-endian
//! integers, u64 lengths, u32 enum tags: the bincode 1.x layout) through serde.
//!
//! bincode 3.0.0 is a tombstone, so bincode 2.0.1 is pinned (ECOSYSTEM.md §1). The layout is
//! pinned by a golden-bytes test (`tests/store.rs`), so the crate can be swapped for a
//! byte-identical one (wincode produces the same bytes) without changing a single object id.

use serde::Serialize;
use serde::de::DeserializeOwned;

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
}

/// Encodes a value canonically.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(value, config()).expect("in-memory encoding cannot fail")
}

/// Decodes a value, requiring that every byte is consumed.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    let (value, used): (T, usize) =
        bincode::serde::decode_from_slice(bytes, config()).map_err(|e| e.to_string())?;
    if used != bytes.len() {
        return Err(format!(
            "{} trailing bytes after the value",
            bytes.len() - used
        ));
    }
    Ok(value)
}
