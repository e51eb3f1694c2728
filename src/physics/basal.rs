//! Basal (bottom-plate) friction with static and dynamic coefficients and a threshold speed
//! (paper §II; PHYSICS.md §4). Applied as a post-force modifier on the half-step velocity
//! (§4.2), exactly where a LIGGGHTS fix adds its force.

use serde::{Deserialize, Serialize};

/// Which reading of the paper's rule is used (PHYSICS.md §4.3–4.4, §9 item 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BasalVariant {
    /// Coulomb stick (Variant B, default): a slow grain sticks while the resultant of the other
    /// forces is within μ_s m g and breaks away when it exceeds it.
    CoulombStick,
    /// The paper's sentence taken literally (Variant A): a slow grain gets −μ_s m g û and its
    /// velocity is zeroed, whatever the other forces; Δt-dependent.
    Literal,
}

impl BasalVariant {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            BasalVariant::CoulombStick => "coulomb-stick",
            BasalVariant::Literal => "literal",
        }
    }
}

/// Per-grain basal thresholds, precomputed from the mass: μ m g for each regime (N).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BasalGrain {
    /// Static capacity μ_s m g (N).
    pub static_force: f64,
    /// Dynamic friction magnitude μ_d m g (N).
    pub dynamic_force: f64,
}

/// What the basal rule decided for one grain in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasalOutcome {
    /// Basal force F_b (N).
    pub force: [f64; 2],
    /// Whether the half-step velocity must be set to zero.
    pub zero_velocity: bool,
    /// The grain's `stuck` flag after this step.
    pub stuck: bool,
}

/// Applies the basal rule to a grain with half-step velocity `u` and in-plane contact force
/// resultant `f_contact` (PHYSICS.md §4.3 for [`BasalVariant::CoulombStick`], §4.4 for
/// [`BasalVariant::Literal`]); `v_threshold` is v'.
#[inline(always)]
pub fn basal_friction(
    variant: BasalVariant,
    grain: BasalGrain,
    v_threshold: f64,
    u: [f64; 2],
    f_contact: [f64; 2],
) -> BasalOutcome {
    let speed2 = u[0] * u[0] + u[1] * u[1];
    if speed2 > v_threshold * v_threshold {
        // Branch 1: dynamic friction against the velocity.
        let inv = grain.dynamic_force / speed2.sqrt();
        return BasalOutcome {
            force: [-u[0] * inv, -u[1] * inv],
            zero_velocity: false,
            stuck: false,
        };
    }
    match variant {
        BasalVariant::CoulombStick => {
            let f2 = f_contact[0] * f_contact[0] + f_contact[1] * f_contact[1];
            if f2 <= grain.static_force * grain.static_force {
                // 2(a): sticks; the basal force balances the others exactly.
                BasalOutcome {
                    force: [-f_contact[0], -f_contact[1]],
                    zero_velocity: true,
                    stuck: true,
                }
            } else {
                // 2(b): breakaway or slow sliding, dynamic friction along û (or along the
                // applied force when the grain is at rest).
                let (dx, dy, norm2) = if speed2 > 0.0 {
                    (u[0], u[1], speed2)
                } else {
                    (f_contact[0], f_contact[1], f2)
                };
                let inv = grain.dynamic_force / norm2.sqrt();
                BasalOutcome {
                    force: [-dx * inv, -dy * inv],
                    zero_velocity: false,
                    stuck: false,
                }
            }
        }
        BasalVariant::Literal => {
            let force = if speed2 > 0.0 {
                let inv = grain.static_force / speed2.sqrt();
                [-u[0] * inv, -u[1] * inv]
            } else {
                [0.0, 0.0]
            };
            BasalOutcome {
                force,
                zero_velocity: true,
                stuck: true,
            }
        }
    }
}
