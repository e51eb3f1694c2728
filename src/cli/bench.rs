//! `dragnet bench SCENE`: ns per particle-step of the traverse step on the scene's packing, at
//! several thread counts, each from the same restored state; with `--scale`, also on cells
//! that many times wider and taller built from that packing ([`scaling`]).

use clap::Args;

use super::{CliError, SceneArgs, StoreArgs, create_store, progress_line};
use dragnet::artifact::Run;
use dragnet::output::figures::{self, ErrorSeries};
use dragnet::stages::{pack, traverse};
use dragnet::store::{Store, Stored};
use dragnet::study::bench::StepTiming;
use dragnet::study::scaling;

/// Arguments of `bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    store: StoreArgs,
    /// Timed steps per thread count.
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
    /// Untimed steps before timing.
    #[arg(long, default_value_t = 500)]
    warmup: u64,
    /// Thread counts to time.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Linear sizes of the cell to time, relative to the scene's: an integer s ≥ 1 tiles the
    /// packing s × s (s² times the grains), a fraction 0 < s < 1 keeps the grains inside the
    /// central s × s of the cell. The grain count per particle-step is each cell's own.
    #[arg(long, value_delimiter = ',', default_value = "1")]
    scale: Vec<f64>,
    /// Timed blocks of `--steps` steps per case, one after the other: the figure is their
    /// mean, with the standard error and the fastest block beside it (this VM's speed varies).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    /// Also draw ns per particle-step against the grain count, one line per thread count, to
    /// STEM.png and STEM.svg.
    #[arg(long, value_name = "STEM")]
    plot: Option<std::path::PathBuf>,
    /// Time the step on a stored state of this run (an id, a unique prefix or a stage key)
    /// instead of on the scene's packing: a traversed state has more contacts than the
    /// packing (Z = 2.23 against 1.97 over the cell at t = 60 s of the paper's base case), and
    /// the step costs accordingly.
    /// The run must be a traverse of SCENE with these `--set`s (any distance).
    #[arg(long, value_name = "RUN", requires = "at")]
    from: Option<String>,
    /// With `--from`: the run's stored state closest to this time (s).
    #[arg(long, value_name = "T", requires = "from")]
    at: Option<f64>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// The stored state of `run` closest to time `at`, as a world, after checking that the run
/// is a traverse of `scene` (up to its distance).
fn stored_world(
    store: &Store,
    scene: &dragnet::scene::Scene,
    run: &str,
    at: f64,
) -> Result<(String, dragnet::physics::world::World), CliError> {
    let id = store.resolve(run)?;
    let (kind, _) = store.read_raw(&id)?;
    if kind != Run::KIND {
        return Err(CliError::Usage(format!(
            "--from {run}: object {} is a `{kind}`, not a `{}`",
            &id.hex()[..12],
            Run::KIND
        )));
    }
    let run_obj: Run = store.load(&id)?;
    let mut mine = traverse::canonical_scene(scene);
    mine.traverse.distance = run_obj.scene.traverse.distance;
    if mine != run_obj.scene {
        let a = serde_json::to_value(&mine).expect("serialises");
        let b = serde_json::to_value(&run_obj.scene).expect("serialises");
        let mut differ = Vec::new();
        for (section, va) in a.as_object().into_iter().flatten() {
            let vb = &b[section];
            match (va.as_object(), vb.as_object()) {
                (Some(oa), Some(ob)) => {
                    for (k, x) in oa {
                        if ob.get(k) != Some(x) {
                            differ.push(format!(
                                "{section}.{k} = {} in the run, {x} here",
                                ob.get(k).unwrap_or(&serde_json::Value::Null)
                            ));
                        }
                    }
                }
                _ if va != vb => differ.push(format!("{section} = {vb} in the run, {va} here")),
                _ => {}
            }
        }
        return Err(CliError::Usage(format!(
            "--from {run}: the run is not a traverse of this scene: {}; pass the scene file and \
             the --set values it was run with",
            differ.join("; ")
        )));
    }
    let snap = run_obj
        .snapshot_near(at)
        .ok_or_else(|| CliError::Usage(format!("--from {run}: the run stored no states")))?;
    let label = format!(
        "run {}, stored state at t = {:.3} s (step {})",
        &id.hex()[..12],
        snap.t,
        snap.step
    );
    let mut world = traverse::world_at(store, &run_obj, snap)?;
    // The skin and the ledger's switch are not part of the stored run (D9, D32): time the
    // ones this scene asks for.
    world.skin = scene.integration.skin;
    world.energy_ledger = scene.integration.energy_ledger;
    world.invalidate_neighbours();
    Ok((label, world))
}

/// The packing of a cell `scale` times the scene's, or an error naming the value.
fn scaled(
    packing: &dragnet::artifact::Packing,
    scale: f64,
) -> Result<dragnet::artifact::Packing, CliError> {
    let allowed = "an integer ≥ 1 (tiles) or a fraction in (0, 1) (a central crop)";
    if packing.walls.is_none() && scale != 1.0 {
        return Err(CliError::Usage(format!(
            "--scale {scale}: the scene has no walled cell to tile or crop"
        )));
    }
    if scale >= 1.0 && scale.fract() == 0.0 && scale <= 64.0 {
        Ok(if scale == 1.0 {
            packing.clone()
        } else {
            scaling::tile(packing, scale as usize)
        })
    } else if scale > 0.0 && scale < 1.0 {
        Ok(scaling::crop(packing, scale))
    } else {
        Err(CliError::Usage(format!(
            "--scale {scale}: not allowed; use {allowed} (at most 64)"
        )))
    }
}

/// Runs the benchmark.
pub fn cmd_bench(args: BenchArgs) -> Result<(), CliError> {
    let scene = args.scene.load()?;
    let store = create_store(&args.store)?;
    let packed = pack::run(&store, &scene, &mut |_, _, _, _| {})?;
    let mut from_label = None;
    let mut stored = None;
    if let (Some(run), Some(at)) = (&args.from, args.at) {
        if args.scale != [1.0] {
            return Err(CliError::Usage(
                "--from times a stored state as it is: --scale must be 1".into(),
            ));
        }
        // Check the run (and load its state) before timing anything.
        let (label, w) = stored_world(&store, &scene, run, at)?;
        progress_line("bench", &format!("timing the {label}"));
        from_label = Some(label);
        stored = Some(w);
    }
    // Check every scale before timing any.
    let packings = args
        .scale
        .iter()
        .map(|&s| scaled(&packed.packing, s).map(|p| (s, p)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut rows = Vec::new();
    // (threads, grains, mean ns, its standard error) of each case, for the plot.
    let mut points: Vec<(usize, f64, f64, f64)> = Vec::new();
    for (scale, packing) in &packings {
        let n = packing.bodies.len();
        for &threads in &args.threads {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| CliError::Other(e.to_string()))?;
            // Every thread count starts from the same state.
            let timing = pool.install(|| match &stored {
                Some(w) => dragnet::study::bench::time_world(
                    w.clone(),
                    args.warmup,
                    args.repeat,
                    args.steps,
                ),
                None => dragnet::study::bench::time_steps(
                    &scene,
                    packing,
                    args.warmup,
                    args.repeat,
                    args.steps,
                ),
            });
            progress_line(
                "bench",
                &format!(
                    "{} listed pairs, {} touching; contact lanes: {}",
                    timing.listed_pairs,
                    timing.touching,
                    dragnet::physics::lanes::lanes_in_use()
                ),
            );
            let StepTiming {
                blocks,
                z,
                rebuilds,
                trigger_checks,
                final_state: hash,
                ..
            } = timing;
            let per = |secs: f64| secs * 1e9 / (args.steps as f64 * n as f64);
            let ns: Vec<f64> = blocks.iter().map(|&s| per(s)).collect();
            let k = ns.len() as f64;
            let mean = ns.iter().sum::<f64>() / k;
            let se = if ns.len() > 1 {
                (ns.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1.0) / k).sqrt()
            } else {
                0.0
            };
            let fastest = ns.iter().copied().fold(f64::INFINITY, f64::min);
            progress_line(
                "bench",
                &format!(
                    "scale {scale}, {n} grains, {threads} thread(s): {mean:.1} ± {se:.1} ns/particle-step (fastest {fastest:.1}), {:.0} steps/s, Z = {z:.2}, {rebuilds} rebuilds ({trigger_checks} checks), state {}",
                    1e9 / (mean * n as f64),
                    &hash.hex()[..12]
                ),
            );
            points.push((threads, n as f64, mean, se));
            rows.push(serde_json::json!({
                "scale": scale, "grains": n, "threads": threads, "ns_per_particle_step": mean,
                "ns_se": se, "ns_fastest": fastest, "blocks": ns.len(),
                "steps_per_s": 1e9 / (mean * n as f64), "z": z, "rebuilds": rebuilds, "trigger_checks": trigger_checks,
                "final_state": hash.hex(),
            }));
        }
    }
    if let Some(stem) = &args.plot {
        let series: Vec<ErrorSeries> = args
            .threads
            .iter()
            .map(|&t| ErrorSeries {
                joined: true,
                label: format!("{t} thread(s)"),
                points: points
                    .iter()
                    .filter(|p| p.0 == t)
                    .map(|&(_, grains, mean, se)| (grains, mean, se))
                    .collect(),
            })
            .collect();
        figures::points_chart(
            stem,
            "Cost of a step per grain",
            ("grains", "ns per particle-step"),
            &series,
            true,
            &[],
        )?;
    }
    let v = serde_json::json!({
        "stage": "bench", "grains": packed.packing.bodies.len(), "steps": args.steps, "packing": packed.artifact.hex(),
        "from": from_label, "lanes": dragnet::physics::lanes::lanes_in_use(), "results": rows,
    });
    if args.json {
        println!("{v}");
    } else {
        println!("{}", serde_json::to_string_pretty(&v).expect("serialises"));
    }
    Ok(())
}
