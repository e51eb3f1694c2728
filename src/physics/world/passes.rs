//! The two passes of the team that make a step's forces and per-grain pass
//! ([`World::step_passes`]): the kernel work is in `forces.rs` and `bodies.rs`, the per-grain
//! work in `per_grain.rs`.

use super::bodies::{IntruderPass, WallPass, add_body_contacts, add_wall_work};
use super::forces::{CrossPairs, Grains, RangeItem, Shared, pair_range};
use super::per_grain::{BlockShare, PerGrain};
use super::*;
use crate::physics::lanes::with_best_lanes;
use dragnet_team::Team;

impl World {
    /// The forces of the current pre-force state and the per-grain pass, in two passes of the
    /// team (one share per thread, [`World::build_shares`]):
    ///
    /// 1. each thread's cross pairs through the kernel (their outputs into `cross_out`), and
    ///    on the last thread the intruder's contacts;
    /// 2. each thread's wall contacts (its own grains'), its ranges ([`pair_range`]: every
    ///    touching pair added to its two grains' [`ContactSum`]s), then its grains' intruder
    ///    and wall contacts ([`add_body_contacts`]), then its grains through the per-grain pass
    ///    ([`BlockShare::run`]; the grains that end a ledger block an earlier thread began
    ///    through [`BlockShare::record`], whose terms the caller then adds to that block's
    ///    partial in grain order).
    ///
    /// A range's pairs touch only its own grains (its pairs with a later range's grain are
    /// cross pairs, done in pass 1), so in pass 2 a thread reads and moves only its own grains
    /// and needs no barrier between its pair work and its per-grain work. Its grains' wall
    /// contacts are its own too (with the vCPUs far apart, evaluating them all on one thread
    /// moved each wall grain's record across and back every step: D34); the walls' work is
    /// added after the pass in list order, or not at all where every term is zero (walls at
    /// rest), which leaves the sum as it is.
    ///
    /// The sums are those of a walk over each grain's pairs in partner-id order, on any thread
    /// count. A pair within one range adds to both its grains there, in list order, which is
    /// each grain's partner-id order. A cross pair's second grain starts its sum with it (its
    /// first grain has a lower id than any partner from the grain's own range), and its first
    /// grain's range adds it where the pair stands in the list. A pair that does not touch adds
    /// nothing, as its exact zeros would leave a sum that starts at +0.0 unchanged. Then come
    /// the grain's intruder contact and its wall contacts, by wall.
    ///
    /// A pair's outputs are stored in the list's `pair_out` only if `keep_outputs` (a step
    /// whose caller may read them) or if it is a cross pair; the sums take them as they come
    /// from the kernel either way.
    pub(super) fn step_passes(&mut self, team: &Team, keep_outputs: bool, kick: bool, drift: bool) {
        let threads = team.threads();
        assert_eq!(
            self.scratch.threads, threads,
            "shares built for another team size"
        );
        assert!(
            self.applied.is_empty() || self.applied.len() == self.kin.len(),
            "World::applied has {} entries for {} grains: it must be empty or one per grain",
            self.applied.len(),
            self.kin.len()
        );
        debug_assert_eq!(self.lists.pair_out.len(), self.lists.pairs.len());
        let law = self.laws.grain_grain;
        let law_wall = self.laws.grain_wall;
        let dt = self.dt;
        let n = self.kin.len();
        self.scratch.contact_sums.resize(n, ContactSum::default());
        self.scratch
            .partials
            .resize(n.div_ceil(REDUCE_CHUNK), [0.0; 4]);

        // Pass 1: the cross pairs, and the intruder on the last thread.
        let mut bodies = Some(IntruderPass {
            intruder: self.intruder.zip(self.intruder_state()),
            laws: &self.laws,
            props: &self.props,
            kin: &self.kin,
            dt,
        });
        let mut firsts: [Option<CrossFirst>; MAX_TEAM] = std::array::from_fn(|_| None);
        {
            let shares = &self.scratch.shares;
            let (mut pairs, mut outs) = (&mut self.lists.pairs[..], &mut self.lists.pair_out[..]);
            let mut cross_out = &mut self.scratch.cross_out[..];
            let mut intruder = Some(&mut self.lists.intruder_contacts[..]);
            for (t, (share, first)) in shares.iter().zip(&mut firsts).enumerate() {
                let len = share.pair_hi - share.pair_lo;
                let (p, o) = (front(&mut pairs, len), front(&mut outs, len));
                let c = front(&mut cross_out, share.cross_hi - share.cross_lo);
                let last = t + 1 == threads;
                *first = Some(CrossFirst {
                    cross: CrossPairs {
                        law: &law,
                        kin: &self.kin,
                        dt,
                        cross: &self.scratch.cross[share.cross_lo..share.cross_hi],
                        pair_lo: share.pair_lo,
                        pairs: p,
                        outs: o,
                        cross_out: c,
                        ledger: self.energy_ledger,
                    },
                    bodies: if last {
                        bodies.take().zip(intruder.take())
                    } else {
                        None
                    },
                    result: None,
                });
            }
        }
        team.each(&mut firsts[..threads], |_, first| {
            if let Some(first) = first {
                first.run();
            }
        });
        let (intruder_force, intruder_work) = firsts[threads - 1]
            .as_mut()
            .and_then(|f| f.result.take())
            .expect("the last share runs the intruder");
        self.intruder_force = intruder_force;

        // Pass 2: each thread's wall contacts and ranges, its grains' body contacts, its grains.
        let pass = PerGrain {
            half: 0.5 * dt,
            dt,
            kick,
            drift,
            basal: self.laws.basal,
            viscous: self.laws.viscous,
            ledger: self.energy_ledger,
        };
        assert_eq!(
            self.verlet.ref_x.len(),
            n,
            "the per-grain pass before the first list build"
        );
        let shared = Shared {
            law: &law,
            applied: &self.applied,
            cross_out: &self.scratch.cross_out,
            cross_in: &self.scratch.cross_in,
            dt,
            keep_outputs,
            ledger: self.energy_ledger,
        };
        let wall_state = self.wall_state();
        let walls = wall_state.map(|w| WallPass {
            walls: w,
            law: &law_wall,
            props: &self.props,
            dt,
        });
        // Each thread's pass, and whether every term of its walls' work was zero.
        let mut seconds: [(Option<ThreadPass>, bool); MAX_TEAM] =
            std::array::from_fn(|_| (None, true));
        {
            let mut wall_contacts = &mut self.lists.wall_contacts[..];
            let shares = &self.scratch.shares;
            let (mut pairs, mut outs) = (&mut self.lists.pairs[..], &mut self.lists.pair_out[..]);
            let mut grains = BlockShare {
                ks: &mut self.kin,
                ps: &self.props,
                ss: &mut self.stuck,
                cs: &mut self.scratch.contact_sums,
                partials: &mut self.scratch.partials,
            };
            let mut terms = &mut self.scratch.terms[..];
            for (share, (second, _)) in shares.iter().zip(&mut seconds) {
                let len = share.pair_hi - share.pair_lo;
                let (p, o) = (front(&mut pairs, len), front(&mut outs, len));
                let grain_count = share.grain_hi - share.grain_lo;
                let (own, rest) = grains.split(grain_count, share.block_hi - share.block_lo);
                grains = rest;
                let own_terms = front(&mut terms, grain_count);
                *second = Some(ThreadPass {
                    ranges: &self.scratch.ranges[share.range_lo..share.range_hi],
                    pairs: p,
                    outs: o,
                    grains: own,
                    terms: own_terms,
                    grain_lo: share.grain_lo,
                    tail: (share.block_lo * REDUCE_CHUNK).min(share.grain_hi) - share.grain_lo,
                    intruder: &self.lists.intruder_contacts[share.intruder.clone()],
                    walls: front(&mut wall_contacts, share.walls.len()),
                });
            }
        }
        team.each(&mut seconds[..threads], |_, (second, zero_work)| {
            if let Some(second) = second.take() {
                *zero_work = second.run(&shared, &pass, walls.as_ref());
            }
        });
        let mut boundary_work = intruder_work;
        if let Some(w) = wall_state
            && !seconds[..threads].iter().all(|(_, zero)| *zero)
        {
            add_wall_work(&mut boundary_work, w, &self.lists.wall_contacts, dt);
        }
        self.step_energy.boundary_work = boundary_work;

        // A block that straddles threads: its later grains' terms after its first thread's
        // partial, in grain order (the sums of one walk over the block).
        for &(b, head_end) in &self.scratch.straddles {
            let end = ((b + 1) * REDUCE_CHUNK).min(n);
            let partial = &mut self.scratch.partials[b];
            for t in &self.scratch.terms[head_end..end] {
                partial[0] += t[0];
                partial[1] += t[1];
                partial[2] += t[2];
                partial[3] = partial[3].max(t[3]);
            }
        }
        self.finish_ledger(drift);
    }
}

/// Pass 1 of one thread: its cross pairs, and on the last thread the intruder's contacts with
/// what they return (the force on the intruder and its work).
struct CrossFirst<'a> {
    cross: CrossPairs<'a>,
    bodies: Option<(IntruderPass<'a>, &'a mut [BodyContact])>,
    result: Option<([f64; 2], f64)>,
}

impl CrossFirst<'_> {
    fn run(&mut self) {
        let CrossFirst {
            cross,
            bodies,
            result,
        } = self;
        with_best_lanes(cross);
        if let Some((pass, intruder)) = bodies {
            *result = Some(pass.run(intruder));
        }
    }
}

/// Pass 2 of one thread: its ranges with their pairs, and its grains.
struct ThreadPass<'a> {
    ranges: &'a [PairRange],
    pairs: &'a mut [Pair],
    outs: &'a mut [PairOut],
    /// The thread's grains (`grain_lo..`), with the partials of the blocks that start among
    /// them.
    grains: BlockShare<'a>,
    /// Ledger terms of its grains, written for the first `tail` (the end of a block that an
    /// earlier thread began).
    terms: &'a mut [[f64; 4]],
    grain_lo: usize,
    tail: usize,
    /// Its grains' intruder and wall contacts (the latter evaluated here).
    intruder: &'a [BodyContact],
    walls: &'a mut [BodyContact],
}

impl ThreadPass<'_> {
    /// Returns whether every term of its walls' work was zero ([`WallPass::run`]).
    fn run(self, shared: &Shared<'_>, pass: &PerGrain, wall_pass: Option<&WallPass<'_>>) -> bool {
        let ThreadPass {
            ranges,
            mut pairs,
            mut outs,
            grains,
            terms,
            grain_lo,
            tail,
            intruder,
            walls,
        } = self;
        let zero_work = wall_pass.is_none_or(|w| w.run(grains.ks, grain_lo, walls));
        {
            let own = Grains {
                kin: grains.ks,
                g0: grain_lo,
            };
            let mut sums = &mut grains.cs[..];
            for range in ranges {
                let len = range.pair_hi - range.pair_lo;
                let (p, o) = (front(&mut pairs, len), front(&mut outs, len));
                let s = front(&mut sums, range.grain_hi - range.grain_lo);
                pair_range(RangeItem {
                    shared,
                    grains: own,
                    range,
                    pairs: p,
                    outs: o,
                    sums: s,
                });
            }
        }
        add_body_contacts(grains.cs, grain_lo, intruder, walls);
        let (continued, blocks) = grains.split(tail, 0);
        if tail > 0 {
            continued.record(pass, &mut terms[..tail]);
        }
        blocks.run(pass);
        zero_work
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lattice of 2 208 polyurethane grains 3.9 mm apart, 4 mm across (so touching; the
    /// step goes parallel from 2 048), with Coulomb-stick basal friction, between fixed walls
    /// 0.1 m from the centre, no intruder, Δt = 10 µs, skin 0.1 mm; grain (a, b) moves and
    /// spins as `motion(a, b)` says ([v_x, v_y], ω).
    fn lattice(motion: impl Fn(usize, usize) -> ([f64; 2], f64)) -> World {
        use crate::physics::basal::{BasalGrain, BasalVariant};
        use crate::physics::contact::{Elastic, PairLaw};
        let grain = Elastic {
            young: 4.14e6,
            poisson: 0.49,
        };
        let glass = Elastic {
            young: 7.0e10,
            poisson: 0.2,
        };
        let (radius, mass) = (2e-3, 1280.0 * std::f64::consts::PI * 4e-6 * 3.2e-3);
        let props = GrainProps {
            radius,
            mass,
            inv_mass: 1.0 / mass,
            inv_inertia: 2.0 / (mass * radius * radius),
            basal: BasalGrain {
                static_force: 0.7 * mass * 9.81,
                dynamic_force: 0.4 * mass * 9.81,
            },
        };
        let mut kin = Vec::new();
        for a in 0..48 {
            for b in 0..46 {
                let (v, omega) = motion(a, b);
                kin.push(Kin {
                    x: [-0.0917 + 0.0039 * a as f64, -0.0878 + 0.0039 * b as f64],
                    v,
                    omega,
                    f: [0.0; 2],
                    torque: 0.0,
                });
            }
        }
        let laws = Laws {
            grain_grain: PairLaw::new(grain, grain, 0.3, 1.2, false),
            grain_intruder: PairLaw::new(grain, glass, 0.3, 0.5, false),
            grain_wall: PairLaw::new(grain, glass, 0.3, 0.5, false),
            basal: Some(BasalLaw {
                variant: BasalVariant::CoulombStick,
                v_threshold: 5e-4,
                scale: 1.0,
                intruder_force: 0.0,
            }),
            viscous: 0.0,
        };
        let mut w = World::new(vec![props; kin.len()], kin, laws, 1e-5, 1e-4);
        w.walls = Some(WallMotion::fixed([0.1, 0.1]));
        w
    }

    /// `f` on a pool of `threads` threads.
    fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    /// The pair pass adds to contact sums that it expects at +0.0 (it does not write them
    /// first): the per-grain pass must leave every grain's sums zeroed after each step, on
    /// both kinds of step and on 1 and 2 threads. A release build skips the pair pass's
    /// `debug_assert`, so this is the invariant's check where the tests run.
    #[test]
    fn every_step_leaves_the_contact_sums_zeroed() {
        for threads in [1, 2] {
            on_threads(threads, || {
                let mut w = lattice(|a, b| {
                    let omega = if (a + b) % 2 == 0 { 5.0 } else { -3.0 };
                    ([0.01, 0.0], omega)
                });
                for n in 0..200 {
                    if n % 2 == 0 {
                        w.step();
                    } else {
                        w.step_observed(&mut |_| {});
                    }
                    let touching = w.lists.pairs.iter().filter(|p| p.touching).count();
                    assert!(touching > 0, "the lattice's grains must touch");
                    assert!(
                        w.scratch
                            .contact_sums
                            .iter()
                            .all(|s| *s == ContactSum::default()),
                        "step {n} on {threads} thread(s) left a grain's contact sums non-zero"
                    );
                }
            });
        }
    }

    /// The energy ledger only reads the dynamics: a world stepped without it
    /// ([`World::energy_ledger`] off) holds the same grains and springs bit for bit as one
    /// stepped with it, on both kinds of step and on 1 and 2 threads, with basal friction and
    /// viscous drag (the two losses the per-grain pass books); its ledger terms are NaN.
    #[test]
    fn the_ledger_reads_the_dynamics_and_never_writes_them() {
        let bits = |w: &World| {
            let grains: Vec<[u64; 5]> = w
                .kin
                .iter()
                .map(|k| [k.x[0], k.x[1], k.v[0], k.v[1], k.omega].map(f64::to_bits))
                .collect();
            let springs: Vec<[u64; 2]> = w
                .lists
                .pairs
                .iter()
                .map(|p| p.xi.map(f64::to_bits))
                .collect();
            (grains, springs, w.stuck.clone())
        };
        for threads in [1, 2] {
            on_threads(threads, || {
                let start = |ledger| {
                    let mut w = lattice(|a, b| {
                        let v = [0.03 * ((a % 3) as f64 - 1.0), 0.02 * ((b % 2) as f64)];
                        (v, if (a + b) % 2 == 0 { 5.0 } else { -3.0 })
                    });
                    w.laws.viscous = 2.0;
                    w.energy_ledger = ledger;
                    w
                };
                let (mut booked, mut unbooked) = (start(true), start(false));
                let mut dissipated = 0.0;
                for n in 0..300 {
                    for w in [&mut booked, &mut unbooked] {
                        if n % 3 == 0 {
                            w.step_observed(&mut |_| {});
                        } else {
                            w.step();
                        }
                    }
                    assert!(
                        bits(&booked) == bits(&unbooked),
                        "step {n}, {threads} thread(s)"
                    );
                    let (e, f) = (booked.step_energy, unbooked.step_energy);
                    assert!(e.contact_dissipation.is_finite() && e.basal_dissipation.is_finite());
                    assert!(f.contact_dissipation.is_nan() && f.basal_dissipation.is_nan());
                    assert!(f.history_work.is_nan());
                    dissipated += e.contact_dissipation;
                }
                assert!(dissipated > 0.0, "the lattice's contacts must dissipate");
            });
        }
    }

    /// The list is rebuilt at exactly the steps where the exact rule (some grain moved more
    /// than half the skin from its position at the last build) asks for it, although the step
    /// measures only a bound on the displacement (`VerletBook::disp_bound`), which must stay
    /// above every grain's displacement. Grains of random speeds up to 0.4 m/s, so that the
    /// bound, the fastest grain's path, runs well ahead of most grains' displacement; every
    /// other step the positions are also remapped towards the centre by 10⁻⁴ (the affine
    /// compression's move, [`World::remap_positions`], up to 9 µm a grain); both kinds of
    /// step, 1 and 2 threads.
    #[test]
    fn the_list_is_rebuilt_where_the_exact_displacement_asks() {
        let mut rng = crate::rng::Rng::new(26);
        let motion: Vec<([f64; 2], f64)> = (0..48 * 46)
            .map(|_| {
                let v = [rng.range(-0.4, 0.4), rng.range(-0.4, 0.4)];
                (v, rng.range(-25.0, 25.0))
            })
            .collect();
        for threads in [1, 2] {
            on_threads(threads, || {
                let mut w = lattice(|a, b| motion[a * 46 + b]);
                w.step();
                let mut rebuilds = 0;
                for n in 0..1500 {
                    if n % 2 == 1 {
                        w.remap_positions([1.0 - 1e-4, 1.0 - 1e-4]);
                    }
                    let exact = w
                        .kin
                        .iter()
                        .zip(&w.verlet.ref_x)
                        .map(|(k, r)| {
                            let (dx, dy) = (k.x[0] - r[0], k.x[1] - r[1]);
                            dx * dx + dy * dy
                        })
                        .fold(0.0f64, f64::max)
                        .sqrt();
                    assert!(
                        exact <= w.verlet.disp_bound,
                        "step {n}: a grain moved {exact} m, beyond the bound {}",
                        w.verlet.disp_bound
                    );
                    let before = w.rebuilds;
                    if n % 3 == 0 {
                        w.step_observed(&mut |_| {});
                    } else {
                        w.step();
                    }
                    let rebuilt = w.rebuilds - before;
                    assert_eq!(
                        rebuilt,
                        u64::from(2.0 * exact > w.skin),
                        "step {n}: largest displacement {exact} m against the skin {} m",
                        w.skin
                    );
                    rebuilds += rebuilt;
                }
                assert!(rebuilds > 5, "{rebuilds} rebuilds: the grains must move");
            });
        }
    }
}
