//! The speed–accuracy trade (`dragnet tradeoff`): each cheaper variant of a reference point
//! set beside it, its cost against its error in every headline quantity, as Markdown, a table
//! and a Pareto plot.

use super::{self as study, Aggregate, METRICS, TradeRow};
use crate::output::table::{Column, Table};
use crate::output::{OutputError, figures};

/// The cost of a variant relative to the reference: wall time where both recorded one,
/// grain-steps otherwise.
pub fn cost(t: &TradeRow) -> f64 {
    t.cost_wall.unwrap_or(t.cost_steps)
}

fn pm(x: f64, se: f64, scale: f64, digits: usize) -> String {
    if se.is_finite() {
        format!("{:+.*} ± {:.*}", digits, x * scale, digits, se * scale)
    } else {
        format!("{:+.*}", digits, x * scale)
    }
}

/// Whether a difference is told from noise: more than twice its standard error.
fn significant(x: f64, se: f64) -> bool {
    se.is_finite() && x.abs() > 2.0 * se
}

/// The trade table as Markdown: each variant's cost and its error against the reference in
/// every headline quantity, with the verdict at tolerance `tol`.
pub fn markdown(r: &Aggregate, trade: &[TradeRow], tol: f64, file: &std::path::Path) -> String {
    let fd = study::metric("fd_total");
    let mut s = format!(
        "# Speed–accuracy trade: `{}`\n\nReference: {} seed(s), Δt = {:.2e} s, V0 = {} mm/s, E = {:.3e} Pa; \
         ⟨F_D,total⟩ = {:.4} ± {:.4} N, ⟨Z⟩ = {:.3}, ⟨ρ⟩ = {:.3}, ⟨L⟩/d_g = {:.2}, cavity = {:.1} mm²; \
         traverse wall time {}.\n\n\
         Errors are (variant − reference)/reference in %, ± the standard error: with two or \
         more common seeds, that of the per-seed differences (paired: the packing spread \
         cancels), otherwise the two means' errors combined (seed-to-seed, or the block SE of \
         the drag with one seed); ρ is compared in absolute \
         terms (×100). Cost is the traverse's wall time relative to the reference's (grain-steps \
         where no wall time was recorded); analysis cost likewise for the analysis (a variant \
         that only analyses fewer stored states shares the reference's traverse). `*`: the difference exceeds twice its standard \
         error.\n\n\
         | variant | seeds | cost | analysis cost | ΔF_D,total % | ΔF_D,contact % | ΔZ % | Δρ ×100 | ΔL % | Δcavity % | verdict |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        file.display(),
        r.seeds,
        r.dt,
        r.v0 * 1e3,
        r.young,
        r.mean[fd],
        r.se[fd],
        r.mean[study::metric("z_all")],
        r.mean[study::metric("rho_all")],
        r.mean[study::metric("reach_over_dg")],
        r.mean[study::metric("cavity_area")] * 1e6,
        r.wall_s[0].map_or("not recorded".into(), |w| format!("{w:.0} s")),
    );
    let mut best: Option<&TradeRow> = None;
    for t in trade {
        let cell = |name: &str, absolute: bool| {
            let m = study::metric(name);
            let (x, se) = if absolute {
                (t.abs_error[m], t.abs_error_se[m])
            } else {
                (t.rel_error[m], t.rel_error_se[m])
            };
            let star = if significant(x, se) { "*" } else { "" };
            format!("{}{star}", pm(x, se, 100.0, 1))
        };
        let (e, se) = (t.rel_error[fd], t.rel_error_se[fd]);
        let accurate = e.abs() <= tol;
        let c = cost(t);
        let mut verdict = match (accurate, significant(e, se)) {
            (true, _) => "F_D within tolerance".to_string(),
            (false, true) => "F_D off".to_string(),
            (false, false) => "F_D not resolved from noise".to_string(),
        };
        if accurate && se > tol {
            verdict.push_str(&format!(
                " (but its noise, ±{:.1} %, exceeds it)",
                100.0 * se
            ));
        }
        if accurate && c <= 0.1 {
            verdict.push_str("; ≥ 10× cheaper");
        }
        // Named only if the error is shown small: within tolerance, and so is its noise.
        if accurate && se <= tol && best.is_none_or(|b| c < cost(b)) {
            best = Some(t);
        }
        s.push_str(&format!(
            "| {} {} | {} ({} paired) | {:.3} | {} | {} | {} | {} | {} | {} | {} | {verdict} |\n",
            t.variant.group,
            t.variant.varied_text(),
            t.variant.seeds,
            t.paired,
            c,
            t.cost_analysis.map_or("—".into(), |a| format!("{a:.3}")),
            cell("fd_total", false),
            cell("fd_contact", false),
            cell("z_all", false),
            cell("rho_all", true),
            cell("reach_over_dg", false),
            cell("cavity_area", false),
        ));
    }
    s.push('\n');
    match best {
        Some(b) => s.push_str(&format!(
            "Cheapest variant with ⟨F_D,total⟩ within {:.0} % (error and its standard error both): **{} {}** at {:.3}× the reference's \
             cost ({:.1}× cheaper), error {} %.\n",
            tol * 100.0,
            b.variant.group,
            b.variant.varied_text(),
            cost(b),
            1.0 / cost(b),
            pm(b.rel_error[fd], b.rel_error_se[fd], 100.0, 1)
        )),
        None => s.push_str(&format!(
            "No variant is shown to have ⟨F_D,total⟩ within {:.0} % of the reference (an error \
             within it, with a standard error within it too); more seeds or a longer reference \
             narrow the error bars.\n",
            tol * 100.0
        )),
    }
    s
}

/// A row of the trade table: the aggregate, and its comparison unless it is the reference.
type TableRow<'a> = (&'a Aggregate, Option<&'a TradeRow>);

/// The trade table (one row per variant) for CSV and Parquet.
pub fn table(r: &Aggregate, trade: &[TradeRow]) -> Table {
    let mut t = Table::default();
    let rows: Vec<TableRow> = std::iter::once((r, None))
        .chain(trade.iter().map(|t| (&t.variant, Some(t))))
        .collect();
    let col = |f: &dyn Fn(&TableRow) -> f64| Column::F64(rows.iter().map(f).collect());
    t.push(
        "group",
        "trade group (`reference` first)",
        Column::Str(rows.iter().map(|(a, _)| a.group.clone()).collect()),
    )
    .push(
        "varied",
        "the varied keys and values",
        Column::Str(rows.iter().map(|(a, _)| a.varied_text()).collect()),
    )
    .push(
        "seeds",
        "seeds averaged",
        Column::U64(rows.iter().map(|(a, _)| a.seeds as u64).collect()),
    )
    .push(
        "paired",
        "seeds shared with the reference",
        Column::U64(
            rows.iter()
                .map(|(a, t)| t.map_or(a.seeds, |t| t.paired) as u64)
                .collect(),
        ),
    )
    .push("dt", "time step (s)", col(&|(a, _)| a.dt))
    .push("v0", "intruder speed (m/s)", col(&|(a, _)| a.v0))
    .push(
        "young",
        "grain Young's modulus (Pa)",
        col(&|(a, _)| a.young),
    )
    .push(
        "traverse_wall_s",
        "mean traverse wall time (s)",
        col(&|(a, _)| a.wall_s[0].unwrap_or(f64::NAN)),
    )
    .push(
        "cost_wall",
        "traverse wall time / the reference's",
        col(&|(_, t)| t.map_or(1.0, |t| t.cost_wall.unwrap_or(f64::NAN))),
    )
    .push(
        "cost_analysis",
        "analysis wall time / the reference's",
        col(&|(_, t)| t.map_or(1.0, |t| t.cost_analysis.unwrap_or(f64::NAN))),
    )
    .push(
        "cost_steps",
        "grain-steps / the reference's",
        col(&|(_, t)| t.map_or(1.0, |t| t.cost_steps)),
    );
    for (m, metric) in METRICS.iter().enumerate() {
        t.push(metric.name, metric.doc, col(&|(a, _)| a.mean[m]));
        t.push(
            &format!("{}_se", metric.name),
            "standard error",
            col(&|(a, _)| a.se[m]),
        );
        t.push(
            &format!("{}_rel_error", metric.name),
            "(variant - reference)/reference",
            col(&|(_, t)| t.map_or(0.0, |t| t.rel_error[m])),
        );
        t.push(
            &format!("{}_rel_error_se", metric.name),
            "its standard error",
            col(&|(_, t)| t.map_or(f64::NAN, |t| t.rel_error_se[m])),
        );
    }
    t
}

/// The Pareto plot: each variant's cost (log axis) against |error in ⟨F_D,total⟩| (%), one
/// colour per group, the tolerance as a line.
pub fn pareto(trade: &[TradeRow], tol: f64, dir: &std::path::Path) -> Result<(), OutputError> {
    let fd = study::metric("fd_total");
    let mut groups: Vec<&str> = trade.iter().map(|t| t.variant.group.as_str()).collect();
    groups.dedup();
    let mut series: Vec<figures::ErrorSeries> = groups
        .iter()
        .map(|g| figures::ErrorSeries {
            joined: true,
            label: (*g).to_string(),
            points: trade
                .iter()
                .filter(|t| t.variant.group == *g)
                .map(|t| {
                    (
                        cost(t),
                        100.0 * t.rel_error[fd].abs(),
                        100.0 * t.rel_error_se[fd],
                    )
                })
                .collect(),
        })
        .collect();
    let costs: Vec<f64> = trade.iter().map(cost).filter(|c| *c > 0.0).collect();
    let lo = costs.iter().copied().fold(1.0, f64::min);
    series.push(figures::ErrorSeries {
        joined: true,
        label: format!("{:.0} % tolerance", tol * 100.0),
        points: vec![(lo, 100.0 * tol, f64::NAN), (1.0, 100.0 * tol, f64::NAN)],
    });
    let notes: Vec<(f64, f64, String)> = trade
        .iter()
        .map(|t| {
            (
                cost(t),
                100.0 * t.rel_error[fd].abs(),
                format!(" {}", t.variant.varied_text()),
            )
        })
        .collect();
    figures::points_chart(
        &dir.join("pareto"),
        "speed–accuracy trade: cost against the error in ⟨F_D,total⟩",
        (
            "cost relative to the reference (traverse wall time)",
            "|Δ⟨F_D⟩| / ⟨F_D⟩ (%)",
        ),
        &series,
        true,
        &notes,
    )
}
