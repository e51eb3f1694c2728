//! The engine's value types: per-grain constants and kinematics, the checkpointed state
//! ([`DynState`] and its contact histories), the kinematic bodies' motion, the laws, and the
//! per-pair scratch records of the step.

use serde::{Deserialize, Serialize};

use crate::physics::basal::{BasalGrain, BasalVariant};
use crate::physics::contact::PairLaw;

/// Static properties of one grain. The fields stay in this order (`repr(C)`): the basal
/// rule's lanes load 1/m, 1/I and the two thresholds as one vector (`per_grain.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct GrainProps {
    /// Radius (m).
    pub radius: f64,
    /// Mass ρ π r² h (kg).
    pub mass: f64,
    /// 1/m.
    pub inv_mass: f64,
    /// 1/I with I = ½ m r².
    pub inv_inertia: f64,
    /// Basal thresholds μ m g.
    pub basal: BasalGrain,
}

/// Kinematic state of one grain: exactly one 64-byte cache line, so a neighbour's position,
/// velocity and spin arrive in one load.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(64))]
pub struct Kin {
    /// Position (m).
    pub x: [f64; 2],
    /// Velocity (m/s).
    pub v: [f64; 2],
    /// Angular velocity about z (rad/s).
    pub omega: f64,
    /// Total force of the last step, contact + basal + applied (N).
    pub f: [f64; 2],
    /// Total torque of the last step (N m).
    pub torque: f64,
}

/// One listed grain pair with its tangential history. 72 bytes, not padded to a cache line:
/// the pair pass streams the whole list every step (DECISIONS.md D8).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub(crate) struct Pair {
    pub(crate) i: u32,
    pub(crate) j: u32,
    pub(crate) touching: bool,
    pub(crate) r_sum: f64,
    pub(crate) r_i: f64,
    pub(crate) r_j: f64,
    pub(crate) sqrt_r_eff: f64,
    pub(crate) sqrt_m_eff: f64,
    pub(crate) xi: [f64; 2],
}

/// The outputs of a listed pair's last evaluation, which the pair pass adds to its grains'
/// sums and observers read ([`super::World::contacts`]); exact zeros for a pair that does not
/// touch.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct PairOut {
    pub(crate) force: [f64; 2],
    /// Torque on grain i, then on grain j.
    pub(crate) torque: [f64; 2],
    /// Energy the contact dissipated this step (J).
    pub(crate) dissipation: f64,
    /// Energy the history model added this step (J).
    pub(crate) history_work: f64,
}

/// One grain's running contact sums, which the pair pass adds each touching pair to (see
/// `World::step_passes`), then the intruder's and the walls' contacts: the force starts at
/// the grain's applied force, and a grain's pairs arrive in partner-id order. The per-grain
/// pass reads them. The fields stay in this order (`repr(C)`): the first four are added to
/// as one vector (`add_row` in `forces.rs`) and gathered as one (`per_grain.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub(crate) struct ContactSum {
    pub(crate) force: [f64; 2],
    pub(crate) torque: f64,
    /// Dissipation of the pairs whose first grain this is (J).
    pub(crate) dissipation: f64,
    /// History work of the pairs whose first grain this is (J).
    pub(crate) history_work: f64,
}

/// A run of consecutive grains and the listed pairs whose first grain is among them (the list
/// is sorted by (i, j), so those pairs are consecutive too): one work item of the pair pass.
/// The pairs that reach a later range (j ≥ `grain_hi`), the *cross* pairs, are evaluated
/// before the ranges (see `World::step_passes`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct PairRange {
    pub(crate) grain_lo: usize,
    pub(crate) grain_hi: usize,
    pub(crate) pair_lo: usize,
    pub(crate) pair_hi: usize,
    /// First entry of `World::cross_in` whose grain is in this range.
    pub(crate) cross_in_lo: usize,
}

/// What one thread of the team takes in a step (`World::build_shares`): ranges
/// `range_lo..range_hi`, whose grains are `grain_lo..grain_hi` and pairs `pair_lo..pair_hi`,
/// their cross pairs (positions `cross_lo..cross_hi` of `World::cross`), the blocks of
/// [`REDUCE_CHUNK`](super::REDUCE_CHUNK) grains `block_lo..block_hi` that start among its
/// grains, and the positions of its grains' entries in the intruder's and the walls' lists.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct ThreadShare {
    pub(crate) range_lo: usize,
    pub(crate) range_hi: usize,
    pub(crate) grain_lo: usize,
    pub(crate) grain_hi: usize,
    pub(crate) pair_lo: usize,
    pub(crate) pair_hi: usize,
    pub(crate) cross_lo: usize,
    pub(crate) cross_hi: usize,
    pub(crate) block_lo: usize,
    pub(crate) block_hi: usize,
    pub(crate) intruder: std::ops::Range<usize>,
    pub(crate) walls: std::ops::Range<usize>,
}

/// A grain listed near the intruder or a wall.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct BodyContact {
    pub(crate) grain: u32,
    /// Wall index 0..4 (left, right, bottom, top); unused for the intruder.
    pub(crate) wall: u8,
    pub(crate) touching: bool,
    pub(crate) xi: [f64; 2],
    /// Force on the grain at the last evaluation (N).
    pub(crate) force: [f64; 2],
    /// Torque on the grain at the last evaluation (N m).
    pub(crate) torque: f64,
    /// Energy dissipated this step (J).
    pub(crate) dissipation: f64,
    /// Energy the history model added this step (J).
    pub(crate) history_work: f64,
}

impl BodyContact {
    /// A newly listed contact of grain `grain` (with wall `wall`; 0 for the intruder): no
    /// history, not touching, no outputs.
    pub(crate) fn fresh(grain: u32, wall: u8) -> Self {
        BodyContact {
            grain,
            wall,
            ..BodyContact::default()
        }
    }
}

/// The tangential history of one touching grain pair, as checkpointed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairHistory {
    /// Lower grain id.
    pub i: u32,
    /// Higher grain id.
    pub j: u32,
    /// Tangential spring ξ (m).
    pub xi: [f64; 2],
}

/// The tangential history of one touching grain–body contact, as checkpointed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BodyHistory {
    /// Grain id.
    pub grain: u32,
    /// Wall index (0 left, 1 right, 2 bottom, 3 top); 0 for the intruder.
    pub wall: u8,
    /// Tangential spring ξ (m).
    pub xi: [f64; 2],
}

/// The complete dynamic state at a pre-force point (see [`super::World::step_observed`]), column by
/// column: what a checkpoint holds. Together with the bodies and the laws it determines every
/// later step bit for bit; forces are not stored because the next evaluation recomputes them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynState {
    /// Steps taken since the motion origin.
    pub step: u64,
    /// x (m).
    pub x: Vec<f64>,
    /// y (m).
    pub y: Vec<f64>,
    /// Half-step v_x^{n−½} (m/s).
    pub vx: Vec<f64>,
    /// Half-step v_y^{n−½} (m/s).
    pub vy: Vec<f64>,
    /// Half-step ω^{n−½} (rad/s).
    pub omega: Vec<f64>,
    /// Basal `stuck` flags.
    pub stuck: Vec<bool>,
    /// Touching grain pairs, sorted by (i, j).
    pub pairs: Vec<PairHistory>,
    /// Grains touching the intruder, sorted.
    pub intruder: Vec<BodyHistory>,
    /// Grain–wall contacts, sorted by (grain, wall).
    pub walls: Vec<BodyHistory>,
}

/// Prescribed motion of the intruder: x(n) = origin + velocity · n Δt (docs/PHYSICS.md §1.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IntruderMotion {
    /// Position at step 0 (m).
    pub origin: [f64; 2],
    /// Constant velocity (m/s).
    pub velocity: [f64; 2],
}

/// The kinematic intruder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntruderBody {
    /// Radius R_I (m).
    pub radius: f64,
    /// Mass (kg), for the reduced effective mass.
    pub mass: f64,
    /// Use m* = m_g instead of the reduced mass.
    pub infinite_mass: bool,
    /// Motion.
    pub motion: IntruderMotion,
}

/// Prescribed motion of the four walls: each half-width h(n) = max(target, start − speed · n Δt).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WallMotion {
    /// Half-widths (x, y) at step 0 (m).
    pub start: [f64; 2],
    /// Final half-widths (m).
    pub target: [f64; 2],
    /// Inward speed while moving (m/s).
    pub speed: f64,
}

impl WallMotion {
    /// Walls at rest at half-widths `h`.
    pub fn fixed(h: [f64; 2]) -> Self {
        WallMotion {
            start: h,
            target: h,
            speed: 0.0,
        }
    }

    /// Half-widths and inward speeds at time t.
    pub fn at(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let mut h = [0.0; 2];
        let mut s = [0.0; 2];
        for a in 0..2 {
            let free = self.start[a] - self.speed * t;
            if free > self.target[a] {
                h[a] = free;
                s[a] = self.speed;
            } else {
                h[a] = self.target[a];
            }
        }
        (h, s)
    }

    /// Whether the walls have reached their target at time t.
    pub fn arrived(&self, t: f64) -> bool {
        let (_, s) = self.at(t);
        s == [0.0, 0.0]
    }
}

/// Inward unit normals of the walls: left, right, bottom, top.
pub const WALL_NORMALS: [[f64; 2]; 4] = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];

/// Energy flows of one step (J), for the budget W = ΔK + ΔU + D (issue: stability).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepEnergy {
    /// Work of the kinematic bodies (intruder and moving walls) on the grains: Σ F·V Δt.
    pub boundary_work: f64,
    /// Dissipated in the contacts (dashpots and Coulomb slip).
    pub contact_dissipation: f64,
    /// Dissipated by basal friction (and viscous drag), including the kinetic energy removed
    /// when a grain is stopped.
    pub basal_dissipation: f64,
    /// Energy added by the tangential history model (see
    /// [`crate::physics::contact::ContactOutput::history_work`]).
    pub history_work: f64,
}

/// What [`super::World::step_light`] shows of step n: everything its drift leaves untouched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepView {
    /// The step n.
    pub step: u64,
    /// Its time since the motion origin (s).
    pub time: f64,
    /// The intruder's position and velocity at step n, if the scene has one.
    pub intruder: Option<([f64; 2], [f64; 2])>,
    /// Contact force on the intruder (N), as [`super::World::intruder_force`].
    pub intruder_force: [f64; 2],
    /// The energy ledger of step n.
    pub energy: StepEnergy,
}

/// The laws in force. The stage may change them between steps (the packing compresses with
/// reduced friction and no basal friction, then relaxes with both).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Laws {
    /// Grain–grain.
    pub grain_grain: PairLaw,
    /// Grain–intruder.
    pub grain_intruder: PairLaw,
    /// Grain–wall.
    pub grain_wall: PairLaw,
    /// Basal friction, if it acts.
    pub basal: Option<BasalLaw>,
    /// Viscous drag rate c_v (1/s): F = −c_v m v; 0 for none.
    pub viscous: f64,
}

/// Basal friction in force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasalLaw {
    /// Variant.
    pub variant: BasalVariant,
    /// Threshold speed v' (m/s).
    pub v_threshold: f64,
    /// μ_s multiplier (scale); the per-grain forces hold μ m g at 100 %.
    pub scale: f64,
    /// Intruder basal friction magnitude μ_iw m_I g × scale (N), reported only.
    pub intruder_force: f64,
}

/// What a grain sees at one contact, used by the analysis and reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRecord {
    /// Grain i.
    pub i: u32,
    /// Partner.
    pub partner: Partner,
    /// Overlap δ (m).
    pub delta: f64,
    /// Unit normal from the partner to i.
    pub n: [f64; 2],
    /// Force on i (N).
    pub force: [f64; 2],
}

/// The other body of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Partner {
    /// Another grain.
    Grain(u32),
    /// The intruder.
    Intruder,
    /// Wall 0..4.
    Wall(u8),
}
