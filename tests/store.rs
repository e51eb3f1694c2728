//! The store: the canonical encoding's byte layout (golden), integrity on every read, `verify`,
//! and a torn journal line.

use crate::util;
use dragnet::store::{Event, Store, StoreError, codec};

#[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
struct Sample {
    step: u64,
    x: Vec<f64>,
    flags: Vec<bool>,
    pair: (u32, u8),
    name: String,
    maybe: Option<i32>,
}

/// The layout is bincode 1.x / bincode 2 fixint little-endian: u64 lengths, fixed-width ints,
/// bool as one byte, Option as a 0/1 tag. Built here by hand, byte by byte.
#[test]
fn canonical_encoding_layout_is_pinned() {
    let v = Sample {
        step: 0x0102030405060708,
        x: vec![1.5, -0.0],
        flags: vec![true, false],
        pair: (7, 9),
        name: "ab".into(),
        maybe: Some(-2),
    };
    let mut expect = Vec::new();
    expect.extend(0x0102030405060708u64.to_le_bytes());
    expect.extend(2u64.to_le_bytes());
    expect.extend(1.5f64.to_le_bytes());
    expect.extend((-0.0f64).to_le_bytes());
    expect.extend(2u64.to_le_bytes());
    expect.extend([1u8, 0u8]);
    expect.extend(7u32.to_le_bytes());
    expect.push(9u8);
    expect.extend(2u64.to_le_bytes());
    expect.extend(b"ab");
    expect.push(1);
    expect.extend((-2i32).to_le_bytes());
    let bytes = codec::encode(&v);
    assert_eq!(bytes, expect);
    assert_eq!(codec::decode::<Sample>(&bytes).unwrap(), v);
    // The id is the sha256 of the kind line plus these bytes (checked against sha256sum's
    // definition through the sha2 crate on a known vector).
    let mut canon = format!("dragnet/sample/v{}\n", dragnet::store::FORMAT_VERSION).into_bytes();
    assert_eq!(
        dragnet::store::FORMAT_VERSION,
        2,
        "a format bump is deliberate: update this line"
    );
    canon.extend(&expect);
    assert_eq!(Store::canonical_bytes("sample", &v), canon);
    assert_eq!(
        dragnet::store::ObjectId::of(b"abc").hex(),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
}

#[test]
fn put_get_roundtrip_and_idempotent() {
    let dir = util::temp_dir("store-rt");
    let store = Store::create(&dir).unwrap();
    let v = vec![1.0f64, 2.0, 3.0];
    let a = store.put("vec", &v).unwrap();
    let b = store.put("vec", &v).unwrap();
    assert_eq!(a, b);
    assert_eq!(store.get::<Vec<f64>>("vec", &a).unwrap(), v);
    assert!(matches!(
        store.get::<Vec<f64>>("other", &a),
        Err(StoreError::WrongKind { .. })
    ));
    // The id does not depend on compression: it is the hash of the canonical bytes.
    assert_eq!(
        a,
        dragnet::store::ObjectId::of(&Store::canonical_bytes("vec", &v))
    );
}

/// Flip one byte anywhere in any object: every read and `verify` fail, naming the object.
#[test]
fn flipped_byte_is_detected_everywhere() {
    let dir = util::temp_dir("store-flip");
    let store_dir = dir.join("store");
    let tiny = util::root().join("data/scenes/tiny.toml");
    let out = util::run(
        &[
            "pack",
            tiny.to_str().unwrap(),
            "--store",
            store_dir.to_str().unwrap(),
            "--json",
        ],
        &[],
    );
    util::assert_ok(&out);
    let store = Store::open(&store_dir).unwrap();
    let ids = store.list_objects().unwrap();
    assert!(
        ids.len() >= 3,
        "pack should leave checkpoints and a packing"
    );
    for id in &ids {
        let h = id.hex();
        let path = store_dir.join("objects").join(&h[..2]).join(&h[2..]);
        let original = std::fs::read(&path).unwrap();
        for pos in [0, 5, 12, original.len() / 2, original.len() - 1] {
            let mut bad = original.clone();
            bad[pos] ^= 0x40;
            std::fs::write(&path, &bad).unwrap();
            let err = store.read_raw(id).unwrap_err();
            assert!(
                err.to_string().contains(&h),
                "read error does not name {h}: {err}"
            );
            let v = util::run(&["verify", "--store", store_dir.to_str().unwrap()], &[]);
            assert!(
                !v.status.success(),
                "verify passed with byte {pos} of {h} flipped"
            );
            let text = String::from_utf8_lossy(&v.stdout);
            assert!(text.contains(&h), "verify output does not name {h}: {text}");
            let s = util::run(&["show", &h, "--store", store_dir.to_str().unwrap()], &[]);
            assert!(!s.status.success());
            assert!(String::from_utf8_lossy(&s.stderr).contains(&h));
        }
        std::fs::write(&path, &original).unwrap();
    }
    let v = util::run(&["verify", "--store", store_dir.to_str().unwrap()], &[]);
    util::assert_ok(&v);
}

/// A crash mid-append leaves a torn last line: it is reported and ignored, every earlier event
/// survives, and the next append continues the chain.
#[test]
fn torn_journal_line_is_reported_and_ignored() {
    let dir = util::temp_dir("store-torn");
    let store = Store::create(&dir).unwrap();
    let j = store.journal();
    for k in 0..3 {
        j.append(Event::StageFailed {
            key: format!("k{k}"),
            stage: "test".into(),
            error: "e".into(),
        })
        .unwrap();
    }
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(j.path())
        .unwrap();
    std::io::Write::write_all(&mut f, br#"{"prev":"00","time":1.0,"type":"stage_fai"#).unwrap();
    drop(f);
    let r = j.read_checked();
    assert_eq!(r.entries.len(), 3);
    assert!(r.errors.is_empty());
    assert_eq!(r.notes.len(), 1, "{:?}", r.notes);
    let v = util::run(&["verify", "--store", dir.to_str().unwrap()], &[]);
    util::assert_ok(&v);
    assert!(String::from_utf8_lossy(&v.stdout).contains("torn"));
    j.append(Event::StageFailed {
        key: "k3".into(),
        stage: "test".into(),
        error: "e".into(),
    })
    .unwrap();
    let r = j.read_checked();
    assert_eq!(r.entries.len(), 4);
    assert!(
        r.errors.is_empty() && r.notes.is_empty(),
        "{:?} {:?}",
        r.errors,
        r.notes
    );
    assert!(
        dir.join("journal.torn.0").exists(),
        "the torn fragment is kept aside"
    );
    // Damage in the middle is an error, not a note.
    let text = std::fs::read_to_string(j.path()).unwrap();
    let damaged = text.replacen("\"k1\"", "\"kX\"", 1);
    std::fs::write(j.path(), damaged).unwrap();
    assert!(!j.read_checked().errors.is_empty());
}

/// `export` writes CSV and Parquet that read back to the stored values (Parquet through the
/// parquet crate's Arrow reader, an implementation independent of our writer's code path).
#[test]
fn export_round_trips() {
    use arrow_array::{Array, Float64Array};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let dir = util::temp_dir("export");
    let store_dir = dir.join("s");
    let tiny = util::root().join("data/scenes/tiny.toml");
    let out = util::run(
        &[
            "pack",
            tiny.to_str().unwrap(),
            "--json",
            "--store",
            store_dir.to_str().unwrap(),
        ],
        &[],
    );
    let id = util::json(&out)["artifact"].as_str().unwrap().to_string();
    let st = Store::open(&store_dir).unwrap();
    let packing: dragnet::artifact::Packing = st
        .load::<dragnet::artifact::Packing>(&id.parse().unwrap())
        .unwrap();
    for fmt in ["csv", "parquet"] {
        let path = dir.join(format!("p.{fmt}"));
        let out = util::run(
            &[
                "export",
                &id[..10],
                "--format",
                fmt,
                "--out",
                path.to_str().unwrap(),
                "--store",
                store_dir.to_str().unwrap(),
            ],
            &[],
        );
        util::assert_ok(&out);
        let xs: Vec<f64> = if fmt == "csv" {
            let text = std::fs::read_to_string(&path).unwrap();
            let mut lines = text.lines();
            let header: Vec<&str> = lines.next().unwrap().split(',').collect();
            let c = header.iter().position(|h| *h == "x").unwrap();
            lines
                .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
                .collect()
        } else {
            let f = std::fs::File::open(&path).unwrap();
            let reader = ParquetRecordBatchReaderBuilder::try_new(f)
                .unwrap()
                .build()
                .unwrap();
            let mut xs = Vec::new();
            for batch in reader {
                let batch = batch.unwrap();
                let col = batch.column_by_name("x").unwrap();
                let col = col.as_any().downcast_ref::<Float64Array>().unwrap();
                xs.extend((0..col.len()).map(|k| col.value(k)));
            }
            xs
        };
        assert_eq!(xs, packing.state.x, "{fmt} x column");
    }
}

/// Damage in the middle of the journal (an unparsable line, an edited digit, a deleted line)
/// makes every command that reads the journal exit 3 and name the damaged line; `verify`
/// and `log` report it and exit 3 too.
#[test]
fn mid_journal_damage_exits_3_everywhere() {
    let dir = util::temp_dir("journal-damage");
    let clean = dir.join("clean");
    let v = util::run_tiny(&clean);
    let run_id = v["traverse"]["artifact"].as_str().unwrap().to_string();
    let tiny = util::root().join("data/scenes/tiny.toml");
    let tiny = tiny.to_str().unwrap();
    let journal = std::fs::read_to_string(clean.join("journal.jsonl")).unwrap();
    let lines: Vec<&str> = journal.lines().collect();
    assert!(lines.len() > 6, "{} journal lines", lines.len());
    // Each damage and the line a reader must blame (1-based).
    let edit_digit = lines[2].replacen("\"time\":1", "\"time\":2", 1);
    assert_ne!(edit_digit, lines[2], "no digit edited");
    let damages: Vec<(&str, Vec<String>, usize)> = vec![
        (
            "garbage",
            {
                let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
                l[2] = "{not json".into();
                l
            },
            3,
        ),
        (
            "digit",
            {
                let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
                l[2] = edit_digit.clone();
                l
            },
            4,
        ),
        (
            "deleted",
            {
                let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
                l.remove(2);
                l
            },
            3,
        ),
    ];
    for (name, damaged, line) in damages {
        let store = dir.join(name);
        std::fs::create_dir_all(&store).unwrap();
        let status = std::process::Command::new("cp")
            .args([
                "-r",
                &format!("{}/.", clean.display()),
                store.to_str().unwrap(),
            ])
            .status()
            .unwrap();
        assert!(status.success());
        std::fs::write(store.join("journal.jsonl"), damaged.join("\n") + "\n").unwrap();
        let s = store.to_str().unwrap();
        let commands: Vec<Vec<&str>> = vec![
            vec!["pack", tiny, "--store", s],
            vec!["traverse", tiny, "--store", s],
            vec!["run", tiny, "--store", s],
            vec!["analyze", &run_id, "--store", s],
            vec!["validate", &run_id, "--store", s, "--out", "/dev/null"],
            vec!["log", "--store", s],
            vec!["verify", "--store", s],
        ];
        for args in commands {
            let out = util::run(&args, &[]);
            let text = format!(
                "{}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            assert_eq!(out.status.code(), Some(3), "{name}: {args:?}: {text}");
            assert!(
                text.contains(&format!("line {line}")),
                "{name}: {args:?} does not name line {line}: {text}"
            );
            assert!(!text.contains("line 0"), "{name}: {args:?}: {text}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Exit codes as the README gives them, for the store commands: an id that names nothing, or
/// an object of the wrong kind, or no store at all, is bad input (2); a healthy store's
/// `verify` and `log` exit 0.
#[test]
fn store_commands_exit_2_on_bad_ids() {
    let dir = util::temp_dir("exit-codes");
    let store = dir.join("s");
    let v = util::run_tiny(&store);
    let s = store.to_str().unwrap();
    let packing = v["pack"]["artifact"].as_str().unwrap().to_string();
    let analysis = v["analyze"]["artifact"].as_str().unwrap().to_string();
    let missing = "00".repeat(32);
    let none = dir.join("nowhere");
    let cases: Vec<(Vec<&str>, i32)> = vec![
        (vec!["show", &missing, "--store", s], 2),
        (vec!["show", "zz-not-hex", "--store", s], 2),
        (vec!["analyze", &packing, "--store", s], 2),
        (vec!["validate", &packing, "--store", s], 2),
        (
            vec!["export", &analysis, "--format", "csv", "--store", s],
            2,
        ),
        (vec!["log", "--store", none.to_str().unwrap()], 2),
        (vec!["verify", "--store", s], 0),
        (vec!["log", "--store", s], 0),
        (vec!["show", &packing, "--store", s], 0),
    ];
    for (args, code) in cases {
        let out = util::run(&args, &[]);
        assert_eq!(
            out.status.code(),
            Some(code),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert!(!none.exists(), "a read command created a store");
}

/// Temporary files left by a writer that died (a SIGKILL between create and rename) are
/// removed when the store is next opened; one whose writer is alive is kept, since it may
/// still be renamed into place, and so is one younger than a minute (its writer may run
/// where this host cannot see it).
#[test]
fn dead_writers_temporary_files_are_swept_on_open() {
    let dir = util::temp_dir("sweep-tmp");
    let store = dir.join("s");
    util::run_tiny(&store);
    // A pid above Linux's largest (2^22) cannot be running.
    let dead = store.join("tmp").join("abcdef.4194999.123");
    let alive = store
        .join("tmp")
        .join(format!("abcdef.{}.456", std::process::id()));
    std::fs::write(&dead, b"half an object").unwrap();
    std::fs::write(&alive, b"being written").unwrap();
    // A minute's grace covers writers this host cannot see: make the dead one older.
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(120);
    for p in [&dead, &alive] {
        std::fs::File::options()
            .write(true)
            .open(p)
            .unwrap()
            .set_modified(old)
            .unwrap();
    }
    let young = store.join("tmp").join("abcdef.4194998.789");
    std::fs::write(&young, b"just created elsewhere").unwrap();
    let out = util::run(&["log", "--store", store.to_str().unwrap()], &[]);
    util::assert_ok(&out);
    assert!(!dead.exists(), "a dead writer's temporary file was kept");
    assert!(alive.exists(), "a live writer's temporary file was removed");
    assert!(young.exists(), "a file younger than a minute was removed");
}

/// `du` reports a run's bytes per grain per stored state and splits its delta snapshots by
/// field (spins, contact histories, …) with a positive total.
#[test]
fn du_accounts_for_a_runs_bytes() {
    let dir = util::temp_dir("du");
    let store = dir.join("s");
    let v = util::run_tiny(&store);
    let run = v["traverse"]["artifact"].as_str().unwrap();
    let out = util::run(&["du", run, "--store", store.to_str().unwrap()], &[]);
    util::assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    for field in ["omega", "pairs set", "bytes per grain per stored state"] {
        assert!(text.contains(field), "`{field}` missing:\n{text}");
    }
    let per_field: f64 = text
        .lines()
        .find(|l| l.contains("all fields"))
        .and_then(|l| l.split_whitespace().nth(2))
        .and_then(|x| x.parse().ok())
        .expect("all-fields line");
    assert!(per_field > 0.0, "{text}");
    // A store this version wrote is on disk as this version writes it.
    let number = |label: &str| -> f64 {
        text.lines()
            .find(|l| l.contains(label))
            .and_then(|l| l.split_whitespace().next())
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("`{label}` missing:\n{text}"))
    };
    assert_eq!(
        number("per stored state on disk"),
        number("as this version writes them")
    );
    assert!(text.contains("xi (pairs)"), "{text}");
}

/// The stage key a stage prints is accepted wherever an artefact id is (resolved through the
/// journal to the stage's artefact), and `show RUN` lists every stored state with its id and
/// time.
#[test]
fn stage_keys_resolve_and_show_lists_states() {
    let dir = util::temp_dir("keys");
    let store = dir.join("s");
    let v = util::run_tiny(&store);
    let s = store.to_str().unwrap();
    let key = v["traverse"]["key"].as_str().unwrap();
    let run = v["traverse"]["artifact"].as_str().unwrap();
    let shown = util::run(&["show", &key[..12], "--store", s], &[]);
    util::assert_ok(&shown);
    let text = String::from_utf8_lossy(&shown.stdout).to_string();
    assert!(text.starts_with(&format!("object {run}")), "{text}");
    let states = text
        .lines()
        .filter(|l| l.trim_start().starts_with("t = "))
        .count();
    assert_eq!(states as u64, v["snapshots"].as_u64().unwrap(), "{text}");
    let analyzed = util::run(
        &[
            "analyze",
            key,
            "--json",
            "--no-figures",
            "--vtk-every",
            "0",
            "--store",
            s,
        ],
        &[],
    );
    util::assert_ok(&analyzed);
    assert_eq!(
        util::json(&analyzed)["artifact"],
        v["analyze"]["artifact"],
        "a stage key and the run id give one analysis"
    );
}

fn object_file(store: &std::path::Path, id: &dragnet::store::ObjectId) -> std::path::PathBuf {
    let h = id.hex();
    store.join("objects").join(&h[..2]).join(&h[2..])
}

/// The storage filter of `state` and `snapshot` objects (src/store/filter.rs) is a storage
/// detail: a filtered file's canonical bytes still hash to its id and decode to the value; its
/// layout matches the real types (every stored state is filtered, none falls back); damage
/// inside the filtered frame is refused naming the object; an unfiltered file of the same
/// value, as older stores wrote, reads back the same.
#[test]
fn filtered_states_keep_their_ids_and_bytes() {
    use dragnet::artifact::{DynState, StateDelta};
    use dragnet::store::{FORMAT_VERSION, ObjectId, filter};
    let dir = util::temp_dir("filter");
    let root = dir.join("s");
    util::run_tiny(&root);
    let store = Store::open(&root).unwrap();
    let mut seen = std::collections::BTreeMap::<String, usize>::new();
    for id in store.list_objects().unwrap() {
        let (kind, body) = store.read_raw(&id).unwrap();
        let Some(layout) = filter::layout(&kind) else {
            continue;
        };
        *seen.entry(kind.clone()).or_default() += 1;
        let path = object_file(&root, &id);
        let file = std::fs::read(&path).unwrap();
        let frame = 10 + kind.len();
        assert_eq!(&file[frame..frame + 4], b"FLT1", "{kind} {id} not filtered");
        let mut canonical = format!("dragnet/{kind}/v{FORMAT_VERSION}\n").into_bytes();
        canonical.extend_from_slice(&body);
        assert_eq!(ObjectId::of(&canonical), id);
        let packed = filter::pack(layout, &body).expect("the value follows its layout");
        assert_eq!(filter::unpack(layout, &packed).unwrap(), body);
        for cut in (0..packed.len()).step_by(packed.len() / 97 + 1) {
            assert!(filter::unpack(layout, &packed[..cut]).is_err());
        }
        let reencoded = if kind == "state" {
            codec::encode(&store.load::<DynState>(&id).unwrap())
        } else {
            codec::encode(&store.load::<StateDelta>(&id).unwrap())
        };
        assert_eq!(reencoded, body);
        for pos in [
            frame + 4,
            frame + 4 + (file.len() - frame - 4) / 2,
            file.len() - 1,
        ] {
            let mut bad = file.clone();
            bad[pos] ^= 0x40;
            std::fs::write(&path, &bad).unwrap();
            let err = store.read_raw(&id).unwrap_err();
            assert!(err.to_string().contains(&id.hex()), "{err}");
        }
        // The same value unfiltered, as a store written before the filter holds it.
        let mut plain = file[..frame].to_vec();
        plain.extend(zstd::bulk::compress(&canonical, 3).unwrap());
        std::fs::write(&path, &plain).unwrap();
        assert_eq!(store.read_raw(&id).unwrap(), (kind.clone(), body.clone()));
        std::fs::write(&path, &file).unwrap();
    }
    assert!(seen.get("state").is_some_and(|&n| n > 0), "{seen:?}");
    assert!(seen.get("snapshot").is_some_and(|&n| n > 0), "{seen:?}");
    let v = util::run(&["verify", "--store", root.to_str().unwrap()], &[]);
    util::assert_ok(&v);
}

/// `gc` removes orphan objects and dead writers' temporary files older than `--min-age`, and
/// nothing else; `--dry-run` lists the same and removes nothing; a held stage lock makes it
/// refuse.
#[test]
fn gc_removes_orphans_and_stray_files_only() {
    let dir = util::temp_dir("gc");
    let root = dir.join("s");
    util::run_tiny(&root);
    let s = root.to_str().unwrap();
    let store = Store::open(&root).unwrap();
    let before = store.list_objects().unwrap();
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(7200);
    let age = |p: &std::path::Path| {
        std::fs::File::options()
            .write(true)
            .open(p)
            .unwrap()
            .set_modified(old)
            .unwrap()
    };
    let orphan = store.put("note", &"named by nothing".to_string()).unwrap();
    age(&object_file(&root, &orphan));
    let young = store.put("note", &"just written".to_string()).unwrap();
    let stray = root.join("tmp").join("abcdef.4194999.123");
    std::fs::write(&stray, b"half an object").unwrap();
    age(&stray);

    let dry = util::run(&["gc", "--dry-run", "--json", "--store", s], &[]);
    util::assert_ok(&dry);
    let report = util::json(&dry);
    let listed: Vec<&str> = report["orphans"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["id"].as_str().unwrap())
        .collect();
    assert_eq!(listed, vec![orphan.hex().as_str()]);
    assert_eq!(report["temporary"].as_array().unwrap().len(), 1);
    assert!(
        object_file(&root, &orphan).exists() && stray.exists(),
        "a dry run removed files"
    );

    // A running stage (its lock held) makes gc refuse, removing nothing.
    let lock_path = root.join("locks").join("somekey.lock");
    let lock = std::fs::File::create(&lock_path).unwrap();
    lock.lock().unwrap();
    let busy = util::run(&["gc", "--store", s], &[]);
    assert!(!busy.status.success());
    assert!(String::from_utf8_lossy(&busy.stderr).contains("somekey"));
    assert!(object_file(&root, &orphan).exists());
    drop(lock);

    let out = util::run(&["gc", "--store", s], &[]);
    util::assert_ok(&out);
    assert!(!object_file(&root, &orphan).exists() && !stray.exists());
    assert!(
        object_file(&root, &young).exists(),
        "an orphan younger than --min-age went"
    );
    let mut after = store.list_objects().unwrap();
    after.retain(|id| *id != young);
    assert_eq!(after, before, "gc removed an object something names");
    let v = util::run(&["verify", "--store", s], &[]);
    util::assert_ok(&v);
}

/// Every file of a store with its bytes, to show that a command left it untouched.
fn store_files(root: &std::path::Path) -> Vec<(std::path::PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut dirs = vec![root.to_path_buf()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// `import` merges another store's finished stages: afterwards the merged store has the
/// source's run cached (a rerun simulates nothing and names the same artefact), passes
/// `verify`, and its journal carries the source's events with their times; the source is not
/// touched; a second import copies nothing; a damaged source is refused (exit 3) leaving the
/// destination byte for byte as it was; a store cannot import itself (exit 2); and the
/// merged store keeps its imported stages once the source is deleted (hard links or copies).
#[test]
fn import_merges_another_stores_finished_stages() {
    let dir = util::temp_dir("import");
    let (here, there) = (dir.join("here"), dir.join("there"));
    let tiny = util::root().join("data/scenes/tiny.toml");
    let short = "traverse.distance=0.004";
    util::run_scene(&here, &tiny, &[short]);
    util::run_scene(&there, &tiny, &[short]);
    let theirs = util::run_scene(&there, &tiny, &[short, "seed=2"]);
    let (h, t) = (here.to_str().unwrap(), there.to_str().unwrap());
    let source_before = store_files(&there);

    let here_before = store_files(&here);
    let dry = util::run(&["import", t, "--dry-run", "--json", "--store", h], &[]);
    util::assert_ok(&dry);
    let dry = util::json(&dry);
    assert_eq!(dry["stages"].as_array().unwrap().len(), 3, "{dry}");
    assert!(dry["copied"].as_u64().unwrap() > 0, "{dry}");
    assert_eq!(store_files(&here), here_before, "a dry run wrote");

    let out = util::run(&["import", t, "--json", "--store", h], &[]);
    util::assert_ok(&out);
    let report = util::json(&out);
    let stages: Vec<&str> = report["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["stage"].as_str().unwrap())
        .collect();
    assert_eq!(stages, vec!["pack", "traverse", "analyze"], "{report}");
    assert_eq!(report["already"], 3, "{report}");
    assert_eq!(report["copied"], dry["copied"], "{report} {dry}");
    assert_eq!(
        store_files(&there),
        source_before,
        "import wrote into its source"
    );
    util::assert_ok(&util::run(&["verify", "--store", h], &[]));

    // The source's events, in its order and with its times, at the end of this journal.
    let tail = |root: &std::path::Path, key: &str| -> Vec<(f64, String)> {
        Store::open(root)
            .unwrap()
            .journal()
            .read()
            .unwrap()
            .into_iter()
            .filter(|e| e.event.key() == key)
            .map(|e| (e.time, serde_json::to_string(&e.event).unwrap()))
            .collect()
    };
    let key = theirs["traverse"]["key"].as_str().unwrap();
    assert!(!tail(&there, key).is_empty());
    assert_eq!(tail(&here, key), tail(&there, key));

    let again = util::run_scene(&here, &tiny, &[short, "seed=2"]);
    assert_eq!(again["pack"]["cached"], true, "{again}");
    assert_eq!(again["traverse"]["cached"], true, "{again}");
    assert_eq!(
        again["traverse"]["artifact"],
        theirs["traverse"]["artifact"]
    );

    let twice = util::run(&["import", t, "--json", "--store", h], &[]);
    util::assert_ok(&twice);
    let twice = util::json(&twice);
    assert_eq!(
        (twice["copied"].as_u64(), twice["events"].as_u64()),
        (Some(0), Some(0))
    );

    // A damaged source: refused before anything is written here.
    let other = dir.join("other");
    util::run_scene(&other, &tiny, &[short, "seed=3"]);
    let run3 = Store::open(&other).unwrap();
    let victim = run3.list_objects().unwrap()[0];
    let file = object_file(&other, &victim);
    let mut bytes = std::fs::read(&file).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(&file, bytes).unwrap();
    let before = store_files(&here);
    let bad = util::run(&["import", other.to_str().unwrap(), "--store", h], &[]);
    assert_eq!(bad.status.code(), Some(3), "{bad:?}");
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains(&victim.hex()),
        "{bad:?}"
    );
    assert_eq!(store_files(&here), before, "a refused import wrote here");

    let same = util::run(&["import", h, "--store", h], &[]);
    assert_eq!(same.status.code(), Some(2), "{same:?}");

    // Linked or copied, the objects are this store's own: the source can go.
    std::fs::remove_dir_all(&there).unwrap();
    util::assert_ok(&util::run(&["verify", "--store", h], &[]));
    let last = util::run_scene(&here, &tiny, &[short, "seed=2"]);
    assert_eq!(last["traverse"]["cached"], true, "{last}");
}

/// `verify` on a store that a stage is writing to reports no missing object: the writer makes
/// each object durable before it journals it, and `verify` reads the journal before it lists
/// the objects (read the other way round, every object journaled during the re-hashing was
/// reported missing, and `verify` of a store with a sweep running exited 3).
#[test]
fn verify_of_a_store_in_use_reports_no_missing_object() {
    let dir = util::temp_dir("verify-busy");
    let root = dir.join("s");
    util::run_tiny(&root);
    let done = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        scope.spawn(|| {
            let store = Store::open(&root).unwrap();
            for step in 0..400u64 {
                let id = store.put("note", &format!("state {step}")).unwrap();
                store
                    .journal()
                    .append(Event::Checkpoint {
                        key: "busy".into(),
                        label: "snapshot".into(),
                        step,
                        t: step as f64,
                        object: id.hex(),
                    })
                    .unwrap();
            }
            done.store(true, std::sync::atomic::Ordering::SeqCst);
        });
        let store = Store::open(&root).unwrap();
        let mut checks = 0;
        while !done.load(std::sync::atomic::Ordering::SeqCst) || checks == 0 {
            let r = store.verify().unwrap();
            assert!(
                r.missing.is_empty(),
                "check {checks}: missing {:?}",
                r.missing
            );
            checks += 1;
        }
    });
}
