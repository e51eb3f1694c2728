//! The largest stable Δt of a scene: the bounds of [`crate::physics::stability`] evaluated for
//! every class of contact the scene has (grain–grain, grain–wall, grain–intruder), at the
//! smallest grain; the smallest bound wins (DECISIONS.md D15).

use super::{GrainSource, Scene};
use crate::physics::contact::PairLaw;
use crate::physics::stability::{REFERENCE_OVERLAP, packed_dt_bound};

/// The largest stable Δt estimated for `scene` (s).
pub fn critical_dt(scene: &Scene) -> f64 {
    let (d, h) = match &scene.grains.source {
        GrainSource::Packed => (scene.grains.small_diameter, scene.grains.thickness),
        GrainSource::Explicit(list) if !list.is_empty() => list
            .iter()
            .map(|g| (g.diameter, g.thickness))
            .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a }),
        GrainSource::Explicit(_) => return f64::INFINITY,
    };
    let r = 0.5 * d;
    let m = scene.grain_material.density * std::f64::consts::PI * r * r * h;
    let delta = REFERENCE_OVERLAP * d;
    let c = &scene.contact;
    let gm = scene.grain_material.elastic();
    let gg = PairLaw::new(
        gm,
        gm,
        c.grain_grain.restitution,
        c.grain_grain.friction,
        false,
    );
    let mut bound = packed_dt_bound(&gg, 0.5 * r, m, delta);
    if scene.cell.is_some_and(|c| c.walls) {
        let wm = scene.wall_material.elastic();
        let gw = PairLaw::new(
            gm,
            wm,
            c.grain_wall.restitution,
            c.grain_wall.friction,
            false,
        );
        bound = bound.min(packed_dt_bound(&gw, r, m, delta));
    }
    if let Some(intr) = scene.intruder {
        let im = scene.intruder_material.elastic();
        let gi = PairLaw::new(
            gm,
            im,
            c.grain_intruder.restitution,
            c.grain_intruder.friction,
            false,
        );
        let ri = 0.5 * intr.diameter;
        // The grain's mass, not the reduced one: the intruder is kinematic (docs/PHYSICS.md §3.5),
        // and the collective modes involve the grain's inertia only.
        bound = bound.min(packed_dt_bound(&gi, r * ri / (r + ri), m, delta));
    }
    bound
}
