//! The canonical encoding of stored values: bincode's wire format (fixed-width little-endian
//! integers, u64 lengths, u32 enum tags: the bincode 1.x layout) through serde.
//!
//! bincode 3.0.0 is a tombstone, so bincode 2.0.1 is pinned (DECISIONS.md D7). The layout is
//! pinned by a golden-bytes test (`tests/store.rs`), so the crate can be swapped for a
//! byte-identical one (wincode produces the same bytes) without changing a single object id.

use serde::Serialize;
use serde::de::DeserializeOwned;

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
}

/// Why bytes do not decode as the value asked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// The bytes do not follow the value's layout (bincode's message).
    #[error("{0}")]
    Format(String),
    /// The value ends before the bytes do.
    #[error("{0} trailing bytes after the value")]
    Trailing(usize),
}

/// Encodes a value canonically.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(value, config()).expect("in-memory encoding cannot fail")
}

/// Decodes a value, requiring that every byte is consumed.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, DecodeError> {
    let (value, used): (T, usize) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| DecodeError::Format(e.to_string()))?;
    if used != bytes.len() {
        return Err(DecodeError::Trailing(bytes.len() - used));
    }
    Ok(value)
}
