//! The time-step stability estimate for the Hertz contacts of a scene (PHYSICS.md §5.3).
//!
//! For a damped linear oscillator of frequency ω and damping ratio ζ, velocity Verlet is stable
//! for Δt < (2/ω)(√(1 + ζ²) − ζ). A Hertz contact stiffens with overlap, so the estimate is taken
//! at a large reference overlap, [`REFERENCE_OVERLAP`] × the smallest grain diameter (about 0.6 N
//! on a small–small contact). Both the normal mode (ω² = S_n/m*) and the tangential–rotational mode
//! of disks (effective inertia m*/3, ω² = 3 S_t/m*) are checked, for every class of contact the
//! scene has (grain–grain, grain–intruder, grain–wall); the smallest bound wins.

use crate::physics::contact::PairLaw;
use crate::scene::{GrainSource, IntruderMass, Scene};

/// Overlap at which the stiffness is evaluated, as a fraction of the smallest grain diameter.
pub const REFERENCE_OVERLAP: f64 = 0.05;

/// Stability bound of one contact class with effective radius `r_eff` and mass `m_eff`.
pub fn contact_dt_bound(law: &PairLaw, r_eff: f64, m_eff: f64, delta: f64) -> f64 {
    let c = law.coefficients(r_eff, m_eff, delta);
    let omega_n = (c.s_n / m_eff).sqrt();
    let omega_t = (3.0 * c.s_t / m_eff).sqrt();
    let zeta = 0.5 * law.damping_prefactor;
    let factor = (1.0 + zeta * zeta).sqrt() - zeta;
    2.0 / omega_n.max(omega_t) * factor
}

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
    let mut bound = contact_dt_bound(&gg, 0.5 * r, 0.5 * m, delta);
    if scene.cell.is_some_and(|c| c.walls) {
        let wm = scene.wall_material.elastic();
        let gw = PairLaw::new(
            gm,
            wm,
            c.grain_wall.restitution,
            c.grain_wall.friction,
            false,
        );
        bound = bound.min(contact_dt_bound(&gw, r, m, delta));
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
        let mi = intr.mass_kg(&scene.intruder_material);
        let m_eff = match intr.mass {
            IntruderMass::Reduced => m * mi / (m + mi),
            IntruderMass::Infinite => m,
        };
        bound = bound.min(contact_dt_bound(&gi, r * ri / (r + ri), m_eff, delta));
    }
    bound
}
