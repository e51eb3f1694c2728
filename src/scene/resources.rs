//! What a scene would cost, estimated before anything is allocated: a scene above
//! `integration.max_grains` or `integration.max_steps` is refused with the estimate.

use super::*;

/// Grains above which a scene is refused unless `integration.max_grains` allows it: 10⁶ grains
/// need ≈ 1 GB and ≈ 30 ms per step on this project's 2-core reference machine.
pub const DEFAULT_MAX_GRAINS: f64 = 1e6;
/// Steps of one stage above which a scene is refused unless `integration.max_steps` allows it
/// (the paper's slowest point, V0 = 0.1 mm/s at Δt = 3.2 µs, is 10⁹ steps).
pub const DEFAULT_MAX_STEPS: f64 = 1e10;
/// Bytes per grain of a running stage (engine arrays, neighbour lists, one checkpoint in
/// flight), rounded up from the measured 24.5 MB peak for 7 925 grains.
const BYTES_PER_GRAIN: f64 = 3100.0;
/// Cost of one grain-step (s) for the estimate: the measured 28.5 ns on 2 threads, rounded.
const SECONDS_PER_GRAIN_STEP: f64 = 30e-9;

/// A resource refusal: placed as the estimate, not at a line (no single key causes it).
fn resource(field: &str, value: String, allowed: String) -> SceneError {
    SceneError::Invalid {
        at: "resource estimate".into(),
        field: field.into(),
        value,
        allowed,
    }
}

/// Refuses a scene whose grain count or step count is above its bound, with the estimate of
/// memory and time that a user needs to decide whether to raise the bound.
pub(super) fn check_resources(
    scene: &Scene,
    max_grains: f64,
    max_steps: f64,
) -> Result<(), SceneError> {
    let grains = match &scene.grains.source {
        GrainSource::Packed => {
            let c = grain_counts(scene);
            c.small as f64 + c.large as f64
        }
        GrainSource::Explicit(list) => list.len() as f64,
    };
    let steps = scene.traverse.distance / (scene.traverse.v0 * scene.integration.dt);
    // The pack stage: the walls travel from the insertion square, L √(φ/φ0) wide, to the
    // cell at wall_speed (either protocol), then at most relax_max_time of relaxation.
    let pack_steps = match (&scene.grains.source, scene.cell) {
        (GrainSource::Packed, Some(c)) => {
            let travel =
                0.5 * c.lx.max(c.ly) * ((scene.pack.phi / scene.pack.phi_initial).sqrt() - 1.0);
            (travel.max(0.0) / scene.pack.wall_speed + scene.pack.relax_max_time) / scene.pack.dt
        }
        _ => 0.0,
    };
    let approx = |v: f64| {
        if v < 1e6 {
            format!("{v:.0}")
        } else {
            format!("{v:.2e}")
        }
    };
    let estimate = |steps: f64| {
        let hours = grains * steps * SECONDS_PER_GRAIN_STEP / 3600.0;
        format!(
            "{} grains, ≈ {} of memory, {} steps, ≈ {} h at 30 ns per grain-step",
            approx(grains),
            if grains * BYTES_PER_GRAIN >= 1e9 {
                format!("{:.1} GB", grains * BYTES_PER_GRAIN / 1e9)
            } else {
                format!("{:.0} MB", grains * BYTES_PER_GRAIN / 1e6)
            },
            approx(steps),
            approx(hours)
        )
    };
    if grains > max_grains {
        return Err(resource(
            "integration.max_grains",
            show_number(max_grains),
            format!(
                "the scene would hold {}; set integration.max_grains to at least {} to run it",
                estimate(steps),
                approx(grains)
            ),
        ));
    }
    if pack_steps > max_steps {
        return Err(resource(
            "integration.max_steps",
            show_number(max_steps),
            format!(
                "packing would take {} (compression at pack.wall_speed, then up to \
                 pack.relax_max_time); set integration.max_steps to at least {} to run it",
                estimate(pack_steps),
                approx(pack_steps.ceil())
            ),
        ));
    }
    if steps > max_steps {
        return Err(resource(
            "integration.max_steps",
            show_number(max_steps),
            format!(
                "the traverse would take {}; set integration.max_steps to at least {} to run it",
                estimate(steps),
                approx(steps.ceil())
            ),
        ));
    }
    Ok(())
}
