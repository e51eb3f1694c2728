//! Basal (bottom-plate) friction with static and dynamic coefficients and a threshold speed
//! (paper §II; docs/PHYSICS.md §4). Applied as a post-force modifier on the half-step velocity
//! (§4.2), exactly where a LIGGGHTS fix adds its force.

use serde::{Deserialize, Serialize};

use crate::physics::lanes::Lanes;

/// Which reading of the paper's rule is used (docs/PHYSICS.md §4, DECISIONS.md D17, D21).
///
/// New variants go at the end: the scene's canonical encoding (and so every artefact id)
/// carries the variant's index and name, and the unit variants must keep theirs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BasalVariant {
    /// Coulomb stick (Variant B): a slow grain sticks while the resultant of the other
    /// forces is within μ_s m g and breaks away when it exceeds it.
    CoulombStick,
    /// The paper's sentence taken literally (Variant A): a slow grain gets −μ_s m g û and its
    /// velocity is zeroed, whatever the other forces; Δt-dependent.
    Literal,
    /// The default (D22): the literal rule's physics at step Δt_ref, written so that it does
    /// not depend on the integrator's Δt (D21): a slow grain sticks while |F_c| ≤ μ_s m g, creeps
    /// with the overdamped velocity w = Δt_ref (|F_c| − μ_s m g)/m along F_c while w ≤ v', and
    /// breaks away (dynamic friction, free motion) when w > v', i.e. when
    /// |F_c| > μ_s m g + m v'/Δt_ref.
    Regularized {
        /// Δt_ref (s): the literal rule's step whose hold and creep this reproduces.
        reference_dt: f64,
    },
    /// The literal rule's mean creep at Δt_ref at every load (DECISIONS.md D28): a slow grain
    /// creeps at w = Δt_ref max(|F_c|/2, |F_c| − μ_s m g)/m along F_c and breaks away when
    /// w > v'. Up to 2 μ_s m g the literal rule's basal force chatters in a two-step cycle
    /// either side of F_c, whose mean drift is Δt |F_c|/(2m); above, its steady drift
    /// Δt (|F_c| − μ_s m g)/m (the one [`BasalVariant::Regularized`] uses at every load above
    /// μ_s m g) is the stable one. So no loaded grain is ever held exactly: a region the
    /// intruder does not reach still relaxes, as in the paper's code, where `regularized`
    /// freezes it bit for bit.
    LiteralMean {
        /// Δt_ref (s), as for [`BasalVariant::Regularized`].
        reference_dt: f64,
    },
}

impl BasalVariant {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            BasalVariant::CoulombStick => "coulomb-stick",
            BasalVariant::Literal => "literal",
            BasalVariant::Regularized { .. } => "regularized",
            BasalVariant::LiteralMean { .. } => "literal-mean",
        }
    }
}

/// Per-grain basal thresholds, precomputed from the mass: μ m g for each regime (N). In this
/// order (`repr(C)`), as [`crate::physics::world::GrainProps`] holds them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct BasalGrain {
    /// Static capacity μ_s m g (N).
    pub static_force: f64,
    /// Dynamic friction magnitude μ_d m g (N).
    pub dynamic_force: f64,
}

/// What the basal rule decided for one grain in one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BasalOutcome {
    /// Basal force F_b (N).
    pub force: [f64; 2],
    /// The half-step velocity the grain must take instead of its own (zero for a grain the
    /// rule stops, the creep velocity w for [`BasalVariant::Regularized`]); `None` to keep it.
    pub set_velocity: Option<[f64; 2]>,
    /// The grain's `stuck` flag after this step.
    pub stuck: bool,
}

/// Applies the basal rule to a grain with half-step velocity `u` and in-plane contact force
/// resultant `f_contact` (docs/PHYSICS.md §4.3 for [`BasalVariant::CoulombStick`], §4.4 for
/// [`BasalVariant::Literal`], D21 for [`BasalVariant::Regularized`], D28 for
/// [`BasalVariant::LiteralMean`]); `v_threshold` is v' and
/// `inv_mass` the grain's 1/m.
#[inline(always)]
pub fn basal_friction(
    variant: BasalVariant,
    grain: BasalGrain,
    v_threshold: f64,
    inv_mass: f64,
    u: [f64; 2],
    f_contact: [f64; 2],
) -> BasalOutcome {
    let speed2 = u[0] * u[0] + u[1] * u[1];
    if speed2 > v_threshold * v_threshold {
        // Branch 1: dynamic friction against the velocity.
        let inv = grain.dynamic_force / speed2.sqrt();
        return BasalOutcome {
            force: [-u[0] * inv, -u[1] * inv],
            set_velocity: None,
            stuck: false,
        };
    }
    let f2 = f_contact[0] * f_contact[0] + f_contact[1] * f_contact[1];
    match variant {
        BasalVariant::CoulombStick => {
            if f2 <= grain.static_force * grain.static_force {
                stick(f_contact)
            } else {
                breakaway(grain, u, speed2, f_contact, f2)
            }
        }
        BasalVariant::Regularized { reference_dt } => {
            if f2 <= grain.static_force * grain.static_force {
                return stick(f_contact);
            }
            // The literal rule at step Δt_ref zeroes the grain's velocity each step, so its
            // next drift velocity is Δt_ref (F_c + F_b)/m with F_b = −μ_s m g û: in steady
            // creep, w = Δt_ref (|F_c| − μ_s m g)/m along F_c. Setting the velocity to w with
            // the net force zero (F_b = −F_c) makes the next drift exactly w at any Δt, and
            // the grain leaves the slow branch where the literal rule's does, at w > v'.
            let f = f2.sqrt();
            let creep = reference_dt * (f - grain.static_force) * inv_mass;
            creep_or_breakaway(grain, u, speed2, f_contact, f2, f, creep, v_threshold)
        }
        BasalVariant::LiteralMean { reference_dt } => {
            if f2 == 0.0 {
                return stick(f_contact);
            }
            // The literal rule's mean drift (D28): up to 2 μ_s m g its basal force chatters
            // in a two-step cycle at cos θ = |F_c|/(2 μ_s m g) either side of F_c, and the
            // grain creeps on average at Δt_ref |F_c|/(2m); above, its steady drift
            // Δt_ref (|F_c| − μ_s m g)/m is the stable one. The two meet at 2 μ_s m g. The
            // grain takes w with the net force zero, so the next drift is exactly w at any Δt.
            let f = f2.sqrt();
            let creep = reference_dt * (0.5 * f).max(f - grain.static_force) * inv_mass;
            creep_or_breakaway(grain, u, speed2, f_contact, f2, f, creep, v_threshold)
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
                set_velocity: Some([0.0; 2]),
                stuck: true,
            }
        }
    }
}

/// The inputs of [`literal_mean_x4`] for four grains, lane k from grain k: what
/// [`basal_friction`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BasalRows {
    /// Half-step velocities u, x and y (m/s).
    pub u: [[f64; 4]; 2],
    /// The other forces' resultant F_c, x and y (N).
    pub f_contact: [[f64; 4]; 2],
    /// μ_s m g (N).
    pub static_force: [f64; 4],
    /// μ_d m g (N).
    pub dynamic_force: [f64; 4],
    /// 1/m (1/kg).
    pub inv_mass: [f64; 4],
}

/// [`basal_friction`] under [`BasalVariant::LiteralMean`] for four grains at once, in lanes
/// `L`: every branch computed for every lane and the outcome selected, with the scalar
/// rule's operations in its order, so each lane's outcome is the scalar one bit for bit for
/// any inputs that are not NaN (`tests/physics.rs`). A grain that creeps or sticks and one
/// that slides cost the same, two square roots and two divisions per four grains, and no
/// branch on a grain's state is mispredicted.
#[inline(always)]
pub fn literal_mean_x4<L: Lanes>(
    isa: L::Isa,
    reference_dt: f64,
    v_threshold: f64,
    rows: &BasalRows,
) -> [BasalOutcome; 4] {
    let load = |a: [f64; 4]| L::from_array(isa, a);
    let lanes = BasalLanes {
        u: [load(rows.u[0]), load(rows.u[1])],
        f_contact: [load(rows.f_contact[0]), load(rows.f_contact[1])],
        static_force: load(rows.static_force),
        dynamic_force: load(rows.dynamic_force),
        inv_mass: load(rows.inv_mass),
    };
    literal_mean_in_lanes(isa, reference_dt, v_threshold, &lanes)
}

/// [`BasalRows`] in lanes.
#[derive(Debug, Clone, Copy)]
pub struct BasalLanes<L> {
    /// Half-step velocities u, x and y (m/s).
    pub u: [L; 2],
    /// The other forces' resultant F_c, x and y (N).
    pub f_contact: [L; 2],
    /// μ_s m g (N).
    pub static_force: L,
    /// μ_d m g (N).
    pub dynamic_force: L,
    /// 1/m (1/kg).
    pub inv_mass: L,
}

/// What [`literal_mean_in_lanes`] decides for four grains, lane k for grain k, in the rows the
/// lanes hold it in, so that a sweep in lanes reads it back as vectors (the per-grain pass's
/// sweep 2): the basal force, the velocity a held grain takes, and the held lanes as a mask.
/// [`Self::outcomes`] gives the four [`BasalOutcome`]s. Aligned to a cache line, so that no
/// row's 32-byte store or load straddles two lines: unaligned (160-byte records), the lanes'
/// sweep 2 ran 6–9 % slower than the scalar one on a traversed state on Zen 3, aligned 5–11 %
/// faster (data/validation/README.md, "Session 31").
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(64))]
pub struct BasalOutcomeRows {
    /// Basal force F_b, x and y (N).
    pub force: [[f64; 4]; 2],
    /// The velocity w a held lane takes, x and y (m/s); not used where not held.
    pub velocity: [[f64; 4]; 2],
    /// All bits set in a held (stuck) lane, zero in the others.
    pub held: [f64; 4],
}

impl BasalOutcomeRows {
    /// The four grains' outcomes: a held lane sets its velocity to w and is stuck.
    #[inline(always)]
    pub fn outcomes(&self) -> [BasalOutcome; 4] {
        std::array::from_fn(|l| {
            let held = self.held[l].to_bits() != 0;
            BasalOutcome {
                force: [self.force[0][l], self.force[1][l]],
                set_velocity: held.then_some([self.velocity[0][l], self.velocity[1][l]]),
                stuck: held,
            }
        })
    }
}

/// [`literal_mean_x4`] on inputs already in lanes.
#[inline(always)]
pub fn literal_mean_in_lanes<L: Lanes>(
    isa: L::Isa,
    reference_dt: f64,
    v_threshold: f64,
    rows: &BasalLanes<L>,
) -> [BasalOutcome; 4] {
    literal_mean_rows(isa, reference_dt, v_threshold, rows).outcomes()
}

/// [`literal_mean_in_lanes`], its outcome left in rows ([`BasalOutcomeRows`]).
#[inline(always)]
pub fn literal_mean_rows<L: Lanes>(
    isa: L::Isa,
    reference_dt: f64,
    v_threshold: f64,
    rows: &BasalLanes<L>,
) -> BasalOutcomeRows {
    let splat = |x: f64| L::splat(isa, x);
    let zero = splat(0.0);
    let (ux, uy) = (rows.u[0], rows.u[1]);
    let (fx, fy) = (rows.f_contact[0], rows.f_contact[1]);
    let vt = splat(v_threshold);
    let speed2 = ux * ux + uy * uy;
    let fast = speed2.gt(vt * vt);
    let f2 = fx * fx + fy * fy;
    // The slow branch: hold at zero (F_c = 0) or creep at w while w ≤ v'.
    let f = f2.sqrt();
    let half_f = splat(0.5) * f;
    let excess = f - rows.static_force;
    // f64::max: the larger, or the other one where one is NaN.
    let larger = excess.gt(half_f).or(half_f.is_nan()).select(excess, half_f);
    let creep = splat(reference_dt) * larger * rows.inv_mass;
    let s = creep / f;
    let at_rest = f2.eq(zero);
    let held = fast.select(zero, at_rest.or(creep.le(vt)));
    let wx = at_rest.select(zero, fx * s);
    let wy = at_rest.select(zero, fy * s);
    // Dynamic friction, fast or breaking away: against u, or against F_c for a grain at rest;
    // computed only where a lane needs it. In a quasi-static drag 99.6 % of the groups of four
    // are all held (data/validation/README.md, "session 19"), so that skips a square root and
    // a division per group; a held lane takes −F_c either way, so the bits are the same.
    let (force_x, force_y) = if held.all() {
        (-fx, -fy)
    } else {
        let moving = speed2.gt(zero);
        let (dx, dy) = (moving.select(ux, fx), moving.select(uy, fy));
        let norm2 = moving.select(speed2, f2);
        let inv = rows.dynamic_force / norm2.sqrt();
        (held.select(-fx, -dx * inv), held.select(-fy, -dy * inv))
    };
    BasalOutcomeRows {
        force: [force_x.to_array(), force_y.to_array()],
        velocity: [wx.to_array(), wy.to_array()],
        held: held.to_array(),
    }
}

/// Branch 2(a): the grain sticks; the basal force balances the others exactly.
#[inline(always)]
fn stick(f_contact: [f64; 2]) -> BasalOutcome {
    BasalOutcome {
        force: [-f_contact[0], -f_contact[1]],
        set_velocity: Some([0.0; 2]),
        stuck: true,
    }
}

/// The regularized rules' slow branch: creep at speed `creep` along F_c with the net force
/// zero (so the next drift is exactly `creep` at any Δt) while it is within v', else break
/// away; `f` = |F_c| > 0, `f2` = |F_c|².
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn creep_or_breakaway(
    grain: BasalGrain,
    u: [f64; 2],
    speed2: f64,
    f_contact: [f64; 2],
    f2: f64,
    f: f64,
    creep: f64,
    v_threshold: f64,
) -> BasalOutcome {
    if creep <= v_threshold {
        let s = creep / f;
        BasalOutcome {
            force: [-f_contact[0], -f_contact[1]],
            set_velocity: Some([f_contact[0] * s, f_contact[1] * s]),
            stuck: true,
        }
    } else {
        breakaway(grain, u, speed2, f_contact, f2)
    }
}

/// Branch 2(b): breakaway or slow sliding, dynamic friction along û (or along the applied
/// force when the grain is at rest); `f2` = |F_c|².
#[inline(always)]
fn breakaway(
    grain: BasalGrain,
    u: [f64; 2],
    speed2: f64,
    f_contact: [f64; 2],
    f2: f64,
) -> BasalOutcome {
    let (dx, dy, norm2) = if speed2 > 0.0 {
        (u[0], u[1], speed2)
    } else {
        (f_contact[0], f_contact[1], f2)
    };
    let inv = grain.dynamic_force / norm2.sqrt();
    BasalOutcome {
        force: [-dx * inv, -dy * inv],
        set_velocity: None,
        stuck: false,
    }
}
