//! The per-grain pass of a step: each grain's contact resultant, basal friction and viscous
//! drag, the second half-kick, and (fused) the next step's first half-kick and drift.

use super::*;
use crate::physics::basal::{
    BasalGrain, BasalLanes, BasalOutcome, BasalOutcomeRows, BasalVariant, basal_friction,
    literal_mean_in_lanes, literal_mean_rows,
};
use crate::physics::lanes::{Lanes, WithLanes, with_best_lanes};

mod lanes;

impl World {
    /// The step's energy ledger from the blocks' partial sums (contact dissipation, basal
    /// loss, history work), combined in block order (the same bits on any thread count), or
    /// NaN without the ledger ([`World::energy_ledger`]); and on a fused step (`drift`) the
    /// fastest drift added to the displacement bound.
    pub(super) fn finish_ledger(&mut self, drift: bool) {
        let mut total = [0.0; 3];
        let mut speed2 = 0.0f64;
        for p in &self.scratch.partials {
            for a in 0..3 {
                total[a] += p[a];
            }
            speed2 = speed2.max(p[3]);
        }
        if drift {
            self.verlet.add_drift(self.dt, speed2, self.skin);
        }
        if !self.energy_ledger {
            // The bodies' contacts still book theirs (a few hundred scalar evaluations), so
            // the sums hold only part of the ledger: none is reported.
            total = [f64::NAN; 3];
        }
        self.step_energy.contact_dissipation = total[0];
        self.step_energy.basal_dissipation = total[1];
        self.step_energy.history_work = total[2];
    }
}

/// Consecutive grains, from the first grain of a block of [`REDUCE_CHUNK`] on (or, for
/// [`BlockShare::record`], the end of one): their records and contact sums, and the partial
/// sums of the blocks a thread of the per-grain pass works through in order
/// (`World::step_passes`).
pub(super) struct BlockShare<'a> {
    pub(super) ks: &'a mut [Kin],
    pub(super) ps: &'a [GrainProps],
    pub(super) ss: &'a mut [bool],
    pub(super) cs: &'a mut [ContactSum],
    pub(super) partials: &'a mut [[f64; 4]],
}

impl<'a> BlockShare<'a> {
    /// The first `grains` grains with the first `blocks` partials, and the rest.
    pub(super) fn split(self, grains: usize, blocks: usize) -> (BlockShare<'a>, BlockShare<'a>) {
        let (ks, ks_rest) = self.ks.split_at_mut(grains);
        let (ps, ps_rest) = self.ps.split_at(grains);
        let (ss, ss_rest) = self.ss.split_at_mut(grains);
        let (cs, cs_rest) = self.cs.split_at_mut(grains);
        let (partials, partials_rest) = self.partials.split_at_mut(blocks);
        (
            BlockShare {
                ks,
                ps,
                ss,
                cs,
                partials,
            },
            BlockShare {
                ks: ks_rest,
                ps: ps_rest,
                ss: ss_rest,
                cs: cs_rest,
                partials: partials_rest,
            },
        )
    }

    /// The grains block by block (one per partial) in order, each through [`BlockJob`] in the
    /// CPU's best lanes: the post-force modifiers (viscous drag, basal friction, §4.2), if
    /// `kick` the second half-kick, if `drift` the next step's first half-kick and drift; its
    /// ledger terms summed in grain order and its largest squared drift speed into its partial.
    pub(super) fn run(self, pass: &PerGrain) {
        BLOCK_OUTCOMES.with_borrow_mut(|(outcomes, rows)| {
            outcomes.resize(REDUCE_CHUNK, BasalOutcome::default());
            rows.resize(REDUCE_CHUNK / 4, BasalOutcomeRows::default());
            let blocks = self
                .ks
                .chunks_mut(REDUCE_CHUNK)
                .zip(self.ps.chunks(REDUCE_CHUNK))
                .zip(self.ss.chunks_mut(REDUCE_CHUNK))
                .zip(self.cs.chunks_mut(REDUCE_CHUNK))
                .zip(self.partials.iter_mut());
            for ((((ks, ps), ss), cs), out) in blocks {
                let n = ks.len();
                *out = with_best_lanes(BlockJob {
                    pass,
                    ks,
                    ps,
                    ss,
                    bo: &mut outcomes[..n],
                    rows: &mut rows[..n / 4],
                    cs,
                    terms: None,
                });
            }
        })
    }

    /// [`Self::run`] for grains that continue a block another thread began (at most one
    /// block's worth, one [`BlockJob`]): each grain's ledger terms and squared drift speed
    /// into `terms` instead of a partial.
    pub(super) fn record(self, pass: &PerGrain, terms: &mut [[f64; 4]]) {
        let n = self.ks.len();
        debug_assert!(n <= REDUCE_CHUNK && terms.len() == n);
        BLOCK_OUTCOMES.with_borrow_mut(|(outcomes, _)| {
            outcomes.resize(REDUCE_CHUNK, BasalOutcome::default());
            with_best_lanes(BlockJob {
                pass,
                ks: self.ks,
                ps: self.ps,
                ss: self.ss,
                bo: &mut outcomes[..n],
                // No rows: a block's continuation records per-grain terms, so its sweep 2
                // is the scalar one, which reads `bo` only.
                rows: &mut [],
                cs: self.cs,
                terms: Some(terms),
            });
        })
    }
}

thread_local! {
    /// The basal rule's outcomes of the block a thread works on: written by sweep 1 and read
    /// by sweep 2 while they are in the core's nearest cache, one block's worth per thread
    /// (allocated once), rather than a grain-long scratch streamed through memory each step
    /// (at 127k grains that was 96 bytes a grain of memory traffic). With them, the same
    /// block's outcomes in rows of four, for the traverse's sweep 2 in lanes.
    static BLOCK_OUTCOMES: std::cell::RefCell<(Vec<BasalOutcome>, Vec<BasalOutcomeRows>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

/// What the per-grain pass reads besides its blocks of grains. The sweeps are methods, each
/// `#[inline(always)]`, so that a block compiles into one function in the region that
/// [`with_best_lanes`] picks (closures in another codegen unit would stay outside it).
pub(super) struct PerGrain {
    pub(super) half: f64,
    pub(super) dt: f64,
    pub(super) kick: bool,
    pub(super) drift: bool,
    pub(super) basal: Option<BasalLaw>,
    pub(super) viscous: f64,
    /// [`World::energy_ledger`]: whether sweep 2 computes each grain's basal and viscous loss.
    pub(super) ledger: bool,
}

impl PerGrain {
    /// The viscous drag on a grain, for a scene with `viscous > 0` (sweeps 1 and 2 both
    /// need it; the same operations give the same bits in each). Written as 0 − x, as the
    /// one-loop pass summed it, so that a zero drag is +0.0.
    #[inline(always)]
    fn viscous_loss(&self, k: &Kin, p: &GrainProps) -> [f64; 2] {
        [
            0.0 - self.viscous * p.mass * k.v[0],
            0.0 - self.viscous * p.mass * k.v[1],
        ]
    }

    /// Sweep 1 (only with basal friction): the basal rule on the resultant of the other
    /// forces (`cs`, the grain's contact sums), in a short loop of independent grains, so
    /// that the core can overlap one grain's square root and division with the next grain's.
    #[inline(always)]
    fn rule(&self, k: &Kin, cs: &ContactSum, p: &GrainProps, b: &BasalLaw) -> BasalOutcome {
        let (f, grain) = self.rule_inputs(k, cs, p, b);
        basal_friction(b.variant, grain, b.v_threshold, p.inv_mass, k.v, f)
    }

    /// What the basal rule reads of a grain besides its velocity and 1/m: the resultant of
    /// the other forces (contacts and viscous drag) and its thresholds at the law's scale.
    #[inline(always)]
    fn rule_inputs(
        &self,
        k: &Kin,
        cs: &ContactSum,
        p: &GrainProps,
        b: &BasalLaw,
    ) -> ([f64; 2], BasalGrain) {
        let mut f = cs.force;
        if self.viscous > 0.0 {
            let l = self.viscous_loss(k, p);
            f[0] += l[0];
            f[1] += l[1];
        }
        let grain = BasalGrain {
            static_force: p.basal.static_force * b.scale,
            dynamic_force: p.basal.dynamic_force * b.scale,
        };
        (f, grain)
    }

    /// Sweep 1 under the default `literal-mean` rule: four grains at a time in lanes `L`
    /// ([`literal_mean_in_lanes`], each lane the scalar rule's bits), the inputs of
    /// [`Self::rule_inputs`] gathered from the records as vectors (four consecutive fields of
    /// each record, transposed into rows: values moved) and computed in lanes with its
    /// operations (the viscous drag, the thresholds at the law's scale); the last one to
    /// three grains through [`Self::rule`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn rule_in_lanes<L: Lanes>(
        &self,
        isa: L::Isa,
        reference_dt: f64,
        ks: &[Kin],
        cs: &[ContactSum],
        ps: &[GrainProps],
        bo: &mut [BasalOutcome],
        b: &BasalLaw,
    ) {
        // One loop per case, so that the traverse's (no drag) has no test in it.
        if self.viscous > 0.0 {
            self.rule_in_lanes_with::<L, true, false>(isa, reference_dt, ks, cs, ps, bo, &mut [], b)
        } else {
            self.rule_in_lanes_with::<L, false, false>(
                isa,
                reference_dt,
                ks,
                cs,
                ps,
                bo,
                &mut [],
                b,
            )
        }
    }

    /// [`Self::rule_in_lanes`] for a scene with (`VISCOUS`) or without viscous drag; with
    /// `ROWS` each full group's outcome goes into `rows` as the lanes hold it (for the lanes'
    /// sweep 2, `lanes.rs`), the last one to three grains' into `bo` as always.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn rule_in_lanes_with<L: Lanes, const VISCOUS: bool, const ROWS: bool>(
        &self,
        isa: L::Isa,
        reference_dt: f64,
        ks: &[Kin],
        cs: &[ContactSum],
        ps: &[GrainProps],
        bo: &mut [BasalOutcome],
        rows: &mut [BasalOutcomeRows],
        b: &BasalLaw,
    ) {
        let full = ks.len() - ks.len() % 4;
        for (q, (((k4, c4), p4), o4)) in ks[..full]
            .chunks_exact(4)
            .zip(cs[..full].chunks_exact(4))
            .zip(ps[..full].chunks_exact(4))
            .zip(bo[..full].chunks_exact_mut(4))
            .enumerate()
        {
            let [ux, uy, _, _] = L::transpose([
                motion(isa, &k4[0]),
                motion(isa, &k4[1]),
                motion(isa, &k4[2]),
                motion(isa, &k4[3]),
            ]);
            let [fx, fy, _, _] = contact_rows::<L>(isa, c4);
            let [inv_mass, _, static_force, dynamic_force] = property_rows::<L>(isa, p4);
            let (mut fx, mut fy) = (fx, fy);
            if VISCOUS {
                // `viscous_loss`, 0 − (c m) u, added to the contact resultant.
                let mass = L::from_array(isa, [p4[0].mass, p4[1].mass, p4[2].mass, p4[3].mass]);
                let drag = L::splat(isa, self.viscous) * mass;
                let zero = L::splat(isa, 0.0);
                fx = fx + (zero - drag * ux);
                fy = fy + (zero - drag * uy);
            }
            let scale = L::splat(isa, b.scale);
            let lanes = BasalLanes {
                u: [ux, uy],
                f_contact: [fx, fy],
                static_force: static_force * scale,
                dynamic_force: dynamic_force * scale,
                inv_mass,
            };
            if ROWS {
                rows[q] = literal_mean_rows::<L>(isa, reference_dt, b.v_threshold, &lanes);
            } else {
                o4.copy_from_slice(&literal_mean_in_lanes::<L>(
                    isa,
                    reference_dt,
                    b.v_threshold,
                    &lanes,
                ));
            }
        }
        for (((k, c), p), out) in ks[full..]
            .iter()
            .zip(&cs[full..])
            .zip(&ps[full..])
            .zip(&mut bo[full..])
        {
            *out = self.rule(k, c, p, b);
        }
    }

    /// Sweep 2: the post-force modifiers on the contact resultant `cs` (the basal rule's
    /// outcome from sweep 1), the second half-kick; returns the grain's basal and viscous
    /// loss for the ledger (+0.0 without the ledger, whose terms the compiler then drops: they
    /// only read the dynamics).
    ///
    /// `VISCOUS`, `BASAL` and `KICK` are the pass's `viscous > 0`, `basal.is_some()` and
    /// `kick`, as constants, so that a sweep tests none of them per grain.
    #[inline(always)]
    fn finish<const VISCOUS: bool, const BASAL: bool, const KICK: bool>(
        &self,
        k: &mut Kin,
        cs: &ContactSum,
        p: &GrainProps,
        stuck: &mut bool,
        out: &BasalOutcome,
    ) -> f64 {
        let (half, dt) = (self.half, self.dt);
        let mut f = cs.force;
        k.torque = cs.torque;
        // Non-contact forces, whose work over the step is booked below as F · v^n Δt
        // (v^n = u + ½Δt F/m is the mean of the velocities before and after the step).
        let mut f_loss = [0.0; 2];
        let mut zeroed = 0.0;
        // Half the drift velocity of a grain whose velocity is zeroed (see below).
        let mut zeroed_drift = None;
        if VISCOUS {
            f_loss = self.viscous_loss(k, p);
            f[0] += f_loss[0];
            f[1] += f_loss[1];
        }
        if BASAL {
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
        let mut basal_loss = 0.0;
        if self.ledger {
            basal_loss = zeroed - (f_loss[0] * v_mid[0] + f_loss[1] * v_mid[1]) * dt;
            if let Some(u) = zeroed_drift {
                let f_contact = [f[0] - f_loss[0], f[1] - f_loss[1]];
                basal_loss += (f_contact[0] * u[0] + f_contact[1] * u[1]) * dt;
            }
        }
        if KICK {
            k.v[0] += half * k.f[0] * p.inv_mass;
            k.v[1] += half * k.f[1] * p.inv_mass;
            k.omega += half * k.torque * p.inv_inertia;
        }
        basal_loss
    }
}

/// A grain's v_x, v_y and ω, as one vector with the field after them (consecutive fields of
/// [`Kin`], one load; the fourth lane, the last step's F_x, is not used).
#[inline(always)]
fn motion<L: Lanes>(isa: L::Isa, k: &Kin) -> L {
    L::from_array(isa, [k.v[0], k.v[1], k.omega, k.f[0]])
}

/// A grain's contact resultant F_x, F_y, its torque and dissipation, as one vector
/// (consecutive fields of [`ContactSum`]).
#[inline(always)]
fn contact_resultant<L: Lanes>(isa: L::Isa, c: &ContactSum) -> L {
    L::from_array(isa, [c.force[0], c.force[1], c.torque, c.dissipation])
}

/// A grain's 1/m, 1/I, μ_s m g and μ_d m g, as one vector (consecutive fields of
/// [`GrainProps`]).
#[inline(always)]
fn inverses_and_thresholds<L: Lanes>(isa: L::Isa, p: &GrainProps) -> L {
    L::from_array(
        isa,
        [
            p.inv_mass,
            p.inv_inertia,
            p.basal.static_force,
            p.basal.dynamic_force,
        ],
    )
}

/// Four grains' contact sums as rows: F_x, F_y, torque and dissipation, lane k from grain k.
#[inline(always)]
fn contact_rows<L: Lanes>(isa: L::Isa, c4: &[ContactSum]) -> [L; 4] {
    L::transpose([
        contact_resultant(isa, &c4[0]),
        contact_resultant(isa, &c4[1]),
        contact_resultant(isa, &c4[2]),
        contact_resultant(isa, &c4[3]),
    ])
}

/// Four grains' constants as rows: 1/m, 1/I, μ_s m g and μ_d m g, lane k from grain k.
#[inline(always)]
fn property_rows<L: Lanes>(isa: L::Isa, p4: &[GrainProps]) -> [L; 4] {
    L::transpose([
        inverses_and_thresholds(isa, &p4[0]),
        inverses_and_thresholds(isa, &p4[1]),
        inverses_and_thresholds(isa, &p4[2]),
        inverses_and_thresholds(isa, &p4[3]),
    ])
}

/// One block of the per-grain pass, for the dispatch to the CPU's best instruction set (the
/// `literal-mean` rule runs in its lanes; the rest gains the region's encoding).
struct BlockJob<'p, 'b> {
    pass: &'p PerGrain,
    ks: &'b mut [Kin],
    ps: &'b [GrainProps],
    ss: &'b mut [bool],
    bo: &'b mut [BasalOutcome],
    /// The `literal-mean` rule's outcomes of each full group of four grains in rows, where
    /// sweep 2 runs in lanes (`finish_in_lanes`); `bo` then holds only the last one to three.
    rows: &'b mut [BasalOutcomeRows],
    /// The grains' contact sums (grain pairs, intruder, walls), zeroed once read (the pair
    /// pass of the next step adds to them from +0.0).
    cs: &'b mut [ContactSum],
    /// Where the grains' ledger terms and squared drift speeds go one by one instead of into
    /// the block's sums: a block's part after its first thread's (`World::step_passes`),
    /// which the caller adds to that thread's partial in grain order.
    terms: Option<&'b mut [[f64; 4]]>,
}

impl BlockJob<'_, '_> {
    /// Sweep 2 with the drift over the block, once sweep 1 has left each grain's outcome in
    /// `bo`: its ledger terms summed in grain order (each sum on its own, so the sweeps add in
    /// the order one loop did), and the largest squared drift speed; the pass's flags as constants.
    #[inline(always)]
    fn finish_all(self) -> [f64; 4] {
        let pass = self.pass;
        match (pass.viscous > 0.0, pass.basal.is_some(), pass.kick) {
            (false, false, false) => self.finish_drift::<false, false, false>(),
            (false, false, true) => self.finish_drift::<false, false, true>(),
            (false, true, false) => self.finish_drift::<false, true, false>(),
            (false, true, true) => self.finish_drift::<false, true, true>(),
            (true, false, false) => self.finish_drift::<true, false, false>(),
            (true, false, true) => self.finish_drift::<true, false, true>(),
            (true, true, false) => self.finish_drift::<true, true, false>(),
            (true, true, true) => self.finish_drift::<true, true, true>(),
        }
    }

    /// [`Self::finish_all`] for constant flags, the drift's among them.
    #[inline(always)]
    fn finish_drift<const VISCOUS: bool, const BASAL: bool, const KICK: bool>(self) -> [f64; 4] {
        match (self.pass.drift, self.terms.is_some()) {
            (true, false) => self.finish_loop::<VISCOUS, BASAL, KICK, true, false>([0.0; 4]),
            (false, false) => self.finish_loop::<VISCOUS, BASAL, KICK, false, false>([0.0; 4]),
            (true, true) => self.finish_loop::<VISCOUS, BASAL, KICK, true, true>([0.0; 4]),
            (false, true) => self.finish_loop::<VISCOUS, BASAL, KICK, false, true>([0.0; 4]),
        }
    }

    /// [`Self::finish_all`] for constant flags; `RECORD`: each grain's terms into `terms`.
    #[inline(always)]
    fn finish_loop<
        const VISCOUS: bool,
        const BASAL: bool,
        const KICK: bool,
        const DRIFT: bool,
        const RECORD: bool,
    >(
        self,
        mut sum: [f64; 4],
    ) -> [f64; 4] {
        let BlockJob {
            pass,
            ks,
            ps,
            ss,
            bo,
            rows: _,
            cs,
            terms,
        } = self;
        let terms = terms.unwrap_or_default();
        for (g, ((((k, c), p), s), out)) in ks
            .iter_mut()
            .zip(cs.iter_mut())
            .zip(ps)
            .zip(ss.iter_mut())
            .zip(bo.iter())
            .enumerate()
        {
            let basal = pass.finish::<VISCOUS, BASAL, KICK>(k, c, p, s, out);
            let disp2 = if DRIFT {
                super::kick_drift_grain(k, p, pass.half, pass.dt)
            } else {
                0.0
            };
            if RECORD {
                terms[g] = [c.dissipation, basal, c.history_work, disp2];
            } else {
                sum[0] += c.dissipation;
                sum[2] += c.history_work;
                sum[1] += basal;
                sum[3] = sum[3].max(disp2);
            }
            *c = ContactSum::default();
        }
        sum
    }
}

impl WithLanes for BlockJob<'_, '_> {
    type Output = [f64; 4];
    /// One block: its grains in order, their ledger terms summed from zero in that order
    /// (each sum on its own, so the sweeps add in the order one loop did). The basal rule in a
    /// sweep of its own, so that consecutive grains' square roots and divisions overlap. The
    /// contact sums are read where they are needed (the rule's input, the resultant, the
    /// ledger terms) rather than first copied into the grain records by a sweep of their
    /// own: 5 % of the step (D29).
    #[inline(always)]
    fn run<L: Lanes>(self, isa: L::Isa) -> [f64; 4] {
        let (pass, ks, ps, cs) = (self.pass, &*self.ks, self.ps, &*self.cs);
        let bo = &mut *self.bo;
        match &pass.basal {
            Some(
                b @ BasalLaw {
                    variant: BasalVariant::LiteralMean { reference_dt },
                    ..
                },
            ) => {
                // The traverse's case (a fused step, no viscous drag, into the block's
                // partial): sweep 2 in lanes too, reading the rule's rows (`lanes.rs`).
                if pass.viscous == 0.0 && pass.kick && pass.drift && self.terms.is_none() {
                    let rows = &mut *self.rows;
                    pass.rule_in_lanes_with::<L, false, true>(
                        isa,
                        *reference_dt,
                        ks,
                        cs,
                        ps,
                        bo,
                        rows,
                        b,
                    );
                    return if pass.ledger {
                        self.finish_in_lanes::<L, true>(isa)
                    } else {
                        self.finish_in_lanes::<L, false>(isa)
                    };
                }
                pass.rule_in_lanes::<L>(isa, *reference_dt, ks, cs, ps, bo, b)
            }
            Some(b) => {
                for (((k, c), p), out) in ks.iter().zip(cs).zip(ps).zip(bo.iter_mut()) {
                    *out = pass.rule(k, c, p, b);
                }
            }
            None => {}
        }
        self.finish_all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Sweep 1 under the default rule for a block, in lanes `L`.
    struct Sweep1<'a> {
        pass: &'a PerGrain,
        ks: &'a [Kin],
        cs: &'a [ContactSum],
        ps: &'a [GrainProps],
        law: BasalLaw,
        reference_dt: f64,
    }

    impl WithLanes for Sweep1<'_> {
        type Output = Vec<BasalOutcome>;
        #[inline(always)]
        fn run<L: Lanes>(self, isa: L::Isa) -> Vec<BasalOutcome> {
            let mut out = vec![BasalOutcome::default(); self.ks.len()];
            self.pass.rule_in_lanes::<L>(
                isa,
                self.reference_dt,
                self.ks,
                self.cs,
                self.ps,
                &mut out,
                &self.law,
            );
            out
        }
    }

    /// The default rule for the tests, with its Δt_ref and threshold speed v'.
    pub(super) fn test_law() -> (BasalLaw, f64, f64) {
        let (reference_dt, v_threshold) = (1.0e-6, 1.0e-4);
        let law = BasalLaw {
            variant: BasalVariant::LiteralMean { reference_dt },
            v_threshold,
            scale: 0.7,
            intruder_force: 0.0,
        };
        (law, reference_dt, v_threshold)
    }

    /// `n` grains for a block of the per-grain pass, drawn from `seed` around the basal
    /// threshold speed `v_threshold`: still, slow and fast, unloaded, held and breaking away,
    /// with thresholds that differ from grain to grain, in groups of four that mix the
    /// branches and groups that are all held.
    pub(super) fn random_block(
        n: usize,
        seed: u64,
        v_threshold: f64,
    ) -> (Vec<Kin>, Vec<ContactSum>, Vec<GrainProps>) {
        let mut rng = Rng::new(seed);
        let mut ks = Vec::new();
        let mut ps = Vec::new();
        let mut cs = Vec::new();
        for g in 0..n {
            let mass = rng.range(1.0e-5, 4.0e-5);
            let weight = mass * 9.81;
            let basal = BasalGrain {
                static_force: rng.range(0.3, 0.5) * weight,
                dynamic_force: rng.range(0.1, 0.3) * weight,
            };
            // Every fourth grain fast in half the groups of four; in the others all four
            // are slow, so that some groups are all held (the rule's shortcut).
            let fast = if (g / 16) % 2 == 0 { 30.0 } else { 0.5 };
            let speed = [0.0, 0.3, 1.0, fast][g % 4] * v_threshold;
            let load = [0.0, 0.5, 1.0 + 1e-3, 1e3][(g / 4) % 4] * basal.static_force;
            let (a, b) = (rng.range(0.0, std::f64::consts::TAU), rng.range(0.0, 6.3));
            ks.push(Kin {
                x: [rng.uniform(), rng.uniform()],
                v: [speed * a.cos(), speed * a.sin()],
                omega: rng.range(-1.0, 1.0),
                // The last step's force, which the rule must not read (its input is the
                // contact sum).
                f: [f64::NAN; 2],
                torque: f64::NAN,
            });
            cs.push(ContactSum {
                force: [load * b.cos(), load * b.sin()],
                torque: rng.range(-1e-6, 1e-6),
                dissipation: rng.range(0.0, 1e-9),
                history_work: rng.range(-1e-9, 1e-9),
            });
            ps.push(GrainProps {
                radius: 2e-3,
                mass,
                inv_mass: 1.0 / mass,
                inv_inertia: 2.0 / (mass * 4e-6),
                basal,
            });
        }
        (ks, cs, ps)
    }

    /// The default rule's inputs gathered from the grain records (four fields at a time,
    /// transposed) give every grain the scalar rule's outcome bit for bit, in the portable
    /// lanes and in the CPU's best: grains still, slow and fast, unloaded, held and breaking
    /// away, with thresholds that differ from grain to grain (so that a field taken for its
    /// neighbour shows), in groups of four that mix the branches and groups that are all held
    /// (where the lanes skip the dynamic branch), without and with viscous drag. The last three grains of the block
    /// go through the scalar rule.
    #[test]
    fn gathered_basal_inputs_give_the_scalar_rule() {
        let (law, reference_dt, v_threshold) = test_law();
        let n = 4 * 40 + 3;
        let (ks, cs, ps) = random_block(n, 11, v_threshold);
        // Without viscous drag (every traverse) and with it (compression).
        for viscous in [0.0, 5.0] {
            let pass = PerGrain {
                half: 0.5e-5,
                dt: 1e-5,
                kick: true,
                drift: true,
                basal: Some(law),
                viscous,
                ledger: true,
            };
            let job = || Sweep1 {
                pass: &pass,
                ks: &ks,
                cs: &cs,
                ps: &ps,
                law,
                reference_dt,
            };
            let bits = |o: &BasalOutcome| {
                (
                    o.force.map(f64::to_bits),
                    o.set_velocity.map(|w| w.map(f64::to_bits)),
                    o.stuck,
                )
            };
            let portable = job().run::<wide::f64x4>(());
            let best = with_best_lanes(job());
            let (mut held, mut groups_held) = (0, 0);
            for g in 0..n {
                let scalar = pass.rule(&ks[g], &cs[g], &ps[g], &law);
                held += usize::from(scalar.stuck);
                if g % 4 == 3 && g < n - n % 4 {
                    groups_held += usize::from((g - 3..=g).all(|h| best[h].stuck));
                }
                assert_eq!(
                    bits(&portable[g]),
                    bits(&scalar),
                    "portable, c = {viscous}, grain {g}"
                );
                assert_eq!(
                    bits(&best[g]),
                    bits(&scalar),
                    "best lanes, c = {viscous}, grain {g}"
                );
            }
            assert!(
                held > n / 8 && held < n - n / 8,
                "{held} of {n} held: the branches are not mixed"
            );
            assert!(
                groups_held > n / 32 && groups_held < n / 4 - n / 32,
                "{groups_held} of {} groups of four all held: the shortcut is not mixed in",
                n / 4
            );
        }
    }
}
