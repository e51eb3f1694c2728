//! The force passes of a step: grain–grain pairs in parallel, grain–intruder and grain–wall
//! contacts, then the per-grain gather with basal friction and the second half-kick.

use rayon::prelude::*;

use super::*;
use crate::physics::basal::{BasalGrain, BasalOutcome, basal_friction};
use crate::physics::contact::{
    ContactInput, ContactLanes, PairLaw, hertz_mindlin, hertz_mindlin_x4,
};
use wide::f64x4;

impl World {
    /// The grain–grain pairs through the contact law. On the parallel path each pair's
    /// outputs wait in `pair_out` for the per-grain gather; on the serial path (one thread, or
    /// a world too small to split) every touching pair also adds them to its two grains'
    /// [`ContactSum`]s at once, which spares the gather its walk over each grain's pairs.
    /// Both give the same bits: the list is sorted by (i, j), so a grain's pairs reach its
    /// sums in partner-id order, the gather's order, and the pairs that do not touch, whose
    /// exact zeros the gather adds, change no sum that starts at +0.0.
    pub(super) fn pair_forces(&mut self, parallel: bool) {
        let kin = &self.kin;
        let law = self.laws.grain_grain;
        let dt = self.dt;
        debug_assert_eq!(self.pair_out.len(), self.pairs.len());
        if parallel {
            self.contact_sums.clear();
            self.pairs
                .par_chunks_mut(self.split.pair_chunk)
                .zip(self.pair_out.par_chunks_mut(self.split.pair_chunk))
                .for_each(|(c, o)| pair_spans(&law, kin, c, o, dt, &mut NoSums));
        } else {
            // `applied` is normalised to +0.0 when zero (see `stages::build::grain_props`).
            self.contact_sums.clear();
            self.contact_sums
                .extend(self.props.iter().map(|p| ContactSum {
                    force: p.applied,
                    ..ContactSum::default()
                }));
            let sums = &mut self.contact_sums[..];
            pair_spans(&law, kin, &mut self.pairs, &mut self.pair_out, dt, sums);
        }
    }

    /// Grain–intruder and grain–wall contact forces (few, sequential), each stored on its
    /// contact for the per-grain pass; the intruder's total is summed here in grain order.
    pub(super) fn body_forces(&mut self) {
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
    /// (viscous drag, basal friction, §4.2), if `kick` the second half-kick, and if `drift` the
    /// next step's first half-kick and drift. It works in blocks of [`REDUCE_CHUNK`] grains,
    /// each summing its grains' energy-ledger terms in grain order (and taking their largest
    /// displacement), the blocks then combined in order: the same bits on any thread count,
    /// and one pass over memory (three sweeps of each cache-resident block) and one parallel
    /// region for what took three.
    pub(super) fn gather_post_force_kick(&mut self, parallel: bool, kick: bool, drift: bool) {
        let half = 0.5 * self.dt;
        let basal = self.laws.basal;
        let viscous = self.laws.viscous;
        let pairs = &self.pair_out;
        let sums = &self.contact_sums;
        let start = &self.incidence_start;
        let inc = &self.incidence;
        let body_start = &self.body_start;
        let body_refs = &self.body_refs;
        let intruder_contacts = &self.intruder_contacts;
        let wall_contacts = &self.wall_contacts;
        let dt = self.dt;
        // Sweep 1 of a block: the sum of a grain's contact forces and torques (left in `k.f`
        // and `k.torque` for sweeps 2 and 3) and its contact energy-ledger terms.
        let contacts = |g: usize, k: &mut Kin, p: &GrainProps| -> [f64; 2] {
            // Energy ledger: contact dissipation (each pair booked on its first grain) and the
            // history model's work.
            let (mut f, mut t, mut d_contact, mut h_work);
            if parallel {
                // `applied` is normalised to +0.0 when zero (see `stages::build::grain_props`).
                f = p.applied;
                t = 0.0;
                d_contact = 0.0;
                h_work = 0.0;
                // Without a branch on the grain's role (which alternates unpredictably along
                // a grain's list): the force enters with sign ±1 and the energies times 1 or
                // 0, which gives the bits of the branchy sum exactly (a + (−1)·b = a − b, and
                // adding 0·x = ±0 to a sum that is never −0 leaves it unchanged).
                for &e in &inc[start[g] as usize..start[g + 1] as usize] {
                    let role = (e >> 31) as usize;
                    let pair = &pairs[(e & !SECOND) as usize];
                    let sign = [1.0, -1.0][role];
                    let first = [1.0, 0.0][role];
                    f[0] += sign * pair.force[0];
                    f[1] += sign * pair.force[1];
                    t += pair.torque[role];
                    d_contact += first * pair.dissipation;
                    h_work += first * pair.history_work;
                }
            } else {
                // The serial pair pass has summed them already (`pair_forces`).
                let s = &sums[g];
                f = s.force;
                t = s.torque;
                d_contact = s.dissipation;
                h_work = s.history_work;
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
            k.f = f;
            k.torque = t;
            [d_contact, h_work]
        };
        // The viscous drag on a grain, for a scene with `viscous > 0` (sweeps 2 and 3 both
        // need it; the same operations give the same bits in each). Written as 0 − x, as the
        // one-loop pass summed it, so that a zero drag is +0.0.
        let viscous_loss = |k: &Kin, p: &GrainProps| -> [f64; 2] {
            [
                0.0 - viscous * p.mass * k.v[0],
                0.0 - viscous * p.mass * k.v[1],
            ]
        };
        // Sweep 2 (only with basal friction): the basal rule on the resultant of the other
        // forces, in a short loop of independent grains, so that the core can overlap one
        // grain's square root and division with the next grain's.
        let rule = |k: &Kin, p: &GrainProps, b: &BasalLaw| {
            let mut f = k.f;
            if viscous > 0.0 {
                let l = viscous_loss(k, p);
                f[0] += l[0];
                f[1] += l[1];
            }
            let grain = BasalGrain {
                static_force: p.basal.static_force * b.scale,
                dynamic_force: p.basal.dynamic_force * b.scale,
            };
            basal_friction(b.variant, grain, b.v_threshold, p.inv_mass, k.v, f)
        };
        // Sweep 3: the post-force modifiers on the contact resultant in `k.f` (the basal
        // rule's outcome from sweep 2), the second half-kick; returns the grain's basal and
        // viscous loss for the ledger.
        let finish = |k: &mut Kin, p: &GrainProps, stuck: &mut bool, out: &BasalOutcome| -> f64 {
            let mut f = k.f;
            // Non-contact forces, whose work over the step is booked below as F · v^n Δt
            // (v^n = u + ½Δt F/m is the mean of the velocities before and after the step).
            let mut f_loss = [0.0; 2];
            let mut zeroed = 0.0;
            // Half the drift velocity of a grain whose velocity is zeroed (see below).
            let mut zeroed_drift = None;
            if viscous > 0.0 {
                f_loss = viscous_loss(k, p);
                f[0] += f_loss[0];
                f[1] += f_loss[1];
            }
            if basal.is_some() {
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
            let mut basal_loss = zeroed - (f_loss[0] * v_mid[0] + f_loss[1] * v_mid[1]) * dt;
            if let Some(u) = zeroed_drift {
                let f_contact = [f[0] - f_loss[0], f[1] - f_loss[1]];
                basal_loss += (f_contact[0] * u[0] + f_contact[1] * u[1]) * dt;
            }
            if kick {
                k.v[0] += half * k.f[0] * p.inv_mass;
                k.v[1] += half * k.f[1] * p.inv_mass;
                k.omega += half * k.torque * p.inv_inertia;
            }
            basal_loss
        };
        // One block: its grains in order, their ledger terms summed from zero in that order
        // (each sum on its own, so the sweeps add in the order one did). Sweeps rather than
        // one loop so that the later ones, free of the contact lists' variable-length loops,
        // overlap consecutive grains' square roots and divisions.
        let block = |c: usize,
                     ks: &mut [Kin],
                     ps: &[GrainProps],
                     ss: &mut [bool],
                     rx: &[[f64; 2]],
                     bo: &mut [BasalOutcome]| {
            let mut sum = [0.0; 4];
            for (o, (k, p)) in ks.iter_mut().zip(ps).enumerate() {
                let [d_contact, h_work] = contacts(c * REDUCE_CHUNK + o, k, p);
                sum[0] += d_contact;
                sum[2] += h_work;
            }
            if let Some(b) = &basal {
                for ((k, p), out) in ks.iter().zip(ps).zip(bo.iter_mut()) {
                    *out = rule(k, p, b);
                }
            }
            for (o, (((k, p), s), out)) in ks
                .iter_mut()
                .zip(ps)
                .zip(ss.iter_mut())
                .zip(bo.iter())
                .enumerate()
            {
                sum[1] += finish(k, p, s, out);
                if drift {
                    sum[3] = sum[3].max(super::kick_drift_grain(k, p, rx[o], half, dt));
                }
            }
            sum
        };
        assert_eq!(
            self.ref_x.len(),
            self.kin.len(),
            "gather before the first list build"
        );
        self.partials
            .resize(self.kin.len().div_ceil(REDUCE_CHUNK), [0.0; 4]);
        self.basal_out
            .resize(self.kin.len(), BasalOutcome::default());
        if parallel {
            self.kin
                .par_chunks_mut(REDUCE_CHUNK)
                .zip(self.props.par_chunks(REDUCE_CHUNK))
                .zip(self.stuck.par_chunks_mut(REDUCE_CHUNK))
                .zip(self.ref_x.par_chunks(REDUCE_CHUNK))
                .zip(self.basal_out.par_chunks_mut(REDUCE_CHUNK))
                .zip(self.partials.par_iter_mut())
                .enumerate()
                .for_each(|(c, (((((ks, ps), ss), rx), bo), out))| {
                    *out = block(c, ks, ps, ss, rx, bo)
                });
        } else {
            for (c, (((((ks, ps), ss), rx), bo), out)) in self
                .kin
                .chunks_mut(REDUCE_CHUNK)
                .zip(self.props.chunks(REDUCE_CHUNK))
                .zip(self.stuck.chunks_mut(REDUCE_CHUNK))
                .zip(self.ref_x.chunks(REDUCE_CHUNK))
                .zip(self.basal_out.chunks_mut(REDUCE_CHUNK))
                .zip(self.partials.iter_mut())
                .enumerate()
            {
                *out = block(c, ks, ps, ss, rx, bo);
            }
        }
        let mut total = [0.0; 3];
        let mut disp2 = 0.0f64;
        for p in &self.partials {
            for a in 0..3 {
                total[a] += p[a];
            }
            disp2 = disp2.max(p[3]);
        }
        if drift {
            self.max_disp2 = disp2;
        }
        self.step_energy.contact_dissipation = total[0];
        self.step_energy.basal_dissipation = total[1];
        self.step_energy.history_work = total[2];
    }
}

/// Distances from a centre to the four walls (left, right, bottom, top) at half-widths h.
#[inline]
pub(super) fn wall_gaps(x: [f64; 2], h: [f64; 2]) -> [f64; 4] {
    [x[0] + h[0], h[0] - x[0], x[1] + h[1], h[1] - x[1]]
}

/// Where the pair pass puts a touching pair's outputs besides `pair_out`.
trait PairSink {
    fn add(&mut self, pair: &Pair, out: &PairOut);
}

/// The parallel path: the gather reads `pair_out`.
struct NoSums;

impl PairSink for NoSums {
    #[inline(always)]
    fn add(&mut self, _: &Pair, _: &PairOut) {}
}

/// The serial path: each grain's sums, the operations of the gather's loop (the second grain
/// takes −F, which is the gather's `+ (−1)·F`; dissipation and history work are booked on
/// the first grain).
impl PairSink for [ContactSum] {
    #[inline(always)]
    fn add(&mut self, pair: &Pair, out: &PairOut) {
        let a = &mut self[pair.i as usize];
        a.force[0] += out.force[0];
        a.force[1] += out.force[1];
        a.torque += out.torque[0];
        a.dissipation += out.dissipation;
        a.history_work += out.history_work;
        let b = &mut self[pair.j as usize];
        b.force[0] -= out.force[0];
        b.force[1] -= out.force[1];
        b.torque += out.torque[1];
    }
}

/// A run of listed pairs through the contact law. Touching pairs go through the four-lane
/// kernel in batches of four, the rest of a span through the scalar one: every lane gives the
/// scalar kernel's bits, so the result does not depend on how pairs fall into batches. In
/// runs of up to `SPAN` pairs, two sweeps: which pairs touch (their separations kept), then
/// those through the kernel, four at a time, so that the distance tests' scattered loads are
/// not queued behind the kernel's square roots and divisions. Touching pairs reach `sink` in
/// list order.
fn pair_spans<S: PairSink + ?Sized>(
    law: &PairLaw,
    kin: &[Kin],
    pairs: &mut [Pair],
    outs: &mut [PairOut],
    dt: f64,
    sink: &mut S,
) {
    const SPAN: usize = 256;
    let mut touching = [0usize; SPAN];
    let mut seps = [[0.0f64; 3]; SPAN];
    let mut base = 0;
    while base < pairs.len() {
        let end = (base + SPAN).min(pairs.len());
        let mut nt = 0;
        for k in base..end {
            let p = &mut pairs[k];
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
                    outs[k] = PairOut::default();
                }
                continue;
            }
            touching[nt] = k;
            seps[nt] = [dx, dy, r2];
            nt += 1;
        }
        let full = nt - nt % 4;
        for q in (0..full).step_by(4) {
            let batch = [
                touching[q],
                touching[q + 1],
                touching[q + 2],
                touching[q + 3],
            ];
            let sep = [seps[q], seps[q + 1], seps[q + 2], seps[q + 3]];
            eval_x4(law, kin, pairs, outs, &batch, &sep, dt);
            for k in batch {
                sink.add(&pairs[k], &outs[k]);
            }
        }
        for q in full..nt {
            let k = touching[q];
            outs[k] = eval_one(law, kin, &mut pairs[k], seps[q], dt);
            sink.add(&pairs[k], &outs[k]);
        }
        base = end;
    }
}

/// One touching pair through the scalar kernel; `sep` = [dx, dy, r²].
#[inline(always)]
fn eval_one(law: &PairLaw, kin: &[Kin], p: &mut Pair, sep: [f64; 3], dt: f64) -> PairOut {
    let a = &kin[p.i as usize];
    let b = &kin[p.j as usize];
    let [dx, dy, r2] = sep;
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
    let out = hertz_mindlin(law, &input, &mut p.xi, dt);
    p.touching = true;
    PairOut {
        force: out.force,
        torque: [-c_i * out.n_cross_ft, -c_j * out.n_cross_ft],
        dissipation: out.dissipation,
        history_work: out.history_work,
    }
}

/// Four touching pairs (indices `batch` into `pairs`) through the four-lane kernel, with the
/// operations of [`eval_one`] lane by lane.
#[inline(always)]
fn eval_x4(
    law: &PairLaw,
    kin: &[Kin],
    pairs: &mut [Pair],
    outs: &mut [PairOut],
    batch: &[usize; 4],
    seps: &[[f64; 3]; 4],
    dt: f64,
) {
    let mut g = [[0.0f64; 4]; 14];
    for l in 0..4 {
        let p = &pairs[batch[l]];
        let a = &kin[p.i as usize];
        let b = &kin[p.j as usize];
        let col = [
            seps[l][0],
            seps[l][1],
            seps[l][2],
            p.r_sum,
            p.r_i,
            p.r_j,
            p.sqrt_r_eff,
            p.sqrt_m_eff,
            p.xi[0],
            p.xi[1],
            a.v[0] - b.v[0],
            a.v[1] - b.v[1],
            a.omega,
            b.omega,
        ];
        for (row, v) in g.iter_mut().zip(col) {
            row[l] = v;
        }
    }
    let v = |k: usize| f64x4::from(g[k]);
    let r = v(2).sqrt();
    let delta = v(3) - r;
    let inv = f64x4::splat(1.0) / r;
    let n = [v(0) * inv, v(1) * inv];
    let half = f64x4::splat(0.5);
    let c_i = v(4) - half * delta;
    let c_j = v(5) - half * delta;
    let lanes = ContactLanes {
        n,
        delta,
        sqrt_r_eff: v(6),
        sqrt_m_eff: v(7),
        v_rel: [v(10), v(11)],
        spin: c_i * v(12) + c_j * v(13),
    };
    let mut xi = [v(8), v(9)];
    let (force, n_cross_ft, dissipation, history_work) = hertz_mindlin_x4(law, &lanes, &mut xi, dt);
    let fx = force[0].to_array();
    let fy = force[1].to_array();
    let ti = (-c_i * n_cross_ft).to_array();
    let tj = (-c_j * n_cross_ft).to_array();
    let d = dissipation.to_array();
    let h = history_work.to_array();
    let x0 = xi[0].to_array();
    let x1 = xi[1].to_array();
    for l in 0..4 {
        let p = &mut pairs[batch[l]];
        p.xi = [x0[l], x1[l]];
        p.touching = true;
        outs[batch[l]] = PairOut {
            force: [fx[l], fy[l]],
            torque: [ti[l], tj[l]],
            dissipation: d[l],
            history_work: h[l],
        };
    }
}
