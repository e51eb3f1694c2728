//! `dragnet pack SCENE`.

use clap::Args;

use super::{CliError, SceneArgs, StoreArgs, create_store, progress_line};
use dragnet::stages::pack;

/// Arguments of `pack`.
#[derive(Args, Debug)]
pub struct PackArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    store: StoreArgs,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs `pack`.
pub fn cmd_pack(args: PackArgs) -> Result<(), CliError> {
    let scene = args.scene.load()?;
    let store = create_store(&args.store)?;
    if let dragnet::scene::GrainSource::Explicit(list) = &scene.grains.source {
        progress_line(
            "pack",
            &format!(
                "the scene lists its {} grains: the packing is the list itself",
                list.len()
            ),
        );
    } else {
        let counts = pack::grain_counts(&scene);
        progress_line(
            "pack",
            &format!(
                "φ = {} target: {} small + {} large grains",
                scene.pack.phi, counts.small, counts.large
            ),
        );
    }
    let start = std::time::Instant::now();
    let mut report = |phase: &str, t: f64, ke: f64, stuck: f64| {
        progress_line(
            "pack",
            &format!(
                "{phase} t = {t:.3} s, kinetic energy {ke:.3e} J, stuck {:.1} %, wall {:.0} s",
                100.0 * stuck,
                start.elapsed().as_secs_f64()
            ),
        )
    };
    let out = pack::run(&store, &scene, &mut report)?;
    let r = &out.packing.report;
    if args.json {
        let v = serde_json::json!({
            "stage": "pack",
            "key": out.key,
            "artifact": out.artifact.hex(),
            "cached": out.cached,
            "phi": r.phi,
            "n_small": r.n_small,
            "n_large": r.n_large,
            "z_grains": r.z_grains,
            "z_all": r.z_all,
            "max_overlap": r.max_overlap,
            "kinetic_energy": r.kinetic_energy,
            "rotational_energy": r.rotational_energy,
            "settled": r.settled,
            "wall_s": start.elapsed().as_secs_f64(),
        });
        println!("{v}");
    } else {
        println!(
            "pack {}: packing {}\n  stage key {}\n  φ = {:.5}  N_s = {}  N_l = {}  Z = {:.3} (grain pairs; {:.3} with walls and intruder)\n  \
             largest overlap {:.3e} m  kinetic energy {:.3e} J (rotational {:.3e} J)  {}  \
             compression {:.3} s + relaxation {:.3} s",
            if out.cached { "cached" } else { "done" },
            out.artifact,
            out.key,
            r.phi,
            r.n_small,
            r.n_large,
            r.z_grains,
            r.z_all,
            r.max_overlap,
            r.kinetic_energy,
            r.rotational_energy,
            if r.settled {
                "settled"
            } else {
                "NOT settled (relax_max_time reached)"
            },
            r.compress_time,
            r.relax_time,
        );
    }
    Ok(())
}
