//! The Verlet list: when it must be rebuilt (a grain, a wall or the intruder moved more than
//! half the skin), and the rebuild, which carries every listed contact's tangential history
//! over to the new lists ([`super::history::carry`]: histories survive rebuilds bit for bit).

use super::bodies::wall_gaps;
use super::history::carry;
use super::*;

impl World {
    /// Whether some grain, the intruder or a wall may have moved far enough since the last
    /// build for a pair outside the list to touch. The grains' displacement is first taken
    /// as its bound (`VerletBook::disp_bound`, no pass over the grains); only where the bound
    /// decides a rebuild is it replaced by the exact largest displacement from the build's
    /// positions, which then decides. Either way the list holds every pair that can touch
    /// before the next check, so the step's bits do not depend on it (D9).
    pub(super) fn needs_rebuild(&mut self) -> bool {
        if self.moved_beyond_skin(self.verlet.disp_bound) {
            self.trigger_checks += 1;
            let exact = self
                .kin
                .iter()
                .zip(&self.verlet.ref_x)
                .fold(0.0f64, |m, (k, r)| {
                    let (dx, dy) = (k.x[0] - r[0], k.x[1] - r[1]);
                    m.max(dx * dx + dy * dy)
                })
                .sqrt();
            self.verlet.disp_bound = exact;
            return self.moved_beyond_skin(exact);
        }
        false
    }

    /// [`Self::needs_rebuild`] for a largest grain displacement `d_grain` (m).
    fn moved_beyond_skin(&self, d_grain: f64) -> bool {
        if 2.0 * d_grain > self.skin || d_grain.is_nan() {
            return true;
        }
        if let Some((p, _)) = self.intruder_state() {
            let d = ((p[0] - self.verlet.ref_intruder[0]).powi(2)
                + (p[1] - self.verlet.ref_intruder[1]).powi(2))
            .sqrt();
            if d_grain + d > self.skin {
                return true;
            }
        }
        if let Some((h, _)) = self.wall_state() {
            let d = (h[0] - self.verlet.ref_walls[0])
                .abs()
                .max((h[1] - self.verlet.ref_walls[1]).abs());
            if d_grain + d > self.skin {
                return true;
            }
        }
        false
    }

    /// Rebuilds the Verlet lists, carrying the tangential history of listed pairs over.
    pub(super) fn rebuild(&mut self) {
        self.rebuilds += 1;
        self.verlet.positions.clear();
        self.verlet.positions.extend(self.kin.iter().map(|k| k.x));
        self.verlet.radii.clear();
        self.verlet
            .radii
            .extend(self.props.iter().map(|p| p.radius));
        // The search shared out over the step's team (the same list on any number of threads).
        let threads = self.team_size();
        let (skin, verlet) = (self.skin, &mut self.verlet);
        with_team(threads, |team| {
            verlet.cells.pairs_within_on_team(
                team,
                &verlet.positions,
                &verlet.radii,
                skin,
                &mut verlet.pair_ids,
            )
        });

        // Intruder and wall lists, sorted by grain (then wall).
        if let Some((pos, _)) = self.intruder_state() {
            let reach = self.intruder.map(|b| b.radius).unwrap_or(0.0) + self.skin;
            std::mem::swap(
                &mut self.lists.intruder_contacts,
                &mut self.lists.spare_bodies,
            );
            self.lists.intruder_contacts.clear();
            for (g, (k, p)) in self.kin.iter().zip(&self.props).enumerate() {
                let dx = k.x[0] - pos[0];
                let dy = k.x[1] - pos[1];
                let cut = reach + p.radius;
                if dx * dx + dy * dy < cut * cut {
                    self.lists
                        .intruder_contacts
                        .push(BodyContact::fresh(g as u32, 0));
                }
            }
            carry(&self.lists.spare_bodies, &mut self.lists.intruder_contacts);
            self.verlet.ref_intruder = pos;
        }
        if let Some((h, _)) = self.wall_state() {
            std::mem::swap(&mut self.lists.wall_contacts, &mut self.lists.spare_bodies);
            self.lists.wall_contacts.clear();
            for (g, (k, p)) in self.kin.iter().zip(&self.props).enumerate() {
                for (w, gap) in wall_gaps(k.x, h).into_iter().enumerate() {
                    if gap - p.radius < self.skin {
                        self.lists
                            .wall_contacts
                            .push(BodyContact::fresh(g as u32, w as u8));
                    }
                }
            }
            carry(&self.lists.spare_bodies, &mut self.lists.wall_contacts);
            self.verlet.ref_walls = h;
        }

        // The pair pass's work items, after the body lists (the shares hold their ranges),
        // then each share's pair records, made by the thread that steps them.
        self.build_shares(threads);
        self.build_pairs(threads);

        self.verlet.ref_x.clear();
        self.verlet.ref_x.extend(self.kin.iter().map(|k| k.x));
        self.verlet.disp_bound = 0.0;
        self.verlet.list_valid = true;
    }

    /// The pair pass's work items and the threads' shares of them, for a team of `threads`
    /// (see `World::step_passes`): runs of consecutive grains with their pairs ([`PairRange`]),
    /// the *cross* pairs between runs, for each thread a run of ranges ([`ThreadShare`]),
    /// whose grains it also takes through the per-grain pass, and the ledger blocks of
    /// [`REDUCE_CHUNK`] grains that run on from one thread's grains into the next's (their
    /// later grains' terms are added after the pass).
    ///
    /// By default each thread has one range, its boundaries at the pair list's t/T points
    /// (equal pair counts; a boundary rounded to a block boundary balanced worse, D34). Under
    /// `DRAGNET_PARALLEL_TEST` the ranges are `range_grains` long and dealt out by count, so
    /// that tiny test scenes meet cross pairs, several ranges per thread and straddling
    /// blocks. None of this changes a result.
    fn build_shares(&mut self, threads: usize) {
        let n = self.kin.len();
        let pairs = &self.verlet.pair_ids;
        let scratch = &mut self.scratch;
        scratch.ranges.clear();
        scratch.cross.clear();
        scratch.shares.clear();
        scratch.straddles.clear();
        scratch.threads = threads;
        let push_range = |scratch: &mut StepScratch, grain_lo: usize, grain_hi: usize| {
            let pair_lo = scratch.ranges.last().map_or(0, |r: &PairRange| r.pair_hi);
            let pair_hi = pair_lo + pairs[pair_lo..].partition_point(|p| (p.0 as usize) < grain_hi);
            for (k, p) in pairs[pair_lo..pair_hi].iter().enumerate() {
                if p.1 as usize >= grain_hi {
                    scratch.cross.push((pair_lo + k) as u32);
                }
            }
            scratch.ranges.push(PairRange {
                grain_lo,
                grain_hi,
                pair_lo,
                pair_hi,
                cross_in_lo: 0,
            });
        };
        // Range boundaries, and for each thread its first range (`first_range[t]`).
        let mut first_range = [0usize; MAX_TEAM + 1];
        match self.split.range_grains {
            Some(len) => {
                let len = len.max(1);
                for grain_lo in (0..n).step_by(len) {
                    push_range(scratch, grain_lo, (grain_lo + len).min(n));
                }
                let r = scratch.ranges.len();
                for (t, first) in first_range[..=threads].iter_mut().enumerate() {
                    *first = t * r / threads;
                }
            }
            None => {
                let mut grain_lo = 0;
                for (t, first) in first_range[..=threads].iter_mut().enumerate() {
                    *first = t;
                    if t == threads {
                        break;
                    }
                    let grain_hi = if t + 1 == threads {
                        n
                    } else {
                        let target = (t + 1) * pairs.len() / threads;
                        pairs
                            .get(target)
                            .map_or(n, |p| p.0 as usize)
                            .clamp(grain_lo, n)
                    };
                    push_range(scratch, grain_lo, grain_hi);
                    grain_lo = grain_hi;
                }
            }
        }
        for t in 0..threads {
            let (range_lo, range_hi) = (first_range[t], first_range[t + 1]);
            let (grain_lo, grain_hi, pair_lo, pair_hi) =
                match scratch.ranges.get(range_lo..range_hi) {
                    Some([first, .., last]) => {
                        (first.grain_lo, last.grain_hi, first.pair_lo, last.pair_hi)
                    }
                    Some([only]) => (only.grain_lo, only.grain_hi, only.pair_lo, only.pair_hi),
                    _ => {
                        let at = scratch
                            .shares
                            .last()
                            .map_or((0, 0), |s: &ThreadShare| (s.grain_hi, s.pair_hi));
                        (at.0, at.0, at.1, at.1)
                    }
                };
            let cross_lo = scratch.cross.partition_point(|&k| (k as usize) < pair_lo);
            let cross_hi = scratch.cross.partition_point(|&k| (k as usize) < pair_hi);
            scratch.shares.push(ThreadShare {
                range_lo,
                range_hi,
                grain_lo,
                grain_hi,
                pair_lo,
                pair_hi,
                cross_lo,
                cross_hi,
                block_lo: grain_lo.div_ceil(REDUCE_CHUNK),
                block_hi: grain_hi.div_ceil(REDUCE_CHUNK),
                intruder: bodies_of(&self.lists.intruder_contacts, grain_lo, grain_hi),
                walls: bodies_of(&self.lists.wall_contacts, grain_lo, grain_hi),
            });
            // A block that starts in this share and runs on into the next.
            let b = grain_hi / REDUCE_CHUNK;
            if grain_hi % REDUCE_CHUNK != 0 && grain_hi < n && b * REDUCE_CHUNK >= grain_lo {
                scratch.straddles.push((b, grain_hi));
            }
        }
        scratch.terms.resize(n, [0.0; 4]);

        scratch.cross_out.clear();
        scratch
            .cross_out
            .resize(scratch.cross.len(), PairOut::default());
        scratch.cross_in.clear();
        scratch.cross_in.extend(
            scratch
                .cross
                .iter()
                .enumerate()
                .map(|(c, &k)| (pairs[k as usize].1, c as u32)),
        );
        scratch.cross_in.sort_unstable();
        for r in scratch.ranges.iter_mut() {
            r.cross_in_lo = scratch
                .cross_in
                .partition_point(|&(g, _)| (g as usize) < r.grain_lo);
        }
    }

    /// The pair records of the new list (`verlet.pair_ids`), each share's made by its own
    /// thread, which steps them next and so finds them in its own cache rather than the
    /// caller's: fresh coefficients, the histories of the old list's same pairs carried over
    /// ([`carry`] on the parts of both lists whose first grain is in the share: the same
    /// matches as over the whole lists), the outputs zeroed (the kernel writes only pairs that
    /// touch or just stopped).
    fn build_pairs(&mut self, threads: usize) {
        std::mem::swap(&mut self.lists.pairs, &mut self.lists.spare_pairs);
        let len = self.verlet.pair_ids.len();
        // Only entries beyond the old length are written here; each share overwrites its own.
        self.lists.pairs.resize(len, Pair::default());
        self.lists.pair_out.resize(len, PairOut::default());
        /// One share's part of the lists.
        struct Part<'a> {
            grains: std::ops::Range<usize>,
            ids: &'a [(u32, u32)],
            pairs: &'a mut [Pair],
            outs: &'a mut [PairOut],
        }
        let mut parts: [Option<Part>; MAX_TEAM] = std::array::from_fn(|_| None);
        let (mut pairs, mut outs) = (&mut self.lists.pairs[..], &mut self.lists.pair_out[..]);
        let mut ids = &self.verlet.pair_ids[..];
        for (share, part) in self.scratch.shares.iter().zip(&mut parts) {
            let n = share.pair_hi - share.pair_lo;
            *part = Some(Part {
                grains: share.grain_lo..share.grain_hi,
                ids: front_of(&mut ids, n),
                pairs: front(&mut pairs, n),
                outs: front(&mut outs, n),
            });
        }
        let (props, old) = (&self.props, &self.lists.spare_pairs[..]);
        with_team(threads, |team| {
            team.each(&mut parts[..threads], |_, part| {
                let Some(part) = part else { return };
                for (p, &(i, j)) in part.pairs.iter_mut().zip(part.ids) {
                    let (pi, pj) = (&props[i as usize], &props[j as usize]);
                    let r_eff = pi.radius * pj.radius / (pi.radius + pj.radius);
                    let m_eff = pi.mass * pj.mass / (pi.mass + pj.mass);
                    *p = Pair {
                        i,
                        j,
                        touching: false,
                        r_sum: pi.radius + pj.radius,
                        r_i: pi.radius,
                        r_j: pj.radius,
                        sqrt_r_eff: r_eff.sqrt(),
                        sqrt_m_eff: m_eff.sqrt(),
                        xi: [0.0; 2],
                    };
                }
                let lo = old.partition_point(|p| (p.i as usize) < part.grains.start);
                let hi = old.partition_point(|p| (p.i as usize) < part.grains.end);
                carry(&old[lo..hi], part.pairs);
                part.outs.fill(PairOut::default());
            })
        });
    }
}

/// The positions of the entries of a body list (sorted by grain) whose grain is in
/// `grain_lo..grain_hi`.
fn bodies_of(list: &[BodyContact], grain_lo: usize, grain_hi: usize) -> std::ops::Range<usize> {
    let lo = list.partition_point(|c| (c.grain as usize) < grain_lo);
    let hi = list.partition_point(|c| (c.grain as usize) < grain_hi);
    lo..hi
}
