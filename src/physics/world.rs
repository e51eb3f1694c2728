//! The DEM engine: grains, optional walls and intruder, and the velocity-Verlet step
//! (PHYSICS.md §5.1).
//!
//! One [`World::step`]:
//! 1. first half-kick and drift of every grain; kinematic bodies move to t_{n+1};
//! 2. Verlet-list rebuild if some grain, wall or the intruder moved more than the skin allows;
//! 3. grain–grain contact forces, in parallel, one slot per listed pair;
//! 4. per grain, in parallel: the sum of its pair forces in partner-id order;
//! 5. grain–intruder then grain–wall contacts (few, sequential, in grain order);
//! 6. per grain, in parallel: basal friction and viscous drag (post-force), second half-kick.
//!
//! Floating-point sums are always taken in an order fixed by grain ids, never by thread
//! scheduling or by when the neighbour list was built, so a run is bitwise identical on any
//! thread count and across a checkpoint/resume. The step does no I/O and, once the buffers
//! have grown to the scene, no allocation.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::physics::basal::{BasalGrain, BasalVariant, basal_friction};
use crate::physics::contact::{ContactInput, PairLaw, hertz_mindlin};
use crate::physics::neighbor::CellList;

/// How the per-grain and per-pair passes are split into parallel work items.
///
/// No pass reduces floating-point values across items, so the split never changes a result;
/// it is fixed (never derived from the thread count) all the same. Setting the environment
/// variable `DRAGNET_PARALLEL_TEST=1` makes even a tiny scene use small parallel chunks, so that
/// tests exercise the threaded path on scenes that run in seconds.
#[derive(Debug, Clone, Copy)]
struct Split {
    grain_chunk: usize,
    pair_chunk: usize,
    parallel_min_grains: usize,
}

/// Chunk of every floating-point reduction over grains (partial sums combined in order): a
/// constant, unlike [`Split`], because it does shape the rounding.
const REDUCE_CHUNK: usize = 512;

fn split() -> Split {
    static SPLIT: std::sync::OnceLock<Split> = std::sync::OnceLock::new();
    *SPLIT.get_or_init(|| {
        if std::env::var_os("DRAGNET_PARALLEL_TEST").is_some_and(|v| v == "1") {
            Split {
                grain_chunk: 64,
                pair_chunk: 64,
                parallel_min_grains: 0,
            }
        } else {
            Split {
                grain_chunk: 512,
                pair_chunk: 1024,
                parallel_min_grains: 2048,
            }
        }
    })
}

/// Static properties of one grain.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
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
    /// Steady applied force (N).
    pub applied: [f64; 2],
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

/// One listed grain pair with its tangential history and the outputs of the last evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(64))]
struct Pair {
    i: u32,
    j: u32,
    touching: bool,
    r_sum: f64,
    r_i: f64,
    r_j: f64,
    sqrt_r_eff: f64,
    sqrt_m_eff: f64,
    xi: [f64; 2],
}

/// What the pair pass leaves for the per-grain gather: a compact array (32 bytes a pair) that
/// stays in cache. A listed pair that does not touch holds exact zeros, which leave any sum
/// that starts at +0.0 unchanged bit for bit (a running sum from +0.0 is never −0.0), so the
/// gather needs no branch and its result does not depend on which pairs are listed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct PairOut {
    force: [f64; 2],
    torque_i: f64,
    torque_j: f64,
    /// Energy the contact dissipated this step (J).
    dissipation: f64,
    /// Energy the history model added this step (J).
    history_work: f64,
}

/// A grain listed near the intruder or a wall.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct BodyContact {
    grain: u32,
    /// Wall index 0..4 (left, right, bottom, top); unused for the intruder.
    wall: u8,
    touching: bool,
    xi: [f64; 2],
    /// Force on the grain at the last evaluation (N).
    force: [f64; 2],
    /// Torque on the grain at the last evaluation (N m).
    torque: f64,
    /// Energy dissipated this step (J).
    dissipation: f64,
    /// Energy the history model added this step (J).
    history_work: f64,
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

/// The complete dynamic state at a pre-force point (see [`World::step_observed`]), column by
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

/// Prescribed motion of the intruder: x(n) = origin + velocity · n Δt (PHYSICS.md §1.4).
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

/// The engine state and its scratch buffers.
#[derive(Debug, Clone)]
pub struct World {
    /// Per-grain constants.
    pub props: Vec<GrainProps>,
    /// Per-grain kinematics.
    pub kin: Vec<Kin>,
    /// Basal stuck flags.
    pub stuck: Vec<bool>,
    /// The intruder, if the scene has one.
    pub intruder: Option<IntruderBody>,
    /// The walls, if the scene has them.
    pub walls: Option<WallMotion>,
    /// Laws in force.
    pub laws: Laws,
    /// Δt (s).
    pub dt: f64,
    /// Verlet skin (m).
    pub skin: f64,
    /// Steps since the motion origin.
    pub step: u64,
    /// Contact force on the intruder at the last step (N): −Σ F_ij over its contacts.
    pub intruder_force: [f64; 2],
    /// The energy ledger of the last step.
    pub step_energy: StepEnergy,
    losses: Vec<[f64; 3]>,
    partials: Vec<[f64; 3]>,

    pairs: Vec<Pair>,
    pair_out: Vec<PairOut>,
    spare_pairs: Vec<Pair>,
    incidence_start: Vec<u32>,
    incidence: Vec<u32>,
    /// Per grain (CSR), its entries in the intruder list (plain index) and the wall list
    /// (index | [`SECOND`]), intruder first, walls by index.
    body_start: Vec<u32>,
    body_refs: Vec<u32>,
    intruder_contacts: Vec<BodyContact>,
    wall_contacts: Vec<BodyContact>,
    spare_bodies: Vec<BodyContact>,
    cells: CellList,
    pair_ids: Vec<(u32, u32)>,
    fill: Vec<u32>,
    /// Largest squared displacement since the last list build, measured by the drift.
    max_disp2: f64,
    positions: Vec<[f64; 2]>,
    radii: Vec<f64>,
    ref_x: Vec<[f64; 2]>,
    ref_intruder: [f64; 2],
    ref_walls: [f64; 2],
    list_valid: bool,
    split: Split,
    /// Whether the first force evaluation (LIGGGHTS `setup()`) has happened.
    started: bool,
    /// Neighbour-list rebuilds so far (a performance counter, not state).
    pub rebuilds: u64,
}

/// Bit marking an incidence entry in which the grain is the second member j of the pair.
const SECOND: u32 = 1 << 31;

impl World {
    /// A world of grains with the given constants and kinematics.
    pub fn new(props: Vec<GrainProps>, kin: Vec<Kin>, laws: Laws, dt: f64, skin: f64) -> Self {
        let n = props.len();
        assert_eq!(n, kin.len());
        assert!(n < (SECOND as usize), "too many grains");
        World {
            props,
            kin,
            stuck: vec![false; n],
            intruder: None,
            walls: None,
            laws,
            dt,
            skin,
            step: 0,
            intruder_force: [0.0; 2],
            step_energy: StepEnergy::default(),
            losses: Vec::new(),
            partials: Vec::new(),
            pairs: Vec::new(),
            pair_out: Vec::new(),
            spare_pairs: Vec::new(),
            incidence_start: Vec::new(),
            incidence: Vec::new(),
            body_start: Vec::new(),
            body_refs: Vec::new(),
            intruder_contacts: Vec::new(),
            wall_contacts: Vec::new(),
            spare_bodies: Vec::new(),
            cells: CellList::default(),
            pair_ids: Vec::new(),
            fill: Vec::new(),
            max_disp2: 0.0,
            positions: Vec::new(),
            radii: Vec::new(),
            ref_x: Vec::new(),
            ref_intruder: [0.0; 2],
            ref_walls: [0.0; 2],
            list_valid: false,
            split: split(),
            started: false,
            rebuilds: 0,
        }
    }

    fn parallel(&self) -> bool {
        self.kin.len() >= self.split.parallel_min_grains && rayon::current_num_threads() > 1
    }

    /// Number of grains.
    pub fn len(&self) -> usize {
        self.kin.len()
    }

    /// Whether there are no grains.
    pub fn is_empty(&self) -> bool {
        self.kin.is_empty()
    }

    /// Simulated time since the motion origin, n Δt (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Intruder position and velocity at the current step.
    pub fn intruder_state(&self) -> Option<([f64; 2], [f64; 2])> {
        self.intruder.map(|b| {
            let t = self.time();
            let m = b.motion;
            (
                [
                    m.origin[0] + m.velocity[0] * t,
                    m.origin[1] + m.velocity[1] * t,
                ],
                m.velocity,
            )
        })
    }

    /// Wall half-widths and inward speeds at the current step.
    pub fn wall_state(&self) -> Option<([f64; 2], [f64; 2])> {
        self.walls.map(|w| w.at(self.time()))
    }

    /// Marks the neighbour list stale, e.g. after the stage moved bodies by hand.
    pub fn invalidate_neighbours(&mut self) {
        self.list_valid = false;
    }

    /// Advances the world by one step.
    pub fn step(&mut self) {
        self.step_observed(&mut |_| {});
    }

    /// Advances the world by one step, showing `observe` the full-step state of step n
    /// (x^n, v^n, ω^n, the forces F^n and the intruder force of step n) before the first
    /// half-kick and drift of step n + 1.
    ///
    /// Between calls the world holds the *pre-force state* of its current step n: positions
    /// x^n, half-step velocities v^{n−½}, ω^{n−½} and the histories ξ^{n−1}, exactly the
    /// inputs of the next force evaluation. That is what a checkpoint stores, so a resumed
    /// run and an analysis that re-evaluates the forces of a snapshot get the very bits the
    /// run computed.
    pub fn step_observed(&mut self, observe: &mut dyn FnMut(&World)) {
        // The first evaluation of a new world is LIGGGHTS's `setup()`: forces, no half-kick.
        self.forces_then_kick(self.started);
        self.started = true;
        observe(self);
        self.kick_drift();
        self.step += 1;
    }

    /// Evaluates every force of the current pre-force state: contacts (updating the
    /// tangential histories as the step does) and the post-force rules (basal friction, which
    /// may zero a velocity, and viscous drag). Forces land in `kin[..].f` and `intruder_force`.
    pub fn evaluate_forces(&mut self) {
        self.forces_then_kick(false);
    }

    fn forces_then_kick(&mut self, kick: bool) {
        if !self.list_valid || self.needs_rebuild() {
            self.rebuild();
        }
        self.pair_forces();
        self.body_forces();
        self.gather_post_force_kick(kick);
    }

    /// First half-kick and drift; also measures the largest displacement since the last
    /// Verlet-list build (a max, exact in any order, so the parallel reduction is
    /// deterministic; it only decides when to rebuild anyway).
    fn kick_drift(&mut self) {
        let dt = self.dt;
        let half = 0.5 * dt;
        let kick_drift = |m: f64, ((k, p), r): ((&mut Kin, &GrainProps), &[f64; 2])| {
            k.v[0] += half * k.f[0] * p.inv_mass;
            k.v[1] += half * k.f[1] * p.inv_mass;
            k.omega += half * k.torque * p.inv_inertia;
            k.x[0] += dt * k.v[0];
            k.x[1] += dt * k.v[1];
            let dx = k.x[0] - r[0];
            let dy = k.x[1] - r[1];
            m.max(dx * dx + dy * dy)
        };
        let chunk = self.split.grain_chunk;
        assert_eq!(
            self.ref_x.len(),
            self.kin.len(),
            "drift before the first list build"
        );
        self.max_disp2 = if self.parallel() {
            self.kin
                .par_chunks_mut(chunk)
                .zip(self.props.par_chunks(chunk))
                .zip(self.ref_x.par_chunks(chunk))
                .map(|((k, p), r)| k.iter_mut().zip(p).zip(r).fold(0.0, kick_drift))
                .reduce(|| 0.0, f64::max)
        } else {
            self.kin
                .iter_mut()
                .zip(&self.props)
                .zip(&self.ref_x)
                .fold(0.0, kick_drift)
        };
    }

    fn needs_rebuild(&self) -> bool {
        let d_grain = self.max_disp2.sqrt();
        if 2.0 * d_grain > self.skin || d_grain.is_nan() {
            return true;
        }
        if let Some((p, _)) = self.intruder_state() {
            let d = ((p[0] - self.ref_intruder[0]).powi(2) + (p[1] - self.ref_intruder[1]).powi(2))
                .sqrt();
            if d_grain + d > self.skin {
                return true;
            }
        }
        if let Some((h, _)) = self.wall_state() {
            let d = (h[0] - self.ref_walls[0])
                .abs()
                .max((h[1] - self.ref_walls[1]).abs());
            if d_grain + d > self.skin {
                return true;
            }
        }
        false
    }

    /// Rebuilds the Verlet lists, carrying the tangential history of listed pairs over.
    fn rebuild(&mut self) {
        self.rebuilds += 1;
        let n = self.kin.len();
        self.positions.clear();
        self.positions.extend(self.kin.iter().map(|k| k.x));
        self.radii.clear();
        self.radii.extend(self.props.iter().map(|p| p.radius));
        self.cells
            .pairs_within(&self.positions, &self.radii, self.skin, &mut self.pair_ids);

        // Merge the new pair ids with the old list (both sorted) to keep histories.
        std::mem::swap(&mut self.pairs, &mut self.spare_pairs);
        self.pairs.clear();
        let mut old = 0;
        for &(i, j) in &self.pair_ids {
            while old < self.spare_pairs.len()
                && (self.spare_pairs[old].i, self.spare_pairs[old].j) < (i, j)
            {
                old += 1;
            }
            let (xi, touching) = match self.spare_pairs.get(old) {
                Some(p) if (p.i, p.j) == (i, j) => (p.xi, p.touching),
                _ => ([0.0; 2], false),
            };
            let (pi, pj) = (&self.props[i as usize], &self.props[j as usize]);
            let r_eff = pi.radius * pj.radius / (pi.radius + pj.radius);
            let m_eff = pi.mass * pj.mass / (pi.mass + pj.mass);
            self.pairs.push(Pair {
                i,
                j,
                touching,
                r_sum: pi.radius + pj.radius,
                r_i: pi.radius,
                r_j: pj.radius,
                sqrt_r_eff: r_eff.sqrt(),
                sqrt_m_eff: m_eff.sqrt(),
                xi,
            });
        }

        // Outputs start at zero: the kernel writes only pairs that touch or just stopped.
        self.pair_out.clear();
        self.pair_out.resize(self.pairs.len(), PairOut::default());

        // Per-grain incidence lists (CSR), in partner-id order (see module docs).
        self.incidence_start.clear();
        self.incidence_start.resize(n + 1, 0);
        for p in &self.pairs {
            self.incidence_start[p.i as usize + 1] += 1;
            self.incidence_start[p.j as usize + 1] += 1;
        }
        for g in 0..n {
            self.incidence_start[g + 1] += self.incidence_start[g];
        }
        self.incidence.clear();
        self.incidence.resize(2 * self.pairs.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.incidence_start[..n]);
        for (k, p) in self.pairs.iter().enumerate() {
            for (g, tag) in [(p.i, 0), (p.j, SECOND)] {
                let slot = &mut self.fill[g as usize];
                self.incidence[*slot as usize] = k as u32 | tag;
                *slot += 1;
            }
        }

        // Intruder and wall lists, sorted by grain (then wall).
        if let Some((pos, _)) = self.intruder_state() {
            let reach = self.intruder.map(|b| b.radius).unwrap_or(0.0) + self.skin;
            std::mem::swap(&mut self.intruder_contacts, &mut self.spare_bodies);
            self.intruder_contacts.clear();
            let mut old = 0;
            for (g, (k, p)) in self.kin.iter().zip(&self.props).enumerate() {
                let dx = k.x[0] - pos[0];
                let dy = k.x[1] - pos[1];
                let cut = reach + p.radius;
                if dx * dx + dy * dy < cut * cut {
                    let g = g as u32;
                    while old < self.spare_bodies.len() && self.spare_bodies[old].grain < g {
                        old += 1;
                    }
                    let (xi, touching) = match self.spare_bodies.get(old) {
                        Some(c) if c.grain == g => (c.xi, c.touching),
                        _ => ([0.0; 2], false),
                    };
                    self.intruder_contacts.push(BodyContact {
                        grain: g,
                        wall: 0,
                        touching,
                        xi,
                        force: [0.0; 2],
                        torque: 0.0,
                        dissipation: 0.0,
                        history_work: 0.0,
                    });
                }
            }
            self.ref_intruder = pos;
        }
        if let Some((h, _)) = self.wall_state() {
            std::mem::swap(&mut self.wall_contacts, &mut self.spare_bodies);
            self.wall_contacts.clear();
            let mut old = 0;
            for (g, (k, p)) in self.kin.iter().zip(&self.props).enumerate() {
                for (w, gap) in wall_gaps(k.x, h).into_iter().enumerate() {
                    if gap - p.radius < self.skin {
                        let key = (g as u32, w as u8);
                        while old < self.spare_bodies.len()
                            && (self.spare_bodies[old].grain, self.spare_bodies[old].wall) < key
                        {
                            old += 1;
                        }
                        let (xi, touching) = match self.spare_bodies.get(old) {
                            Some(c) if (c.grain, c.wall) == key => (c.xi, c.touching),
                            _ => ([0.0; 2], false),
                        };
                        self.wall_contacts.push(BodyContact {
                            grain: key.0,
                            wall: key.1,
                            touching,
                            xi,
                            force: [0.0; 2],
                            torque: 0.0,
                            dissipation: 0.0,
                            history_work: 0.0,
                        });
                    }
                }
            }
            self.ref_walls = h;
        }

        // Per-grain references to its intruder and wall entries (both lists sorted by grain).
        self.body_start.clear();
        self.body_refs.clear();
        let (mut a, mut b) = (0, 0);
        for g in 0..n as u32 {
            self.body_start.push(self.body_refs.len() as u32);
            if self.intruder_contacts.get(a).is_some_and(|c| c.grain == g) {
                self.body_refs.push(a as u32);
                a += 1;
            }
            while self.wall_contacts.get(b).is_some_and(|c| c.grain == g) {
                self.body_refs.push(b as u32 | SECOND);
                b += 1;
            }
        }
        self.body_start.push(self.body_refs.len() as u32);
        self.ref_x.clear();
        self.ref_x.extend(self.kin.iter().map(|k| k.x));
        self.max_disp2 = 0.0;
        self.list_valid = true;
    }

    fn pair_forces(&mut self) {
        let kin = &self.kin;
        let law = self.laws.grain_grain;
        let dt = self.dt;
        let eval = |(p, o): (&mut Pair, &mut PairOut)| {
            let a = &kin[p.i as usize];
            let b = &kin[p.j as usize];
            let dx = a.x[0] - b.x[0];
            let dy = a.x[1] - b.x[1];
            let r2 = dx * dx + dy * dy;
            if r2 >= p.r_sum * p.r_sum || r2 == 0.0 {
                // Only a contact that just opened has anything to clear.
                if p.touching {
                    p.touching = false;
                    p.xi = [0.0; 2];
                    *o = PairOut::default();
                }
                return;
            }
            let r = r2.sqrt();
            let delta = p.r_sum - r;
            let inv = 1.0 / r;
            let n = [dx * inv, dy * inv];
            let c_i = p.r_i - 0.5 * delta;
            let c_j = p.r_j - 0.5 * delta;
            let input = ContactInput {
                n,
                delta,
                sqrt_r_eff: p.sqrt_r_eff,
                sqrt_m_eff: p.sqrt_m_eff,
                v_rel: [a.v[0] - b.v[0], a.v[1] - b.v[1]],
                spin: c_i * a.omega + c_j * b.omega,
            };
            let out = hertz_mindlin(&law, &input, &mut p.xi, dt);
            p.touching = true;
            *o = PairOut {
                force: out.force,
                torque_i: -c_i * out.n_cross_ft,
                torque_j: -c_j * out.n_cross_ft,
                dissipation: out.dissipation,
                history_work: out.history_work,
            };
        };
        debug_assert_eq!(self.pair_out.len(), self.pairs.len());
        if self.parallel() {
            self.pairs
                .par_chunks_mut(self.split.pair_chunk)
                .zip(self.pair_out.par_chunks_mut(self.split.pair_chunk))
                .for_each(|(c, o)| c.iter_mut().zip(o.iter_mut()).for_each(eval));
        } else {
            self.pairs
                .iter_mut()
                .zip(self.pair_out.iter_mut())
                .for_each(eval);
        }
    }

    /// Grain–intruder and grain–wall contact forces (few, sequential), each stored on its
    /// contact for the per-grain pass; the intruder's total is summed here in grain order.
    fn body_forces(&mut self) {
        let dt = self.dt;
        self.intruder_force = [0.0; 2];
        let mut work = 0.0;
        if let (Some(body), Some((pos, vel))) = (self.intruder, self.intruder_state()) {
            let law = self.laws.grain_intruder;
            let mut total = [0.0; 2];
            for c in self.intruder_contacts.iter_mut() {
                let g = c.grain as usize;
                let p = &self.props[g];
                let k = &self.kin[g];
                let dx = k.x[0] - pos[0];
                let dy = k.x[1] - pos[1];
                let r2 = dx * dx + dy * dy;
                let r_sum = p.radius + body.radius;
                if r2 >= r_sum * r_sum || r2 == 0.0 {
                    c.touching = false;
                    c.xi = [0.0; 2];
                    continue;
                }
                let r = r2.sqrt();
                let delta = r_sum - r;
                let n = [dx / r, dy / r];
                let c_i = p.radius - 0.5 * delta;
                let m_eff = if body.infinite_mass {
                    p.mass
                } else {
                    p.mass * body.mass / (p.mass + body.mass)
                };
                let input = ContactInput {
                    n,
                    delta,
                    sqrt_r_eff: (p.radius * body.radius / r_sum).sqrt(),
                    sqrt_m_eff: m_eff.sqrt(),
                    v_rel: [k.v[0] - vel[0], k.v[1] - vel[1]],
                    spin: c_i * k.omega,
                };
                let out = hertz_mindlin(&law, &input, &mut c.xi, dt);
                c.touching = true;
                c.force = out.force;
                c.torque = -c_i * out.n_cross_ft;
                c.dissipation = out.dissipation;
                c.history_work = out.history_work;
                total[0] -= out.force[0];
                total[1] -= out.force[1];
                work += (out.force[0] * vel[0] + out.force[1] * vel[1]) * dt;
            }
            self.intruder_force = total;
        }
        if let Some((h, s)) = self.wall_state() {
            let law = self.laws.grain_wall;
            for c in self.wall_contacts.iter_mut() {
                let g = c.grain as usize;
                let w = c.wall as usize;
                let p = &self.props[g];
                let k = &self.kin[g];
                let gap = wall_gaps(k.x, h)[w];
                let delta = p.radius - gap;
                if delta <= 0.0 {
                    c.touching = false;
                    c.xi = [0.0; 2];
                    continue;
                }
                let n = WALL_NORMALS[w];
                // A wall moving inward moves along its normal at the inward speed.
                let speed = s[w / 2];
                let vw = [n[0] * speed, n[1] * speed];
                let c_i = p.radius - 0.5 * delta;
                let input = ContactInput {
                    n,
                    delta,
                    sqrt_r_eff: p.radius.sqrt(),
                    sqrt_m_eff: p.mass.sqrt(),
                    v_rel: [k.v[0] - vw[0], k.v[1] - vw[1]],
                    spin: c_i * k.omega,
                };
                let out = hertz_mindlin(&law, &input, &mut c.xi, dt);
                c.touching = true;
                c.force = out.force;
                c.torque = -c_i * out.n_cross_ft;
                c.dissipation = out.dissipation;
                c.history_work = out.history_work;
                work += (out.force[0] * vw[0] + out.force[1] * vw[1]) * dt;
            }
        }
        self.step_energy.boundary_work = work;
    }

    /// The per-grain pass: the sum of the grain's contact forces in a fixed order (grain
    /// partners by id, then the intruder, then the walls by index), the post-force modifiers
    /// (viscous drag, basal friction, §4.2) and, if `kick`, the second half-kick.
    fn gather_post_force_kick(&mut self, kick: bool) {
        let half = 0.5 * self.dt;
        let basal = self.laws.basal;
        let viscous = self.laws.viscous;
        let pairs = &self.pair_out;
        let start = &self.incidence_start;
        let inc = &self.incidence;
        let body_start = &self.body_start;
        let body_refs = &self.body_refs;
        let intruder_contacts = &self.intruder_contacts;
        let wall_contacts = &self.wall_contacts;
        let dt = self.dt;
        let finish =
            |g: usize, k: &mut Kin, p: &GrainProps, stuck: &mut bool, lost: &mut [f64; 3]| {
                // `applied` is normalised to +0.0 when zero (see `model::grain_props`).
                let mut f = p.applied;
                let mut t = 0.0;
                // Energy ledger: contact dissipation (each pair booked on its first grain) and
                // basal + viscous losses of this grain.
                let mut d_contact = 0.0;
                let mut h_work = 0.0;
                for &e in &inc[start[g] as usize..start[g + 1] as usize] {
                    let pair = &pairs[(e & !SECOND) as usize];
                    if e & SECOND == 0 {
                        f[0] += pair.force[0];
                        f[1] += pair.force[1];
                        t += pair.torque_i;
                        d_contact += pair.dissipation;
                        h_work += pair.history_work;
                    } else {
                        f[0] -= pair.force[0];
                        f[1] -= pair.force[1];
                        t += pair.torque_j;
                    }
                }
                for &b in &body_refs[body_start[g] as usize..body_start[g + 1] as usize] {
                    let c = if b & SECOND == 0 {
                        &intruder_contacts[b as usize]
                    } else {
                        &wall_contacts[(b & !SECOND) as usize]
                    };
                    if c.touching {
                        f[0] += c.force[0];
                        f[1] += c.force[1];
                        t += c.torque;
                        d_contact += c.dissipation;
                        h_work += c.history_work;
                    }
                }
                // Non-contact forces, whose work over the step is booked below as F · v^n Δt
                // (v^n = u + ½Δt F/m is the mean of the velocities before and after the step).
                let mut f_loss = [0.0; 2];
                let mut zeroed = 0.0;
                // Half the drift velocity of a grain whose velocity is zeroed (see below).
                let mut zeroed_drift = None;
                if viscous > 0.0 {
                    f_loss[0] -= viscous * p.mass * k.v[0];
                    f_loss[1] -= viscous * p.mass * k.v[1];
                    f[0] += f_loss[0];
                    f[1] += f_loss[1];
                }
                if let Some(b) = basal {
                    let grain = BasalGrain {
                        static_force: p.basal.static_force * b.scale,
                        dynamic_force: p.basal.dynamic_force * b.scale,
                    };
                    let out = basal_friction(b.variant, grain, b.v_threshold, p.inv_mass, k.v, f);
                    if let Some(w) = out.set_velocity {
                        // Kinetic energy the reset removes, ½m(|u|² − |w|²), and half the
                        // change of drift velocity, ½(u − w) (both exact for w = 0).
                        let u2 = k.v[0] * k.v[0] + k.v[1] * k.v[1];
                        zeroed = 0.5 * p.mass * (u2 - (w[0] * w[0] + w[1] * w[1]));
                        zeroed_drift = Some([0.5 * (k.v[0] - w[0]), 0.5 * (k.v[1] - w[1])]);
                        k.v = w;
                    }
                    f[0] += out.force[0];
                    f[1] += out.force[1];
                    f_loss[0] += out.force[0];
                    f_loss[1] += out.force[1];
                    *stuck = out.stuck;
                }
                k.f = f;
                k.torque = t;
                let v_mid = [
                    k.v[0] + half * f[0] * p.inv_mass,
                    k.v[1] + half * f[1] * p.inv_mass,
                ];
                // Leapfrog bookkeeping pairs each force with the mean of the drift velocities
                // before and after it; for a free grain that is v^n = u + ½Δt F/m, and the
                // contact side of the budget (ΔU from positions, W, D) is paired that way. A
                // zeroed grain drifted at u but leaves at v^n, so the contact forces F_c on it
                // are paired with v^n + ½u there: the kinetic energy misses F_c · ½u Δt, the
                // work the contacts did on the grain during its last drift, which the base
                // dissipates. Without this term the budget lost 17 % of the intruder's work at
                // V0 = 0.1 mm/s, where grains stick and unstick all the time (issue: trade).
                let mut basal_loss = zeroed - (f_loss[0] * v_mid[0] + f_loss[1] * v_mid[1]) * dt;
                if let Some(u) = zeroed_drift {
                    let f_contact = [f[0] - f_loss[0], f[1] - f_loss[1]];
                    basal_loss += (f_contact[0] * u[0] + f_contact[1] * u[1]) * dt;
                }
                *lost = [d_contact, basal_loss, h_work];
                if kick {
                    k.v[0] += half * k.f[0] * p.inv_mass;
                    k.v[1] += half * k.f[1] * p.inv_mass;
                    k.omega += half * k.torque * p.inv_inertia;
                }
            };
        let chunk = self.split.grain_chunk;
        self.losses.resize(self.kin.len(), [0.0; 3]);
        if self.parallel() {
            self.kin
                .par_chunks_mut(chunk)
                .zip(self.props.par_chunks(chunk))
                .zip(self.stuck.par_chunks_mut(chunk))
                .zip(self.losses.par_chunks_mut(chunk))
                .enumerate()
                .for_each(|(c, (((ks, ps), ss), ls))| {
                    for (o, (((k, p), s), l)) in ks
                        .iter_mut()
                        .zip(ps)
                        .zip(ss.iter_mut())
                        .zip(ls.iter_mut())
                        .enumerate()
                    {
                        finish(c * chunk + o, k, p, s, l);
                    }
                });
        } else {
            for (g, (((k, p), s), l)) in self
                .kin
                .iter_mut()
                .zip(&self.props)
                .zip(self.stuck.iter_mut())
                .zip(self.losses.iter_mut())
                .enumerate()
            {
                finish(g, k, p, s, l);
            }
        }
        // Fixed-chunk sums in grain order, the partials combined in order: the same bits on
        // any thread count.
        let block = |part: &[[f64; 3]]| {
            let mut sum = [0.0; 3];
            for l in part {
                for a in 0..3 {
                    sum[a] += l[a];
                }
            }
            sum
        };
        self.partials
            .resize(self.losses.len().div_ceil(REDUCE_CHUNK), [0.0; 3]);
        if self.parallel() {
            self.losses
                .par_chunks(REDUCE_CHUNK)
                .zip(self.partials.par_iter_mut())
                .for_each(|(part, out)| *out = block(part));
        } else {
            for (part, out) in self
                .losses
                .chunks(REDUCE_CHUNK)
                .zip(self.partials.iter_mut())
            {
                *out = block(part);
            }
        }
        let mut total = [0.0; 3];
        for p in &self.partials {
            for a in 0..3 {
                total[a] += p[a];
            }
        }
        self.step_energy.contact_dissipation = total[0];
        self.step_energy.basal_dissipation = total[1];
        self.step_energy.history_work = total[2];
    }

    /// Rescales every grain position by `s` per axis about the origin (the affine
    /// compression of `pack`, D20). Velocities are kept; the Verlet list sees the move as a
    /// displacement like any other.
    pub fn remap_positions(&mut self, s: [f64; 2]) {
        for k in &mut self.kin {
            k.x[0] *= s[0];
            k.x[1] *= s[1];
        }
    }

    /// The complete dynamic state (a checkpoint's payload).
    pub fn dyn_state(&self) -> DynState {
        let col = |f: fn(&Kin) -> f64| self.kin.iter().map(f).collect::<Vec<f64>>();
        DynState {
            step: self.step,
            x: col(|k| k.x[0]),
            y: col(|k| k.x[1]),
            vx: col(|k| k.v[0]),
            vy: col(|k| k.v[1]),
            omega: col(|k| k.omega),
            stuck: self.stuck.clone(),
            pairs: self
                .pairs
                .iter()
                .filter(|p| p.touching)
                .map(|p| PairHistory {
                    i: p.i,
                    j: p.j,
                    xi: p.xi,
                })
                .collect(),
            intruder: self
                .intruder_contacts
                .iter()
                .filter(|c| c.touching)
                .map(|c| BodyHistory {
                    grain: c.grain,
                    wall: 0,
                    xi: c.xi,
                })
                .collect(),
            walls: self
                .wall_contacts
                .iter()
                .filter(|c| c.touching)
                .map(|c| BodyHistory {
                    grain: c.grain,
                    wall: c.wall,
                    xi: c.xi,
                })
                .collect(),
        }
    }

    /// Restores a dynamic state captured by [`World::dyn_state`] on a world with the same
    /// grains. The next [`World::step`] continues exactly as the original run did.
    pub fn restore(&mut self, s: &DynState) {
        let n = self.kin.len();
        assert_eq!(s.x.len(), n, "checkpoint grain count");
        self.step = s.step;
        for (g, k) in self.kin.iter_mut().enumerate() {
            *k = Kin {
                x: [s.x[g], s.y[g]],
                v: [s.vx[g], s.vy[g]],
                omega: s.omega[g],
                f: [0.0; 2],
                torque: 0.0,
            };
        }
        self.stuck.clone_from(&s.stuck);
        self.started = true;
        // Rebuild the lists, then plant the saved histories into them.
        self.pairs.clear();
        self.intruder_contacts.clear();
        self.wall_contacts.clear();
        self.list_valid = false;
        self.rebuild();
        let mut k = 0;
        for h in &s.pairs {
            while k < self.pairs.len() && (self.pairs[k].i, self.pairs[k].j) < (h.i, h.j) {
                k += 1;
            }
            let p = self
                .pairs
                .get_mut(k)
                .filter(|p| (p.i, p.j) == (h.i, h.j))
                .expect("a touching pair of the checkpoint is within the neighbour cutoff");
            p.xi = h.xi;
            p.touching = true;
        }
        plant(&mut self.intruder_contacts, &s.intruder);
        plant(&mut self.wall_contacts, &s.walls);
    }

    /// Every touching contact with its force as evaluated in the last step, grain pairs first
    /// (sorted), then the intruder's, then the walls'. Forces on i.
    pub fn contacts(&self) -> Vec<ContactRecord> {
        let mut out = Vec::new();
        for (p, o) in self
            .pairs
            .iter()
            .zip(&self.pair_out)
            .filter(|(p, _)| p.touching)
        {
            let (a, b) = (&self.kin[p.i as usize], &self.kin[p.j as usize]);
            let d = [a.x[0] - b.x[0], a.x[1] - b.x[1]];
            let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
            out.push(ContactRecord {
                i: p.i,
                partner: Partner::Grain(p.j),
                delta: p.r_sum - r,
                n: [d[0] / r, d[1] / r],
                force: o.force,
            });
        }
        if let (Some(body), Some((pos, _))) = (self.intruder, self.intruder_state()) {
            for c in self.intruder_contacts.iter().filter(|c| c.touching) {
                let k = &self.kin[c.grain as usize];
                let d = [k.x[0] - pos[0], k.x[1] - pos[1]];
                let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
                out.push(ContactRecord {
                    i: c.grain,
                    partner: Partner::Intruder,
                    delta: self.props[c.grain as usize].radius + body.radius - r,
                    n: [d[0] / r, d[1] / r],
                    force: c.force,
                });
            }
        }
        if let Some((h, _)) = self.wall_state() {
            for c in self.wall_contacts.iter().filter(|c| c.touching) {
                let k = &self.kin[c.grain as usize];
                let gap = wall_gaps(k.x, h)[c.wall as usize];
                out.push(ContactRecord {
                    i: c.grain,
                    partner: Partner::Wall(c.wall),
                    delta: self.props[c.grain as usize].radius - gap,
                    n: WALL_NORMALS[c.wall as usize],
                    force: c.force,
                });
            }
        }
        out
    }

    /// The force each touching grain exerts on the intruder at the last evaluation (N), in
    /// grain order: their sum, in this order, is `intruder_force` bit for bit.
    pub fn intruder_contact_forces(&self) -> Vec<(u32, [f64; 2])> {
        self.intruder_contacts
            .iter()
            .filter(|c| c.touching)
            .map(|c| (c.grain, [-c.force[0], -c.force[1]]))
            .collect()
    }

    /// Largest overlap among touching contacts of every kind (m), from the current positions.
    pub fn max_overlap(&self) -> f64 {
        let mut best: f64 = 0.0;
        for p in self.pairs.iter().filter(|p| p.touching) {
            let (a, b) = (&self.kin[p.i as usize], &self.kin[p.j as usize]);
            let r = ((a.x[0] - b.x[0]).powi(2) + (a.x[1] - b.x[1]).powi(2)).sqrt();
            best = best.max(p.r_sum - r);
        }
        if let (Some(body), Some((pos, _))) = (self.intruder, self.intruder_state()) {
            for c in self.intruder_contacts.iter().filter(|c| c.touching) {
                let k = &self.kin[c.grain as usize];
                let r = ((k.x[0] - pos[0]).powi(2) + (k.x[1] - pos[1]).powi(2)).sqrt();
                best = best.max(self.props[c.grain as usize].radius + body.radius - r);
            }
        }
        if let Some((h, _)) = self.wall_state() {
            for c in self.wall_contacts.iter().filter(|c| c.touching) {
                let k = &self.kin[c.grain as usize];
                let gap = wall_gaps(k.x, h)[c.wall as usize];
                best = best.max(self.props[c.grain as usize].radius - gap);
            }
        }
        best
    }

    /// Pairs in the Verlet list (touching or not).
    pub fn listed_pairs(&self) -> usize {
        self.pairs.len()
    }

    /// Counts of touching contacts: (grain–grain, grain–intruder, grain–wall).
    pub fn contact_counts(&self) -> (usize, usize, usize) {
        (
            self.pairs.iter().filter(|p| p.touching).count(),
            self.intruder_contacts.iter().filter(|c| c.touching).count(),
            self.wall_contacts.iter().filter(|c| c.touching).count(),
        )
    }

    /// Elastic energy stored in every touching contact (J), from the current positions and
    /// histories ([`crate::physics::contact::elastic_energy`]).
    pub fn elastic_energy(&self) -> f64 {
        use crate::physics::contact::elastic_energy;
        let mut u = 0.0;
        for p in self.pairs.iter().filter(|p| p.touching) {
            let (a, b) = (&self.kin[p.i as usize], &self.kin[p.j as usize]);
            let r = ((a.x[0] - b.x[0]).powi(2) + (a.x[1] - b.x[1]).powi(2)).sqrt();
            let delta = p.r_sum - r;
            if delta > 0.0 {
                u += elastic_energy(&self.laws.grain_grain, p.sqrt_r_eff, delta, p.xi);
            }
        }
        if let (Some(body), Some((pos, _))) = (self.intruder, self.intruder_state()) {
            for c in self.intruder_contacts.iter().filter(|c| c.touching) {
                let k = &self.kin[c.grain as usize];
                let rg = self.props[c.grain as usize].radius;
                let r = ((k.x[0] - pos[0]).powi(2) + (k.x[1] - pos[1]).powi(2)).sqrt();
                let delta = rg + body.radius - r;
                if delta > 0.0 {
                    let r_eff = rg * body.radius / (rg + body.radius);
                    u += elastic_energy(&self.laws.grain_intruder, r_eff.sqrt(), delta, c.xi);
                }
            }
        }
        if let Some((h, _)) = self.wall_state() {
            for c in self.wall_contacts.iter().filter(|c| c.touching) {
                let k = &self.kin[c.grain as usize];
                let rg = self.props[c.grain as usize].radius;
                let delta = rg - wall_gaps(k.x, h)[c.wall as usize];
                if delta > 0.0 {
                    u += elastic_energy(&self.laws.grain_wall, rg.sqrt(), delta, c.xi);
                }
            }
        }
        u
    }

    /// Translational and rotational kinetic energy (J), summed in fixed chunks in grain order.
    pub fn kinetic_energy(&self) -> (f64, f64) {
        let mut trans = 0.0;
        let mut rot = 0.0;
        for (ks, ps) in self
            .kin
            .chunks(REDUCE_CHUNK)
            .zip(self.props.chunks(REDUCE_CHUNK))
        {
            let (mut a, mut b) = (0.0, 0.0);
            for (k, p) in ks.iter().zip(ps) {
                a += 0.5 * p.mass * (k.v[0] * k.v[0] + k.v[1] * k.v[1]);
                b += 0.5 * k.omega * k.omega / p.inv_inertia;
            }
            trans += a;
            rot += b;
        }
        (trans, rot)
    }

    /// Number of grains whose basal flag is `stuck`.
    pub fn stuck_count(&self) -> usize {
        self.stuck.iter().filter(|&&s| s).count()
    }

    /// Whether every position, velocity, spin and force is finite.
    pub fn is_finite(&self) -> bool {
        self.kin.iter().all(|k| {
            k.x.iter()
                .chain(&k.v)
                .chain(&k.f)
                .chain([&k.omega, &k.torque])
                .all(|v| v.is_finite())
        })
    }
}

fn plant(list: &mut [BodyContact], saved: &[BodyHistory]) {
    let mut k = 0;
    for h in saved {
        while k < list.len() && (list[k].grain, list[k].wall) < (h.grain, h.wall) {
            k += 1;
        }
        let c = list
            .get_mut(k)
            .filter(|c| (c.grain, c.wall) == (h.grain, h.wall))
            .expect("a touching body contact of the checkpoint is within the neighbour cutoff");
        c.xi = h.xi;
        c.touching = true;
    }
}

/// Distances from a centre to the four walls (left, right, bottom, top) at half-widths h.
#[inline]
fn wall_gaps(x: [f64; 2], h: [f64; 2]) -> [f64; 4] {
    [x[0] + h[0], h[0] - x[0], x[1] + h[1], h[1] - x[1]]
}
