//! The DEM engine: grains, optional walls and intruder, and the velocity-Verlet step
//! (docs/PHYSICS.md §5.1).
//!
//! One [`World::step`]:
//! 1. first half-kick and drift of every grain; kinematic bodies move to t_{n+1};
//! 2. Verlet-list rebuild if some grain, wall or the intruder moved more than the skin allows;
//! 3. grain–grain contact forces, in parallel over runs of grains, each touching pair added
//!    to its two grains' sums so that every grain sums its pairs in partner-id order;
//! 4. grain–intruder then grain–wall contacts (few, sequential, in grain order);
//! 5. per grain, in parallel: its pair sums plus its intruder and wall contacts, basal
//!    friction and viscous drag (post-force), second half-kick.
//!
//! [`World::step`] and [`World::step_light`] do 1 of the next step inside 5 (one pass over
//! the grains fewer); [`World::step_observed`], whose observer sees the full-step state
//! between 5 and 1, keeps them apart. Both compute the same bits.
//!
//! Floating-point sums are always taken in an order fixed by grain ids, never by thread
//! scheduling or by when the neighbour list was built, so a run is bitwise identical on any
//! thread count and across a checkpoint/resume. The step does no I/O and, once the buffers
//! have grown to the scene, no allocation.
//!
//! The parallel passes run on a [`Team`] (crates/team): the calling thread and fixed helpers
//! that spin between passes instead of sleeping, each pass split into one share per thread
//! (DECISIONS.md D34). A world too small for threads runs the same shares on the caller alone.

use dragnet_team::Team;

mod bodies;
mod forces;
mod history;
mod neighbours;
mod observe;
mod passes;
mod per_grain;
mod types;

pub use types::*;

use crate::physics::neighbor::CellList;

/// How the pair pass is split into work items and when a world uses threads.
///
/// No pass reduces floating-point values across items (the ledger's blocks are fixed by
/// [`REDUCE_CHUNK`], not by the split), so the split never changes a result: by default one
/// range per thread (`World::build_shares`). Setting the environment variable
/// `DRAGNET_PARALLEL_TEST=1` makes even a tiny scene use threads and short ranges, and
/// `DRAGNET_PARALLEL_TEST=shares` threads with the default one range per thread, so that
/// tests exercise both threaded paths on scenes that run in seconds.
#[derive(Debug, Clone, Copy)]
struct Split {
    /// Grains of one work item of the pair pass ([`PairRange`]); `None`: one item per thread
    /// (see `World::build_shares`).
    range_grains: Option<usize>,
    parallel_min_grains: usize,
}

/// Chunk of every floating-point reduction over grains (partial sums combined in order): a
/// constant, unlike [`Split`], because it does shape the rounding.
pub(crate) const REDUCE_CHUNK: usize = 512;

fn split() -> Split {
    static SPLIT: std::sync::OnceLock<Split> = std::sync::OnceLock::new();
    *SPLIT.get_or_init(|| {
        let test = std::env::var_os("DRAGNET_PARALLEL_TEST");
        if test.as_ref().is_some_and(|v| v == "1") {
            Split {
                range_grains: Some(64),
                parallel_min_grains: 0,
            }
        } else if test.is_some_and(|v| v == "shares") {
            Split {
                range_grains: None,
                parallel_min_grains: 0,
            }
        } else {
            Split {
                range_grains: None,
                parallel_min_grains: 2048,
            }
        }
    })
}

/// The engine: the state a checkpoint keeps ([`World::dyn_state`]: the grains' columns, the
/// step and the contact histories in `lists`), the constants and bodies the scene fixes, and
/// what the step derives from them (`verlet`, `scratch`).
#[derive(Debug, Clone)]
pub struct World {
    /// Per-grain constants.
    pub props: Vec<GrainProps>,
    /// Per grain, a steady applied force (N), each component +0.0 where zero (force sums
    /// start at +0.0); empty where no grain has one, as in every scene of the paper, so that
    /// the pair pass then starts each grain's sums at zero without reading a record for it.
    /// Either empty or one entry per grain.
    pub applied: Vec<[f64; 2]>,
    /// Per-grain kinematics. Positions moved other than by the step need
    /// [`World::invalidate_neighbours`] (or [`World::remap_positions`], which does its own
    /// accounting): the Verlet list's trigger sees only the step's drifts.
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
    /// The energy ledger of the last step (its dissipation and history terms NaN without
    /// [`World::energy_ledger`]).
    pub step_energy: StepEnergy,
    /// Whether the step books its energy ledger: the contacts' dissipation and history work
    /// and the basal loss (D11). Off, the dynamics are the same bits (the ledger only reads
    /// them) and the step 5–10 % cheaper; the step's dissipation and history terms are then
    /// NaN, so no budget can be closed by mistake on them (DECISIONS.md D32). On by default.
    pub energy_ledger: bool,
    /// The contact lists with their tangential histories (state a checkpoint keeps, through
    /// [`World::dyn_state`]) and the outputs of their last evaluation.
    lists: ContactLists,
    /// When the lists were built and what a rebuild needs (no physics).
    verlet: VerletBook,
    /// The force passes' buffers and work items, derived from the lists (no state).
    scratch: StepScratch,
    split: Split,
    /// Whether the first force evaluation (LIGGGHTS `setup()`) has happened.
    started: bool,
    /// Whether `lists.pair_out` holds the last evaluation's outputs of every touching pair
    /// (false after a fused step, which keeps only the cross pairs').
    outputs_kept: bool,
    /// Neighbour-list rebuilds so far (a performance counter, not state).
    pub rebuilds: u64,
    /// Exact displacement checks so far, made when the displacement bound passed half the
    /// skin (`World::needs_rebuild`; a performance counter, not state).
    pub trigger_checks: u64,
}

/// The listed contacts of a world: the Verlet list of grain pairs, the grains near the
/// intruder and the walls, each entry with its tangential history, and the outputs of the last
/// evaluation. The histories are the part of a step's state that is not per grain.
#[derive(Debug, Clone, Default)]
struct ContactLists {
    /// Grain pairs within the cutoff, sorted by (i, j).
    pairs: Vec<Pair>,
    /// The outputs of each pair's last evaluation, by position in `pairs`: those of the pairs
    /// that touch as of the last observed step ([`World::step_observed`],
    /// [`World::evaluate_forces`]), which is all [`World::contacts`] reads, and those of the
    /// cross pairs as of every step. A fused step ([`World::step_light`]), whose caller sees
    /// no pair, does not store the others (DECISIONS.md D30).
    pair_out: Vec<PairOut>,
    /// The previous pair list, kept across a rebuild to carry its histories over.
    spare_pairs: Vec<Pair>,
    /// Grains near the intruder, sorted.
    intruder_contacts: Vec<BodyContact>,
    /// (grain, wall) entries near the walls, sorted.
    wall_contacts: Vec<BodyContact>,
    /// The previous body list, kept across a rebuild like `spare_pairs`.
    spare_bodies: Vec<BodyContact>,
}

/// The Verlet list's bookkeeping: the positions at the last build and a bound on the grains'
/// displacement since, which decide the next rebuild, and the rebuild's own buffers.
#[derive(Debug, Clone, Default)]
struct VerletBook {
    cells: CellList,
    pair_ids: Vec<(u32, u32)>,
    positions: Vec<[f64; 2]>,
    radii: Vec<f64>,
    /// Grain positions at the last build.
    ref_x: Vec<[f64; 2]>,
    ref_intruder: [f64; 2],
    ref_walls: [f64; 2],
    list_valid: bool,
    /// A bound on every grain's displacement since the last list build (m): the sum over the
    /// drifts of Δt times the fastest grain's speed, reset to the exact largest displacement
    /// whenever it passes half the skin ([`World::needs_rebuild`]).
    disp_bound: f64,
}

/// The buffers of the force passes, rewritten within each step, and the pair pass's work
/// items, fixed at each list build.
#[derive(Debug, Clone, Default)]
struct StepScratch {
    /// Per [`REDUCE_CHUNK`] block of grains: its energy-ledger sums (contact dissipation,
    /// basal loss, history work) and, on a fused step, its largest squared drift speed.
    partials: Vec<[f64; 4]>,
    /// Per grain, its contact sums, added to by the pair pass and read by the per-grain
    /// pass, which leaves them at +0.0 for the next step's pair pass (D30): between steps
    /// every entry is `ContactSum::default()`.
    contact_sums: Vec<ContactSum>,
    /// The pair pass's work items, fixed at each list build ([`Split`]).
    ranges: Vec<PairRange>,
    /// The cross pairs (first grain in one range, second in a later one), in list order.
    cross: Vec<u32>,
    /// Their outputs of this step, by position in `cross`.
    cross_out: Vec<PairOut>,
    /// (second grain, position in `cross`) of every cross pair, sorted: what each grain gets
    /// from earlier ranges, in partner-id order.
    cross_in: Vec<(u32, u32)>,
    /// What each thread of the team takes of the ranges and the grains.
    shares: Vec<ThreadShare>,
    /// The blocks of [`REDUCE_CHUNK`] grains that run on from one share into later ones, in
    /// order, each with the end of its first share's grains.
    straddles: Vec<(usize, usize)>,
    /// Per grain, its ledger terms and squared drift speed, where a thread that continues
    /// a straddling block leaves them (only those grains' entries are read).
    terms: Vec<[f64; 4]>,
    /// The team size the shares are for.
    threads: usize,
}

impl World {
    /// A world of grains with the given constants and kinematics.
    pub fn new(props: Vec<GrainProps>, kin: Vec<Kin>, laws: Laws, dt: f64, skin: f64) -> Self {
        let n = props.len();
        assert_eq!(n, kin.len());
        assert!(n < u32::MAX as usize, "too many grains");
        World {
            props,
            applied: Vec::new(),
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
            energy_ledger: true,
            lists: ContactLists::default(),
            verlet: VerletBook::default(),
            scratch: StepScratch::default(),
            split: split(),
            started: false,
            outputs_kept: true,
            rebuilds: 0,
            trigger_checks: 0,
        }
    }

    /// Threads for this world's passes: the rayon pool's size (`--threads`,
    /// `RAYON_NUM_THREADS`), but never more than the cores this process may use (a team
    /// waits by spinning, and more threads than cores turn every pass into a round of
    /// time slices: 3 threads on 2 cores ran the tiny scene in 31 s against 1.5 s on one,
    /// D34) nor [`MAX_TEAM`]; 1 for a world of fewer than `parallel_min_grains` grains.
    fn team_size(&self) -> usize {
        static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
        let cores =
            *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        if self.kin.len() >= self.split.parallel_min_grains {
            rayon::current_num_threads().min(cores).clamp(1, MAX_TEAM)
        } else {
            1
        }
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
        self.verlet.list_valid = false;
    }

    /// Advances the world by one step, with the next step's first half-kick and drift done in
    /// the per-grain pass (one pass over the grains fewer; the same operations in the same
    /// order, so the same bits as [`World::step_observed`]).
    pub fn step(&mut self) {
        self.step_light(&mut |_| {});
    }

    /// Advances the world by one step like [`World::step`], showing `observe` what the drift
    /// leaves untouched: the bodies' forces, the intruder's motion and the energy ledger of
    /// step n. An observer that needs the grains' full-step state uses
    /// [`World::step_observed`].
    pub fn step_light(&mut self, observe: &mut dyn FnMut(&StepView)) {
        self.forces(self.started, true, false);
        self.started = true;
        observe(&self.view());
        self.step += 1;
    }

    /// What [`World::step_light`] shows of the current step.
    pub fn view(&self) -> StepView {
        StepView {
            step: self.step,
            time: self.time(),
            intruder: self.intruder_state(),
            intruder_force: self.intruder_force,
            energy: self.step_energy,
        }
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
        self.forces(self.started, false, true);
        self.started = true;
        observe(self);
        self.kick_drift();
        self.step += 1;
    }

    /// Evaluates every force of the current pre-force state: contacts (updating the
    /// tangential histories as the step does) and the post-force rules (basal friction, which
    /// may zero a velocity, and viscous drag). Forces land in `kin[..].f` and `intruder_force`.
    pub fn evaluate_forces(&mut self) {
        self.forces(false, false, true);
    }

    /// Forces of the current pre-force state, then (`kick`) the second half-kick of this step
    /// and (`drift`) the first half-kick and drift of the next; `observed` if the step's
    /// caller may read the grain pairs' forces ([`World::contacts`]), which the pair pass
    /// then keeps.
    fn forces(&mut self, kick: bool, drift: bool, observed: bool) {
        let threads = self.team_size();
        if !self.verlet.list_valid || self.scratch.threads != threads || self.needs_rebuild() {
            self.rebuild();
        }
        with_team(threads, |team| {
            self.step_passes(team, observed, kick, drift)
        });
        self.outputs_kept = observed;
    }

    /// First half-kick and drift; also adds the fastest grain's drift to the displacement
    /// bound since the last Verlet-list build (a max, exact in any order, so the parallel
    /// reduction is deterministic; it only decides when to rebuild anyway).
    fn kick_drift(&mut self) {
        let dt = self.dt;
        let half = 0.5 * dt;
        assert_eq!(
            self.verlet.ref_x.len(),
            self.kin.len(),
            "drift before the first list build"
        );
        /// One thread's grains, and their largest squared drift speed.
        struct Share<'a> {
            kin: &'a mut [Kin],
            props: &'a [GrainProps],
            max_speed2: f64,
        }
        let n = self.kin.len();
        let threads = self.team_size();
        let mut shares: [Option<Share>; MAX_TEAM] = std::array::from_fn(|_| None);
        let (mut kin, mut props) = (&mut self.kin[..], &self.props[..]);
        with_team(threads, |team| {
            for (t, share) in shares[..threads].iter_mut().enumerate() {
                let len = (t + 1) * n / threads - t * n / threads;
                *share = Some(Share {
                    kin: front(&mut kin, len),
                    props: front_of(&mut props, len),
                    max_speed2: 0.0,
                });
            }
            team.each(&mut shares[..threads], |_, share| {
                if let Some(s) = share {
                    s.max_speed2 = s
                        .kin
                        .iter_mut()
                        .zip(s.props)
                        .fold(0.0, |m, (k, p)| m.max(kick_drift_grain(k, p, half, dt)));
                }
            });
        });
        let max_speed2 = shares
            .iter()
            .flatten()
            .fold(0.0f64, |m, s| m.max(s.max_speed2));
        self.verlet.add_drift(dt, max_speed2, self.skin);
    }
}

/// The first `len` elements of `rest`, which keeps the others: a pass's slices dealt out share
/// by share.
fn front<'a, T>(rest: &mut &'a mut [T], len: usize) -> &'a mut [T] {
    rest.split_off_mut(..len).expect("a share within its slice")
}

/// [`front`] for a shared slice.
fn front_of<'a, T>(rest: &mut &'a [T], len: usize) -> &'a [T] {
    rest.split_off(..len).expect("a share within its slice")
}

/// The most threads a world's passes use (the per-pass shares live in arrays of this size,
/// so that no pass allocates).
pub(super) const MAX_TEAM: usize = 64;

thread_local! {
    /// This thread's team for the step's passes, kept from step to step (its helpers spin
    /// between passes) and remade when a world asks for another size; dropped, and its
    /// helpers stopped, when the thread ends.
    static TEAM: std::cell::RefCell<Option<Team>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` with this thread's team of `threads` threads.
fn with_team<R>(threads: usize, f: impl FnOnce(&Team) -> R) -> R {
    TEAM.with_borrow_mut(|slot| {
        if slot.as_ref().is_none_or(|t| t.threads() != threads) {
            *slot = None;
            *slot = Some(Team::new(threads));
        }
        f(slot.as_ref().expect("just made"))
    })
}

/// The first half-kick and drift of one grain; returns its squared drift speed (the drift
/// moves it by Δt times that speed, [`VerletBook::add_drift`]). One function for the separate
/// pass and the fused one, so that both do the same operations.
#[inline(always)]
pub(super) fn kick_drift_grain(k: &mut Kin, p: &GrainProps, half: f64, dt: f64) -> f64 {
    k.v[0] += half * k.f[0] * p.inv_mass;
    k.v[1] += half * k.f[1] * p.inv_mass;
    k.omega += half * k.torque * p.inv_inertia;
    k.x[0] += dt * k.v[0];
    k.x[1] += dt * k.v[1];
    k.v[0] * k.v[0] + k.v[1] * k.v[1]
}

impl VerletBook {
    /// Adds a drift whose fastest grain moved at `max_speed2.sqrt()` to the displacement
    /// bound ([`Self::add_move`] of Δt |v|).
    pub(super) fn add_drift(&mut self, dt: f64, max_speed2: f64, skin: f64) {
        self.add_move(dt * max_speed2.sqrt(), skin);
    }

    /// Adds a move of every grain by at most `d` (m) to the displacement bound, widened by
    /// 10⁻⁹ of itself and 10⁻⁹ of the `skin` for the positions' rounding (at most half an ulp
    /// of a coordinate per move, 10⁻¹⁴ m at 100 m).
    pub(super) fn add_move(&mut self, d: f64, skin: f64) {
        self.disp_bound += d * (1.0 + 1e-9) + 1e-9 * skin;
    }
}
