//! Same scene + seed → the same artefact id: on 1 or 2 threads, with any Verlet skin, and after
//! a pack killed with SIGKILL is rerun. A restored state continues bit for bit.

use std::process::{Command, Stdio};
use std::time::Duration;

use crate::util;
use dragnet::artifact::Packing;
use dragnet::stages::build;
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
    util::assert_ok(&out);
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

/// The tiny scene's packing, made by `dragnet pack` in `store` and loaded from it.
fn tiny_packing(store: &std::path::Path) -> Packing {
    let (id, _) = pack_id(store, &[], &[]);
    Store::open(store)
        .unwrap()
        .load::<dragnet::artifact::Packing>(&id.parse().unwrap())
        .unwrap()
}

/// Run 600 steps straight, or 300 + checkpoint + restore into a fresh world + 300: identical,
/// under the CI scene's Coulomb-stick and under the default `literal-mean` rule.
#[test]
fn restored_state_continues_bit_for_bit() {
    let dir = util::temp_dir("det-restore");
    let packing = tiny_packing(&dir.join("s"));
    for sets in [vec![], vec!["basal.variant=literal-mean".to_string()]] {
        restored_state_continues_bit_for_bit_with(&packing, &sets);
    }
}

fn restored_state_continues_bit_for_bit_with(packing: &Packing, sets: &[String]) {
    let scene = dragnet::scene::load(std::path::Path::new(&tiny()), sets).unwrap();
    let mut straight = build::traverse_world(&scene, packing);
    for _ in 0..600 {
        straight.step();
    }
    let mut first = build::traverse_world(&scene, packing);
    for _ in 0..300 {
        first.step();
    }
    let saved = first.dyn_state();
    let encoded = dragnet::store::codec::encode(&saved);
    let decoded = dragnet::store::codec::decode(&encoded).unwrap();
    let mut second = build::traverse_world(&scene, packing);
    second.restore(&decoded);
    for _ in 0..300 {
        second.step();
    }
    let a = dragnet::store::codec::encode(&straight.dyn_state());
    let b = dragnet::store::codec::encode(&second.dyn_state());
    assert!(a == b, "{sets:?}: restore changed the trajectory");
    assert!(
        straight.intruder_force != [0.0, 0.0],
        "the intruder should be pushing grains"
    );
}

/// The fused step keeps no grain-pair forces (DECISIONS.md D30), so what an observer reads must not depend
/// on it: the contacts seen at step 300 after 299 fused steps are, bit for bit, those seen
/// after 299 observed ones (each of which kept every pair's forces); and asking for them
/// right after a fused step is refused rather than answered with stale forces.
#[test]
fn contacts_after_fused_steps_are_those_of_observed_steps() {
    let dir = util::temp_dir("det-fused-contacts");
    let packing = tiny_packing(&dir.join("s"));
    let scene = dragnet::scene::load(std::path::Path::new(&tiny()), &[]).unwrap();
    let seen = |fused: bool| {
        let mut w = build::traverse_world(&scene, &packing);
        for _ in 0..299 {
            if fused {
                w.step();
            } else {
                w.step_observed(&mut |_| {});
            }
        }
        let mut records = Vec::new();
        w.step_observed(&mut |w| records = w.contacts());
        (records, w)
    };
    let (observed, _) = seen(false);
    let (fused, mut w) = seen(true);
    assert!(
        observed.iter().filter(|c| c.force != [0.0; 2]).count() > 100,
        "too few loaded contacts to compare"
    );
    assert_eq!(observed.len(), fused.len());
    for (a, b) in observed.iter().zip(&fused) {
        assert_eq!(
            format!("{a:?}"),
            format!("{b:?}"),
            "a contact's record differs"
        );
    }
    w.step();
    let stale = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| w.contacts()));
    assert!(stale.is_err(), "contacts after a fused step were answered");
}

/// Mean x displacement (m) of the tiny packing's grains after 10 ms, each pushed along +x by
/// `push` × its own μ_s m g, the intruder held still, under `variant` at step `dt`.
fn pushed_packing(packing: &Packing, variant: &str, dt: f64, push: f64) -> f64 {
    pushed(packing, variant, dt, push, false)
}

/// [`pushed_packing`] averaged over the grains that touch another grain at the start only:
/// a grain alone, pushed exactly along x, stays on the literal rule's x-aligned chatter, a
/// cycle that any sideways force destroys (D28), and which no grain of a real scene is on.
fn pushed_touching(packing: &Packing, variant: &str, dt: f64, push: f64) -> f64 {
    pushed(packing, variant, dt, push, true)
}

fn pushed(packing: &Packing, variant: &str, dt: f64, push: f64, touching_only: bool) -> f64 {
    let dt_text = format!("integration.dt={dt}");
    let variant_text = format!("basal.variant={variant}");
    let scene =
        dragnet::scene::load(std::path::Path::new(&tiny()), &[variant_text, dt_text]).unwrap();
    let mut w = build::traverse_world(&scene, packing);
    if let Some(i) = w.intruder.as_mut() {
        i.motion.velocity = [0.0, 0.0];
    }
    w.applied = w
        .props
        .iter()
        .map(|p| [push * p.basal.static_force, 0.0])
        .collect();
    let mut counted = vec![!touching_only; w.len()];
    if touching_only {
        w.evaluate_forces();
        for c in w.contacts() {
            if let dragnet::physics::world::Partner::Grain(j) = c.partner {
                counted[c.i as usize] = true;
                counted[j as usize] = true;
            }
        }
    }
    let x0: Vec<f64> = w.kin.iter().map(|k| k.x[0]).collect();
    for _ in 0..(0.01 / dt).round() as usize {
        w.step();
    }
    let (sum, n) = w
        .kin
        .iter()
        .zip(&x0)
        .zip(&counted)
        .filter(|(_, c)| **c)
        .fold((0.0, 0), |(s, n), ((k, x), _)| (s + k.x[0] - x, n + 1));
    sum / n as f64
}

/// The regularized rule's hold does not depend on Δt (DECISIONS.md D21): the tiny packing,
/// every grain pushed by 10 μ_s m g, creeps as far at 4 Δt_ref as at Δt_ref and as the literal rule at Δt_ref (within 1 %; measured 0.03 %),
/// while the literal rule at 4× its step holds 4× less, lets grains break away, and moves them
/// more than twice as far. The bound fails if the rule's hold or creep scales with Δt.
#[test]
fn regularized_hold_is_dt_independent_on_the_tiny_packing() {
    let dir = util::temp_dir("det-hold");
    let packing = tiny_packing(&dir.join("s"));
    let tau = 3.2e-6;
    let fine = pushed_packing(&packing, "regularized", tau, 10.0);
    let coarse = pushed_packing(&packing, "regularized", 4.0 * tau, 10.0);
    let literal_fine = pushed_packing(&packing, "literal", tau, 10.0);
    let literal_coarse = pushed_packing(&packing, "literal", 4.0 * tau, 10.0);
    eprintln!(
        "regularized {fine:e} / {coarse:e} m, literal {literal_fine:e} / {literal_coarse:e} m"
    );
    assert!(fine > 0.0, "the push moved nothing");
    assert!(
        ((coarse - fine) / fine).abs() < 0.01,
        "regularized: {fine:e} m at Δt_ref, {coarse:e} m at 4 Δt_ref"
    );
    assert!(
        ((literal_fine - fine) / fine).abs() < 0.01,
        "regularized {fine:e} m vs literal {literal_fine:e} m at Δt_ref"
    );
    assert!(
        literal_coarse > 2.0 * literal_fine,
        "literal: {literal_fine:e} m at Δt_ref, {literal_coarse:e} m at 4 Δt_ref"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The literal rule's mean creep at Δt_ref, Δt_ref max(F/2, F − μ_s m g)/m (D28), holds in a
/// packing, and `literal-mean` gives it at any Δt: the tiny packing, every grain pushed by
/// 0.5 or 1.5 μ_s m g for 10 ms, moves its touching grains as far under `literal-mean` at
/// 4 Δt_ref as at Δt_ref (within 1 %) and as under the literal rule at Δt_ref (within 3 %;
/// measured 1.3 % and 0.3 %), while `regularized` moves them under a twentieth as far at 0.5
/// and about two thirds as far at 1.5. The bound fails if the creep scaled with Δt (it would
/// be 4× off).
#[test]
fn literal_mean_creep_is_dt_independent_on_the_tiny_packing() {
    let dir = util::temp_dir("det-creep");
    let packing = tiny_packing(&dir.join("s"));
    let tau = 3.2e-6;
    for (push, held_below) in [(0.5, 0.05), (1.5, 0.8)] {
        let fine = pushed_touching(&packing, "literal-mean", tau, push);
        let coarse = pushed_touching(&packing, "literal-mean", 4.0 * tau, push);
        let literal = pushed_touching(&packing, "literal", tau, push);
        let held = pushed_touching(&packing, "regularized", tau, push);
        eprintln!(
            "{push} μ_s m g: literal-mean {fine:e} / {coarse:e} m, literal {literal:e} m, \
             regularized {held:e} m"
        );
        assert!(fine > 0.0, "the push moved nothing");
        assert!(
            ((coarse - fine) / fine).abs() < 0.01,
            "literal-mean: {fine:e} m at Δt_ref, {coarse:e} m at 4 Δt_ref"
        );
        assert!(
            ((literal - fine) / fine).abs() < 0.03,
            "literal-mean {fine:e} m vs literal {literal:e} m at Δt_ref"
        );
        assert!(
            held < held_below * literal,
            "regularized moved the touching grains {held:e} m, literal {literal:e} m"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
