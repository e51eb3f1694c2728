//! Hertz–Mindlin contact with tangential history and restitution damping, exactly as LIGGGHTS
//! `model hertz tangential history` (docs/PHYSICS.md §3; Di Renzo & Di Maio 2005).
//!
//! Everything here is a pure function of the pair geometry, the kinematics and the tangential
//! history. The engine calls [`hertz_mindlin`] for grain–grain, grain–intruder and grain–wall
//! contacts; only the effective radius `R*`, the effective mass `m*` and the lever arm of the
//! partner differ between them (§2.1, §2.2, §3.5).

use crate::physics::lanes::Lanes;
use serde::{Deserialize, Serialize};

/// Elastic constants of one material (docs/PHYSICS.md Table I).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Elastic {
    /// Young's modulus E (Pa).
    pub young: f64,
    /// Poisson ratio ν.
    pub poisson: f64,
}

/// `Y*` of a pair: 1/Y* = (1 − ν_i²)/E_i + (1 − ν_j²)/E_j (docs/PHYSICS.md §3.1).
pub fn effective_young(a: Elastic, b: Elastic) -> f64 {
    1.0 / ((1.0 - a.poisson * a.poisson) / a.young + (1.0 - b.poisson * b.poisson) / b.young)
}

/// `G*` of a pair, the LIGGGHTS (Di Renzo) tangential modulus:
/// 1/G* = 2(2 − ν_i)(1 + ν_i)/E_i + 2(2 − ν_j)(1 + ν_j)/E_j (docs/PHYSICS.md §3.1).
pub fn effective_shear(a: Elastic, b: Elastic) -> f64 {
    let term = |m: Elastic| 2.0 * (2.0 - m.poisson) * (1.0 + m.poisson) / m.young;
    1.0 / (term(a) + term(b))
}

/// β = ln e / √(ln² e + π²), negative for e < 1 and 0 for e = 1 (docs/PHYSICS.md §3.1).
pub fn damping_beta(restitution: f64) -> f64 {
    let l = restitution.ln();
    l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// The constants of one class of contact (grain–grain, grain–intruder or grain–wall), computed
/// once when a scene is resolved so that the kernel does no material arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairLaw {
    /// Effective Young's modulus Y* (Pa).
    pub y_eff: f64,
    /// Effective tangential modulus G* (Pa).
    pub g_eff: f64,
    /// Restitution coefficient e, kept for reports.
    pub restitution: f64,
    /// Coulomb cap μ of the tangential force.
    pub friction: f64,
    /// −2√(5/6) β ≥ 0: the prefactor of γ = −2√(5/6) β √(S m*) (docs/PHYSICS.md §3.2).
    pub damping_prefactor: f64,
    /// Clamp attractive normal forces to zero (LIGGGHTS `limitForce`, default off, §3.4).
    pub limit_force: bool,
    /// −2√(5/6) β √(2Y*): γ_n = this × (R*δ)^¼ × √m*, so the kernel needs no extra root.
    pub damping_n: f64,
    /// −2√(5/6) β √(8G*): γ_t = this × (R*δ)^¼ × √m*.
    pub damping_t: f64,
}

impl PairLaw {
    /// Builds the law of a pair of materials with restitution `e` and friction `mu`.
    pub fn new(a: Elastic, b: Elastic, restitution: f64, friction: f64, limit_force: bool) -> Self {
        let y_eff = effective_young(a, b);
        let g_eff = effective_shear(a, b);
        let damping_prefactor = -2.0 * (5.0f64 / 6.0).sqrt() * damping_beta(restitution);
        PairLaw {
            y_eff,
            g_eff,
            restitution,
            friction,
            damping_prefactor,
            limit_force,
            damping_n: damping_prefactor * (2.0 * y_eff).sqrt(),
            damping_t: damping_prefactor * (8.0 * g_eff).sqrt(),
        }
    }

    /// Stiffnesses and damping coefficients at overlap `delta` for a pair with effective radius
    /// `r_eff` and effective mass `m_eff` (docs/PHYSICS.md §3.2). Used by tests, reports and the
    /// time-step estimate; the kernel inlines the same arithmetic.
    pub fn coefficients(&self, r_eff: f64, m_eff: f64, delta: f64) -> Coefficients {
        let root = (r_eff * delta).sqrt();
        let s_n = 2.0 * self.y_eff * root;
        let s_t = 8.0 * self.g_eff * root;
        Coefficients {
            k_n: 4.0 / 3.0 * self.y_eff * root,
            k_t: s_t,
            s_n,
            s_t,
            gamma_n: self.damping_prefactor * (s_n * m_eff).sqrt(),
            gamma_t: self.damping_prefactor * (s_t * m_eff).sqrt(),
        }
    }
}

/// Stiffness and damping of one contact at one overlap (docs/PHYSICS.md §3.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// Normal spring k_n = (4/3) Y* √(R* δ) (N/m), so that F_n,el = k_n δ.
    pub k_n: f64,
    /// Tangential spring k_t = S_t (N/m).
    pub k_t: f64,
    /// Normal contact stiffness S_n = 2 Y* √(R* δ) = dF_n/dδ (N/m).
    pub s_n: f64,
    /// Tangential contact stiffness S_t = 8 G* √(R* δ) (N/m).
    pub s_t: f64,
    /// Normal damping γ_n (N s/m).
    pub gamma_n: f64,
    /// Tangential damping γ_t (N s/m).
    pub gamma_t: f64,
}

/// Elastic energy stored in a contact (J): the Hertz normal part (8/15) Y* √R* δ^{5/2} =
/// (2/5) k_n δ², plus the tangential spring ½ k_t |ξ|² (docs/PHYSICS.md §3.2).
pub fn elastic_energy(law: &PairLaw, sqrt_r_eff: f64, delta: f64, xi: [f64; 2]) -> f64 {
    let root = sqrt_r_eff * delta.sqrt();
    let k_n = 4.0 / 3.0 * law.y_eff * root;
    let k_t = 8.0 * law.g_eff * root;
    0.4 * k_n * delta * delta + 0.5 * k_t * (xi[0] * xi[0] + xi[1] * xi[1])
}

/// Geometry and kinematics of one contact, in the frame of body i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactInput {
    /// Unit normal from j to i.
    pub n: [f64; 2],
    /// Overlap δ > 0 (m).
    pub delta: f64,
    /// √R* (√m), precomputed per pair.
    pub sqrt_r_eff: f64,
    /// √m* (√kg), precomputed per pair.
    pub sqrt_m_eff: f64,
    /// Relative velocity of the centres v_i − v_j (m/s).
    pub v_rel: [f64; 2],
    /// c_i ω_i + c_j ω_j (m/s): the rolling part of the contact-point velocity (§3.3).
    pub spin: f64,
}

/// Result of one contact evaluation: the force on body i (the partner gets the opposite) and
/// the shared torque factor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactOutput {
    /// Force on i, F_n n + F_t (N).
    pub force: [f64; 2],
    /// Normal force F_n (N), negative for an attractive damping tail.
    pub f_n: f64,
    /// n × F_t (N); the torques are T_i = −c_i (n × F_t), T_j = −c_j (n × F_t) (§3.4 step 7).
    pub n_cross_ft: f64,
    /// Whether the Coulomb cap was active (sliding contact).
    pub sliding: bool,
    /// Energy dissipated by this contact over the step (J): the normal dashpot
    /// (F_n,el − F_n) v_n Δt, plus the tangential dashpot γ_t |v_tr|² Δt when sticking, or the
    /// Coulomb slip μ|F_n| × (the history cut by the cap) when sliding.
    pub dissipation: f64,
    /// Energy the history model itself adds to the tangential spring this step (J): the
    /// spring's stiffness k_t ∝ √δ changes under a fixed history, ½ Δk_t |ξ|², and the
    /// projection onto the new tangent plane removes ½ k_t (ξ·n)². LIGGGHTS's "total"
    /// tangential spring is not conservative; booking these terms lets the energy budget
    /// close on what the model really does.
    pub history_work: f64,
}

/// One Hertz–Mindlin evaluation (docs/PHYSICS.md §3.2–3.4), updating the tangential history `xi` in
/// place. `dt` is the time step used to integrate the history.
#[inline(always)]
pub fn hertz_mindlin(law: &PairLaw, c: &ContactInput, xi: &mut [f64; 2], dt: f64) -> ContactOutput {
    hertz_mindlin_booked::<true>(law, c, xi, dt)
}

/// [`hertz_mindlin`], with its energy-ledger terms (`dissipation`, `history_work`) computed
/// only if `LEDGER`, else +0.0. The force, the spring and the sliding flag are the same
/// operations either way, so the same bits: the ledger only reads the dynamics (DECISIONS.md
/// D32). Without it the compiler drops the terms' arithmetic, a division among it.
#[inline(always)]
pub fn hertz_mindlin_booked<const LEDGER: bool>(
    law: &PairLaw,
    c: &ContactInput,
    xi: &mut [f64; 2],
    dt: f64,
) -> ContactOutput {
    let [nx, ny] = c.n;
    // √(R* δ), shared by every stiffness; (R* δ)^¼ enters the damping through √S.
    let root = c.sqrt_r_eff * c.delta.sqrt();
    let quarter = root.sqrt();
    let k_n = 4.0 / 3.0 * law.y_eff * root;
    let k_t = 8.0 * law.g_eff * root;
    // γ = −2√(5/6) β √(S m*), with √S = √(2Y* or 8G*) (R*δ)^¼.
    let damp = quarter * c.sqrt_m_eff;
    let gamma_n = law.damping_n * damp;
    let gamma_t = law.damping_t * damp;

    let [vx, vy] = c.v_rel;
    let v_n = vx * nx + vy * ny;
    let mut f_n = k_n * c.delta - gamma_n * v_n;
    if law.limit_force && f_n < 0.0 {
        f_n = 0.0;
    }
    // Tangential relative velocity at the contact point: v_t − (c_i ω_i + c_j ω_j) t, t = ẑ × n.
    let (tx, ty) = (-ny, nx);
    let vtr_x = vx - v_n * nx - c.spin * tx;
    let vtr_y = vy - v_n * ny - c.spin * ty;

    // 1. increment, 2. project onto the current tangent plane.
    let xi2_old = xi[0] * xi[0] + xi[1] * xi[1];
    let mut sx = xi[0] + vtr_x * dt;
    let mut sy = xi[1] + vtr_y * dt;
    let sn = sx * nx + sy * ny;
    sx -= sn * nx;
    sy -= sn * ny;
    // k_t ∝ √δ: Δk_t = k_t Δδ/(2δ) with Δδ = −v_n Δt. A listed pair whose r² lies just
    // below (r_i + r_j)² can have r = r_i + r_j after the square root's rounding: δ = 0,
    // k_t = 0, and k_t/δ is 0/0. Its spring holds no energy then, so its term is 0 (seen
    // once in the study's 43 traverses; the NaN stuck in the ledger's sum, DECISIONS.md
    // D32). δ < 0 cannot come out: r² < fl((r_i + r_j)²) keeps the root ≤ r_i + r_j.
    let history_work = if c.delta > 0.0 {
        -0.25 * k_t * v_n * dt / c.delta * xi2_old - 0.5 * k_t * sn * sn
    } else {
        0.0
    };
    // 3. elastic trial force, 4./5. Coulomb cap or damped stick.
    let mut ftx = -k_t * sx;
    let mut fty = -k_t * sy;
    let cap = law.friction * f_n.abs();
    let trial2 = ftx * ftx + fty * fty;
    let sliding = trial2 > cap * cap;
    let mut dissipation = (k_n * c.delta - f_n) * v_n * dt;
    if sliding {
        let trial = trial2.sqrt();
        if trial > 0.0 {
            let scale = cap / trial;
            ftx *= scale;
            fty *= scale;
        } else {
            ftx = 0.0;
            fty = 0.0;
        }
        sx = -ftx / k_t;
        sy = -fty / k_t;
        dissipation += cap * (trial - cap) / k_t;
    } else {
        ftx -= gamma_t * vtr_x;
        fty -= gamma_t * vtr_y;
        dissipation += gamma_t * (vtr_x * vtr_x + vtr_y * vtr_y) * dt;
    }
    xi[0] = sx;
    xi[1] = sy;
    let (dissipation, history_work) = if LEDGER {
        (dissipation, history_work)
    } else {
        (0.0, 0.0)
    };
    ContactOutput {
        force: [f_n * nx + ftx, f_n * ny + fty],
        f_n,
        n_cross_ft: nx * fty - ny * ftx,
        sliding,
        dissipation,
        history_work,
    }
}

/// Four contacts' inputs, lane k holding contact k (structure of arrays for
/// [`hertz_mindlin_x4`]), in lanes `L` ([`crate::physics::lanes`]; the portable
/// [`wide::f64x4`] by default).
#[derive(Debug, Clone, Copy)]
pub struct ContactLanes<L = wide::f64x4> {
    /// Unit normals, x and y.
    pub n: [L; 2],
    /// Overlaps (m).
    pub delta: L,
    /// √R* (√m).
    pub sqrt_r_eff: L,
    /// √m* (√kg).
    pub sqrt_m_eff: L,
    /// Relative velocities, x and y (m/s).
    pub v_rel: [L; 2],
    /// Spin terms c_i ω_i + c_j ω_j (m/s).
    pub spin: L,
}

impl ContactLanes {
    /// Four scalar inputs laid into portable lanes, lane k holding `c[k]`.
    pub fn from_inputs(c: [&ContactInput; 4]) -> Self {
        Self::from_inputs_in((), c)
    }
}

impl<L: Lanes> ContactLanes<L> {
    /// Four scalar inputs laid into lanes of the instruction set `isa`, lane k holding `c[k]`.
    pub fn from_inputs_in(isa: L::Isa, c: [&ContactInput; 4]) -> Self {
        let lane = |f: fn(&ContactInput) -> f64| L::from_array(isa, c.map(f));
        ContactLanes {
            n: [lane(|c| c.n[0]), lane(|c| c.n[1])],
            delta: lane(|c| c.delta),
            sqrt_r_eff: lane(|c| c.sqrt_r_eff),
            sqrt_m_eff: lane(|c| c.sqrt_m_eff),
            v_rel: [lane(|c| c.v_rel[0]), lane(|c| c.v_rel[1])],
            spin: lane(|c| c.spin),
        }
    }
}

/// [`hertz_mindlin`] on four contacts at once, each lane computed with the very operations of
/// the scalar kernel in the same order (no fused multiply–add), so every lane equals the
/// scalar result bit for bit, in any [`Lanes`]. The sliding branch is computed only if a lane
/// slides, and blended in where one does; under a frictionless law, where all four lanes
/// slide, it costs no root or division.
#[inline(always)]
pub fn hertz_mindlin_x4<L: Lanes>(
    law: &PairLaw,
    c: &ContactLanes<L>,
    xi: &mut [L; 2],
    dt: f64,
) -> ([L; 2], L, L, L) {
    let root = c.sqrt_r_eff * c.delta.sqrt();
    let quarter = root.sqrt();
    hertz_mindlin_x4_rooted::<L, true>(law, c, [root, quarter], xi, dt)
}

/// [`hertz_mindlin_x4`] with its chain of roots already taken: `roots` = [√R*·√δ, (√R*·√δ)^½],
/// computed as that function computes them. The pair pass takes a span's roots in a sweep of
/// their own, so that the batches' chains of three square roots overlap instead of each
/// batch waiting on its own (D33). The energy-ledger terms (dissipation, history work) are
/// computed only if `LEDGER`, else +0.0, as in [`hertz_mindlin_booked`]: the force and the
/// springs are the same bits either way.
#[inline(always)]
pub fn hertz_mindlin_x4_rooted<L: Lanes, const LEDGER: bool>(
    law: &PairLaw,
    c: &ContactLanes<L>,
    roots: [L; 2],
    xi: &mut [L; 2],
    dt: f64,
) -> ([L; 2], L, L, L) {
    let isa = c.delta.isa();
    let splat = |x: f64| L::splat(isa, x);
    let [nx, ny] = c.n;
    let [root, quarter] = roots;
    let k_n = splat(4.0 / 3.0 * law.y_eff) * root;
    let k_t = splat(8.0 * law.g_eff) * root;
    let damp = quarter * c.sqrt_m_eff;
    let gamma_n = splat(law.damping_n) * damp;
    let gamma_t = splat(law.damping_t) * damp;
    let dt4 = splat(dt);
    let zero = splat(0.0);

    let [vx, vy] = c.v_rel;
    let v_n = vx * nx + vy * ny;
    let mut f_n = k_n * c.delta - gamma_n * v_n;
    if law.limit_force {
        f_n = f_n.lt(zero).select(zero, f_n);
    }
    let (tx, ty) = (-ny, nx);
    let vtr_x = vx - v_n * nx - c.spin * tx;
    let vtr_y = vy - v_n * ny - c.spin * ty;

    let xi2_old = xi[0] * xi[0] + xi[1] * xi[1];
    let mut sx = xi[0] + vtr_x * dt4;
    let mut sy = xi[1] + vtr_y * dt4;
    let sn = sx * nx + sy * ny;
    sx -= sn * nx;
    sy -= sn * ny;
    // δ = 0 after the root's rounding gives 0 ([`hertz_mindlin_booked`]).
    let history_work = c.delta.gt(zero).select(
        splat(-0.25) * k_t * v_n * dt4 / c.delta * xi2_old - splat(0.5) * k_t * sn * sn,
        zero,
    );
    let mut ftx = -k_t * sx;
    let mut fty = -k_t * sy;
    let cap = splat(law.friction) * f_n.abs();
    let trial2 = ftx * ftx + fty * fty;
    let sliding = trial2.gt(cap * cap);
    let mut dissipation = (k_n * c.delta - f_n) * v_n * dt4;
    // The sticking branch, for every lane.
    let st_ftx = ftx - gamma_t * vtr_x;
    let st_fty = fty - gamma_t * vtr_y;
    let st_diss = dissipation + gamma_t * (vtr_x * vtr_x + vtr_y * vtr_y) * dt4;
    if law.friction.to_bits() == 0 && sliding.all() {
        // A frictionless law (μ = +0.0) caps F_t at +0, so every lane slides unless its trial
        // force is exactly zero. Where all four slide, the general branch's operations reduce
        // without its root and four divisions, to the same bits: the scale 0/|F_t| is +0, so
        // F_t = F_t·(+0); the spring −F_t/k_t is −F_t (a signed zero over k_t > 0); the slip
        // loss 0·(|F_t| − 0)/k_t is 0·|F_t|² (+0, or the same NaN where |F_t| is infinite).
        // The spring thus stays a signed zero: no tangential history in a frictionless scene.
        ftx = ftx * zero;
        fty = fty * zero;
        sx = -ftx;
        sy = -fty;
        dissipation = dissipation + cap * trial2;
    } else if sliding.any() {
        let trial = trial2.sqrt();
        let positive = trial.gt(zero);
        let scale = cap / trial;
        let sl_ftx = positive.select(ftx * scale, zero);
        let sl_fty = positive.select(fty * scale, zero);
        let sl_sx = -sl_ftx / k_t;
        let sl_sy = -sl_fty / k_t;
        let sl_diss = dissipation + cap * (trial - cap) / k_t;
        ftx = sliding.select(sl_ftx, st_ftx);
        fty = sliding.select(sl_fty, st_fty);
        sx = sliding.select(sl_sx, sx);
        sy = sliding.select(sl_sy, sy);
        dissipation = sliding.select(sl_diss, st_diss);
    } else {
        ftx = st_ftx;
        fty = st_fty;
        dissipation = st_diss;
    }
    xi[0] = sx;
    xi[1] = sy;
    let (dissipation, history_work) = if LEDGER {
        (dissipation, history_work)
    } else {
        (zero, zero)
    };
    (
        [f_n * nx + ftx, f_n * ny + fty],
        nx * fty - ny * ftx,
        dissipation,
        history_work,
    )
}
