//! `validate`: the paper's targets (PHYSICS.md §8) beside one run's values, with the tolerance
//! used and pass/fail, as a Markdown table. Targets that need a sweep (⟨F_D⟩ vs V0 or φ, basal
//! factors) or an analysis not made yet are listed as such, never silently dropped.

use super::analyze::Analysis;
use super::traverse::Run;

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// PHYSICS.md §8 row number.
    pub target: u32,
    /// What is compared.
    pub quantity: String,
    /// The paper's value or statement.
    pub paper: String,
    /// This run's value.
    pub ours: String,
    /// The tolerance or criterion used.
    pub tolerance: String,
    /// `Some(pass)`, or `None` when not measured by this run.
    pub pass: Option<bool>,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

/// The checks for `run` and its `analysis`.
pub fn checks(run: &Run, a: &Analysis) -> Vec<Check> {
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
    let scene = &run.scene;
    let base_case = (scene.pack.phi - 0.76).abs() < 1e-9
        && (scene.traverse.v0 - 2.7e-3).abs() < 1e-12
        && (scene.basal.scale - 1.0).abs() < 1e-12;
    let note = if base_case {
        ""
    } else {
        " (not the base case)"
    };
    let fd = a.drag_total.mean;
    push(
        7,
        &format!("⟨F_D,total⟩ over the ROI window{note}"),
        "≈ 0.21 N (experiment ≈ 0.22 N)",
        format!(
            "{fd:.4} N ± {:.4} (block SE); contact only {:.4} N",
            a.drag_total.block_se, a.drag_contact.mean
        ),
        "within ±30 % of 0.21 N",
        Some((fd - 0.21).abs() <= 0.3 * 0.21),
    );
    push(
        8,
        "F_D(t) peaks over the mean",
        "≈ 3×",
        format!(
            "{:.2}× (largest per-step F_D,total in the ROI window over its mean)",
            run.summary.peak_to_mean_total
        ),
        "between 2× and 5×",
        Some((2.0..=5.0).contains(&run.summary.peak_to_mean_total)),
    );
    // Fabric time windows: whole system early (t < 5 s) vs late (t > 30 s).
    let fab = |net: u8, region: u8, lo: f64, hi: f64, z: bool| {
        mean(
            a.fabric
                .iter()
                .filter(|r| r.network == net && r.region == region && r.t >= lo && r.t <= hi)
                .filter(|r| r.fabric.n > 0)
                .map(|r| if z { r.fabric.z } else { r.fabric.rho }),
        )
    };
    let end = run.series.last().map_or(0.0, |r| r.t);
    let (z_early, z_late) = (fab(0, 0, 0.0, 5.0, true), fab(0, 0, 30.0, end, true));
    let (r_early, r_late) = (fab(0, 0, 0.0, 5.0, false), fab(0, 0, 30.0, end, false));
    push(
        11,
        "Z and ρ of the whole system: transient",
        "Z rises, ρ falls in the first 20 s; steady after 30 s",
        format!("Z {z_early:.3} (t < 5 s) → {z_late:.3} (t > 30 s); ρ {r_early:.3} → {r_late:.3}"),
        "Z(late) > Z(early) and ρ(late) < ρ(early)",
        (end > 30.0).then_some(z_late > z_early && r_late < r_early),
    );
    let [all, bearing, dissipative] = a.roi_average;
    let close = |x: f64, target: f64, rel: f64| (x - target).abs() <= rel * target;
    push(
        12,
        "all contacts, ROI window: ⟨Z⟩, ⟨ρ⟩",
        "2.903, 0.041",
        format!("{:.3}, {:.3}", all.z, all.rho),
        "Z within ±10 %; ρ within ±0.03",
        Some(close(all.z, 2.903, 0.10) && (all.rho - 0.041).abs() <= 0.03),
    );
    push(
        13,
        "bearing network, ROI window: ⟨Z⟩, ⟨ρ⟩",
        "2.592, 0.107",
        format!("{:.3}, {:.3}", bearing.z, bearing.rho),
        "Z within ±10 %; ρ within ±0.05",
        Some(close(bearing.z, 2.592, 0.10) && (bearing.rho - 0.107).abs() <= 0.05),
    );
    push(
        14,
        "dissipative network, ROI window: ⟨Z⟩, ⟨ρ⟩",
        "2.711, 0.060",
        format!("{:.3}, {:.3}", dissipative.z, dissipative.rho),
        "Z within ±10 %; ρ within ±0.04",
        Some(close(dissipative.z, 2.711, 0.10) && (dissipative.rho - 0.060).abs() <= 0.04),
    );
    push(
        15,
        "ratios Z_dis/Z_bear and ρ_bear/ρ_dis",
        "1.046 and 1.78",
        format!(
            "{:.3} and {:.2}",
            dissipative.z / bearing.z,
            bearing.rho / dissipative.rho
        ),
        "both > 1",
        Some(dissipative.z > bearing.z && bearing.rho > dissipative.rho),
    );
    // ρ by region at the end: left column (I, IV, VII = regions 2, 5, 8) vs right (4, 7, 10).
    let last_t = a.frames.last().map_or(0.0, |f| f.t);
    let late = (last_t - 5.0).max(0.0);
    let col = |regions: [u8; 3]| mean(regions.iter().map(|&r| fab(0, r, late, last_t, false)));
    let (left, right) = (col([2, 5, 8]), col([4, 7, 10]));
    push(
        17,
        "ρ by region at the end: left column over right",
        "≥ 3×",
        format!("{:.2}× (last 5 s: {left:.3} vs {right:.3})", left / right),
        "≥ 2×",
        (end > 60.0).then_some(left / right >= 2.0),
    );
    let cav = a.cavity_area[0];
    push(
        10,
        &format!("cavity behind the intruder{note}"),
        "present at φ = 0.76, gone at 0.83",
        format!(
            "⟨area⟩ = {:.1} mm² (1 mm probe), {:.1} mm² (2 mm)",
            cav * 1e6,
            a.cavity_area[1] * 1e6
        ),
        "area > π R_I² / 4 at φ = 0.76",
        base_case.then_some(cav > 0.25 * std::f64::consts::PI * 0.008 * 0.008),
    );
    push(
        24,
        "⟨L⟩/d_g",
        "≈ 30 % lower at 0.1 % than at 100 % basal friction",
        format!(
            "{:.1} ± {:.1} (this run)",
            a.reach[0] / 4.5e-3,
            a.reach[1] / 4.5e-3
        ),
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
    // Chains (§IV B 3): transverse chains that broke within their replay window.
    let transverse: Vec<&super::analyze::ChainTrack> = a
        .chains
        .iter()
        .filter(|c| c.orientation == crate::analysis::chains::Orientation::Transverse && c.broke)
        .collect();
    let at_break = |c: &super::analyze::ChainTrack| -> Option<Vec<f64>> {
        c.times
            .iter()
            .zip(&c.displacement)
            .rfind(|(t, _)| **t <= c.t_break + 1e-12)
            .map(|(_, d)| d.clone())
    };
    // The first grain label from which no grain moved 0.01 d_g.
    let still_from = |d: &[f64]| d.iter().rposition(|&v| v >= 0.01).map_or(1, |k| k + 2);
    if let Some(c) = transverse.iter().max_by_key(|c| c.grains.len()) {
        let d = at_break(c).unwrap_or_default();
        let k = still_from(&d);
        push(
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
        );
    } else {
        push(
            19,
            "example transverse chain",
            "grains ≥ 14 do not move",
            "no transverse chain of ≥ 15 grains broke in the replay windows".into(),
            "needs a transverse chain",
            None,
        );
    }
    if transverse.is_empty() {
        push(
            20,
            "ensemble of transverse chains",
            "no creep from the 15th grain on",
            "—".into(),
            "needs transverse chains",
            None,
        );
        push(
            21,
            "creep duration Δt/t_c",
            "≈ 0.06–0.1",
            "—".into(),
            "needs transverse chains",
            None,
        );
    } else {
        let worst = transverse
            .iter()
            .filter_map(|c| at_break(c))
            .map(|d| d.iter().skip(14).cloned().fold(0.0, f64::max))
            .fold(0.0, f64::max);
        push(
            20,
            &format!(
                "{} transverse chains: largest ΔS_k/d_g for k ≥ 15 at the break",
                transverse.len()
            ),
            "no creep from the 15th grain on (11 chains)",
            format!("{worst:.4}"),
            "< 0.01",
            Some(worst < 0.01),
        );
        let t_c =
            0.5 * (scene.grains.small_diameter + scene.grains.large_diameter) / scene.traverse.v0;
        let ratios: Vec<f64> = transverse
            .iter()
            .filter_map(|c| {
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
        push(
            21,
            "creep duration Δt/t_c (transverse chains)",
            "≈ 0.06–0.1",
            format!("{m:.3} over {} chains", ratios.len()),
            "between 0.02 and 0.3",
            (!ratios.is_empty()).then_some((0.02..=0.3).contains(&m)),
        );
    }
    out.sort_by_key(|c| c.target);
    out
}

/// The checks as a Markdown table.
pub fn markdown(run_id: &str, checks: &[Check]) -> String {
    markdown_titled(
        &format!(
            "Validation of run `{}` against the paper (PHYSICS.md §8)",
            &run_id[..12.min(run_id.len())]
        ),
        "this run",
        checks,
    )
}

/// The checks as a Markdown table under a `# title`, `ours` heading the measured column.
pub fn markdown_titled(title: &str, ours: &str, checks: &[Check]) -> String {
    let mut s = format!(
        "# {title}\n\n| # | quantity | paper | {ours} | criterion | result |\n|---|---|---|---|---|---|\n"
    );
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
