//! Golden regression: the artefact ids of the CI scene's stages, and of its traverse under
//! the paper's default basal rule, pinned in `data/expected-hashes.toml`. These numbers come from this code's own output: they do not
//! show that the physics is right (the other tests do), only that nothing changed it.
//! On a mismatch the test names the stage and the first field that differs. Regenerate with
//! `DRAGNET_UPDATE_HASHES=1 cargo test --release expected` after a deliberate change (see
//! tests/README.md, "Expected hashes").

use std::collections::BTreeMap;

use crate::util;
use dragnet::stages::fingerprint::fingerprint;
use dragnet::store::Store;

#[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
struct Expected {
    artifact: String,
    fields: BTreeMap<String, String>,
}

#[test]
fn ci_scene_artefacts_match_expected_hashes() {
    let dir = util::temp_dir("expected");
    let store = dir.join("s");
    let v = util::run_tiny(&store);
    let st = Store::open(&store).unwrap();
    let mut got: BTreeMap<String, Expected> = BTreeMap::new();
    for stage in ["pack", "traverse", "analyze"] {
        let id = v[stage]["artifact"].as_str().unwrap().to_string();
        let fields = fingerprint(&st, &id.parse().unwrap()).unwrap();
        got.insert(
            format!("tiny-{stage}"),
            Expected {
                artifact: id,
                fields,
            },
        );
    }
    // The paper's default rule (`literal-mean`, whose per-grain pass runs in lanes) on the
    // same packing: the CI scene itself uses `coulomb-stick`.
    let scene = util::root().join("data/scenes/tiny.toml");
    let v = util::run_scene(&store, &scene, &["basal.variant=literal-mean"]);
    let id = v["traverse"]["artifact"].as_str().unwrap().to_string();
    let fields = fingerprint(&st, &id.parse().unwrap()).unwrap();
    got.insert(
        "tiny-literal-mean-traverse".into(),
        Expected {
            artifact: id,
            fields,
        },
    );
    let path = util::root().join("data/expected-hashes.toml");
    if std::env::var_os("DRAGNET_UPDATE_HASHES").is_some_and(|v| v == "1") {
        let header = "# Golden regression file: artefact ids of the CI scene (data/scenes/tiny.toml),\n\
                      # written by `DRAGNET_UPDATE_HASHES=1 cargo test --release expected`.\n\
                      # They change only with a deliberate change (format or algorithm version bump,\n\
                      # a physics change); see tests/README.md, \"Expected hashes\".\n\n";
        std::fs::write(&path, format!("{header}{}", toml::to_string(&got).unwrap())).unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let text = std::fs::read_to_string(&path).expect("data/expected-hashes.toml");
    let expected: BTreeMap<String, Expected> = toml::from_str(&text).unwrap();
    for (stage, want) in &expected {
        let have = &got[stage];
        if have.artifact == want.artifact {
            continue;
        }
        let first = want
            .fields
            .iter()
            .find(|(k, h)| have.fields.get(*k) != Some(h))
            .map(|(k, _)| k.clone())
            .unwrap_or_else(|| "(a field was added or removed)".into());
        panic!(
            "stage {stage}: artefact {} ≠ expected {}; first field that differs: `{first}`",
            have.artifact, want.artifact
        );
    }
    assert_eq!(expected.len(), got.len());
}
