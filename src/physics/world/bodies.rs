//! The grain–intruder and grain–wall contacts of a step: few. The intruder's are evaluated
//! beside the pair pass's cross pairs (`forces.rs`), in grain order on one thread (the force on
//! the intruder is their sum); each thread evaluates the wall contacts of its own grains.
//! Both are added to their grains' sums after the grain pairs.

use super::*;
use crate::physics::contact::{ContactInput, PairLaw, hertz_mindlin};

/// Two plane vectors (a body's position and velocity, the walls' half-widths and speeds).
type TwoVectors = ([f64; 2], [f64; 2]);

/// The grain–intruder contacts of a step (few, sequential), each contact's outputs stored on it
/// for the per-grain pass: what they read.
pub(super) struct IntruderPass<'a> {
    /// The intruder with its position and velocity ([`World::intruder_state`]).
    pub(super) intruder: Option<(IntruderBody, TwoVectors)>,
    pub(super) laws: &'a Laws,
    pub(super) props: &'a [GrainProps],
    pub(super) kin: &'a [Kin],
    pub(super) dt: f64,
}

impl IntruderPass<'_> {
    /// The contacts' forces, each stored on its contact; returns the force on the intruder
    /// (−Σ F over its contacts, in grain order) and the intruder's work on the grains this
    /// step (from +0.0, in grain order; the walls' terms follow it, [`add_wall_work`]).
    pub(super) fn run(&self, intruder_contacts: &mut [BodyContact]) -> ([f64; 2], f64) {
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
        (intruder_force, work)
    }
}

/// What a thread's wall contacts read besides its grains: the walls' half-widths and inward
/// speeds ([`World::wall_state`]), the law and Δt.
#[derive(Clone, Copy)]
pub(super) struct WallPass<'a> {
    pub(super) walls: TwoVectors,
    pub(super) law: &'a PairLaw,
    pub(super) props: &'a [GrainProps],
    pub(super) dt: f64,
}

impl WallPass<'_> {
    /// One thread's wall contacts, those of its own grains (`kin[0]` is grain `g0`), each
    /// contact's outputs stored on it; returns whether every touching contact's term of the
    /// walls' work ([`wall_work_term`]) is zero, as it is for walls at rest, so that the
    /// caller need not read the contacts back to add them (an exact zero leaves the sum
    /// unchanged, [`add_wall_work`]).
    pub(super) fn run(&self, kin: &[Kin], g0: usize, wall_contacts: &mut [BodyContact]) -> bool {
        let (h, s) = self.walls;
        let mut zero = true;
        for c in wall_contacts.iter_mut() {
            let g = c.grain as usize;
            let w = c.wall as usize;
            let p = &self.props[g];
            let k = &kin[g - g0];
            let gap = wall_gaps(k.x, h)[w];
            let delta = p.radius - gap;
            if delta <= 0.0 {
                c.touching = false;
                c.xi = [0.0; 2];
                continue;
            }
            let n = WALL_NORMALS[w];
            let vw = wall_velocity(w, s);
            let c_i = p.radius - 0.5 * delta;
            let input = ContactInput {
                n,
                delta,
                sqrt_r_eff: p.radius.sqrt(),
                sqrt_m_eff: p.mass.sqrt(),
                v_rel: [k.v[0] - vw[0], k.v[1] - vw[1]],
                spin: c_i * k.omega,
            };
            let force = evaluate(c, self.law, &input, c_i, self.dt);
            zero &= wall_work_term(force, vw, self.dt) == 0.0;
        }
        zero
    }
}

/// Wall `w`'s velocity: a wall moving inward moves along its normal at the inward speed `s`.
#[inline]
fn wall_velocity(w: usize, s: [f64; 2]) -> [f64; 2] {
    let n = WALL_NORMALS[w];
    let speed = s[w / 2];
    [n[0] * speed, n[1] * speed]
}

/// A wall contact's work on its grain this step, F · v_wall Δt.
#[inline]
fn wall_work_term(force: [f64; 2], vw: [f64; 2], dt: f64) -> f64 {
    (force[0] * vw[0] + force[1] * vw[1]) * dt
}

/// Adds the walls' work this step to `work` (the intruder's, [`IntruderPass::run`]): each
/// touching contact's term in list order, from its stored force, as one walk over the
/// intruder's and then the walls' contacts adds them.
pub(super) fn add_wall_work(
    work: &mut f64,
    walls: TwoVectors,
    wall_contacts: &[BodyContact],
    dt: f64,
) {
    for c in wall_contacts.iter().filter(|c| c.touching) {
        *work += wall_work_term(c.force, wall_velocity(c.wall as usize, walls.1), dt);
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
