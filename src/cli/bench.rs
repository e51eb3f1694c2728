//! `dragnet bench SCENE`: ns per particle-step of the traverse step on the scene's packing, at
//! several thread counts, each from the same restored state.

use clap::Args;

use super::{CliError, SceneArgs, StoreArgs, create_store, progress_line};
use dragnet::physics::model;
use dragnet::stages::pack;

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
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs the benchmark.
pub fn cmd_bench(args: BenchArgs) -> Result<(), CliError> {
    let scene = args.scene.load()?;
    let store = create_store(&args.store)?;
    let packed = pack::run(&store, &scene, &mut |_, _, _, _| {})?;
    let n = packed.packing.bodies.len();
    let mut rows = Vec::new();
    for &threads in &args.threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| CliError::Other(e.to_string()))?;
        let (secs, z, rebuilds, hash) = pool.install(|| {
            let mut w = model::traverse_world(&scene, &packed.packing);
            for _ in 0..args.warmup {
                w.step();
            }
            let r0 = w.rebuilds;
            let t = std::time::Instant::now();
            for _ in 0..args.steps {
                w.step();
            }
            let secs = t.elapsed().as_secs_f64();
            let (gg, gi, gw) = w.contact_counts();
            let z = (2 * gg + gi + gw) as f64 / n as f64;
            progress_line(
                "bench",
                &format!("{} listed pairs, {gg} touching", w.listed_pairs()),
            );
            let state = dragnet::store::Store::canonical_bytes("state", &w.dyn_state());
            (
                secs,
                z,
                w.rebuilds - r0,
                dragnet::store::ObjectId::of(&state),
            )
        });
        let ns = secs * 1e9 / (args.steps as f64 * n as f64);
        progress_line(
            "bench",
            &format!(
                "{threads} thread(s): {ns:.1} ns/particle-step, {:.0} steps/s, Z = {z:.2}, {rebuilds} rebuilds, state {}",
                args.steps as f64 / secs,
                &hash.hex()[..12]
            ),
        );
        rows.push(serde_json::json!({
            "threads": threads, "ns_per_particle_step": ns, "steps_per_s": args.steps as f64 / secs,
            "z": z, "rebuilds": rebuilds, "final_state": hash.hex(),
        }));
    }
    let v = serde_json::json!({
        "stage": "bench", "grains": n, "steps": args.steps, "packing": packed.artifact.hex(),
        "results": rows,
    });
    if args.json {
        println!("{v}");
    } else {
        println!("{}", serde_json::to_string_pretty(&v).expect("serialises"));
    }
    Ok(())
}
