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

/// The tiny sweep started in the background (stdout dropped, stderr kept), to be stopped.
fn spawn_sweep(store: &std::path::Path, out: &std::path::Path) -> std::process::Child {
    Command::new(util::bin())
        .args([
            "sweep",
            &tiny_sweep(),
            "--store",
            store.to_str().unwrap(),
            "--out",
        ])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// `sweep --status --json` of the tiny sweep on `store`.
fn status(store: &std::path::Path) -> serde_json::Value {
    let out = util::run(
        &[
            "sweep",
            &tiny_sweep(),
            "--status",
            "--json",
            "--store",
            store.to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&out);
    util::json(&out)
}

/// Returns once the sweep on `store` is inside its first traverse (1–2 s long; the whole
/// tiny sweep takes ≈ 4 s on two cores), so that a stop lands mid-way on any machine.
fn inside_first_traverse(store: &std::path::Path) {
    let journal = store.join("journal.jsonl");
    let started = std::time::Instant::now();
    while !std::fs::read_to_string(&journal).is_ok_and(|j| j.contains(r#""stage":"traverse""#)) {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no traverse started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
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

/// Asserts that each of the `stages` stages on `store` finished once and none started again
/// after it had finished.
#[track_caller]
fn assert_each_stage_ran_once(store: &std::path::Path, stages: usize) {
    let (done, rerun) = finishes(store);
    assert_eq!(rerun, 0);
    assert!(
        done.values().all(|&n| n == 1),
        "a stage ran twice: {done:?}"
    );
    assert_eq!(done.len(), stages);
}

#[test]
fn killed_sweep_resumes_without_redoing_work() {
    let dir = util::temp_dir("sweep-kill");
    let out = sweep(&dir.join("ref"), &dir.join("ref-out"));
    util::assert_ok(&out);
    // Each point's progress line says where the sweep stands; the last, that all are done.
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        log.contains("4 of 4 points done, traverse work left ≈ 0 min"),
        "{log}"
    );
    let store = dir.join("killed");
    let mut child = spawn_sweep(&store, &dir.join("killed-out"));
    inside_first_traverse(&store);
    child.kill().unwrap();
    child.wait().unwrap();
    let (before, _) = finishes(&store);
    let out = sweep(&store, &dir.join("killed-out"));
    util::assert_ok(&out);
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
    // The journal folded once per key (what `--status` and the progress lines walk) says
    // what folding it for each key alone says, resumes and the kill's leftovers included.
    let st = Store::open(&store).unwrap();
    let all = dragnet::stages::Statuses::read(&st).unwrap();
    for key in after.keys() {
        let one = dragnet::stages::status(&st, key).unwrap();
        assert_eq!(format!("{:?}", all.get(key)), format!("{one:?}"), "{key}");
    }
    // 4 points share 2 packings (one per φ): 2 + 4 traverses + 4 analyses.
    assert_eq!(after.len(), 2 + 4 + 4, "{after:?}");
    for f in ["study.csv", "study.parquet"] {
        let a = std::fs::read(dir.join("ref-out").join(f)).unwrap();
        let b = std::fs::read(dir.join("killed-out").join(f)).unwrap();
        assert!(a == b, "{f} differs from the uninterrupted sweep's");
    }
    // The study's report page: its figures inline, and `report` rewrites the same page.
    let page = std::fs::read_to_string(dir.join("ref-out/report.html")).unwrap();
    let figures: Vec<_> = std::fs::read_dir(dir.join("ref-out"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    for f in &figures {
        let png = dragnet::output::html::base64(&std::fs::read(f).unwrap());
        assert!(page.contains(&png), "{f:?} is not inline in the report");
    }
    assert!(page.contains("Validation against the paper") && page.contains("Aggregate over seeds"));
    for run in std::fs::read_to_string(dir.join("ref-out/study.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').find(|c| c.len() == 64))
    {
        assert!(page.contains(run), "run {run} is not in the study report");
    }
    // A file with two more points than the store holds: `report` refuses it, `--partial`
    // writes a page of the four that finished, named as partial, in a folder of its own.
    let wider = sweep_file(
        &dir,
        "wider.toml",
        "[[group]]\nname = \"grid\"\nvary = { \"pack.phi\" = [0.76, 0.80, 0.78], \"basal.scale\" = [1.0, 0.1] }\n",
    );
    let report_wider = |extra: &[&str]| {
        let mut a = vec!["report", wider.to_str().unwrap()];
        a.extend_from_slice(extra);
        util::run(&a, &[])
    };
    let ref_store = dir.join("ref");
    let refused = report_wider(&["--store", ref_store.to_str().unwrap()]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--partial"));
    let partial_page = dir.join("partial/report.html");
    let out = report_wider(&[
        "--store",
        ref_store.to_str().unwrap(),
        "--partial",
        "--out",
        partial_page.to_str().unwrap(),
    ]);
    util::assert_ok(&out);
    let html = std::fs::read_to_string(&partial_page).unwrap();
    assert!(html.contains("partial: 4 of 6 points finished"));
    let rows = std::fs::read_to_string(dir.join("partial/study.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 4, "{rows}");
    let again = dir.join("again/report.html");
    let out = util::run(
        &[
            "report",
            &tiny_sweep(),
            "--out",
            again.to_str().unwrap(),
            "--store",
            dir.join("ref").to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&out);
    assert_eq!(std::fs::read_to_string(&again).unwrap(), page);
    // `--status` of the finished sweep: every point done, and a speed measured from its runs.
    let st = status(&dir.join("ref"));
    assert_eq!(st["done"], 4, "{st}");
    assert_eq!(st["hours_left"], 0.0);
    assert!(
        st["speed_basis"].as_str().unwrap().starts_with("measured"),
        "{st}"
    );
    assert!(st["ns_per_particle_step"].as_f64().unwrap() > 0.0);
    // Each done point names its run and analysis: those of the study's table.
    let csv = std::fs::read_to_string(dir.join("ref-out/study.csv")).unwrap();
    for p in st["points"].as_array().unwrap() {
        let run = p["run"].as_str().expect("a done point names its run");
        assert!(csv.contains(run), "run {run} of {p} is not in study.csv");
        assert_eq!(p["analysis"].as_str().map(str::len), Some(64), "{p}");
    }
    // The rate counts the points run at once: at most the sweep's 4 (one per core).
    let at_once = st["points_at_once"].as_f64().unwrap();
    assert!((1.0..=4.0 + 1e-9).contains(&at_once), "{st}");
}

/// A sweep stopped by a signal exits 130, and `--status` calls the stage it stopped
/// interrupted (it resumes from its checkpoint), not failed; the rerun finishes every point.
#[test]
fn signalled_sweep_is_interrupted_not_failed() {
    let dir = util::temp_dir("sweep-term");
    let store = dir.join("s");
    let work = |st: &serde_json::Value| st["particle_steps_left"].as_f64().unwrap();
    let all_work = work(&status(&store));
    let child = spawn_sweep(&store, &dir.join("out"));
    inside_first_traverse(&store);
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "the signal came after the end: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let st = status(&store);
    let stages: Vec<&str> = st["points"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| ["pack", "traverse", "analyze"].map(|k| p[k].as_str().unwrap()))
        .collect();
    assert!(stages.contains(&"interrupted"), "{st}");
    assert!(!stages.contains(&"failed"), "{st}");
    assert_eq!(st["failed"], 0, "{st}");
    // The signal wrote a checkpoint: the interrupted traverse counts only what it has left,
    // and says how far along its path it is.
    assert!(work(&st) < all_work, "{st}");
    let progress = |st: &serde_json::Value, state: &str| -> Vec<f64> {
        st["points"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["traverse"] == state)
            .map(|p| p["traverse_progress"].as_f64().unwrap())
            .collect()
    };
    let stopped = progress(&st, "interrupted");
    assert!(
        !stopped.is_empty() && stopped.iter().all(|&f| f > 0.0 && f < 1.0),
        "{st}"
    );
    assert!(progress(&st, "done").iter().all(|&f| f == 1.0), "{st}");
    util::assert_ok(&sweep(&store, &dir.join("out")));
    let end = status(&store);
    assert_eq!(end["done"], 4);
    assert_eq!(progress(&end, "done"), [1.0; 4], "{end}");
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
        util::assert_ok(&o);
    }
    assert_each_stage_ran_once(&store, 10);
    let v = util::run(&["verify", "--store", store.to_str().unwrap()], &[]);
    util::assert_ok(&v);
    assert_eq!(
        std::fs::read(dir.join("out0/study.csv")).unwrap(),
        std::fs::read(dir.join("out1/study.csv")).unwrap()
    );
    walls_take_what_the_base_cannot(&std::fs::read_to_string(dir.join("out0/study.csv")).unwrap());
}

/// `sweep --only` runs a subset under the whole sweep's stage keys: the subset's rows are the
/// whole sweep's rows for those points, and the whole sweep after it redoes none of the
/// subset's stages. A pattern that matches no point is bad input (exit 2) that names it and
/// touches no store.
#[test]
fn only_runs_a_subset_under_the_whole_sweeps_keys() {
    let dir = util::temp_dir("sweep-only");
    let (store, file) = (dir.join("s"), tiny_sweep());
    let sweep_with = |extra: &[&str]| {
        let mut args = vec!["sweep", file.as_str(), "--store", store.to_str().unwrap()];
        args.extend_from_slice(extra);
        util::run(&args, &[])
    };
    let bad = sweep_with(&["--only", "grid-*,nothing-*"]);
    assert_eq!(bad.status.code(), Some(2), "{bad:?}");
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("`--only` = nothing-*") && err.contains("grid-scale1.0-phi0.76-s1"),
        "{err}"
    );
    assert!(!store.exists(), "a refused sweep created its store");

    // φ = 0.80 at both basal factors: one packing, two traverses, two analyses.
    let sub = sweep_with(&["--only", "*-phi0.8-s1"]);
    util::assert_ok(&sub);
    let (done_sub, _) = finishes(&store);
    assert_eq!(done_sub.len(), 5, "{done_sub:?}");
    let sub_csv =
        std::fs::read_to_string(dir.join("dragnet-out/sweep-tiny-only-x-phi0.8-s1/study.csv"))
            .unwrap();
    let sub_rows: Vec<&str> = sub_csv.lines().skip(1).collect();
    assert_eq!(sub_rows.len(), 2, "{sub_csv}");
    let mut sub_labels: Vec<&str> = sub_rows
        .iter()
        .map(|r| r.split(',').next().unwrap())
        .collect();
    sub_labels.sort();
    assert_eq!(
        sub_labels,
        ["grid-scale0.1-phi0.8-s1", "grid-scale1.0-phi0.8-s1"],
        "{sub_csv}"
    );
    // The φ = 0.76 points have not run: their `--status` times them by the points that
    // have (the same file in the same store), not by the assumed reference speed.
    let st = sweep_with(&["--only", "*-phi0.76-*", "--status", "--json"]);
    util::assert_ok(&st);
    let st: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert_eq!(st["left"], 2, "{st}");
    let basis = st["speed_basis"].as_str().unwrap();
    assert!(
        basis.starts_with("measured: none of these points has checkpointed yet"),
        "{basis}"
    );
    let ns = st["ns_per_particle_step"].as_f64().unwrap();
    assert!(
        ns > 0.0 && ns != dragnet::study::progress::FALLBACK_NS,
        "{st}"
    );

    let whole = sweep_with(&["--out", dir.join("whole").to_str().unwrap()]);
    util::assert_ok(&whole);
    assert_each_stage_ran_once(&store, 10);
    let whole_csv = std::fs::read_to_string(dir.join("whole/study.csv")).unwrap();
    assert_eq!(whole_csv.lines().count(), 5, "{whole_csv}");
    assert_eq!(sub_csv.lines().next(), whole_csv.lines().next());
    for row in sub_rows {
        assert!(
            whole_csv.lines().any(|w| w == row),
            "{row} not in\n{whole_csv}"
        );
    }
}

/// The walls' share of `study.csv` against the grains' momentum balance: over the averaging
/// window the intruder's mean push equals the walls' mean load plus the basal friction on the
/// grains plus the grains' mean rate of momentum change. The base can hold at most
/// μ_s · scale · g · M, M the grains' mass (φ · L_x L_y · ρ · h, read from the tiny scene the
/// sweep runs), so |share − 1| ≤ μ_s scale g M / ⟨F_contact⟩ + 5 % (the momentum change and
/// the sampling of every 10th state). On the tiny scene's 2 φ × 2 basal points this pins the
/// share within 6–11 % of 1 where the drag is large (φ = 0.80), so a lost wall, a sign or a
/// ratio upside down fails it.
fn walls_take_what_the_base_cannot(csv: &str) {
    let text = std::fs::read_to_string(util::root().join("data/scenes/tiny.toml")).unwrap();
    let sc = util::scene(&text);
    let cell = sc.cell.expect("the tiny scene has a cell");
    let mass_per_phi = cell.lx * cell.ly * sc.grain_material.density * sc.grains.thickness;
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (phi, scale, fc, share) = (
        col("phi"),
        col("basal_scale"),
        col("fd_contact"),
        col("walls_share"),
    );
    let mut tight = 0;
    for line in lines {
        let f: Vec<f64> = line
            .split(',')
            .map(|v| v.parse().unwrap_or(f64::NAN))
            .collect();
        let mass = f[phi] * mass_per_phi;
        let base = sc.basal.mu_static * f[scale] * sc.basal.gravity * mass;
        let bound = base / f[fc] + 0.05;
        assert!(
            (f[share] - 1.0).abs() <= bound,
            "walls' share {} outside 1 ± {bound:.3}: {line}",
            f[share]
        );
        tight += usize::from(bound < 0.15);
    }
    assert_eq!(tight, 2, "the two φ = 0.80 points bound the share closely");
}

/// A sweep file in `dir` over the tiny scene with the given groups (TOML).
fn sweep_file(dir: &std::path::Path, name: &str, groups: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    let scene = util::root().join("data/scenes/tiny.toml");
    std::fs::write(
        &path,
        format!(
            "scene = {:?}\nseeds = [1]\n{groups}",
            scene.to_str().unwrap()
        ),
    )
    .unwrap();
    path
}

fn is_png(path: &std::path::Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG\r\n\x1a\n") && b.len() > 2000)
}

#[test]
fn a_one_key_group_gets_its_cross_run_figures_and_the_study_validation() {
    let dir = util::temp_dir("sweep-study");
    let file = sweep_file(
        &dir,
        "basal.toml",
        "[[group]]\nname = \"basal\"\nvary = { \"basal.scale\" = [1.0, 0.001] }\n\
         [[group]]\nname = \"speed\"\nvary = { \"traverse.v0\" = [0.02, 0.04] }\n",
    );
    let out = dir.join("out");
    let o = util::run(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--store",
            dir.join("s").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&o);
    // The tiny scene's own point (basal 100 %, V0 = 20 mm/s) is in both groups: run once,
    // tabled and drawn in both.
    for stem in [
        "basal-drag",
        "basal-reach",
        "basal-cavity",
        "speed-drag",
        "speed-reach",
        "speed-cavity",
    ] {
        assert!(is_png(&out.join(format!("{stem}.png"))), "{stem}.png");
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{stem}.svg");
    }
    // The snapshot panels of the basal group, two values side by side (Figs. 10 and 12); the
    // speed group is not a figure of the paper's and gets none.
    for stem in ["basal-fig10-networks", "basal-fig12-cavities"] {
        let png = out.join(format!("{stem}.png"));
        assert!(is_png(&png), "{stem}.png");
        let bytes = std::fs::read(&png).unwrap();
        let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let single = if stem.contains("networks") {
            1300
        } else {
            1000
        };
        assert_eq!(width, 2 * single, "{stem}: two panels in a row");
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.contains("basal.scale = 1 (seed 1)")
                && svg.contains("basal.scale = 0.001 (seed 1)"),
            "{stem}.svg"
        );
    }
    for stem in [
        "speed-fig10-networks",
        "speed-fig12-cavities",
        "basal-fig1d-cavities",
    ] {
        assert!(!out.join(format!("{stem}.png")).exists(), "{stem}.png");
    }
    let agg = std::fs::read_to_string(out.join("aggregate.csv")).unwrap();
    assert_eq!(agg.lines().count(), 5, "header + 2 × 2 points:\n{agg}");
    let st = Store::open(&dir.join("s")).unwrap();
    let traverses = st
        .journal()
        .read()
        .unwrap()
        .iter()
        .filter(|e| matches!(&e.event, Event::StageFinished { stage, .. } if stage == "traverse"))
        .count();
    assert_eq!(traverses, 3, "the shared point ran twice");
    let md = std::fs::read_to_string(out.join("validate.md")).unwrap();
    let row = |t: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {t} |")))
            .unwrap_or_else(|| panic!("row {t} in\n{md}"))
            .to_string()
    };
    // The basal group measures targets 24–26, the speed group 7; there is no φ group.
    for t in ["7", "24", "25", "26"] {
        assert!(!row(t).contains("not measured"), "{}", row(t));
    }
    for t in ["9", "10"] {
        assert!(row(t).contains("not measured"), "{}", row(t));
    }
    // What the study printed is what it wrote.
    assert!(String::from_utf8_lossy(&o.stdout).contains(&row("25")));
}

#[test]
fn tradeoff_compares_cheaper_variants_with_the_reference() {
    let dir = util::temp_dir("tradeoff");
    let out = dir.join("out");
    let trade = util::root().join("pipeline/tradeoff-tiny.toml");
    // Before anything ran: the work left counts each distinct traverse once. The cadence
    // variant only analyses the reference's runs differently, so the total is that of the
    // reference, dt and speed points (2 seeds each), computed here from the scenes.
    let o = util::run(
        &[
            "sweep",
            trade.to_str().unwrap(),
            "--status",
            "--json",
            "--store",
            dir.join("s").to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&o);
    let tiny = util::root().join("data/scenes/tiny.toml");
    let work = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let scene = dragnet::scene::load(&tiny, &sets).unwrap();
        let c = dragnet::stages::pack::grain_counts(&scene);
        dragnet::stages::traverse::Cadence::of(&scene).total as f64 * (c.small + c.large) as f64
    };
    let expected =
        2.0 * (work(&[]) + work(&["integration.dt=2.0e-5"]) + work(&["traverse.v0=0.04"]));
    let st = util::json(&o);
    assert_eq!(
        st["particle_steps_left"].as_f64().unwrap(),
        expected,
        "{st}"
    );
    let o = util::run(
        &[
            "tradeoff",
            trade.to_str().unwrap(),
            "--store",
            dir.join("s").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    util::assert_ok(&o);
    let csv = std::fs::read_to_string(out.join("trade.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let get = |group: &str, name: &str| -> f64 {
        rows.iter()
            .find(|r| r[col("group")] == group)
            .unwrap_or_else(|| panic!("{group} in\n{csv}"))[col(name)]
        .parse()
        .unwrap()
    };
    assert_eq!(rows.len(), 4, "reference + 3 variants:\n{csv}");
    assert_eq!(get("reference", "seeds"), 2.0);
    // Steps = distance / (V0 Δt): twice V0 or twice Δt is half the grain-steps.
    assert!((get("dt", "cost_steps") - 0.5).abs() < 1e-4);
    assert!((get("speed", "cost_steps") - 0.5).abs() < 1e-4);
    // A coarser snapshot cadence re-analyses the same runs: same traverse, and a drag that
    // comes from the every-step series, so not a bit of difference in ⟨F_D⟩.
    assert_eq!(get("cadence", "cost_steps"), 1.0);
    assert_eq!(get("cadence", "fd_total_rel_error"), 0.0);
    assert!(get("cadence", "z_all_rel_error").is_finite());
    // Two seeds: a seed-to-seed standard error for every quantity of every row.
    for g in ["reference", "dt", "speed", "cadence"] {
        assert!(get(g, "fd_total_se") > 0.0, "{g}");
        assert!(get(g, "z_all_se") > 0.0, "{g}");
    }
    let md = std::fs::read_to_string(out.join("trade.md")).unwrap();
    assert!(md.contains("| dt integration.dt="), "{md}");
    assert!(md.contains("| cadence analyze.snapshot_stride=2 |"), "{md}");
    assert!(
        md.contains("Cheapest variant") || md.contains("No variant"),
        "{md}"
    );
    assert!(is_png(&out.join("pareto.png")));
    assert!(out.join("trade.parquet").is_file());

    // A trade file without a reference is refused before anything is made.
    let bad = sweep_file(
        &dir,
        "noref.toml",
        "[[group]]\nname = \"dt\"\nvary = { \"integration.dt\" = [2e-5] }\n",
    );
    let o = util::run(
        &[
            "tradeoff",
            bad.to_str().unwrap(),
            "--store",
            dir.join("s2").to_str().unwrap(),
        ],
        &[],
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("reference"));
    assert!(
        !dir.join("s2").exists(),
        "a refused trade file made a store"
    );
    // So is an unknown analysis key, naming it.
    let bad = sweep_file(
        &dir,
        "badkey.toml",
        "[[group]]\nname = \"reference\"\nset = [\"analyze.snapshot_strde=2\"]\n",
    );
    let o = util::run(
        &[
            "tradeoff",
            bad.to_str().unwrap(),
            "--store",
            dir.join("s3").to_str().unwrap(),
        ],
        &[],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("analyze.snapshot_strde"), "{err}");
    assert!(!dir.join("s3").exists());
}

/// Stability at the extremes (issue: trade, item 2) on the tiny scene: φ = 0.83, basal factor
/// 0.1 % and 100 %, V0 = 10 mm/s and 0.1 mm/s, Δt at ½×, 1× and 2× the stability estimate.
/// Every point but the last ends with a finite state, an overlap below the smallest radius
/// and an energy budget closed within 1 % of the intruder's work at every sample once that
/// work is 5 % of its final value; 2× the estimate is stopped by the engine's own checks.
#[test]
fn extremes_close_the_energy_budget() {
    let dir = util::temp_dir("extremes");
    let file = util::root().join("pipeline/extremes-tiny.toml");
    let out = util::run(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--store",
            dir.join("s").to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the 2× Δt point must fail: {err}");
    assert!(
        err.contains("point dt-dt0.00006514-s1 failed") && err.contains("unstable"),
        "{err}"
    );
    assert_eq!(err.matches("failed: stage").count(), 1, "{err}");
    let table = std::fs::read_to_string(dir.join("out/study.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (label, end, max, overlap, work) = (
        col("label"),
        col("energy_residual_end"),
        col("energy_residual_max"),
        col("max_overlap"),
        col("work"),
    );
    let mut rows = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let num = |c: usize| cells[c].parse::<f64>().unwrap();
        let name = cells[label];
        assert!(num(work) > 0.0, "{name}: no work done");
        assert!(
            num(end).abs() < 0.01,
            "{name}: residual {} at the end",
            num(end)
        );
        assert!(
            num(max) < 0.01,
            "{name}: residual {} during the run",
            num(max)
        );
        // Smallest radius 2 mm: no grain passes through another.
        assert!(
            num(overlap).is_finite() && num(overlap) < 2e-3,
            "{name}: overlap {}",
            num(overlap)
        );
        rows += 1;
    }
    assert_eq!(rows, 7, "{table}");
}

/// A group's own `seeds` replace the file's for its points, and groups that share a name give
/// some values of their key other overrides while staying one table (the slow speeds of
/// `pipeline/paper.toml` on a shorter path); the base point reached from two groups runs once
/// per seed.
#[test]
fn group_seeds_and_same_name_groups_expand_as_written() {
    let dir = util::temp_dir("sweep-plan");
    let file = sweep_file(
        &dir,
        "plan.toml",
        "[[group]]\nname = \"base\"\nseeds = [1, 2, 3]\n\
         [[group]]\nname = \"speed\"\nvary = { \"traverse.v0\" = [0.03] }\n\
         [[group]]\nname = \"speed\"\nset = [\"traverse.distance=0.004\"]\n\
         vary = { \"traverse.v0\" = [0.01] }\n",
    );
    let o = util::run(&["sweep", file.to_str().unwrap(), "--plan", "--json"], &[]);
    util::assert_ok(&o);
    let v = util::json(&o);
    let points = v["points"].as_array().unwrap();
    let seeds = |group: &str| -> Vec<u64> {
        points
            .iter()
            .filter(|p| p["group"] == group)
            .map(|p| p["seed"].as_u64().unwrap())
            .collect()
    };
    assert_eq!(seeds("base"), [1, 2, 3], "{v}");
    assert_eq!(seeds("speed"), [1, 1], "{v}");
    let overrides = |v0: &str| -> Vec<String> {
        let p = points
            .iter()
            .find(|p| p["varied"]["traverse.v0"] == v0)
            .unwrap_or_else(|| panic!("no point at {v0}: {v}"));
        p["overrides"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| o.as_str().unwrap().to_string())
            .collect()
    };
    assert!(overrides("0.01").contains(&"traverse.distance=0.004".to_string()));
    assert!(
        !overrides("0.03")
            .iter()
            .any(|o| o.starts_with("traverse.distance"))
    );
    assert_eq!(points[0]["label"], "base-s1", "{v}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Every sweep file the repository ships plans: its scene resolves and every override names
/// a real key with an allowed value, so that a study documented in the README or in
/// data/validation cannot silently rot (a renamed key would otherwise surface only hours into
/// a run). The trade files also have their `reference` group.
#[test]
fn every_shipped_sweep_file_plans() {
    let dir = util::root().join("pipeline");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 8, "{files:?}");
    for f in &files {
        let o = util::run(&["sweep", f.to_str().unwrap(), "--plan", "--json"], &[]);
        assert!(
            o.status.success(),
            "{}: {}",
            f.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let v = util::json(&o);
        let points = v["points"].as_array().unwrap();
        assert!(!points.is_empty(), "{}: no points", f.display());
        let name = f.file_name().unwrap().to_str().unwrap();
        if name.starts_with("tradeoff") || name == "equivalence.toml" {
            assert!(
                points.iter().any(|p| p["group"] == "reference"),
                "{}: a trade file without a reference group",
                f.display()
            );
        }
    }
}
