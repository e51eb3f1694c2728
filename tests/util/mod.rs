//! Shared helpers: scenes from text, worlds from listed grains, the CLI binary, temp dirs.

#![allow(dead_code)] // each test module uses a different subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use dragnet::physics::world::{IntruderMotion, WallMotion, World};
use dragnet::scene::{self, Scene};
use dragnet::stages::build::{self, LawOptions};

/// A scene from TOML text (no CSV paths).
pub fn scene(text: &str) -> Scene {
    scene::from_str(text, "test", Path::new("."), &[]).expect("test scene is valid")
}

/// A world of the listed grains of `scene`, with its walls fixed at the cell, its intruder at
/// rest at its start, Δt = integration.dt, and the scene's basal law.
pub fn world(scene: &Scene) -> World {
    let walls = build::cell_half_widths(scene).map(WallMotion::fixed);
    world_with_walls(scene, walls)
}

/// [`world`] with the walls moving as `walls` says (or none).
pub fn world_with_walls(scene: &Scene, walls: Option<WallMotion>) -> World {
    let (bodies, kin) = build::listed_bodies(scene).expect("listed grains");
    let intruder = scene.intruder.map(|i| IntruderMotion {
        origin: i.start,
        velocity: [0.0, 0.0],
    });
    build::world(
        scene,
        &bodies,
        kin,
        scene.integration.dt,
        LawOptions::traverse(scene),
        intruder,
        walls,
    )
}

/// A test's own temporary directory, removed with everything in it when dropped (also when
/// the test fails), so that the suite leaves nothing in the system temp folder.
#[derive(Debug)]
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A fresh temporary directory, removed when the returned guard is dropped.
pub fn temp_dir(tag: &str) -> TempDir {
    let base = std::env::temp_dir().join(format!(
        "dragnet-test-{tag}-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos()
    ));
    std::fs::create_dir_all(&base).unwrap();
    TempDir(base)
}

/// Path of the `dragnet` binary built for these tests.
pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_dragnet"))
}

/// Runs `dragnet` with `args` and extra environment.
pub fn run(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(bin());
    c.args(args);
    // Whatever a command writes relative to its working directory (the default
    // `dragnet-out/`, `dragnet-store/`) lands beside the store it is given, inside the test's
    // own temporary directory, never in the working tree.
    if let Some(store) = args
        .iter()
        .position(|a| *a == "--store")
        .and_then(|k| args.get(k + 1))
        .and_then(|s| Path::new(s).parent())
        .filter(|p| p.is_dir())
    {
        c.current_dir(store);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("dragnet runs")
}

/// Asserts that a command succeeded, showing its standard error (and output) when it did not.
#[track_caller]
pub fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "dragnet exited with {}\nstderr: {}\nstdout: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Parses the one JSON object a `--json` command prints.
pub fn json(out: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): stdout {text}\nstderr {}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// `dragnet run` on the tiny scene into `store`, asserting success; its `--json` object.
pub fn run_tiny(store: &Path) -> serde_json::Value {
    run_scene(store, &root().join("data/scenes/tiny.toml"), &[])
}

/// `dragnet run SCENE --set S …` into `store`, asserting success; its `--json` object.
pub fn run_scene(store: &Path, scene: &Path, sets: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "run".to_string(),
        scene.to_str().unwrap().to_string(),
        "--json".into(),
        "--store".into(),
        store.to_str().unwrap().into(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.to_string());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = run(&refs, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out)
}
