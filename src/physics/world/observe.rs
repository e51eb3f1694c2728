//! Reading a world: its checkpointable state and restoring it, its contacts, energies and
//! counters. Nothing here changes the trajectory.

use super::bodies::wall_gaps;
use super::history::plant;
use super::*;

impl World {
    /// Rescales every grain position by `s` per axis about the origin (the affine
    /// compression of `pack`, D20). Velocities are kept; the largest move is added to the
    /// Verlet list's displacement bound, so the list sees it as a displacement like any
    /// other (the bound sees only drifts and this).
    pub fn remap_positions(&mut self, s: [f64; 2]) {
        let mut moved2 = 0.0f64;
        for k in &mut self.kin {
            let old = k.x;
            k.x[0] *= s[0];
            k.x[1] *= s[1];
            let (dx, dy) = (k.x[0] - old[0], k.x[1] - old[1]);
            moved2 = moved2.max(dx * dx + dy * dy);
        }
        self.verlet.add_move(moved2.sqrt(), self.skin);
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
                .lists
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
                .lists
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
                .lists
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
        self.lists.pairs.clear();
        self.lists.intruder_contacts.clear();
        self.lists.wall_contacts.clear();
        self.verlet.list_valid = false;
        self.rebuild();
        plant(&mut self.lists.pairs, &s.pairs, "grain pair");
        plant(&mut self.lists.intruder_contacts, &s.intruder, "intruder");
        plant(&mut self.lists.wall_contacts, &s.walls, "wall");
    }

    /// Every touching contact with its force as evaluated in the last step, grain pairs first
    /// (sorted), then the intruder's, then the walls'. Forces on i.
    ///
    /// # Panics
    ///
    /// After a fused step ([`World::step`], [`World::step_light`]), which does not keep the
    /// grain pairs' forces: observe through [`World::step_observed`] or re-evaluate with
    /// [`World::evaluate_forces`].
    pub fn contacts(&self) -> Vec<ContactRecord> {
        assert!(
            self.outputs_kept,
            "World::contacts after a fused step, which keeps no pair forces: observe with \
             step_observed or call evaluate_forces first"
        );
        let mut out = Vec::new();
        for (p, o) in self
            .lists
            .pairs
            .iter()
            .zip(&self.lists.pair_out)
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
            for c in self.lists.intruder_contacts.iter().filter(|c| c.touching) {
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
            for c in self.lists.wall_contacts.iter().filter(|c| c.touching) {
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
        self.lists
            .intruder_contacts
            .iter()
            .filter(|c| c.touching)
            .map(|c| (c.grain, [-c.force[0], -c.force[1]]))
            .collect()
    }

    /// Largest overlap among touching contacts of every kind (m), from the current positions.
    pub fn max_overlap(&self) -> f64 {
        let mut best: f64 = 0.0;
        for p in self.lists.pairs.iter().filter(|p| p.touching) {
            let (a, b) = (&self.kin[p.i as usize], &self.kin[p.j as usize]);
            let r = ((a.x[0] - b.x[0]).powi(2) + (a.x[1] - b.x[1]).powi(2)).sqrt();
            best = best.max(p.r_sum - r);
        }
        if let (Some(body), Some((pos, _))) = (self.intruder, self.intruder_state()) {
            for c in self.lists.intruder_contacts.iter().filter(|c| c.touching) {
                let k = &self.kin[c.grain as usize];
                let r = ((k.x[0] - pos[0]).powi(2) + (k.x[1] - pos[1]).powi(2)).sqrt();
                best = best.max(self.props[c.grain as usize].radius + body.radius - r);
            }
        }
        if let Some((h, _)) = self.wall_state() {
            for c in self.lists.wall_contacts.iter().filter(|c| c.touching) {
                let k = &self.kin[c.grain as usize];
                let gap = wall_gaps(k.x, h)[c.wall as usize];
                best = best.max(self.props[c.grain as usize].radius - gap);
            }
        }
        best
    }

    /// Pairs in the Verlet list (touching or not).
    pub fn listed_pairs(&self) -> usize {
        self.lists.pairs.len()
    }

    /// Counts of touching contacts: (grain–grain, grain–intruder, grain–wall).
    pub fn contact_counts(&self) -> (usize, usize, usize) {
        (
            self.lists.pairs.iter().filter(|p| p.touching).count(),
            self.lists
                .intruder_contacts
                .iter()
                .filter(|c| c.touching)
                .count(),
            self.lists
                .wall_contacts
                .iter()
                .filter(|c| c.touching)
                .count(),
        )
    }

    /// Elastic energy stored in every touching contact (J), from the current positions and
    /// histories ([`crate::physics::contact::elastic_energy`]).
    pub fn elastic_energy(&self) -> f64 {
        use crate::physics::contact::elastic_energy;
        let mut u = 0.0;
        for p in self.lists.pairs.iter().filter(|p| p.touching) {
            let (a, b) = (&self.kin[p.i as usize], &self.kin[p.j as usize]);
            let r = ((a.x[0] - b.x[0]).powi(2) + (a.x[1] - b.x[1]).powi(2)).sqrt();
            let delta = p.r_sum - r;
            if delta > 0.0 {
                u += elastic_energy(&self.laws.grain_grain, p.sqrt_r_eff, delta, p.xi);
            }
        }
        if let (Some(body), Some((pos, _))) = (self.intruder, self.intruder_state()) {
            for c in self.lists.intruder_contacts.iter().filter(|c| c.touching) {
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
            for c in self.lists.wall_contacts.iter().filter(|c| c.touching) {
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
