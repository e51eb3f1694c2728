//! The Verlet list: when it must be rebuilt (a grain, a wall or the intruder moved more than
//! half the skin), and the rebuild, which carries every listed contact's tangential history
//! over to the new lists ([`super::history::carry`]: histories survive rebuilds bit for bit).

use super::bodies::wall_gaps;
use super::history::carry;
use super::*;

impl World {
    pub(super) fn needs_rebuild(&self) -> bool {
        let d_grain = self.verlet.max_disp2.sqrt();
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
        let n = self.kin.len();
        self.verlet.positions.clear();
        self.verlet.positions.extend(self.kin.iter().map(|k| k.x));
        self.verlet.radii.clear();
        self.verlet
            .radii
            .extend(self.props.iter().map(|p| p.radius));
        // The search shared out over the pool on the parallel path (the same list).
        let search = if self.parallel() {
            CellList::pairs_within_parallel
        } else {
            CellList::pairs_within
        };
        search(
            &mut self.verlet.cells,
            &self.verlet.positions,
            &self.verlet.radii,
            self.skin,
            &mut self.verlet.pair_ids,
        );

        // The new list with fresh histories, then the old list's carried over (both sorted).
        std::mem::swap(&mut self.lists.pairs, &mut self.lists.spare_pairs);
        self.lists.pairs.clear();
        for &(i, j) in &self.verlet.pair_ids {
            let (pi, pj) = (&self.props[i as usize], &self.props[j as usize]);
            let r_eff = pi.radius * pj.radius / (pi.radius + pj.radius);
            let m_eff = pi.mass * pj.mass / (pi.mass + pj.mass);
            self.lists.pairs.push(Pair {
                i,
                j,
                touching: false,
                r_sum: pi.radius + pj.radius,
                r_i: pi.radius,
                r_j: pj.radius,
                sqrt_r_eff: r_eff.sqrt(),
                sqrt_m_eff: m_eff.sqrt(),
                xi: [0.0; 2],
            });
        }
        carry(&self.lists.spare_pairs, &mut self.lists.pairs);

        // Outputs start at zero: the kernel writes only pairs that touch or just stopped.
        self.lists.pair_out.clear();
        self.lists
            .pair_out
            .resize(self.lists.pairs.len(), PairOut::default());

        // The pair pass's work items: runs of `range_grains` grains with their pairs, and
        // the cross pairs between them (see `World::pair_forces`).
        self.scratch.ranges.clear();
        self.scratch.cross.clear();
        // Runs of at most max(range_grains, n/8) grains, as few as that allows, so that a large
        // cell has few runs and few cross pairs (the boundary between two runs crosses about
        // the same number of pairs whatever their length); and of equal length, so that two
        // threads halving them get the same work (the last run is not a short remainder).
        let longest = self.split.range_grains.max(n / 8).max(1);
        let step = n.div_ceil(n.div_ceil(longest).max(1)).max(1);
        let mut pair_lo = 0;
        for grain_lo in (0..n).step_by(step) {
            let grain_hi = (grain_lo + step).min(n);
            let pair_hi = pair_lo
                + self.lists.pairs[pair_lo..].partition_point(|p| (p.i as usize) < grain_hi);
            for (k, p) in self.lists.pairs[pair_lo..pair_hi].iter().enumerate() {
                if p.j as usize >= grain_hi {
                    self.scratch.cross.push((pair_lo + k) as u32);
                }
            }
            self.scratch.ranges.push(PairRange {
                grain_lo,
                grain_hi,
                pair_lo,
                pair_hi,
                cross_in_lo: 0,
            });
            pair_lo = pair_hi;
        }
        self.scratch.cross_out.clear();
        self.scratch
            .cross_out
            .resize(self.scratch.cross.len(), PairOut::default());
        self.scratch.cross_in.clear();
        self.scratch.cross_in.extend(
            self.scratch
                .cross
                .iter()
                .enumerate()
                .map(|(c, &k)| (self.lists.pairs[k as usize].j, c as u32)),
        );
        self.scratch.cross_in.sort_unstable();
        for r in self.scratch.ranges.iter_mut() {
            r.cross_in_lo = self
                .scratch
                .cross_in
                .partition_point(|&(g, _)| (g as usize) < r.grain_lo);
        }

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

        self.verlet.ref_x.clear();
        self.verlet.ref_x.extend(self.kin.iter().map(|k| k.x));
        self.verlet.max_disp2 = 0.0;
        self.verlet.list_valid = true;
    }
}
