//! Sweep 2 and the drift of the per-grain pass in lanes, for the traverse's fused step
//! (basal friction under the `literal-mean` rule, no viscous drag): four grains at a time,
//! each lane the scalar sweep's bits.
//!
//! The scalar sweep (`finish_loop`) spent ≈ 65 instructions a grain on a kick, a drift and
//! the ledger's terms of light arithmetic; in lanes, with the rule's outcomes kept in rows
//! ([`BasalOutcomeRows`]) rather than packed into a [`BasalOutcome`] per grain and unpacked
//! again, the step takes 260–263 instructions per particle-step instead of 292 on the
//! default packing and 293 instead of 325 on a traversed state
//! (`data/validation/probes/instructions.sh`), and 3–11 % less time on Zen 3
//! (data/validation/README.md, "Session 31").

use super::*;

impl BlockJob<'_, '_> {
    /// Sweep 2 and the drift of a fused step with basal friction and no viscous drag (the
    /// traverse's), four grains at a time in lanes `L`: each lane does the operations of
    /// [`PerGrain::finish`] and [`super::kick_drift_grain`] in their order (the same bits),
    /// the ledger terms summed in grain order; the last one to three grains one by one.
    #[inline(always)]
    pub(super) fn finish_in_lanes<L: Lanes, const LEDGER: bool>(self, isa: L::Isa) -> [f64; 4] {
        let BlockJob {
            pass,
            ks,
            ps,
            ss,
            bo,
            rows,
            cs,
            terms: _,
        } = self;
        let n = ks.len();
        let full = n - n % 4;
        let (half, dt) = (L::splat(isa, pass.half), L::splat(isa, pass.dt));
        let zero = L::splat(isa, 0.0);
        let point5 = L::splat(isa, 0.5);
        let mut sum = [0.0; 4];
        let blocks = ks[..full]
            .chunks_exact_mut(4)
            .zip(cs[..full].chunks_exact_mut(4))
            .zip(ps[..full].chunks_exact(4))
            .zip(ss[..full].chunks_exact_mut(4))
            .zip(rows.iter());
        for ((((k4, c4), p4), s4), o4) in blocks {
            let [x0, x1, v0, v1] = L::transpose([
                L::from_array(isa, [k4[0].x[0], k4[0].x[1], k4[0].v[0], k4[0].v[1]]),
                L::from_array(isa, [k4[1].x[0], k4[1].x[1], k4[1].v[0], k4[1].v[1]]),
                L::from_array(isa, [k4[2].x[0], k4[2].x[1], k4[2].v[0], k4[2].v[1]]),
                L::from_array(isa, [k4[3].x[0], k4[3].x[1], k4[3].v[0], k4[3].v[1]]),
            ]);
            let omega = L::from_array(isa, [k4[0].omega, k4[1].omega, k4[2].omega, k4[3].omega]);
            let [fc0, fc1, torque, dissipation] = contact_rows::<L>(isa, c4);
            let [inv_mass, inv_inertia, _, _] = property_rows::<L>(isa, p4);
            let load = |a: [f64; 4]| L::from_array(isa, a);
            let held = load(o4.held);
            let (w0, w1) = (load(o4.velocity[0]), load(o4.velocity[1]));
            let (bf0, bf1) = (load(o4.force[0]), load(o4.force[1]));
            // `finish`: the reset of a held grain's velocity and its ledger terms.
            let mass = L::from_array(isa, [p4[0].mass, p4[1].mass, p4[2].mass, p4[3].mass]);
            let u2 = v0 * v0 + v1 * v1;
            let zeroed = held.select(point5 * mass * (u2 - (w0 * w0 + w1 * w1)), zero);
            let (zd0, zd1) = (point5 * (v0 - w0), point5 * (v1 - w1));
            let (v0, v1) = (held.select(w0, v0), held.select(w1, v1));
            let (f0, f1) = (fc0 + bf0, fc1 + bf1);
            let (fl0, fl1) = (zero + bf0, zero + bf1);
            let (a0, a1) = (half * f0 * inv_mass, half * f1 * inv_mass);
            let (vm0, vm1) = (v0 + a0, v1 + a1);
            let basal = if LEDGER {
                let loss = zeroed - (fl0 * vm0 + fl1 * vm1) * dt;
                let (c0, c1) = (f0 - fl0, f1 - fl1);
                held.select(loss + (c0 * zd0 + c1 * zd1) * dt, loss)
            } else {
                zero
            };
            let spin = half * torque * inv_inertia;
            // The second half-kick, then `kick_drift_grain`'s half-kick and drift.
            let (v0, v1, omega) = (vm0 + a0, vm1 + a1, omega + spin + spin);
            let (x0, x1) = (x0 + dt * v0, x1 + dt * v1);
            let disp2 = v0 * v0 + v1 * v1;
            let motion_rows = L::transpose([x0, x1, v0, v1]).map(L::to_array);
            let force_rows = L::transpose([omega, f0, f1, torque]).map(L::to_array);
            let (d, b, h, q) = (
                dissipation.to_array(),
                basal.to_array(),
                [
                    c4[0].history_work,
                    c4[1].history_work,
                    c4[2].history_work,
                    c4[3].history_work,
                ],
                disp2.to_array(),
            );
            for l in 0..4 {
                let (m, f) = (motion_rows[l], force_rows[l]);
                k4[l] = Kin {
                    x: [m[0], m[1]],
                    v: [m[2], m[3]],
                    omega: f[0],
                    f: [f[1], f[2]],
                    torque: f[3],
                };
                s4[l] = o4.held[l].to_bits() != 0;
                sum[0] += d[l];
                sum[2] += h[l];
                sum[1] += b[l];
                sum[3] = sum[3].max(q[l]);
                c4[l] = ContactSum::default();
            }
        }
        let rest = BlockJob {
            pass,
            ks: &mut ks[full..],
            ps: &ps[full..],
            ss: &mut ss[full..],
            bo: &mut bo[full..],
            rows: &mut [],
            cs: &mut cs[full..],
            terms: None,
        };
        rest.finish_loop::<false, true, true, true, false>(sum)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{random_block, test_law};
    use super::*;

    /// One block of the per-grain pass through [`BlockJob::run`] in lanes `L` (the lanes'
    /// sweep 2 where the pass is the traverse's), or with the rule and sweep 2 one grain at a
    /// time (`scalar`): the grains' records, stuck flags and contact sums after it, and the
    /// block's partial sums.
    struct Block<'a> {
        pass: &'a PerGrain,
        ks: Vec<Kin>,
        cs: Vec<ContactSum>,
        ps: &'a [GrainProps],
        scalar: bool,
    }

    type BlockOut = (Vec<Kin>, Vec<bool>, Vec<ContactSum>, [f64; 4]);

    impl WithLanes for Block<'_> {
        type Output = BlockOut;
        #[inline(always)]
        fn run<L: Lanes>(mut self, isa: L::Isa) -> BlockOut {
            let n = self.ks.len();
            let mut ss = vec![false; n];
            let mut bo = vec![BasalOutcome::default(); n];
            let mut rows = vec![BasalOutcomeRows::default(); n / 4];
            let law = self.pass.basal.expect("a pass with basal friction");
            if self.scalar {
                for (g, out) in bo.iter_mut().enumerate() {
                    *out = self.pass.rule(&self.ks[g], &self.cs[g], &self.ps[g], &law);
                }
            }
            let job = BlockJob {
                pass: self.pass,
                ks: &mut self.ks,
                ps: self.ps,
                ss: &mut ss,
                bo: &mut bo,
                rows: &mut rows,
                cs: &mut self.cs,
                terms: None,
            };
            let sums = if self.scalar {
                job.finish_all()
            } else {
                job.run::<L>(isa)
            };
            (self.ks, ss, self.cs, sums)
        }
    }

    /// Sweep 2 in lanes leaves every grain's record, stuck flag and contact sum, and the
    /// block's ledger sums and largest drift speed, bit for bit as the scalar rule and sweep
    /// do, in the portable lanes and in the CPU's best, with the ledger on and off: grains
    /// held (their velocity reset) and free in mixed groups of four, and the last three of
    /// the block one by one.
    #[test]
    fn sweep_two_in_lanes_gives_the_scalar_sweep() {
        let (law, _, v_threshold) = test_law();
        let n = 4 * 40 + 3;
        let (ks, cs, ps) = random_block(n, 23, v_threshold);
        for ledger in [true, false] {
            let pass = PerGrain {
                half: 0.5e-5,
                dt: 1e-5,
                kick: true,
                drift: true,
                basal: Some(law),
                viscous: 0.0,
                ledger,
            };
            let block = |scalar| Block {
                pass: &pass,
                ks: ks.clone(),
                cs: cs.clone(),
                ps: &ps,
                scalar,
            };
            let bits = |(ks, ss, cs, sums): &BlockOut| {
                let kin = |k: &Kin| {
                    [
                        k.x[0], k.x[1], k.v[0], k.v[1], k.omega, k.f[0], k.f[1], k.torque,
                    ]
                    .map(f64::to_bits)
                };
                let sum = |c: &ContactSum| {
                    [
                        c.force[0],
                        c.force[1],
                        c.torque,
                        c.dissipation,
                        c.history_work,
                    ]
                    .map(f64::to_bits)
                };
                (
                    ks.iter().map(kin).collect::<Vec<_>>(),
                    ss.clone(),
                    cs.iter().map(sum).collect::<Vec<_>>(),
                    sums.map(f64::to_bits),
                )
            };
            let scalar = block(true).run::<wide::f64x4>(());
            let portable = block(false).run::<wide::f64x4>(());
            let best = with_best_lanes(block(false));
            let held = scalar.1.iter().filter(|&&s| s).count();
            assert!(
                held > n / 8 && held < n - n / 8,
                "{held} of {n} held: the branches are not mixed"
            );
            assert!(scalar.3[0] != 0.0 && scalar.3[2] != 0.0 && scalar.3[3] > 0.0);
            assert_eq!(
                scalar.3[1] != 0.0,
                ledger,
                "the basal loss is booked with the ledger"
            );
            assert_eq!(bits(&portable), bits(&scalar), "portable, ledger {ledger}");
            assert_eq!(bits(&best), bits(&scalar), "best lanes, ledger {ledger}");
        }
    }
}
