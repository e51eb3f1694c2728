//! `validate`: the paper's targets (docs/PHYSICS.md §8) beside one run's values, or beside the mean
//! of several runs that differ only by seed with its seed-to-seed standard error, with the
//! criterion used and pass / miss / not measured, as a Markdown table.
//!
//! A row is judged only where the runs measure what it speaks of: a run that never enters
//! the ROI has no ROI-window drag or fabric, one shorter than 30 s no transient, one that
//! stops before the end of the paper's path no end-of-path regions. Those rows say "not
//! measured" and why, never a number from another window. Targets that need a sweep
//! (⟨F_D⟩ vs V0 or φ, basal factors) are listed as such, never silently dropped.

use crate::analysis::chains::Orientation;
use crate::artifact::Run;
use crate::artifact::{Analysis, ChainTrack};
use crate::physics::basal::BasalVariant;
use crate::scene::{Compression, Scene};

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// docs/PHYSICS.md §8 row number.
    pub target: u32,
    /// What is compared.
    pub quantity: String,
    /// The paper's value or statement.
    pub paper: String,
    /// This run's value (or the seeds' mean ± standard error), or why it is not measured.
    pub ours: String,
    /// The tolerance or criterion used.
    pub tolerance: String,
    /// `Some(pass)`, or `None` when not measured by this run.
    pub pass: Option<bool>,
}

/// A value over the seeds: mean, seed-to-seed standard error (σ/√n, `None` for one seed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Stat {
    pub(crate) mean: f64,
    pub(crate) se: Option<f64>,
}

impl Stat {
    /// A mean and its standard error, `None` where that is not finite (NaN: not known).
    pub(crate) fn new(mean: f64, se: f64) -> Stat {
        Stat {
            mean,
            se: se.is_finite().then_some(se),
        }
    }

    /// The mean and standard error of `values`, or `None` if any run lacks the value.
    fn of(values: &[Option<f64>]) -> Option<Stat> {
        let v: Vec<f64> = values.iter().copied().collect::<Option<_>>()?;
        if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let se = (v.len() > 1).then(|| {
            let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
            (var / n).sqrt()
        });
        Some(Stat { mean, se })
    }

    /// `mean ± se` with `digits` decimals (just the mean for one seed).
    pub(crate) fn show(self, digits: usize) -> String {
        match self.se {
            Some(se) => format!("{:.digits$} ± {se:.digits$}", self.mean),
            None => format!("{:.digits$}", self.mean),
        }
    }
}

/// What one run and its analysis measure, each `None` where the run cannot measure it.
#[derive(Debug, Clone, Default)]
struct Measures {
    /// ⟨F_D,total⟩, its block standard error and ⟨F_D,contact⟩ over the ROI window (N).
    drag: Option<[f64; 3]>,
    /// Largest per-step F_D,total in the ROI window over its mean.
    peak_to_mean: Option<f64>,
    /// Whole-system Z and ρ at t ≤ 5 s and over 20–30 s.
    transient: Option<[f64; 4]>,
    /// ROI-window ⟨Z⟩, ⟨ρ⟩ of all, bearing and dissipative contacts.
    roi: Option<[[f64; 2]; 3]>,
    /// Over the last 5 s of a run that covers the paper's path: ρ of the left and right
    /// columns of regions, and the change of Z since the first 5 s in the left column and in
    /// the six other regions.
    regions: Option<[f64; 4]>,
    /// ⟨cavity area⟩ with the 1 and 2 mm probes (m²), base case only.
    cavity: Option<[f64; 2]>,
    /// ⟨L⟩/d_g over the ROI window.
    reach: Option<f64>,
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Whether the scene is the paper's base point (φ = 0.76, V0 = 2.7 mm/s, 100 % basal).
fn base_case(run: &Run) -> bool {
    let s = &run.scene;
    (s.pack.phi - 0.76).abs() < 1e-9
        && (s.traverse.v0 - 2.7e-3).abs() < 1e-12
        && (s.basal.scale - 1.0).abs() < 1e-12
}

impl Measures {
    fn of(run: &Run, a: &Analysis) -> Measures {
        let scene = &run.scene;
        let in_roi = run.summary.roi_steps > 0;
        let fab = |net: u8, region: u8, lo: f64, hi: f64, z: bool| {
            mean(
                a.fabric
                    .iter()
                    .filter(|r| r.network == net && r.region == region && r.t >= lo && r.t <= hi)
                    .filter(|r| r.fabric.n > 0)
                    .map(|r| if z { r.fabric.z } else { r.fabric.rho }),
            )
        };
        let end = a.frames.last().map_or(0.0, |f| f.t);
        let transient = (end >= 30.0)
            .then(|| {
                Some([
                    fab(0, 0, 0.0, 5.0, true)?,
                    fab(0, 0, 20.0, 30.0, true)?,
                    fab(0, 0, 0.0, 5.0, false)?,
                    fab(0, 0, 20.0, 30.0, false)?,
                ])
            })
            .flatten();
        let roi_frames = a.roi_average.iter().all(|n| n.frames > 0);
        let roi = (in_roi && roi_frames).then(|| a.roi_average.map(|n| [n.z, n.rho]));
        // The paper's path ends 40 mm from the far wall: judge the regions only on a run
        // whose intruder got past +0.35 L (the last 5 s then lie beyond the ROI).
        // … and that has two disjoint 5 s windows to compare.
        let covers_path = end >= 10.0
            && scene
                .cell
                .zip(scene.intruder)
                .is_some_and(|(c, i)| i.start[0] + scene.traverse.distance >= 0.35 * c.lx);
        let regions = covers_path
            .then(|| {
                let late = (end - 5.0).max(0.0);
                let cols = |regions: &[u8], lo: f64, hi: f64, z: bool| {
                    mean(regions.iter().filter_map(|&r| fab(0, r, lo, hi, z)))
                };
                // Regions I, IV, VII (indices 2, 5, 8) are the left (downstream) column.
                let (left, others) = ([2, 5, 8], [3, 4, 6, 7, 9, 10]);
                let dz = |rs: &[u8]| Some(cols(rs, late, end, true)? - cols(rs, 0.0, 5.0, true)?);
                Some([
                    cols(&left, late, end, false)?,
                    cols(&[4, 7, 10], late, end, false)?,
                    dz(&left)?,
                    dz(&others)?,
                ])
            })
            .flatten();
        Measures {
            drag: in_roi.then_some([
                a.drag_total.mean,
                a.drag_total.block_se,
                a.drag_contact.mean,
            ]),
            peak_to_mean: in_roi.then_some(run.summary.peak_to_mean_total),
            transient,
            roi,
            regions,
            cavity: (in_roi && base_case(run)).then_some(a.cavity_area),
            reach: in_roi.then(|| a.reach[0] / scene.grains.mean_diameter()),
        }
    }
}

/// The checks for one `run` and its `analysis`.
pub fn checks(run: &Run, a: &Analysis) -> Vec<Check> {
    checks_over_seeds(&[(run, a)])
}

/// The checks for runs that differ only by seed: each value is the mean over the runs with its
/// seed-to-seed standard error, and a criterion is applied to the means.
pub fn checks_over_seeds(runs: &[(&Run, &Analysis)]) -> Vec<Check> {
    let m: Vec<Measures> = runs.iter().map(|(r, a)| Measures::of(r, a)).collect();
    let seeds = runs.len();
    let of = |f: &dyn Fn(&Measures) -> Option<f64>| Stat::of(&m.iter().map(f).collect::<Vec<_>>());
    let mut out = Vec::new();
    let mut push = |target, quantity: &str, paper: &str, ours: String, tolerance: &str, pass| {
        out.push(Check {
            target,
            quantity: quantity.into(),
            paper: paper.into(),
            ours,
            tolerance: tolerance.into(),
            pass,
        })
    };
    let never_roi = "— (the run never enters the ROI)";
    let note = if runs.iter().all(|(r, _)| base_case(r)) {
        ""
    } else {
        " (not the base case)"
    };
    let seeds_note = if seeds > 1 {
        format!(" over {seeds} seeds (± seed SE)")
    } else {
        String::new()
    };

    let fd = of(&|x| x.drag.map(|d| d[0]));
    let fc = of(&|x| x.drag.map(|d| d[2]));
    push(
        7,
        &format!("⟨F_D,total⟩ over the ROI window{note}{seeds_note}"),
        "≈ 0.21 N (experiment ≈ 0.22 N)",
        match (fd, fc) {
            (Some(fd), Some(fc)) => {
                let block = match m[0].drag {
                    Some(d) if seeds == 1 => format!(" ± {:.4} (block SE)", d[1]),
                    _ => String::new(),
                };
                format!("{} N{block}; contact only {} N", fd.show(4), fc.show(4))
            }
            _ => never_roi.into(),
        },
        "within ±15 % of 0.21 N",
        fd.map(|s| (s.mean - 0.21).abs() <= 0.15 * 0.21),
    );
    // The paper's other reading of its drag (DECISIONS.md D26): §III calls it "the drag force
    // F_D exerted by the grains onto the intruder", which leaves out the intruder's own basal
    // friction. Judged beside the headline, never instead of it.
    push(
        7,
        &format!(
            "⟨F_D,contact⟩ over the ROI window{note}{seeds_note}, the paper's §III reading (D26)"
        ),
        "≈ 0.21 N (\"exerted by the grains onto the intruder\")",
        match (fd, fc) {
            (Some(fd), Some(fc)) => format!(
                "{} N (the intruder's basal friction is the other {:.4} N of F_D,total)",
                fc.show(4),
                fd.mean - fc.mean
            ),
            _ => never_roi.into(),
        },
        "within ±15 % of 0.21 N",
        fc.map(|s| (s.mean - 0.21).abs() <= 0.15 * 0.21),
    );
    let peak = of(&|x| x.peak_to_mean);
    push(
        8,
        "F_D(t) peaks over the mean in the ROI window",
        "≈ 3×",
        peak.map_or(never_roi.into(), |p| {
            format!("{}× (largest per-step F_D,total over its mean)", p.show(2))
        }),
        "between 2× and 5×",
        peak.map(|p| (2.0..=5.0).contains(&p.mean)),
    );
    let tr = |k: usize| of(&|x| x.transient.map(|t| t[k]));
    let (z0, z1, r0, r1) = (tr(0), tr(1), tr(2), tr(3));
    push(
        11,
        "Z and ρ of the whole system: transient",
        "Z rises, ρ falls in the first 20 s; steady after 30 s",
        match (z0, z1, r0, r1) {
            (Some(z0), Some(z1), Some(r0), Some(r1)) => format!(
                "Z {} (t ≤ 5 s) → {} (20–30 s); ρ {} → {}",
                z0.show(3),
                z1.show(3),
                r0.show(4),
                r1.show(4)
            ),
            _ => "— (the run is shorter than 30 s)".into(),
        },
        "Z(20–30 s) > Z(≤ 5 s) and ρ(20–30 s) < ρ(≤ 5 s)",
        z0.zip(z1)
            .zip(r0.zip(r1))
            .map(|((z0, z1), (r0, r1))| z1.mean > z0.mean && r1.mean < r0.mean),
    );
    let net = |n: usize, k: usize| of(&|x| x.roi.map(|r| r[n][k]));
    let close = |x: f64, target: f64, rel: f64| (x - target).abs() <= rel * target;
    for (target, n, name, paper, z_t, rho_t, rho_tol) in [
        (12, 0, "all contacts", "2.903, 0.041", 2.903, 0.041, 0.03),
        (13, 1, "bearing network", "2.592, 0.107", 2.592, 0.107, 0.05),
        (
            14,
            2,
            "dissipative network",
            "2.711, 0.060",
            2.711,
            0.060,
            0.04,
        ),
    ] {
        let (z, rho) = (net(n, 0), net(n, 1));
        push(
            target,
            &format!("{name}, ROI window: ⟨Z⟩, ⟨ρ⟩"),
            paper,
            z.zip(rho).map_or(never_roi.into(), |(z, r)| {
                format!("{}, {}", z.show(3), r.show(3))
            }),
            &format!("Z within ±10 %; ρ within ±{rho_tol}"),
            z.zip(rho)
                .map(|(z, r)| close(z.mean, z_t, 0.10) && (r.mean - rho_t).abs() <= rho_tol),
        );
    }
    let z_ratio = of(&|x| x.roi.map(|r| r[2][0] / r[1][0]));
    let rho_ratio = of(&|x| x.roi.map(|r| r[1][1] / r[2][1]));
    push(
        15,
        "ratios Z_dis/Z_bear and ρ_bear/ρ_dis (ROI window)",
        "1.046 and 1.78",
        z_ratio.zip(rho_ratio).map_or(never_roi.into(), |(z, r)| {
            format!("{} and {}", z.show(3), r.show(2))
        }),
        "Z_dis/Z_bear > 1 and ρ_bear/ρ_dis > 1.3",
        z_ratio
            .zip(rho_ratio)
            .map(|(z, r)| z.mean > 1.0 && r.mean > 1.3),
    );
    let short = "— (the run stops before the end of the paper's path)";
    let reg = |k: usize| of(&|x| x.regions.map(|r| r[k]));
    let ratio = of(&|x| x.regions.map(|r| r[0] / r[1]));
    push(
        17,
        "ρ by region at the end: left column (I, IV, VII) over right (III, VI, IX)",
        "≥ 3×",
        match (ratio, reg(0), reg(1)) {
            (Some(q), Some(l), Some(r)) => {
                format!("{}× (last 5 s: {} vs {})", q.show(2), l.show(3), r.show(3))
            }
            _ => short.into(),
        },
        "≥ 2×",
        ratio.map(|q| q.mean >= 2.0),
    );
    let (dz_left, dz_others) = (reg(2), reg(3));
    push(
        18,
        "Z by region: change from the first to the last 5 s",
        "falls in I, IV, VII by the end; not in the others",
        dz_left.zip(dz_others).map_or(short.into(), |(l, o)| {
            format!("left column {}, other six {}", l.show(3), o.show(3))
        }),
        "ΔZ(left) < 0 and ΔZ(left) < ΔZ(others)",
        dz_left
            .zip(dz_others)
            .map(|(l, o)| l.mean < 0.0 && l.mean < o.mean),
    );
    let cav = |k: usize| of(&|x| x.cavity.map(|c| c[k] * 1e6));
    push(
        10,
        &format!("cavity behind the intruder{note}"),
        "present at φ = 0.76, gone at 0.83",
        cav(0).zip(cav(1)).map_or(
            "— (needs the base case inside the ROI)".into(),
            |(a, b)| {
                format!(
                    "⟨area⟩ = {} mm² (1 mm probe), {} mm² (2 mm)",
                    a.show(1),
                    b.show(1)
                )
            },
        ),
        "area > π R_I² / 4 at φ = 0.76",
        cav(0).map(|a| a.mean > 0.25 * std::f64::consts::PI * 8.0 * 8.0),
    );
    let reach = of(&|x| x.reach);
    push(
        24,
        "⟨L⟩/d_g",
        "≈ 30 % lower at 0.1 % than at 100 % basal friction",
        reach.map_or(never_roi.into(), |r| {
            format!("{} at this basal factor", r.show(1))
        }),
        "needs the basal sweep (pipeline/paper.toml)",
        None,
    );
    for (t, q, p) in [
        (
            9,
            "⟨F_D⟩ vs φ",
            "roughly constant to 0.80–0.81, then a strong rise",
        ),
        (
            25,
            "⟨F_D⟩ vs basal factor",
            "an order of magnitude lower at 0.1 %",
        ),
        (26, "cavity vs basal factor", "shrinks steadily"),
    ] {
        push(
            t,
            q,
            p,
            "—".into(),
            "needs the sweep (pipeline/paper.toml)",
            None,
        );
    }
    for c in chain_checks(runs) {
        out.push(c);
    }
    out.sort_by_key(|c| c.target);
    out
}

/// Rows 19–21 (§IV B 3) from the transverse chains of every run that broke within their replay
/// window, pooled over the runs.
fn chain_checks(runs: &[(&Run, &Analysis)]) -> Vec<Check> {
    let row = |target, quantity: &str, paper: &str, ours: String, tolerance: &str, pass| Check {
        target,
        quantity: quantity.into(),
        paper: paper.into(),
        ours,
        tolerance: tolerance.into(),
        pass,
    };
    // (chain, t_c = d_g/V0 of its run)
    let transverse: Vec<(&ChainTrack, f64)> = runs
        .iter()
        .flat_map(|(r, a)| {
            let s = &r.scene;
            let t_c = 0.5 * (s.grains.small_diameter + s.grains.large_diameter) / s.traverse.v0;
            a.chains
                .iter()
                .filter(|c| c.orientation == Orientation::Transverse && c.broke)
                .map(move |c| (c, t_c))
        })
        .collect();
    let at_break = |c: &ChainTrack| -> Option<Vec<f64>> {
        c.times
            .iter()
            .zip(&c.displacement)
            .rfind(|(t, _)| **t <= c.t_break + 1e-12)
            .map(|(_, d)| d.clone())
    };
    // The first grain label from which no grain moved 0.01 d_g.
    let still_from = |d: &[f64]| d.iter().rposition(|&v| v >= 0.01).map_or(1, |k| k + 2);
    let mut out = Vec::new();
    let longest = transverse
        .iter()
        .filter_map(|(c, _)| Some((c, at_break(c)?)))
        .max_by_key(|(c, _)| c.grains.len());
    if let Some((c, d)) = longest {
        let k = still_from(&d);
        out.push(row(
            19,
            "longest transverse chain: first grain from which none moved 0.01 d_g by the break",
            "grains ≥ 14 do not move (a 23-grain example)",
            format!(
                "grain {k} of {} (selected at t = {:.2} s)",
                c.grains.len(),
                c.t_select
            ),
            "k ≤ 20",
            Some(k <= 20),
        ));
    } else {
        out.push(row(
            19,
            "example transverse chain",
            "grains ≥ 14 do not move",
            "— (no transverse chain broke in the replay windows)".into(),
            "needs a transverse chain",
            None,
        ));
    }
    if transverse.is_empty() {
        for (t, q, p) in [
            (
                20,
                "ensemble of transverse chains",
                "no creep from the 15th grain on",
            ),
            (21, "creep duration Δt/t_c", "≈ 0.06–0.1"),
        ] {
            out.push(row(
                t,
                q,
                p,
                "— (no transverse chain broke in the replay windows)".into(),
                "needs transverse chains",
                None,
            ));
        }
        return out;
    }
    let at_breaks: Vec<Vec<f64>> = transverse.iter().filter_map(|(c, _)| at_break(c)).collect();
    let worst = at_breaks
        .iter()
        .map(|d| d.iter().skip(14).cloned().fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let measured = !at_breaks.is_empty();
    out.push(row(
        20,
        &format!(
            "{} transverse chains: largest ΔS_k/d_g for k ≥ 15 at the break",
            at_breaks.len()
        ),
        "no creep from the 15th grain on (11 chains)",
        if measured {
            format!("{worst:.4}")
        } else {
            "— (no chain has a stored state at its break)".into()
        },
        "< 0.01",
        measured.then_some(worst < 0.01),
    ));
    let ratios: Vec<f64> = transverse
        .iter()
        .filter_map(|(c, t_c)| {
            let on = c
                .times
                .iter()
                .zip(&c.displacement)
                .find(|(_, d)| d.first().is_some_and(|&v| v > 0.01))?
                .0;
            (*on <= c.t_break).then(|| (c.t_break - on) / t_c)
        })
        .collect();
    let m = mean(ratios.iter().copied());
    out.push(row(
        21,
        "creep duration Δt/t_c (transverse chains)",
        "≈ 0.06–0.1",
        m.map_or(
            "— (no chain's first grain crept before the break)".into(),
            |m| format!("{m:.3} over {} chains", ratios.len()),
        ),
        "between 0.02 and 0.3",
        m.map(|m| (0.02..=0.3).contains(&m)),
    ));
    out
}

/// The checks as a Markdown table.
pub fn markdown(run_id: &str, scene: &Scene, checks: &[Check]) -> String {
    markdown_titled(
        &format!(
            "Validation of run `{}` against the paper (docs/PHYSICS.md §8)",
            &run_id[..12.min(run_id.len())]
        ),
        Some(scene),
        "this run",
        checks,
    )
}

/// The settings a validation's numbers depend on most, in one line: which physics and which
/// step the runs used, so that a table read later says what it validated.
pub fn settings_line(scene: &Scene) -> String {
    let rule = match scene.basal.variant {
        _ if !scene.basal.enabled => "off".to_string(),
        BasalVariant::Regularized { reference_dt } => {
            format!("`regularized` (Δt_ref = {reference_dt:.2e} s)")
        }
        BasalVariant::LiteralMean { reference_dt } => {
            format!("`literal-mean` (Δt_ref = {reference_dt:.2e} s)")
        }
        v => format!("`{}`", v.name()),
    };
    let packing = match scene.pack.compression {
        Compression::Affine => "affine",
        Compression::Walls => "walls",
    };
    format!(
        "Settings: φ = {}, V0 = {} mm/s, Δt = {:.2e} s, basal rule {rule} at {} % of Table III, \
         {packing} packing, path {} mm.",
        scene.pack.phi,
        scene.traverse.v0 * 1e3,
        scene.integration.dt,
        scene.basal.scale * 100.0,
        scene.traverse.distance * 1e3,
    )
}

/// The checks as a Markdown table under a `# title` (and the settings of `scene`, if given),
/// `ours` heading the measured column.
pub fn markdown_titled(title: &str, scene: Option<&Scene>, ours: &str, checks: &[Check]) -> String {
    let mut s = format!("# {title}\n\n");
    if let Some(scene) = scene {
        s.push_str(&settings_line(scene));
        s.push_str("\n\n");
    }
    s.push_str(&format!(
        "| # | quantity | paper | {ours} | criterion | result |\n|---|---|---|---|---|---|\n"
    ));
    for c in checks {
        let r = match c.pass {
            Some(true) => "pass",
            Some(false) => "**miss**",
            None => "not measured",
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            c.target, c.quantity, c.paper, c.ours, c.tolerance, r
        ));
    }
    s
}
