//! `traverse`: killed with SIGKILL at random moments and rerun → the same artefact; thread
//! count invariance; SIGTERM writes a checkpoint; stored snapshots reproduce the recorded drag.

use std::process::{Command, Stdio};
use std::time::Duration;

use crate::util;
use dragnet::artifact::Run;
use dragnet::stages::traverse;
use dragnet::store::{Event, Store};

fn tiny() -> String {
    util::root()
        .join("data/scenes/tiny.toml")
        .to_str()
        .unwrap()
        .to_string()
}

fn run_json(store: &std::path::Path, env: &[(&str, &str)]) -> serde_json::Value {
    run_json_with(store, env, &[])
}

/// `run` on the tiny scene with `--set` for each of `sets`.
fn run_json_with(
    store: &std::path::Path,
    env: &[(&str, &str)],
    sets: &[&str],
) -> serde_json::Value {
    let tiny = tiny();
    let mut args = vec!["run", &tiny, "--json", "--store", store.to_str().unwrap()];
    for set in sets {
        args.extend(["--set", set]);
    }
    let out = util::run(&args, env);
    util::assert_ok(&out);
    util::json(&out)
}

fn load_run(store: &std::path::Path, id: &str) -> Run {
    let st = Store::open(store).unwrap();
    st.load::<dragnet::artifact::Run>(&id.parse().unwrap())
        .unwrap()
}

#[test]
fn traverse_killed_three_times_matches_uninterrupted() {
    let dir = util::temp_dir("tr-kill");
    let started = std::time::Instant::now();
    let reference = run_json(&dir.join("ref"), &[]);
    let whole = started.elapsed().as_millis() as u64;
    let store = dir.join("killed");
    // Random moments: the clock's nanoseconds pick three delays in 10–60 % of the
    // uninterrupted run's own wall time, so that the kills fall inside the run on any CPU
    // (with fixed delays of 0.3–2.0 s a Zen 5 finished the whole 1.6 s run before the first).
    let mut seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as u64;
    for _ in 0..3 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let delay = whole * (100 + (seed >> 33) % 500) / 1000;
        eprintln!("killing after {delay} ms");
        let mut child = Command::new(util::bin())
            .args(["run", &tiny(), "--store", store.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay));
        child.kill().unwrap();
        child.wait().unwrap();
    }
    let resumed = run_json(&store, &[]);
    assert_eq!(
        resumed["traverse"]["artifact"],
        reference["traverse"]["artifact"]
    );
    assert_eq!(resumed["pack"]["artifact"], reference["pack"]["artifact"]);
    // The journal shows the resumes (at least one stage restarted from a checkpoint).
    let st = Store::open(&store).unwrap();
    let resumes = st
        .journal()
        .read()
        .unwrap()
        .iter()
        .filter(|e| {
            matches!(
                &e.event,
                Event::StageStarted {
                    resumed_from: Some(_),
                    ..
                }
            )
        })
        .count();
    assert!(resumes >= 1, "no resume recorded");
    let v = util::run(&["verify", "--store", store.to_str().unwrap()], &[]);
    util::assert_ok(&v);
}

/// The CI scene's Coulomb-stick, and the default `literal-mean` rule, whose every loaded grain
/// creeps (DECISIONS.md D28): the same run on 1 and 2 threads (short ranges, and one range
/// per thread as in a large scene; DECISIONS.md D34), and in the portable lanes
/// (`DRAGNET_LANES=portable`), in the x86-64-v3 region (`avx2`) and in the CPU's best (one AVX
/// register where it has x86-64-v3, in an x86-64-v4 region where it has AVX-512), so the
/// artefact ids do not depend on the CPU (DECISIONS.md D27). On a CPU without AVX-512 (or
/// AVX2) some of these runs are the same path and their comparison checks only the switch.
#[test]
fn traverse_is_thread_count_and_lane_invariant() {
    for sets in [&[][..], &["basal.variant=literal-mean"][..]] {
        let dir = util::temp_dir("tr-threads");
        let a = run_json_with(&dir.join("a"), &[("RAYON_NUM_THREADS", "1")], sets);
        let b = run_json_with(
            &dir.join("b"),
            &[("RAYON_NUM_THREADS", "2"), ("DRAGNET_PARALLEL_TEST", "1")],
            sets,
        );
        assert_eq!(
            a["traverse"]["artifact"], b["traverse"]["artifact"],
            "{sets:?}"
        );
        // The default split on 2 threads (one range per thread, a ledger block that
        // straddles them), as a large scene has it.
        let shares = run_json_with(
            &dir.join("shares"),
            &[
                ("RAYON_NUM_THREADS", "2"),
                ("DRAGNET_PARALLEL_TEST", "shares"),
            ],
            sets,
        );
        assert_eq!(
            a["traverse"]["artifact"], shares["traverse"]["artifact"],
            "{sets:?}: DRAGNET_PARALLEL_TEST=shares"
        );
        for lanes in ["portable", "avx2"] {
            let other = run_json_with(
                &dir.join(lanes),
                &[("RAYON_NUM_THREADS", "1"), ("DRAGNET_LANES", lanes)],
                sets,
            );
            assert_eq!(
                a["traverse"]["artifact"], other["traverse"]["artifact"],
                "{sets:?}: DRAGNET_LANES={lanes}"
            );
        }
        let again = run_json_with(&dir.join("a"), &[], sets);
        assert_eq!(again["traverse"]["cached"], true);
        assert_eq!(again["pack"]["cached"], true);
    }
}

/// A lane choice that does not exist is refused before any work, naming the variable, the
/// value and what is allowed.
#[test]
fn unknown_lane_choice_is_refused() {
    let dir = util::temp_dir("tr-lanes-bad");
    let store = dir.join("s");
    let out = util::run(
        &["run", &tiny(), "--store", store.to_str().unwrap()],
        &[("DRAGNET_LANES", "avx512")],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    for part in [
        "DRAGNET_LANES",
        "\"avx512\"",
        "\"auto\"",
        "\"avx2\"",
        "\"portable\"",
    ] {
        assert!(err.contains(part), "{part} missing from: {err}");
    }
    assert!(!store.exists(), "a refused command created the store");
}

#[test]
fn sigterm_checkpoints_and_resumes() {
    let dir = util::temp_dir("tr-term");
    let reference = run_json(&dir.join("ref"), &[]);
    let store = dir.join("s");
    let child = Command::new(util::bin())
        .args(["run", &tiny(), "--store", store.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let pid = child.id().to_string();
    let _ = Command::new("kill").args(["-TERM", &pid]).status();
    let out = child.wait_with_output().unwrap();
    let code = out.status.code();
    // Either it was caught mid-traverse (130) or it had already finished (0).
    assert!(
        matches!(code, Some(130) | Some(0)),
        "exit {code:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    if code == Some(130) {
        assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
    }
    let resumed = run_json(&store, &[]);
    assert_eq!(
        resumed["traverse"]["artifact"],
        reference["traverse"]["artifact"]
    );
}

/// Re-evaluating the forces of a stored state gives, bit for bit, the drag the series
/// recorded at that step: snapshots are enough for analysis.
#[test]
fn snapshots_reproduce_the_recorded_drag() {
    let dir = util::temp_dir("tr-snap");
    let v = run_json(&dir.join("s"), &[]);
    let run = load_run(&dir.join("s"), v["traverse"]["artifact"].as_str().unwrap());
    let st = Store::open(&dir.join("s")).unwrap();
    let mut checked = (0, 0);
    for snap in run
        .snapshots
        .iter()
        .filter(|s| s.step > 0 && s.step < run.steps)
    {
        let row = run
            .series
            .iter()
            .find(|r| r.step == snap.step)
            .expect("every snapshot falls on a series sample");
        let mut w = traverse::world_at(&st, &run, snap).unwrap();
        w.evaluate_forces();
        assert_eq!(
            w.intruder_force,
            [row.fc_x, row.fc_y],
            "step {} ({})",
            snap.step,
            if snap.full { "full" } else { "delta" }
        );
        if snap.full {
            checked.0 += 1
        } else {
            checked.1 += 1
        }
    }
    assert!(checked.0 >= 3 && checked.1 >= 10, "checked {checked:?}");
    assert!(
        run.series.iter().any(|r| r.fc > 0.01),
        "the intruder never pushed"
    );
    // The drag also comes out of the stored snapshot through `export`.
    let snap = run.snapshots.iter().find(|s| !s.full).unwrap();
    let csv = dir.join("snap.csv");
    let out = util::run(
        &[
            "export",
            &snap.object.hex(),
            "--format",
            "csv",
            "--out",
            csv.to_str().unwrap(),
            "--store",
            dir.join("s").to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&out);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (cx, cy) = (
        header.iter().position(|h| *h == "fdx").unwrap(),
        header.iter().position(|h| *h == "fdy").unwrap(),
    );
    let mut drag = [0.0f64; 2];
    let mut rows = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let (fx, fy): (f64, f64) = (cells[cx].parse().unwrap(), cells[cy].parse().unwrap());
        if fx != 0.0 || fy != 0.0 {
            drag[0] += fx;
            drag[1] += fy;
        }
        rows += 1;
    }
    let row = run.series.iter().find(|r| r.step == snap.step).unwrap();
    assert_eq!(
        drag,
        [row.fc_x, row.fc_y],
        "exported drag differs from the recorded one"
    );
    assert!(rows > 250);
    // The same state exported by run id and time is the same file.
    let by_time = dir.join("by-time.csv");
    let out = util::run(
        &[
            "export",
            v["traverse"]["artifact"].as_str().unwrap(),
            "--at",
            &format!("{}", snap.t + 1e-4),
            "--out",
            by_time.to_str().unwrap(),
            "--store",
            dir.join("s").to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&out);
    assert_eq!(std::fs::read(&by_time).unwrap(), text.as_bytes());
    // A run id without --at is explained, with exit 2.
    let out = util::run(
        &[
            "export",
            v["traverse"]["artifact"].as_str().unwrap(),
            "--store",
            dir.join("s").to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("pass --at T"));
}

/// The energy budget the engine keeps closes: work done by the intruder + work of the history
/// model = contact and basal dissipation + Δ(kinetic + elastic), within 1 % of the work, at
/// every sample once the intruder has done measurable work (measured: 0.12 % at the end at
/// Δt = 1e-5 s, 0.065 % at 5e-6 s: a discretisation error, first order in Δt).
#[test]
fn energy_budget_closes() {
    // The CI scene's Coulomb-stick, and the regularized and default literal-mean rules, whose
    // creeping grains have their velocity reset to w ≠ 0 (their ledger terms, DECISIONS.md D21).
    for sets in [
        &[][..],
        &["basal.variant=regularized"][..],
        &["basal.variant=literal-mean"][..],
    ] {
        energy_budget_closes_with(sets);
    }
}

fn energy_budget_closes_with(sets: &[&str]) {
    let dir = util::temp_dir("tr-energy");
    let v = util::run_scene(&dir.join("s"), std::path::Path::new(&tiny()), sets);
    let run = load_run(&dir.join("s"), v["traverse"]["artifact"].as_str().unwrap());
    let last = run.series.last().unwrap();
    assert!(last.work_intruder > 1e-3, "W = {}", last.work_intruder);
    let mut checked = 0;
    for r in &run.series {
        if r.work_intruder < 0.05 * last.work_intruder {
            continue;
        }
        let err = r.energy_residual.abs() / r.work_intruder;
        assert!(
            err < 0.01,
            "{sets:?} t = {}: residual {} of W = {}",
            r.t,
            r.energy_residual,
            r.work_intruder
        );
        checked += 1;
    }
    assert!(checked > 100);
    // The history model's own work is real but small next to the dissipation.
    assert!(last.history_work.abs() < 0.05 * last.work_intruder);
    assert!(last.dissipated_contacts > 0.0 && last.dissipated_basal > 0.0);
}

/// A traverse without its energy ledger (`integration.energy_ledger = false`) is the same
/// computation: the same packing, final state, drag summary and every series column outside
/// the ledger bit for bit, under a key of its own; its ledger columns are NaN, so no budget can
/// be read off them, and the run says it booked none. The ledger only reads the dynamics.
#[test]
fn a_run_without_its_energy_ledger_moves_no_bit_of_the_dynamics() {
    let dir = util::temp_dir("tr-no-ledger");
    let store = dir.join("s");
    let short = "traverse.distance=0.012";
    let booked = util::run_scene(&store, std::path::Path::new(&tiny()), &[short]);
    let unbooked = util::run_scene(
        &store,
        std::path::Path::new(&tiny()),
        &[short, "integration.energy_ledger=false"],
    );
    assert_eq!(booked["pack"]["artifact"], unbooked["pack"]["artifact"]);
    assert_ne!(booked["traverse"]["key"], unbooked["traverse"]["key"]);
    assert_ne!(
        booked["traverse"]["artifact"],
        unbooked["traverse"]["artifact"]
    );
    let a = load_run(&store, booked["traverse"]["artifact"].as_str().unwrap());
    let b = load_run(&store, unbooked["traverse"]["artifact"].as_str().unwrap());
    assert_eq!(a.final_state, b.final_state);
    assert_eq!(a.summary, b.summary);
    assert_eq!(a.series.len(), b.series.len());
    assert!(a.energy_booked() && !b.energy_booked());
    let bits = |r: &dragnet::artifact::SeriesRow| {
        let v = [
            r.t,
            r.x_intruder,
            r.fc_x,
            r.fc_y,
            r.fc,
            r.fb_x,
            r.ft,
            r.fc_mean,
            r.ft_mean,
            r.stuck_fraction,
            r.kinetic_energy,
            r.rotational_energy,
            r.max_overlap,
            r.elastic_energy,
            r.work_intruder,
        ];
        let counts = (r.contacts, r.intruder_contacts, r.wall_contacts);
        (r.step, counts, v.map(f64::to_bits))
    };
    for (ra, rb) in a.series.iter().zip(&b.series) {
        assert_eq!(bits(ra), bits(rb), "t = {}", ra.t);
        for x in [
            rb.dissipated_contacts,
            rb.dissipated_basal,
            rb.history_work,
            rb.energy_residual,
        ] {
            assert!(x.is_nan(), "t = {}: a ledger column of {x}", rb.t);
        }
        assert!(ra.dissipated_contacts.is_finite() && ra.energy_residual.is_finite());
    }
    assert!(a.series.last().unwrap().dissipated_contacts > 0.0);
    // The study's stability columns say "not booked" rather than a residual of zero.
    let (sa, sb) = (
        dragnet::study::Stability::of(&a.series),
        dragnet::study::Stability::of(&b.series),
    );
    assert!(sa.residual_max.is_finite() && sa.residual_end.is_finite());
    assert!(sb.residual_max.is_nan() && sb.residual_end.is_nan());
    assert_eq!(sa.max_overlap.to_bits(), sb.max_overlap.to_bits());
}

/// A Δt far above the stability estimate (allowed by the documented override) is caught with
/// an error that says what happened, what to change and which checkpoint is good; a run with
/// a smaller Δt then continues from that checkpoint and finishes.
#[test]
fn unstable_dt_fails_well_and_a_smaller_dt_continues() {
    let dir = util::temp_dir("tr-unstable");
    let store = dir.join("s");
    let s = store.to_str().unwrap();
    let fast = [
        "--set",
        "integration.allow_unstable_dt=true",
        "--set",
        "traverse.series_interval=0.004",
        "--set",
        "traverse.snapshot_interval=0.004",
        "--set",
        "traverse.checkpoint_interval=0.004",
    ];
    let mut args = vec![
        "traverse",
        tiny_str(),
        "--store",
        s,
        "--set",
        "integration.dt=4e-4",
    ];
    args.extend(fast);
    let out = util::run(&args, &[]);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("unstable") && err.contains("integration.dt"),
        "{err}"
    );
    let id = err
        .split("--from ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .expect("the message names the checkpoint to continue from")
        .to_string();
    // The checkpoint it names reads back intact.
    let st = Store::open(&store).unwrap();
    st.read_raw(&id.parse().unwrap())
        .expect("the last good checkpoint is valid");
    let mut args = vec![
        "traverse",
        tiny_str(),
        "--store",
        s,
        "--json",
        "--from",
        &id,
        "--set",
        "integration.dt=1e-5",
    ];
    args.extend(fast);
    let out = util::run(&args, &[]);
    util::assert_ok(&out);
    let v = util::json(&out);
    let run = load_run(&store, v["artifact"].as_str().unwrap());
    let c = run.continued.expect("a continuation");
    assert!(run.series.first().unwrap().t >= c.t0);
    assert!(
        (run.series.last().unwrap().x_intruder - 0.02).abs() < 1e-3,
        "reached the end"
    );
    assert!(run.series.iter().all(|r| r.max_overlap < 0.5 * 0.004));
}

/// A granular gas (data/scenes/gas.toml: 175 grains at 0.1 m/s under the paper's contact laws,
/// whose collisions dissipate far more than the intruder's work) runs to its end with the
/// energy watch on: its ledger closes to a few per cent of what the contacts dissipated (the
/// first-order booking of D18), which the watch once took for a blow-up (D36). At 20 times the
/// step the same gas still stops, on that watch.
#[test]
fn a_granular_gas_runs_to_its_end_and_its_blow_up_still_stops() {
    let dir = util::temp_dir("tr-gas");
    let store = dir.join("s");
    let s = store.to_str().unwrap();
    let gas = util::root().join("data/scenes/gas.toml");
    let gas = gas.to_str().unwrap();
    let out = util::run(&["traverse", gas, "--store", s, "--json"], &[]);
    util::assert_ok(&out);
    let run = load_run(&store, util::json(&out)["artifact"].as_str().unwrap());
    let last = run.series.last().unwrap();
    assert!(
        (last.t - 0.05).abs() < 2e-4,
        "reached the end: t = {}",
        last.t
    );
    assert!(run.series.iter().any(|r| r.intruder_contacts > 0));
    assert!(
        last.dissipated_contacts > 10.0 * last.work_intruder,
        "a gas: the contacts dissipate {} J against {} J of work",
        last.dissipated_contacts,
        last.work_intruder
    );
    assert!(
        -last.energy_residual < 0.05 * last.dissipated_contacts,
        "residual {} against {} J dissipated",
        last.energy_residual,
        last.dissipated_contacts
    );
    let out = util::run(
        &[
            "traverse",
            gas,
            "--store",
            s,
            "--set",
            "integration.allow_unstable_dt=true",
            "--set",
            "integration.dt=2e-4",
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("energy from nowhere"), "{err}");
}

/// A traverse continued from a checkpoint far along another run's path (the intruder 20 mm
/// on, so the packing's contacts with it are out of reach) starts from that run's state: at
/// the same Δt its first drag sample is the original's (the clocks differ only by rounding,
/// t0 + k Δt against (k0 + k) Δt); at a quarter of the Δt (a fork of the run with another
/// step) it starts from the same state, so its first sample is near the original's and far
/// from the drag at the start of the path.
#[test]
fn a_run_continues_from_a_checkpoint_far_along_the_path() {
    let dir = util::temp_dir("tr-fork");
    let store = dir.join("s");
    let s = store.to_str().unwrap();
    let out = util::run(&["traverse", tiny_str(), "--store", s, "--json"], &[]);
    util::assert_ok(&out);
    let v = util::json(&out);
    let key = v["key"].as_str().unwrap().to_string();
    let original = load_run(&store, v["artifact"].as_str().unwrap());
    let (checkpoint, t0) = Store::open(&store)
        .unwrap()
        .journal()
        .read()
        .unwrap()
        .into_iter()
        .find_map(|e| match e.event {
            Event::Checkpoint {
                key: k, object, t, ..
            } if k == key && (t - 1.0).abs() < 1e-9 => Some((object, t)),
            _ => None,
        })
        .expect("the run checkpoints at t = 1 s");
    let drag = |r: &dragnet::artifact::SeriesRow| r.fc_x + r.fb_x;
    let at = |t: f64| {
        original
            .series
            .iter()
            .find(|r| (r.t - t).abs() < 1e-9)
            .expect("the original samples that time")
    };
    // The fork's 10 % band below must exclude a continuation that started from the packing:
    // the original's drag at t0 is more than 20 % from the drag at the path's start.
    let same = at(t0);
    let start = drag(original.series.first().unwrap());
    assert!(
        util::rel(start, drag(same)) > 0.2,
        "the drag at t0 ({}) differs from the drag at the start of the path ({start})",
        drag(same)
    );
    for (dt, tolerance) in [("1e-5", 1e-6), ("2.5e-6", 0.1)] {
        let out = util::run(
            &[
                "traverse",
                tiny_str(),
                "--store",
                s,
                "--json",
                "--from",
                &checkpoint,
                "--set",
                &format!("integration.dt={dt}"),
                "--set",
                "traverse.distance=0.024",
            ],
            &[],
        );
        util::assert_ok(&out);
        let run = load_run(&store, util::json(&out)["artifact"].as_str().unwrap());
        assert_eq!(run.continued.expect("a continuation").t0, t0);
        let first = run.series.first().unwrap();
        assert!(
            (first.t - t0).abs() < 1e-9,
            "the continuation's first sample is at t0"
        );
        assert!(
            util::rel(drag(first), drag(same)) < tolerance,
            "Δt = {dt}: first drag {} against the original's {} at t = {}",
            drag(first),
            drag(same),
            first.t
        );
        assert!((run.series.last().unwrap().x_intruder - (first.x_intruder + 0.004)).abs() < 1e-3);
    }
}

fn tiny_str() -> &'static str {
    static T: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    T.get_or_init(tiny)
}

/// A traverse that differs from one already in the store only by its distance takes over that
/// run's newest shared checkpoint (the two are the same computation up to the shorter
/// distance), in either direction, and ends with the artefact it makes from scratch.
#[test]
fn traverses_of_different_lengths_share_their_common_prefix() {
    let dir = util::temp_dir("tr-prefix");
    let traverse = |store: &std::path::Path, distance: &str| -> (String, String) {
        let out = util::run(
            &[
                "traverse",
                &tiny(),
                "--json",
                "--store",
                store.to_str().unwrap(),
                "--set",
                &format!("traverse.distance={distance}"),
            ],
            &[],
        );
        util::assert_ok(&out);
        let v = util::json(&out);
        (
            v["artifact"].as_str().unwrap().to_string(),
            v["key"].as_str().unwrap().to_string(),
        )
    };
    let first_checkpoint = |store: &std::path::Path, key: &str| -> u64 {
        let st = Store::open(store).unwrap();
        st.journal()
            .read()
            .unwrap()
            .into_iter()
            .find_map(|e| match e.event {
                dragnet::store::Event::Checkpoint {
                    key: k,
                    label,
                    step,
                    ..
                } if k == key && label == "checkpoint" => Some(step),
                _ => None,
            })
            .unwrap()
    };
    // From scratch, each in its own store: 40 mm (200 000 steps) and 25 mm (125 000).
    let (long, _) = traverse(&dir.join("a"), "0.04");
    let (short, _) = traverse(&dir.join("b"), "0.025");
    assert_ne!(long, short);
    // The short one after the long one: it starts at the long run's checkpoint at step
    // 120 000 (checkpoints every 20 000 steps) and needs 5 000 steps of its own.
    let (id, key) = traverse(&dir.join("a"), "0.025");
    assert_eq!(id, short);
    assert_eq!(first_checkpoint(&dir.join("a"), &key), 120_000);
    // The long one after the short one: the short run's last checkpoint (step 125 000, its
    // end, not a regular step of the long run) is not shared; the one at 120 000 is.
    let (id, key) = traverse(&dir.join("b"), "0.04");
    assert_eq!(id, long);
    assert_eq!(first_checkpoint(&dir.join("b"), &key), 120_000);
    // A run interrupted early takes the newer of its own and a sibling's checkpoints.
    let c = dir.join("c");
    let packed = util::run(&["pack", &tiny(), "--store", c.to_str().unwrap()], &[]);
    util::assert_ok(&packed);
    let mut child = Command::new(util::bin())
        .args(["traverse", &tiny(), "--store", c.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    let (short_c, _) = traverse(&c, "0.025");
    assert_eq!(short_c, short);
    let (id, key) = traverse(&c, "0.04");
    assert_eq!(id, long);
    let st = Store::open(&c).unwrap();
    let adopted = st.journal().read().unwrap().into_iter().any(|e| {
        matches!(e.event, dragnet::store::Event::Checkpoint { key: ref k, step, .. }
            if *k == key && step == 120_000)
    });
    assert!(
        adopted,
        "the resumed 40 mm run did not take the 25 mm run's checkpoint"
    );
}

/// The scaling study's cells (`bench --scale`): 2 × 2 copies of a packing hold 4 N grains,
/// each copy the original shifted by a cell width, with every contact history; a crop to the
/// whole cell keeps every grain and contact; a timed bench on a tiled cell reports its own
/// grain count, and a scale that is neither a whole number nor a fraction is refused, naming it.
#[test]
fn scaled_cells_for_the_scaling_study() {
    use dragnet::stages::pack;
    use dragnet::study::scaling;
    let dir = util::temp_dir("scale");
    let tiny = util::root().join("data/scenes/tiny.toml");
    let scene = dragnet::scene::load(&tiny, &[]).unwrap();
    let store = Store::create(&dir.join("s")).unwrap();
    let p = pack::run(&store, &scene, &mut |_, _, _, _| {})
        .unwrap()
        .packing;
    let n = p.bodies.len();
    let h = p.walls.unwrap();
    let t = scaling::tile(&p, 2);
    assert_eq!(t.bodies.len(), 4 * n);
    assert_eq!(t.walls, Some([2.0 * h[0], 2.0 * h[1]]));
    assert_eq!(t.state.pairs.len(), 4 * p.state.pairs.len());
    // Copy (1, 1), the last, is the original moved by (+h_x, +h_y).
    for k in 0..n {
        assert_eq!(t.state.x[3 * n + k], p.state.x[k] + h[0]);
        assert_eq!(t.state.y[3 * n + k], p.state.y[k] + h[1]);
        assert_eq!(t.bodies.radius[3 * n + k], p.bodies.radius[k]);
    }
    let last = t.state.pairs.last().unwrap();
    let orig = p.state.pairs.last().unwrap();
    assert_eq!(
        (last.i, last.j, last.xi),
        (orig.i + 3 * n as u32, orig.j + 3 * n as u32, orig.xi)
    );
    // Grains on the seams touch a wall in the original, not in the tiling: only outer ones do.
    assert!(t.state.walls.len() < 4 * p.state.walls.len());
    // A crop to the whole cell drops only the grains pressed into a wall, and the contacts
    // among the rest keep their histories.
    let c = scaling::crop(&p, 1.0);
    let pressed: std::collections::BTreeSet<u32> = p.state.walls.iter().map(|w| w.grain).collect();
    assert_eq!(c.bodies.len(), n - pressed.len());
    let among: Vec<_> = p
        .state
        .pairs
        .iter()
        .filter(|q| !pressed.contains(&q.i) && !pressed.contains(&q.j))
        .map(|q| q.xi)
        .collect();
    assert_eq!(
        c.state.pairs.iter().map(|q| q.xi).collect::<Vec<_>>(),
        among
    );
    let half = scaling::crop(&p, 0.5);
    assert!(half.bodies.len() < n / 4 && half.bodies.len() > n / 8);
    for k in 0..half.bodies.len() {
        assert!(half.state.x[k].abs() + half.bodies.radius[k] <= 0.5 * h[0]);
    }
    let args = |scale: &str| {
        vec![
            "bench".to_string(),
            tiny.to_str().unwrap().to_string(),
            "--store".to_string(),
            dir.join("s").to_str().unwrap().to_string(),
            "--steps".to_string(),
            "20".to_string(),
            "--warmup".to_string(),
            "0".to_string(),
            "--threads".to_string(),
            "1".to_string(),
            "--scale".to_string(),
            scale.to_string(),
            "--json".to_string(),
        ]
    };
    let a = args("2");
    let out = util::run(&a.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    util::assert_ok(&out);
    let v = util::json(&out);
    assert_eq!(v["results"][0]["grains"], 4 * n);
    let a = args("1.5");
    let out = util::run(&a.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--scale 1.5") && err.contains("integer"),
        "{err}"
    );
}

/// The two compression protocols of `pack` (DECISIONS.md D3, D20) on a 160 mm cell of 1259
/// grains at φ = 0.76. Compressing the space (`affine`) leaves the centre as dense as the
/// cell: the grains wholly inside the central 50 % × 50 % number at least 85 % of N/4 (the
/// rest is the strip the crop cuts), and inside the central 30 % × 30 % at least 75 % of
/// 0.09 N. Pushing with the walls (`walls`) piles the grains up at the walls and leaves the
/// centre near the insertion density, less than 60 % of 0.09 N.
#[test]
fn affine_compression_packs_the_centre_as_densely_as_the_cell() {
    use dragnet::stages::pack;
    use dragnet::study::scaling;
    let dir = util::temp_dir("affine");
    let tiny = util::root().join("data/scenes/tiny.toml");
    let store = Store::create(&dir.join("s")).unwrap();
    let centre = |compression: &str| {
        let scene = dragnet::scene::load(
            &tiny,
            &[
                "cell.lx=0.16".into(),
                "cell.ly=0.16".into(),
                format!("pack.compression={compression}"),
            ],
        )
        .unwrap();
        let p = pack::run(&store, &scene, &mut |_, _, _, _| {})
            .unwrap()
            .packing;
        assert!((p.report.phi - 0.76).abs() < 1e-3, "φ = {}", p.report.phi);
        let n = p.bodies.len() as f64;
        (
            scaling::crop(&p, 0.5).bodies.len() as f64 / (0.25 * n),
            scaling::crop(&p, 0.3).bodies.len() as f64 / (0.09 * n),
        )
    };
    let (half, core) = centre("affine");
    assert!(half >= 0.85 && core >= 0.75, "affine: {half:.2}, {core:.2}");
    let (_, core_walls) = centre("walls");
    assert!(core_walls < 0.6, "walls: {core_walls:.2}");
}

/// A write that fails mid-traverse (a full disk, injected with `DRAGNET_FAIL_WRITE`) stops the
/// command with exit 1 and a message naming it and saying that a rerun resumes; the journal
/// records the failed stage, no temporary file is left, `verify` finds the store sound, and
/// the rerun ends with the uninterrupted run's id.
#[test]
fn failed_write_leaves_nothing_behind_and_resumes() {
    let dir = util::temp_dir("failed-write");
    let tiny = util::root().join("data/scenes/tiny.toml");
    let tiny = tiny.to_str().unwrap();
    let traverse = |store: &std::path::Path, env: &[(&str, &str)]| {
        util::run(
            &[
                "traverse",
                tiny,
                "--json",
                "--store",
                store.to_str().unwrap(),
            ],
            env,
        )
    };
    let clean = traverse(&dir.join("clean"), &[]);
    util::assert_ok(&clean);
    let want = util::json(&clean)["artifact"].as_str().unwrap().to_string();
    let store = dir.join("s");
    let pack = util::run(&["pack", tiny, "--store", store.to_str().unwrap()], &[]);
    util::assert_ok(&pack);
    let failed = traverse(&store, &[("DRAGNET_FAIL_WRITE", "20")]);
    let err = String::from_utf8_lossy(&failed.stderr);
    assert_eq!(failed.status.code(), Some(1), "{err}");
    assert!(
        err.contains("`dragnet traverse` stopped on an I/O error") && err.contains("rerun"),
        "{err}"
    );
    let journal = std::fs::read_to_string(store.join("journal.jsonl")).unwrap();
    assert!(
        journal
            .lines()
            .any(|l| l.contains("\"stage_failed\"") && l.contains("\"traverse\"")),
        "no stage_failed event"
    );
    assert_eq!(std::fs::read_dir(store.join("tmp")).unwrap().count(), 0);
    let verify = util::run(&["verify", "--store", store.to_str().unwrap()], &[]);
    assert!(
        verify.status.success(),
        "{}",
        String::from_utf8_lossy(&verify.stdout)
    );
    let rerun = traverse(&store, &[]);
    util::assert_ok(&rerun);
    assert_eq!(util::json(&rerun)["artifact"].as_str().unwrap(), want);
}

/// `bench --from RUN --at T` times the step on a stored state of a run rather than on the
/// packing: every thread count starts from that state (so all end in the same state, which is
/// not the packing bench's), with the skin the scene asks for, and a run of another scene is
/// refused with the field named.
#[test]
fn bench_times_a_stored_state_of_a_run() {
    let dir = util::temp_dir("bench-from");
    let store = dir.join("s");
    let ran = util::run_tiny(&store);
    let run_id = ran["traverse"]["artifact"].as_str().unwrap().to_string();
    let tiny = util::root().join("data/scenes/tiny.toml");
    let bench = |extra: &[&str]| {
        let mut a = vec![
            "bench",
            tiny.to_str().unwrap(),
            "--store",
            store.to_str().unwrap(),
            "--steps",
            "50",
            "--warmup",
            "0",
            "--threads",
            "1,2",
            "--json",
        ];
        a.extend_from_slice(extra);
        util::run(&a, &[("DRAGNET_PARALLEL_TEST", "1")])
    };
    let from = bench(&["--from", &run_id[..12], "--at", "0.5"]);
    util::assert_ok(&from);
    let v = util::json(&from);
    assert!(v["from"].as_str().unwrap().contains(&run_id[..12]), "{v}");
    let states: Vec<&str> = v["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["final_state"].as_str().unwrap())
        .collect();
    assert_eq!(states.len(), 2);
    assert_eq!(
        states[0], states[1],
        "1 and 2 threads from the same stored state"
    );
    let packing = util::json(&bench(&[]));
    assert_ne!(
        packing["results"][0]["final_state"].as_str().unwrap(),
        states[0]
    );
    // The skin is performance only (not part of the run), so `--set integration.skin` is
    // timed from the stored state too: a skin of 10 nm rebuilds the list more often, to the
    // same state.
    let wide = util::json(&bench(&[
        "--from",
        &run_id[..12],
        "--at",
        "0.5",
        "--set",
        "integration.skin=1e-8",
    ]));
    assert_eq!(
        wide["results"][0]["final_state"].as_str().unwrap(),
        states[0]
    );
    assert_ne!(
        wide["results"][0]["rebuilds"], v["results"][0]["rebuilds"],
        "{wide} against {v}"
    );
    let other = bench(&["--from", &run_id[..12], "--at", "0.5", "--set", "seed=7"]);
    assert!(!other.status.success());
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(
        err.contains("not a traverse of this scene") && err.contains("seed"),
        "{err}"
    );
}
