//! The grain–intruder and grain–wall contacts of a step: few and serial, evaluated beside the
//! pair pass's cross pairs (`forces.rs`) and added to their grains' sums after the grain pairs.

use super::*;
use crate::physics::contact::{ContactInput, PairLaw, hertz_mindlin};

/// Two plane vectors (a body's position and velocity, the walls' half-widths and speeds).
type TwoVectors = ([f64; 2], [f64; 2]);

/// The grain–intruder and grain–wall contacts of a step (few, sequential), each contact's
/// outputs stored on it for the per-grain pass: what they read.
pub(super) struct BodyPass<'a> {
    /// The intruder with its position and velocity ([`World::intruder_state`]).
    pub(super) intruder: Option<(IntruderBody, TwoVectors)>,
    /// The walls' half-widths and inward speeds ([`World::wall_state`]).
    pub(super) walls: Option<TwoVectors>,
    pub(super) laws: &'a Laws,
    pub(super) props: &'a [GrainProps],
    pub(super) kin: &'a [Kin],
    pub(super) dt: f64,
}

impl BodyPass<'_> {
    /// The contacts' forces, each stored on its contact; returns the force on the intruder
    /// (−Σ F over its contacts, in grain order) and the bodies' work on the grains this step.
    pub(super) fn run(
        &self,
        intruder_contacts: &mut [BodyContact],
        wall_contacts: &mut [BodyContact],
    ) -> ([f64; 2], f64) {
        let dt = self.dt;
        let mut intruder_force = [0.0; 2];
        let mut work = 0.0;
        if let Some((body, (pos, vel))) = self.intruder {
            let law = self.laws.grain_intruder;
            let mut total = [0.0; 2];
            for c in intruder_contacts.iter_mut() {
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
                let force = evaluate(c, &law, &input, c_i, dt);
                total[0] -= force[0];
                total[1] -= force[1];
                work += (force[0] * vel[0] + force[1] * vel[1]) * dt;
            }
            intruder_force = total;
        }
        if let Some((h, s)) = self.walls {
            let law = self.laws.grain_wall;
            for c in wall_contacts.iter_mut() {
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
                let force = evaluate(c, &law, &input, c_i, dt);
                work += (force[0] * vw[0] + force[1] * vw[1]) * dt;
            }
        }
        (intruder_force, work)
    }
}

/// A touching body contact through the scalar kernel, its outputs stored on it (`c_i` the
/// grain's lever arm); returns the force on the grain.
#[inline(always)]
fn evaluate(
    c: &mut BodyContact,
    law: &PairLaw,
    input: &ContactInput,
    c_i: f64,
    dt: f64,
) -> [f64; 2] {
    let out = hertz_mindlin(law, input, &mut c.xi, dt);
    c.touching = true;
    c.force = out.force;
    c.torque = -c_i * out.n_cross_ft;
    c.dissipation = out.dissipation;
    c.history_work = out.history_work;
    out.force
}

/// Adds the intruder's and then the walls' touching contacts to their grains' sums (each
/// list sorted by grain; `sums[0]` is grain `g0`'s, and the lists hold only grains that
/// `sums` covers), after the pair pass's grain pairs: each grain's forces, torque and
/// contact energy-ledger terms (contact dissipation, each pair booked on its first grain, and
/// the history model's work) in the fixed order of [`World::step_passes`]. A few hundred
/// entries, a thread's share of them on that thread.
pub(super) fn add_body_contacts(
    sums: &mut [ContactSum],
    g0: usize,
    intruder_contacts: &[BodyContact],
    wall_contacts: &[BodyContact],
) {
    for c in intruder_contacts.iter().chain(wall_contacts) {
        if c.touching {
            let sum = &mut sums[c.grain as usize - g0];
            sum.force[0] += c.force[0];
            sum.force[1] += c.force[1];
            sum.torque += c.torque;
            sum.dissipation += c.dissipation;
            sum.history_work += c.history_work;
        }
    }
}

/// Distances from a centre to the four walls (left, right, bottom, top) at half-widths h.
#[inline]
pub(super) fn wall_gaps(x: [f64; 2], h: [f64; 2]) -> [f64; 4] {
    [x[0] + h[0], h[0] - x[0], x[1] + h[1], h[1] - x[1]]
}
