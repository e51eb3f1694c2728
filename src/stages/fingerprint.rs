//! Field-by-field fingerprints of an artefact, so that a changed artefact id can be traced to
//! the first field that changed (`data/expected-hashes.toml`, DECISIONS.md D10).

use std::collections::BTreeMap;

use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::artifact::{Analysis, Packing, Run};
use crate::store::{ObjectId, Store, StoreError, Stored, hex};

fn fields_of<T: Serialize>(value: &T) -> Vec<(String, String)> {
    let v = serde_json::to_value(value).expect("artefacts serialise");
    match v {
        serde_json::Value::Object(map) => map
            .iter()
            .map(|(k, field)| (k.clone(), hex(&Sha256::digest(field.to_string()))))
            .collect(),
        other => vec![(".".into(), hex(&Sha256::digest(other.to_string())))],
    }
}

/// The top-level fields of artefact `id` (a packing, run or analysis) with the sha256 of each
/// field's JSON, in a fixed (alphabetical) order.
pub fn fingerprint(store: &Store, id: &ObjectId) -> Result<BTreeMap<String, String>, StoreError> {
    let (kind, _) = store.read_raw(id)?;
    let fields = match kind.as_str() {
        Packing::KIND => fields_of(&store.load::<Packing>(id)?),
        Run::KIND => fields_of(&store.load::<Run>(id)?),
        Analysis::KIND => fields_of(&store.load::<Analysis>(id)?),
        _ => vec![(".".into(), id.hex())],
    };
    Ok(fields.into_iter().collect())
}
