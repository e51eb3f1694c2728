//! `sweep`: a tiny study killed mid-way and rerun completes with the outputs of an
//! uninterrupted one and no stage run twice; two sweeps on one store share the work.

use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::util;
use dragnet::store::{Event, Store};

fn tiny_sweep() -> String {
    util::root()
        .join("pipeline/tiny.toml")
        .to_str()
        .unwrap()
        .to_string()
}

fn sweep(store: &std::path::Path, out: &std::path::Path) -> std::process::Output {
    util::run(
        &[
            "sweep",
            &tiny_sweep(),
            "--store",
            store.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    )
}

/// Finished events per key, and the stages that started again after finishing.
fn finishes(store: &std::path::Path) -> (BTreeMap<String, usize>, usize) {
    let st = Store::open(store).unwrap();
    let mut done: BTreeMap<String, usize> = BTreeMap::new();
    let mut rerun = 0;
    for e in st.journal().read().unwrap() {
        match &e.event {
            Event::StageFinished { key, .. } => *done.entry(key.clone()).or_default() += 1,
            Event::StageStarted { key, .. } if done.contains_key(key) => rerun += 1,
            _ => {}
        }
    }
    (done, rerun)
}

#[test]
fn killed_sweep_resumes_without_redoing_work() {
    let dir = util::temp_dir("sweep-kill");
    let out = sweep(&dir.join("ref"), &dir.join("ref-out"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let store = dir.join("killed");
    let mut child = Command::new(util::bin())
        .args([
            "sweep",
            &tiny_sweep(),
            "--store",
            store.to_str().unwrap(),
            "--out",
        ])
        .arg(dir.join("killed-out"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(4000));
    child.kill().unwrap();
    child.wait().unwrap();
    let (before, _) = finishes(&store);
    let out = sweep(&store, &dir.join("killed-out"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (after, rerun) = finishes(&store);
    assert_eq!(rerun, 0, "a finished stage started again");
    assert!(
        after.values().all(|&n| n == 1),
        "a stage finished twice: {after:?}"
    );
    assert!(
        after.len() > before.len(),
        "the kill came after the end (it should come mid-way)"
    );
    // 4 points share 2 packings (one per φ): 2 + 4 traverses + 4 analyses.
    assert_eq!(after.len(), 2 + 4 + 4, "{after:?}");
    for f in ["study.csv", "study.parquet"] {
        let a = std::fs::read(dir.join("ref-out").join(f)).unwrap();
        let b = std::fs::read(dir.join("killed-out").join(f)).unwrap();
        assert!(a == b, "{f} differs from the uninterrupted sweep's");
    }
}

#[test]
fn two_sweeps_on_one_store_share_the_work() {
    let dir = util::temp_dir("sweep-two");
    let store = dir.join("s");
    let spawn = |k: usize| {
        Command::new(util::bin())
            .args([
                "sweep",
                &tiny_sweep(),
                "--jobs",
                "1",
                "--store",
                store.to_str().unwrap(),
                "--out",
            ])
            .arg(dir.join(format!("out{k}")))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(0), spawn(1));
    for c in [a, b] {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (done, rerun) = finishes(&store);
    assert_eq!(rerun, 0);
    assert!(
        done.values().all(|&n| n == 1),
        "a stage ran twice: {done:?}"
    );
    assert_eq!(done.len(), 10);
    let v = util::run(&["verify", "--store", store.to_str().unwrap()], &[]);
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    assert_eq!(
        std::fs::read(dir.join("out0/study.csv")).unwrap(),
        std::fs::read(dir.join("out1/study.csv")).unwrap()
    );
}
