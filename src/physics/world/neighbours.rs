//! The Verlet list: when it must be rebuilt (a grain, a wall or the intruder moved more than
//! half the skin), and the rebuild, which carries every touching contact's tangential history
//! over to the new list (DECISIONS.md: histories survive rebuilds bit for bit).

use super::forces::wall_gaps;
use super::*;

impl World {
    pub(super) fn needs_rebuild(&self) -> bool {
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
    pub(super) fn rebuild(&mut self) {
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

        // The pair pass's work items: runs of `range_grains` grains with their pairs, and
        // the cross pairs between them (see `World::pair_forces`).
        self.ranges.clear();
        self.cross.clear();
        // At least an eighth of the grains a run, so that a large cell has few runs and few
        // cross pairs (the boundary between two runs crosses about the same number of pairs
        // whatever their length).
        let step = self.split.range_grains.max(n / 8).max(1);
        let mut pair_lo = 0;
        for grain_lo in (0..n).step_by(step) {
            let grain_hi = (grain_lo + step).min(n);
            let pair_hi =
                pair_lo + self.pairs[pair_lo..].partition_point(|p| (p.i as usize) < grain_hi);
            for (k, p) in self.pairs[pair_lo..pair_hi].iter().enumerate() {
                if p.j as usize >= grain_hi {
                    self.cross.push((pair_lo + k) as u32);
                }
            }
            self.ranges.push(PairRange {
                grain_lo,
                grain_hi,
                pair_lo,
                pair_hi,
                cross_in_lo: 0,
            });
            pair_lo = pair_hi;
        }
        self.cross_out.clear();
        self.cross_out.resize(self.cross.len(), PairOut::default());
        self.cross_in.clear();
        self.cross_in.extend(
            self.cross
                .iter()
                .enumerate()
                .map(|(c, &k)| (self.pairs[k as usize].j, c as u32)),
        );
        self.cross_in.sort_unstable();
        for r in self.ranges.iter_mut() {
            r.cross_in_lo = self
                .cross_in
                .partition_point(|&(g, _)| (g as usize) < r.grain_lo);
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
}

pub(super) fn plant(list: &mut [BodyContact], saved: &[BodyHistory]) {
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
