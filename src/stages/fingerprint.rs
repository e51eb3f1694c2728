//! Field-by-field fingerprints of an artefact, so that a changed artefact id can be traced to
//! the first field that changed (`data/expected-hashes.toml`, DECISIONS.md D10).

use std::collections::BTreeMap;

use serde::Serialize;
use sha2::{Digest, Sha256};

use super::analyze::{ANALYSIS_KIND, Analysis};
use super::pack::{PACKING_KIND, Packing};
use super::traverse::{RUN_KIND, Run};
use crate::store::{ObjectId, Store, StoreError, hex};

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
        PACKING_KIND => fields_of(&store.get::<Packing>(&kind, id)?),
        RUN_KIND => fields_of(&store.get::<Run>(&kind, id)?),
        ANALYSIS_KIND => fields_of(&store.get::<Analysis>(&kind, id)?),
        _ => vec![(".".into(), id.hex())],
    };
    Ok(fields.into_iter().collect())
}
