//! Same scene + seed → the same artefact id: on 1 or 2 threads, with any Verlet skin, and after
//! a pack killed with SIGKILL is rerun. A restored state continues bit for bit.

use std::process::{Command, Stdio};
use std::time::Duration;

use crate::util;
use dragnet::physics::model;
use dragnet::stages::pack::{self, Packing};
use dragnet::store::Store;

fn tiny() -> String {
    util::root()
        .join("data/scenes/tiny.toml")
        .to_str()
        .unwrap()
        .to_string()
}

fn pack_id(store: &std::path::Path, extra: &[&str], env: &[(&str, &str)]) -> (String, bool) {
    let mut args = vec![
        "pack".to_string(),
        tiny(),
        "--json".into(),
        "--store".into(),
    ];
    args.push(store.to_str().unwrap().into());
    args.extend(extra.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = util::run(&refs, env);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = util::json(&out);
    assert_eq!(v["stage"], "pack");
    assert!(v["key"].as_str().unwrap().len() == 64);
    (
        v["artifact"].as_str().unwrap().to_string(),
        v["cached"].as_bool().unwrap(),
    )
}

#[test]
fn pack_is_thread_count_and_skin_invariant() {
    let dir = util::temp_dir("det-threads");
    let (a, cached) = pack_id(&dir.join("s1"), &[], &[("RAYON_NUM_THREADS", "1")]);
    assert!(!cached);
    let par = [("RAYON_NUM_THREADS", "2"), ("DRAGNET_PARALLEL_TEST", "1")];
    let (b, _) = pack_id(&dir.join("s2"), &[], &par);
    assert_eq!(a, b, "1 thread vs 2 threads (split into parallel chunks)");
    let (c, _) = pack_id(&dir.join("s3"), &["--set", "integration.skin=3e-4"], &par);
    assert_eq!(a, c, "the skin changed the result");
    let (d, cached) = pack_id(&dir.join("s1"), &[], &[]);
    assert_eq!(a, d);
    assert!(cached, "second identical pack must be cached");
}

#[test]
fn killed_pack_resumes_to_the_same_artifact() {
    let dir = util::temp_dir("det-kill");
    // Slow compression: about 2 s of work, checkpoints every 0.05 s of simulated time.
    let slow = ["--set", "pack.wall_speed=0.004"];
    let (reference, _) = pack_id(&dir.join("ref"), &slow, &[]);
    let store = dir.join("killed");
    for delay_ms in [600u64, 500] {
        let mut child = Command::new(util::bin())
            .args(["pack", &tiny(), "--store", store.to_str().unwrap()])
            .args(slow)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
    }
    let st = Store::open(&store).unwrap();
    let starts = st
        .journal()
        .read()
        .unwrap()
        .iter()
        .filter(|e| e.event.type_name() == "stage_started")
        .count();
    assert_eq!(starts, 2);
    let (resumed, cached) = pack_id(&store, &slow, &[]);
    assert!(!cached);
    assert_eq!(
        resumed, reference,
        "killed and resumed pack differs from an uninterrupted one"
    );
    let resumes = st
        .journal()
        .read()
        .unwrap()
        .iter()
        .filter(|e| {
            matches!(
                &e.event,
                dragnet::store::Event::StageStarted {
                    resumed_from: Some(_),
                    ..
                }
            )
        })
        .count();
    assert!(resumes >= 1, "the journal shows no resume");
}

/// Run 600 steps straight, or 300 + checkpoint + restore into a fresh world + 300: identical.
#[test]
fn restored_state_continues_bit_for_bit() {
    let dir = util::temp_dir("det-restore");
    let (id, _) = pack_id(&dir.join("s"), &[], &[]);
    let store = Store::open(&dir.join("s")).unwrap();
    let packing: Packing = store.get(pack::PACKING_KIND, &id.parse().unwrap()).unwrap();
    let scene = dragnet::scene::load(std::path::Path::new(&tiny()), &[]).unwrap();
    let mut straight = model::traverse_world(&scene, &packing);
    for _ in 0..600 {
        straight.step();
    }
    let mut first = model::traverse_world(&scene, &packing);
    for _ in 0..300 {
        first.step();
    }
    let saved = first.dyn_state();
    let encoded = dragnet::store::codec::encode(&saved);
    let decoded = dragnet::store::codec::decode(&encoded).unwrap();
    let mut second = model::traverse_world(&scene, &packing);
    second.restore(&decoded);
    for _ in 0..300 {
        second.step();
    }
    let a = dragnet::store::codec::encode(&straight.dyn_state());
    let b = dragnet::store::codec::encode(&second.dyn_state());
    assert!(a == b, "restore changed the trajectory");
    assert!(
        straight.intruder_force != [0.0, 0.0],
        "the intruder should be pushing grains"
    );
}
