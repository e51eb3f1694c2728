//! The grain–grain pairs of a step through the contact kernel: a thread's cross pairs
//! ([`CrossPairs`]) and its ranges ([`pair_range`]), which `passes.rs` runs on the team.

use super::*;
use crate::physics::contact::{
    ContactInput, ContactLanes, PairLaw, hertz_mindlin_booked, hertz_mindlin_x4_rooted,
};
use crate::physics::lanes::{Lanes, WithLanes, with_best_lanes};

/// The grains a kernel reads: `kin[g − g0]` is grain g's record (the whole world's on pass 1,
/// a thread's own on pass 2).
#[derive(Clone, Copy)]
pub(super) struct Grains<'a> {
    pub(super) kin: &'a [Kin],
    pub(super) g0: usize,
}

impl<'a> Grains<'a> {
    /// Grain `g`'s record.
    #[inline(always)]
    fn at(self, g: u32) -> &'a Kin {
        &self.kin[g as usize - self.g0]
    }
}

/// A share's cross pairs (positions `cross` in the pair list, whose share starts at
/// `pair_lo`) through the kernel, in chunks of [`SPAN`], their outputs in `outs` and in
/// `cross_out`.
pub(super) struct CrossPairs<'a> {
    pub(super) law: &'a PairLaw,
    pub(super) kin: &'a [Kin],
    pub(super) dt: f64,
    pub(super) cross: &'a [u32],
    pub(super) pair_lo: usize,
    pub(super) pairs: &'a mut [Pair],
    pub(super) outs: &'a mut [PairOut],
    pub(super) cross_out: &'a mut [PairOut],
    /// [`World::energy_ledger`].
    pub(super) ledger: bool,
}

impl WithLanes for &mut CrossPairs<'_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lanes>(self, isa: L::Isa) {
        if self.ledger {
            self.run_booked::<L, true>(isa)
        } else {
            self.run_booked::<L, false>(isa)
        }
    }
}

impl CrossPairs<'_> {
    /// The cross pairs in lanes `L`, their ledger terms computed only if `LEDGER`.
    #[inline(always)]
    fn run_booked<L: Lanes, const LEDGER: bool>(&mut self, isa: L::Isa) {
        let c = self;
        let grains = Grains { kin: c.kin, g0: 0 };
        let kernel = Kernel::<L, LEDGER> {
            isa,
            law: c.law,
            grains,
            dt: c.dt,
        };
        let mut stage = Stage::new();
        for chunk in c.cross.chunks(SPAN) {
            stage.len = 0;
            for &k in chunk {
                let k = k as usize - c.pair_lo;
                let p = &mut c.pairs[k];
                match separation(grains, p) {
                    Some(sep) => stage.push(k, sep, p),
                    None => c.outs[k] = PairOut::default(),
                }
            }
            eval_stage(kernel, &mut stage, c.pairs, c.outs, true, &mut NoSums);
        }
        for (out, &k) in c.cross_out.iter_mut().zip(c.cross) {
            *out = c.outs[k as usize - c.pair_lo];
        }
    }
}

/// Listed pairs per span of a work item (and cross pairs per chunk): the distance sweep of a
/// span, then its touching pairs through the kernel.
const SPAN: usize = 128;

/// What every range of the pair pass reads.
pub(super) struct Shared<'a> {
    pub(super) law: &'a PairLaw,
    /// [`World::applied`]: empty, or one per grain.
    pub(super) applied: &'a [[f64; 2]],
    pub(super) cross_out: &'a [PairOut],
    pub(super) cross_in: &'a [(u32, u32)],
    pub(super) dt: f64,
    /// Whether the outputs of the pairs within a range are stored (see `step_passes`).
    pub(super) keep_outputs: bool,
    /// [`World::energy_ledger`].
    pub(super) ledger: bool,
}

/// The separation [dx, dy, r²] of a listed pair if it touches; else `None`, clearing the
/// history of a contact that just opened.
#[inline(always)]
fn separation(grains: Grains<'_>, p: &mut Pair) -> Option<[f64; 3]> {
    let a = grains.at(p.i);
    let b = grains.at(p.j);
    let dx = a.x[0] - b.x[0];
    let dy = a.x[1] - b.x[1];
    let r2 = dx * dx + dy * dy;
    if r2 >= p.r_sum * p.r_sum || r2 == 0.0 {
        if p.touching {
            p.touching = false;
            p.xi = [0.0; 2];
        }
        None
    } else {
        Some([dx, dy, r2])
    }
}

/// Adds a pair's outputs to its first grain's sums (the pair's dissipation and history work
/// are booked there).
#[inline(always)]
fn add_first(s: &mut ContactSum, out: &PairOut) {
    s.force[0] += out.force[0];
    s.force[1] += out.force[1];
    s.torque += out.torque[0];
    s.dissipation += out.dissipation;
    s.history_work += out.history_work;
}

/// Adds a pair's outputs to its second grain's sums: −F, as a walk over the grain's pairs
/// adds (−1)·F, written as + (−F) (the same bits: a − b is a + (−b)), and +0.0 to the
/// dissipation (the same bits: a sum that starts at +0.0 is never −0.0), so that the four
/// additions have the layout of [`add_first`]'s first four and of [`add_row`]'s vector.
#[inline(always)]
fn add_second(s: &mut ContactSum, out: &PairOut) {
    s.force[0] += -out.force[0];
    s.force[1] += -out.force[1];
    s.torque += out.torque[1];
    s.dissipation += 0.0;
}

/// One work item of the pair pass: the range's sums (which arrive at +0.0, zeroed by the
/// last per-grain pass) started at the grains' applied forces and the cross pairs from
/// earlier ranges; then its pairs in spans of up to `SPAN`, two
/// sweeps each: which pairs touch (their kernel inputs staged; the range's own cross pairs were
/// evaluated before), then those through the kernel, four at a time (every lane gives the
/// scalar kernel's bits, so batching changes nothing), each into the sums as it comes.
/// Splitting the sweeps keeps the distance tests' scattered loads from queueing behind the
/// kernel's square roots and divisions. `pairs`, `outs` and `sums` are the range's parts.
///
/// The item runs in the CPU's best lanes ([`with_best_lanes`]: one AVX register where the
/// CPU has x86-64-v3, else two SSE2 halves), the same bits either way.
pub(super) fn pair_range(item: RangeItem<'_, '_>) {
    with_best_lanes(item)
}

/// One work item of the pair pass ([`pair_range`]): what every range reads, the grains, the
/// range, and its parts of the pair list, of the outputs and of the sums.
pub(super) struct RangeItem<'s, 'a> {
    pub(super) shared: &'s Shared<'a>,
    pub(super) grains: Grains<'s>,
    pub(super) range: &'s PairRange,
    pub(super) pairs: &'s mut [Pair],
    pub(super) outs: &'s mut [PairOut],
    pub(super) sums: &'s mut [ContactSum],
}

impl WithLanes for RangeItem<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lanes>(self, isa: L::Isa) {
        // Two direct calls, not a function pointer: a pointer would call the item outside
        // the lanes' region, its vector operations each a call (20× slower).
        if self.shared.ledger {
            pair_range_in::<L, true>(isa, self)
        } else {
            pair_range_in::<L, false>(isa, self)
        }
    }
}

/// [`pair_range`] in lanes `L`, the ledger terms computed only if `LEDGER`.
#[inline(always)]
fn pair_range_in<L: Lanes, const LEDGER: bool>(isa: L::Isa, item: RangeItem<'_, '_>) {
    let RangeItem {
        shared,
        grains,
        range,
        pairs,
        outs,
        sums,
    } = item;
    let &Shared {
        law,
        applied,
        cross_out,
        cross_in,
        dt,
        keep_outputs,
        ledger: _,
    } = shared;
    let kernel = Kernel::<L, LEDGER> {
        isa,
        law,
        grains,
        dt,
    };
    let g0 = range.grain_lo;
    // The sums arrive at +0.0: the per-grain pass zeroes each grain's after reading them
    // (`BlockJob::finish_loop`), while their lines are in its core's nearest cache, so this
    // pass does not write every grain's 40 bytes before adding to them. A grain's applied force
    // (`applied`, normalised to +0.0 when zero, see `stages::build::applied_forces`) is its
    // sum's start, then the cross pairs it is the second grain of, in partner order.
    debug_assert!(sums.iter().all(|s| *s == ContactSum::default()));
    if !applied.is_empty() {
        for (s, f) in sums.iter_mut().zip(&applied[g0..]) {
            s.force = *f;
        }
    }
    for &(g, c) in &cross_in[range.cross_in_lo..] {
        let Some(s) = (g as usize).checked_sub(g0).and_then(|o| sums.get_mut(o)) else {
            break;
        };
        add_second(s, &cross_out[c as usize]);
    }
    // The span's touching pairs to evaluate (positions in the range's slices), staged, and
    // the positions of its touching cross pairs (evaluated before the ranges, their outputs in
    // `outs`).
    let mut stage = Stage::new();
    let mut cross = [0usize; SPAN];
    let mut base = 0;
    while base < pairs.len() {
        let end = (base + SPAN).min(pairs.len());
        stage.len = 0;
        let mut nc = 0;
        for k in base..end {
            let p = &mut pairs[k];
            if p.j as usize >= range.grain_hi {
                if p.touching {
                    cross[nc] = k;
                    nc += 1;
                }
                continue;
            }
            let was_touching = p.touching;
            match separation(grains, p) {
                Some(sep) => stage.push(k, sep, p),
                // Only a contact that just opened has outputs to clear (the others' are
                // zero since the list was built, or, on fused steps, not read).
                None if was_touching && keep_outputs => outs[k] = PairOut::default(),
                None => {}
            }
        }
        // Into the sums as they come, which keeps each grain's partner-id order: the pairs
        // evaluated here in list order, then the cross pairs' first grains, whose cross pairs
        // are the last of their pairs (the partners of highest id) and whose pairs as second
        // grain all come earlier in the list.
        let mut into = RangeSums { sums, g0 };
        eval_stage(kernel, &mut stage, pairs, outs, keep_outputs, &mut into);
        let sums = into.sums;
        // A cross pair's second grain took it when its own range started.
        for &k in &cross[..nc] {
            add_first(&mut sums[pairs[k].i as usize - g0], &outs[k]);
        }
        base = end;
    }
}

/// One touching pair through the scalar kernel; `sep` = [dx, dy, r²].
#[inline(always)]
fn eval_one<const LEDGER: bool>(
    law: &PairLaw,
    grains: Grains<'_>,
    p: &mut Pair,
    sep: [f64; 3],
    dt: f64,
) -> PairOut {
    let a = grains.at(p.i);
    let b = grains.at(p.j);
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
    let out = hertz_mindlin_booked::<LEDGER>(law, &input, &mut p.xi, dt);
    p.touching = true;
    PairOut {
        force: out.force,
        torque: [-c_i * out.n_cross_ft, -c_j * out.n_cross_ft],
        dissipation: out.dissipation,
        history_work: out.history_work,
    }
}

/// What the four-lane kernel's calls read: the lanes' instruction set, the law, the grains'
/// kinematics and Δt; `LEDGER`: whether it computes the energy-ledger terms.
#[derive(Clone, Copy)]
struct Kernel<'a, L: Lanes, const LEDGER: bool> {
    isa: L::Isa,
    law: &'a PairLaw,
    grains: Grains<'a>,
    dt: f64,
}

/// The pairs of a work item's span (at most [`SPAN`]) that touch, with what the distance
/// sweep found of each: `rows[r][n]` is the n-th touching pair's dx, dy, r², r_i + r_j and √R*
/// for r = 0 … 4. [`take_roots`] then replaces them, for the pairs of full batches of four,
/// by n_x, n_y, δ, √R*·√δ and its root. The kernel loads four pairs' rows as one vector each,
/// and gathers the rest of its inputs from the pair and grain records ([`eval_x4`]).
struct Stage {
    /// Positions of the staged pairs in the work item's slices.
    pair: [usize; SPAN],
    rows: [[f64; SPAN]; 5],
    len: usize,
}

impl Stage {
    fn new() -> Self {
        Stage {
            pair: [0; SPAN],
            rows: [[0.0; SPAN]; 5],
            len: 0,
        }
    }

    /// Stages touching pair `k` (the record `p`), separated by `sep` = [dx, dy, r²].
    #[inline(always)]
    fn push(&mut self, k: usize, sep: [f64; 3], p: &Pair) {
        let n = self.len;
        self.rows[0][n] = sep[0];
        self.rows[1][n] = sep[1];
        self.rows[2][n] = sep[2];
        self.rows[3][n] = p.r_sum;
        self.rows[4][n] = p.sqrt_r_eff;
        self.pair[n] = k;
        self.len = n + 1;
    }

    /// Rows `r` of staged pairs `q..q + 4` as one vector.
    #[inline(always)]
    fn lanes<L: Lanes>(&self, isa: L::Isa, r: usize, q: usize) -> L {
        let four: [f64; 4] = self.rows[r][q..q + 4].try_into().expect("four lanes");
        L::from_array(isa, four)
    }
}

/// Where the pair pass's evaluated pairs go: one at a time from the scalar kernel, four at a
/// time from the lanes.
trait Sink {
    /// One pair's outputs.
    fn one(&mut self, pair: &Pair, out: &PairOut);
    /// Four pairs' outputs as lanes: `first[l]` is what pair l adds to its first grain's
    /// force x, force y, torque and dissipation sums, `second[l]` what it adds to its second
    /// grain's (−F, its torque, +0.0), and `history_work[l]` its history work.
    fn four<L: Lanes>(
        &mut self,
        isa: L::Isa,
        pairs: [&Pair; 4],
        first: [L; 4],
        second: [L; 4],
        history_work: [f64; 4],
    );
}

/// The cross pairs' sink: their outputs are only stored.
struct NoSums;

impl Sink for NoSums {
    #[inline(always)]
    fn one(&mut self, _: &Pair, _: &PairOut) {}
    #[inline(always)]
    fn four<L: Lanes>(&mut self, _: L::Isa, _: [&Pair; 4], _: [L; 4], _: [L; 4], _: [f64; 4]) {}
}

/// A work item's sums (grain `g0` first), which its pairs are added to as they come, each pair
/// to its first grain and then to its second, in staging order.
struct RangeSums<'a> {
    sums: &'a mut [ContactSum],
    g0: usize,
}

impl Sink for RangeSums<'_> {
    #[inline(always)]
    fn one(&mut self, pair: &Pair, out: &PairOut) {
        let (i, j) = (pair.i as usize - self.g0, pair.j as usize - self.g0);
        add_first(&mut self.sums[i], out);
        add_second(&mut self.sums[j], out);
    }

    /// [`add_first`] and [`add_second`] with a grain's first four sums moved as one vector
    /// (the same additions, so the same bits).
    #[inline(always)]
    fn four<L: Lanes>(
        &mut self,
        isa: L::Isa,
        pairs: [&Pair; 4],
        first: [L; 4],
        second: [L; 4],
        history_work: [f64; 4],
    ) {
        for l in 0..4 {
            let (i, j) = (pairs[l].i as usize - self.g0, pairs[l].j as usize - self.g0);
            add_row(isa, &mut self.sums[i], first[l]);
            self.sums[i].history_work += history_work[l];
            add_row(isa, &mut self.sums[j], second[l]);
        }
    }
}

/// Adds `row` to a grain's force x, force y, torque and dissipation sums.
#[inline(always)]
fn add_row<L: Lanes>(isa: L::Isa, s: &mut ContactSum, row: L) {
    let sum = L::from_array(isa, [s.force[0], s.force[1], s.torque, s.dissipation]) + row;
    let r = sum.to_array();
    s.force = [r[0], r[1]];
    s.torque = r[2];
    s.dissipation = r[3];
}

/// The staged pairs through the kernel, four at a time in lanes `L` and the last one to three
/// through the scalar kernel, each into `sink` as it comes (not read back from `outs`), in
/// staging order; the outputs are stored in `outs` if `keep`.
#[inline(always)]
fn eval_stage<L: Lanes, const LEDGER: bool>(
    k: Kernel<'_, L, LEDGER>,
    stage: &mut Stage,
    pairs: &mut [Pair],
    outs: &mut [PairOut],
    keep: bool,
    sink: &mut impl Sink,
) {
    let full = stage.len - stage.len % 4;
    take_roots(stage, full);
    for q in (0..full).step_by(4) {
        eval_x4(k, stage, q, pairs, outs, keep, sink);
    }
    for q in full..stage.len {
        let p = stage.pair[q];
        let sep = [stage.rows[0][q], stage.rows[1][q], stage.rows[2][q]];
        let out = eval_one::<LEDGER>(k.law, k.grains, &mut pairs[p], sep, k.dt);
        if keep {
            outs[p] = out;
        }
        sink.one(&pairs[p], &out);
    }
}

/// The chain of roots of staged pairs `0..full`, with [`eval_one`]'s operations pair by pair:
/// r = √r², δ = (r_i + r_j) − r, n = d·(1/r), and the kernel's √R*·√δ and its root (as
/// [`hertz_mindlin_x4`](crate::physics::contact::hertz_mindlin_x4) takes them), in place of
/// their rows (see [`Stage`]). No pair's roots wait on another's, so a span's
/// square roots pipeline rather than each batch's kernel stalling on its own; the loop is
/// plain IEEE arithmetic on arrays, which the compiler lays into the region's widest lanes
/// (8 on AVX-512) with the same bits.
#[inline(always)]
fn take_roots(stage: &mut Stage, full: usize) {
    let [dx, dy, r2, r_sum, sqrt_r_eff] = &mut stage.rows;
    let rows = dx[..full]
        .iter_mut()
        .zip(&mut dy[..full])
        .zip(&mut r2[..full])
        .zip(&mut r_sum[..full])
        .zip(&mut sqrt_r_eff[..full]);
    for ((((dx, dy), r2), r_sum), sqrt_r_eff) in rows {
        let r = r2.sqrt();
        let delta = *r_sum - r;
        let inv = 1.0 / r;
        let root = *sqrt_r_eff * delta.sqrt();
        *dx *= inv;
        *dy *= inv;
        *r2 = delta;
        *r_sum = root;
        *sqrt_r_eff = root.sqrt();
    }
}

/// Staged pairs `q..q + 4` through the four-lane kernel, with the operations of [`eval_one`]
/// lane by lane: the springs updated, the outputs stored if `keep`, and handed to `sink` as
/// one row per pair (the lanes transposed).
#[inline(always)]
fn eval_x4<L: Lanes, const LEDGER: bool>(
    k: Kernel<'_, L, LEDGER>,
    stage: &Stage,
    q: usize,
    pairs: &mut [Pair],
    outs: &mut [PairOut],
    keep: bool,
    sink: &mut impl Sink,
) {
    let Kernel {
        isa,
        law,
        grains,
        dt,
    } = k;
    let batch = &stage.pair[q..q + 4];
    let v = |r: usize| stage.lanes::<L>(isa, r, q);
    let (p0, p1, p2, p3) = (
        &pairs[batch[0]],
        &pairs[batch[1]],
        &pairs[batch[2]],
        &pairs[batch[3]],
    );
    // The pairs' constants and springs, and both grains' velocities and spins, four
    // consecutive fields of each record loaded as one vector and transposed into rows.
    let [_, r_i, r_j, sqrt_r_eff] = L::transpose([
        pair_sizes(isa, p0),
        pair_sizes(isa, p1),
        pair_sizes(isa, p2),
        pair_sizes(isa, p3),
    ]);
    let [sqrt_m_eff, xi_x, xi_y, _] = L::transpose([
        pair_spring(isa, p0),
        pair_spring(isa, p1),
        pair_spring(isa, p2),
        pair_spring(isa, p3),
    ]);
    let [vx_i, vy_i, omega_i, _] = L::transpose([
        grain_motion(isa, grains.at(p0.i)),
        grain_motion(isa, grains.at(p1.i)),
        grain_motion(isa, grains.at(p2.i)),
        grain_motion(isa, grains.at(p3.i)),
    ]);
    let [vx_j, vy_j, omega_j, _] = L::transpose([
        grain_motion(isa, grains.at(p0.j)),
        grain_motion(isa, grains.at(p1.j)),
        grain_motion(isa, grains.at(p2.j)),
        grain_motion(isa, grains.at(p3.j)),
    ]);
    let (n, delta) = ([v(0), v(1)], v(2));
    let half = L::splat(isa, 0.5);
    let c_i = r_i - half * delta;
    let c_j = r_j - half * delta;
    let lanes = ContactLanes {
        n,
        delta,
        sqrt_r_eff,
        sqrt_m_eff,
        v_rel: [vx_i - vx_j, vy_i - vy_j],
        spin: c_i * omega_i + c_j * omega_j,
    };
    let mut xi = [xi_x, xi_y];
    let (force, n_cross_ft, dissipation, history_work) =
        hertz_mindlin_x4_rooted::<L, LEDGER>(law, &lanes, [v(3), v(4)], &mut xi, dt);
    let (torque_i, torque_j) = (-c_i * n_cross_ft, -c_j * n_cross_ft);
    let h = history_work.to_array();
    let x0 = xi[0].to_array();
    let x1 = xi[1].to_array();
    for l in 0..4 {
        let p = &mut pairs[batch[l]];
        p.xi = [x0[l], x1[l]];
        p.touching = true;
    }
    if keep {
        let fx = force[0].to_array();
        let fy = force[1].to_array();
        let (ti, tj) = (torque_i.to_array(), torque_j.to_array());
        let d = dissipation.to_array();
        for l in 0..4 {
            outs[batch[l]] = PairOut {
                force: [fx[l], fy[l]],
                torque: [ti[l], tj[l]],
                dissipation: d[l],
                history_work: h[l],
            };
        }
    }
    let first = L::transpose([force[0], force[1], torque_i, dissipation]);
    let second = L::transpose([-force[0], -force[1], torque_j, L::splat(isa, 0.0)]);
    let batch_pairs = [
        &pairs[batch[0]],
        &pairs[batch[1]],
        &pairs[batch[2]],
        &pairs[batch[3]],
    ];
    sink.four(isa, batch_pairs, first, second, h);
}

/// A pair's r_i + r_j, r_i, r_j and √R*, as one vector (consecutive fields of the record).
#[inline(always)]
fn pair_sizes<L: Lanes>(isa: L::Isa, p: &Pair) -> L {
    L::from_array(isa, [p.r_sum, p.r_i, p.r_j, p.sqrt_r_eff])
}

/// A pair's √m* and spring ξ, and a zero.
#[inline(always)]
fn pair_spring<L: Lanes>(isa: L::Isa, p: &Pair) -> L {
    L::from_array(isa, [p.sqrt_m_eff, p.xi[0], p.xi[1], 0.0])
}

/// A grain's velocity and spin, and a zero.
#[inline(always)]
fn grain_motion<L: Lanes>(isa: L::Isa, k: &Kin) -> L {
    L::from_array(isa, [k.v[0], k.v[1], k.omega, 0.0])
}
