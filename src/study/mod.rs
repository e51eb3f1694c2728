//! The study level: one result row per point of a sweep, the rows aggregated over seeds, the
//! study's targets of docs/PHYSICS.md §8 (rows 7, 9, 10, 24, 25, 26: the ones a single run cannot
//! test) and the speed–accuracy comparison of cheaper variants against a reference
//! (`dragnet tradeoff`).
//!
//! Error bars: with several seeds, the standard error of the seed mean (sample standard
//! deviation / √n), which contains both the time-series noise and the packing-to-packing
//! spread; with one seed, the block-averaged standard error of that run's drag (docs/PHYSICS.md
//! §7.1) and none for the other quantities.

pub mod bench;
pub mod progress;
pub mod report;
pub mod run;
pub mod scaling;
pub mod sweep;
pub mod tradeoff;
pub mod validate;

use std::collections::BTreeMap;

use self::validate::Check;

/// The headline results of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// Point label.
    pub label: String,
    /// Sweep group.
    pub group: String,
    /// Varied keys and values.
    pub varied: BTreeMap<String, String>,
    /// Seed.
    pub seed: u64,
    /// Target packing fraction.
    pub phi: f64,
    /// Intruder speed (m/s).
    pub v0: f64,
    /// Table III factor.
    pub basal_scale: f64,
    /// Time step (s).
    pub dt: f64,
    /// Grain Young's modulus (Pa).
    pub young: f64,
    /// Run artefact id (hex).
    pub run: String,
    /// Analysis artefact id (hex).
    pub analysis: String,
    /// Headline values, indexed like [`METRICS`].
    pub values: [f64; METRICS.len()],
    /// ⟨L_cell⟩/d_g, the largest ⟨L⟩/d_g the cell allows over the averaging window
    /// (`stages::analyze::window_cell_reach`): geometry, not a result, so not a metric.
    pub reach_cell_over_dg: f64,
    /// The walls' share of the intruder's push over the averaging window
    /// (`stages::analyze::walls_share`, every [`WALLS_SHARE_EVERY`]-th stored state).
    pub walls_share: f64,
    /// Block-averaged standard errors of ⟨F_D,total⟩ and ⟨F_D,contact⟩ (N).
    pub drag_block_se: [f64; 2],
    /// Grain-steps of the traverse (steps × grains): the cost model.
    pub particle_steps: f64,
    /// Wall time of the traverse and of the analysis (s), from the journal, if recorded.
    pub wall_s: [Option<f64>; 2],
    /// Stability of the run: see [`Stability`].
    pub stability: Stability,
}

/// What a run says about its own stability (the extremes study).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stability {
    /// Energy-budget residual at the end over the work done, (W + H − D − ΔE)/W (H: the
    /// history model's own work, D: dissipation, E: kinetic + elastic energy).
    pub residual_end: f64,
    /// Largest |residual| / W over the samples where W is at least 5 % of its final value.
    pub residual_max: f64,
    /// Largest overlap seen at any sample (m).
    pub max_overlap: f64,
    /// Work done by the intruder (and walls) over the run (J).
    pub work: f64,
}

impl Stability {
    /// From a run's series; the residuals are NaN for a run without its energy ledger.
    pub fn of(series: &[crate::artifact::SeriesRow]) -> Stability {
        let w_end = series.last().map_or(0.0, |r| r.work_intruder);
        let rel = |r: &crate::artifact::SeriesRow| r.energy_residual / r.work_intruder;
        let booked = crate::artifact::energy_booked(series);
        Stability {
            residual_end: series.last().map_or(f64::NAN, rel),
            residual_max: if booked {
                series
                    .iter()
                    .filter(|r| r.work_intruder >= 0.05 * w_end && r.work_intruder > 0.0)
                    .map(|r| rel(r).abs())
                    // Not `f64::max`, which drops a NaN: a ledger gone non-finite must show.
                    .fold(0.0, |m: f64, x| {
                        if m.is_nan() || x.is_nan() {
                            f64::NAN
                        } else {
                            m.max(x)
                        }
                    })
            } else {
                f64::NAN
            },
            max_overlap: series.iter().map(|r| r.max_overlap).fold(0.0, f64::max),
            work: w_end,
        }
    }
}

/// Every how many stored states of the averaging window the walls' share is taken (60 of a
/// paper traverse's ≈ 600): 0.5 s a run.
pub const WALLS_SHARE_EVERY: usize = 10;

/// One headline quantity.
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// Column name.
    pub name: &'static str,
    /// What it is, with unit.
    pub doc: &'static str,
}

/// The headline quantities of a point, in [`PointResult::values`] order.
pub const METRICS: [Metric; 10] = [
    Metric {
        name: "fd_total",
        doc: "<F_D,total> over the averaging window (N)",
    },
    Metric {
        name: "fd_contact",
        doc: "<F_D,contact> over the averaging window (N)",
    },
    Metric {
        name: "z_all",
        doc: "<Z>, all pair contacts, ROI",
    },
    Metric {
        name: "rho_all",
        doc: "<rho>, all pair contacts, ROI",
    },
    Metric {
        name: "z_bearing",
        doc: "<Z>, bearing network, ROI",
    },
    Metric {
        name: "rho_bearing",
        doc: "<rho>, bearing network, ROI",
    },
    Metric {
        name: "z_dissipative",
        doc: "<Z>, dissipative network, ROI",
    },
    Metric {
        name: "rho_dissipative",
        doc: "<rho>, dissipative network, ROI",
    },
    Metric {
        name: "reach_over_dg",
        doc: "<L>/d_g over the averaging window",
    },
    Metric {
        name: "cavity_area",
        doc: "<cavity area>, 1 mm probe (m^2)",
    },
];

/// Index of a metric by name.
pub fn metric(name: &str) -> usize {
    METRICS
        .iter()
        .position(|m| m.name == name)
        .expect("a known metric")
}

/// The points of one group that differ only by seed, averaged.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Aggregate {
    /// Sweep group.
    pub group: String,
    /// Varied keys and values.
    pub varied: BTreeMap<String, String>,
    /// Seeds averaged.
    pub seeds: usize,
    /// Target packing fraction, speed, Table III factor, Δt and E of the point.
    pub phi: f64,
    /// Intruder speed (m/s).
    pub v0: f64,
    /// Table III factor.
    pub basal_scale: f64,
    /// Time step (s).
    pub dt: f64,
    /// Grain Young's modulus (Pa).
    pub young: f64,
    /// Seed means, indexed like [`METRICS`].
    pub mean: [f64; METRICS.len()],
    /// Their standard errors (see the module docs); NaN where none is known.
    pub se: [f64; METRICS.len()],
    /// The seeds' mean ⟨L_cell⟩/d_g ([`PointResult::reach_cell_over_dg`]).
    pub reach_cell_over_dg: f64,
    /// The seeds' mean walls' share ([`PointResult::walls_share`]).
    pub walls_share: f64,
    /// Mean grain-steps of the traverse.
    pub particle_steps: f64,
    /// Mean wall time of the traverse and of the analysis (s), where every seed recorded one.
    pub wall_s: [Option<f64>; 2],
}

impl Aggregate {
    /// The varied values as `key=value` words.
    pub fn varied_text(&self) -> String {
        self.varied
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The single varied key and its value, if exactly one is varied and it is a number.
    pub fn axis(&self) -> Option<(&str, f64)> {
        if self.varied.len() != 1 {
            return None;
        }
        let (k, v) = self.varied.iter().next()?;
        v.parse().ok().map(|x| (k.as_str(), x))
    }
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, f64::NAN);
    }
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Averages the points of each (group, varied values) over their seeds, in first-seen order.
pub fn aggregate(rows: &[PointResult]) -> Vec<Aggregate> {
    let mut order: Vec<(String, BTreeMap<String, String>)> = Vec::new();
    for r in rows {
        let k = (r.group.clone(), r.varied.clone());
        if !order.contains(&k) {
            order.push(k);
        }
    }
    order
        .into_iter()
        .map(|(group, varied)| {
            let sel: Vec<&PointResult> = rows
                .iter()
                .filter(|r| r.group == group && r.varied == varied)
                .collect();
            let first = sel[0];
            let mut mean = [f64::NAN; METRICS.len()];
            let mut se = [f64::NAN; METRICS.len()];
            for m in 0..METRICS.len() {
                let v: Vec<f64> = sel.iter().map(|r| r.values[m]).collect();
                (mean[m], se[m]) = mean_se(&v);
                if sel.len() == 1 && m < 2 {
                    se[m] = first.drag_block_se[m];
                }
            }
            let seed_mean = |f: fn(&PointResult) -> f64| {
                sel.iter().map(|r| f(r)).sum::<f64>() / sel.len() as f64
            };
            let wall = |k: usize| -> Option<f64> {
                let w: Option<Vec<f64>> = sel.iter().map(|r| r.wall_s[k]).collect();
                w.map(|w| w.iter().sum::<f64>() / w.len() as f64)
            };
            Aggregate {
                group,
                varied,
                seeds: sel.len(),
                phi: first.phi,
                v0: first.v0,
                basal_scale: first.basal_scale,
                dt: first.dt,
                young: first.young,
                mean,
                se,
                reach_cell_over_dg: seed_mean(|r| r.reach_cell_over_dg),
                walls_share: seed_mean(|r| r.walls_share),
                particle_steps: seed_mean(|r| r.particle_steps),
                wall_s: [wall(0), wall(1)],
            }
        })
        .collect()
}

/// The aggregates along one scene key (one varied key, the others at the base case), sorted
/// by its value.
pub fn along<'a>(aggs: &'a [Aggregate], key: &str) -> Vec<(f64, &'a Aggregate)> {
    let mut v: Vec<(f64, &Aggregate)> = aggs
        .iter()
        .filter_map(|a| match a.axis() {
            Some((k, x)) if k == key => Some((x, a)),
            _ => None,
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v.dedup_by(|a, b| a.0 == b.0);
    v
}

fn at(v: &[(f64, &Aggregate)], x: f64) -> Option<usize> {
    v.iter()
        .position(|(k, _)| (k - x).abs() <= 1e-9 * x.abs().max(1e-12))
}

/// The study's targets (docs/PHYSICS.md §8 rows 7, 9, 10, 24, 25, 26) from its aggregates. A target
/// whose points the study lacks is reported as not measured.
pub fn checks(aggs: &[Aggregate]) -> Vec<Check> {
    let fd = metric("fd_total");
    let cav = metric("cavity_area");
    let reach = metric("reach_over_dg");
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
    // Each point's seed mean with its standard error (module docs), where the study has one.
    let list = |v: &[(f64, &Aggregate)], m: usize, scale: f64, unit: &str| {
        v.iter()
            .map(|(x, a)| {
                let s = validate::Stat::new(a.mean[m] * scale, a.se[m] * scale);
                format!("{x}: {}{unit}", s.show(3))
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    // A ratio of two points' means a/b, shown with its standard error
    // r √((σa/a)² + (σb/b)²) (independent seeds) where both have one.
    let ratio = |a: &Aggregate, b: &Aggregate, m: usize, digits: usize| -> (f64, String) {
        let r = a.mean[m] / b.mean[m];
        let rel = ((a.se[m] / a.mean[m]).powi(2) + (b.se[m] / b.mean[m]).powi(2)).sqrt();
        (r, validate::Stat::new(r, (r * rel).abs()).show(digits))
    };

    let speed = along(aggs, "traverse.v0");
    if speed.len() >= 2 {
        let f: Vec<f64> = speed.iter().map(|(_, a)| a.mean[fd]).collect();
        let m = f.iter().sum::<f64>() / f.len() as f64;
        let spread = f.iter().map(|x| (x - m).abs()).fold(0.0, f64::max) / m;
        push(
            7,
            "⟨F_D,total⟩ vs V0 (m/s)",
            "roughly the same for 0.1–10 mm/s",
            format!(
                "{} (largest deviation from the mean {:.0} %)",
                list(&speed, fd, 1.0, " N"),
                100.0 * spread
            ),
            "every V0 within ±30 % of the mean",
            Some(spread <= 0.3),
        );
    } else {
        // One speed (a sweep narrowed to one V0, say) has nothing to compare: its drag is shown.
        let ours = if speed.is_empty() {
            "no V0 group in this study".to_string()
        } else {
            format!("one V0 only, {}", list(&speed, fd, 1.0, " N"))
        };
        push(
            7,
            "⟨F_D,total⟩ vs V0",
            "roughly the same for 0.1–10 mm/s",
            ours,
            "—",
            None,
        );
    }

    let phi = along(aggs, "pack.phi");
    match (at(&phi, 0.76), at(&phi, 0.83)) {
        (Some(lo), Some(hi)) => {
            let base = phi[lo].1.mean[fd];
            let flat = phi
                .iter()
                .filter(|(x, _)| *x <= 0.80 + 1e-9)
                .map(|(_, a)| (a.mean[fd] / base - 1.0).abs())
                .fold(0.0, f64::max);
            let (rise, rise_shown) = ratio(phi[hi].1, phi[lo].1, fd, 2);
            push(
                9,
                "⟨F_D,total⟩ vs φ",
                "roughly constant up to φ ≈ 0.80–0.81, strong rise from 0.81",
                format!(
                    "{}; φ ≤ 0.80 within {:.0} % of φ = 0.76; F(0.83)/F(0.76) = {rise_shown}",
                    list(&phi, fd, 1.0, " N"),
                    100.0 * flat
                ),
                "φ ≤ 0.80 within ±30 % of φ = 0.76, and F(0.83) ≥ 2 F(0.76)",
                Some(flat <= 0.3 && rise >= 2.0),
            );
            let r80 = at(&phi, 0.80).map(|k| ratio(phi[k].1, phi[lo].1, cav, 2));
            let (r83, r83_shown) = ratio(phi[hi].1, phi[lo].1, cav, 2);
            push(
                10,
                "cavity area vs φ (mm²)",
                "shrinks as φ rises; almost gone at 0.80; absent at 0.83",
                format!(
                    "{}; A(0.80)/A(0.76) = {}, A(0.83)/A(0.76) = {r83_shown}",
                    list(&phi, cav, 1e6, ""),
                    r80.as_ref().map_or("—", |r| r.1.as_str())
                ),
                "A(0.80) ≤ 0.25 A(0.76) and A(0.83) ≤ 0.1 A(0.76)",
                r80.map(|r| r.0 <= 0.25 && r83 <= 0.1),
            );
        }
        (lo, hi) => {
            // Say which end of the φ range is missing, not "one of them".
            let missing: Vec<&str> = [(lo, "0.76"), (hi, "0.83")]
                .iter()
                .filter(|(k, _)| k.is_none())
                .map(|(_, v)| *v)
                .collect();
            let why = if phi.is_empty() {
                "the study has no φ group".to_string()
            } else {
                format!("the study's φ group lacks φ = {}", missing.join(" and "))
            };
            for (t, q, p) in [
                (
                    9,
                    "⟨F_D,total⟩ vs φ",
                    "roughly constant up to 0.80–0.81, strong rise from 0.81",
                ),
                (10, "cavity area vs φ", "shrinks as φ rises; absent at 0.83"),
            ] {
                push(t, q, p, why.clone(), "—", None);
            }
        }
    }

    let basal = along(aggs, "basal.scale");
    match (at(&basal, 1.0), at(&basal, 0.001)) {
        (Some(full), Some(least)) => {
            let (f, l) = (basal[full].1, basal[least].1);
            let (lr, lr_shown) = ratio(l, f, reach, 2);
            // An end point whose ⟨L⟩ is within 5 % of the cell's bound measures the cell (the
            // bearing component spans it), so the ratio is not judged.
            let bounded: Vec<String> = [(1.0, f), (0.001, l)]
                .iter()
                .filter(|(_, a)| a.mean[reach] >= 0.95 * a.reach_cell_over_dg)
                .map(|(x, a)| format!("{x}: the cell allows {:.1}", a.reach_cell_over_dg))
                .collect();
            let (note, pass) = if bounded.is_empty() {
                (String::new(), Some((0.55..=0.85).contains(&lr)))
            } else {
                (
                    format!(
                        "; not judged: ⟨L⟩ within 5 % of the cell's bound ({})",
                        bounded.join(", ")
                    ),
                    None,
                )
            };
            push(
                24,
                "⟨L⟩/d_g vs basal factor",
                "about 30 % lower at 0.1 % than at 100 %",
                format!(
                    "{}; L(0.1 %)/L(100 %) = {lr_shown}{note}",
                    list(&basal, reach, 1.0, "")
                ),
                "ratio between 0.55 and 0.85",
                pass,
            );
            let (fr, fr_shown) = ratio(f, l, fd, 1);
            push(
                25,
                "⟨F_D,total⟩ vs basal factor",
                "drops about one order of magnitude from 100 % to 0.1 %",
                format!(
                    "{}; F(100 %)/F(0.1 %) = {fr_shown}",
                    list(&basal, fd, 1.0, " N")
                ),
                "ratio between 5 and 20",
                Some((5.0..=20.0).contains(&fr)),
            );
            let (cr, cr_shown) = ratio(l, f, cav, 2);
            push(
                26,
                "cavity area vs basal factor (mm²)",
                "shrinks steadily; only a slight cavity at 0.1 %",
                format!(
                    "{}; A(0.1 %)/A(100 %) = {cr_shown}",
                    list(&basal, cav, 1e6, "")
                ),
                "A(0.1 %) ≤ 0.5 A(100 %)",
                Some(cr <= 0.5),
            );
        }
        _ => {
            for (t, q) in [
                (24, "⟨L⟩/d_g vs basal factor"),
                (25, "⟨F_D,total⟩ vs basal factor"),
                (26, "cavity area vs basal factor"),
            ] {
                push(
                    t,
                    q,
                    "Table III, Figs. 11–12",
                    "the study lacks basal factors 100 % and 0.1 %".into(),
                    "—",
                    None,
                );
            }
        }
    }
    out
}

/// One variant of a speed–accuracy study beside its reference.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TradeRow {
    /// The variant.
    pub variant: Aggregate,
    /// Seeds it shares with the reference (the paired comparison needs two or more).
    pub paired: usize,
    /// Relative error of each metric against the reference, (variant − ref)/ref.
    pub rel_error: [f64; METRICS.len()],
    /// Its standard error, √(se_v² + se_ref²)/|ref|; NaN where either has none.
    pub rel_error_se: [f64; METRICS.len()],
    /// The error in the metric's own unit, variant − reference, and its standard error.
    pub abs_error: [f64; METRICS.len()],
    /// Standard error of `abs_error`.
    pub abs_error_se: [f64; METRICS.len()],
    /// Cost relative to the reference in grain-steps.
    pub cost_steps: f64,
    /// Cost relative to the reference in traverse wall time, where both were recorded.
    pub cost_wall: Option<f64>,
    /// Analysis wall time relative to the reference's, where both were recorded (the cost of
    /// the snapshot cadence).
    pub cost_analysis: Option<f64>,
}

fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    }
}

/// Compares every aggregate of a study with the one of group `reference`. `None` if the study
/// has no such group or it has more than one point (seeds aside).
///
/// The comparison is paired: variants run on the reference's seeds start from the same
/// packings, so the error is the mean over seeds of (variant − reference), and its standard
/// error that of the per-seed differences, which leaves the packing-to-packing spread out.
/// Without at least two common seeds the errors of the two means are combined instead.
pub fn trade(rows: &[PointResult], reference: &str) -> Option<(Aggregate, Vec<TradeRow>)> {
    let aggs = aggregate(rows);
    let refs: Vec<&Aggregate> = aggs.iter().filter(|a| a.group == reference).collect();
    if refs.len() != 1 {
        return None;
    }
    let r = refs[0].clone();
    let ref_rows: Vec<&PointResult> = rows.iter().filter(|p| p.group == reference).collect();
    let out = aggs
        .iter()
        .filter(|a| a.group != reference)
        .map(|a| {
            let pairs: Vec<(&PointResult, &PointResult)> = rows
                .iter()
                .filter(|p| p.group == a.group && p.varied == a.varied)
                .filter_map(|p| ref_rows.iter().find(|q| q.seed == p.seed).map(|q| (p, *q)))
                .collect();
            let mut rel_error = [f64::NAN; METRICS.len()];
            let mut rel_error_se = [f64::NAN; METRICS.len()];
            let mut abs_error = [f64::NAN; METRICS.len()];
            let mut abs_error_se = [f64::NAN; METRICS.len()];
            for m in 0..METRICS.len() {
                if pairs.len() >= 2 {
                    let d: Vec<f64> = pairs
                        .iter()
                        .map(|(v, q)| v.values[m] - q.values[m])
                        .collect();
                    let base =
                        pairs.iter().map(|(_, q)| q.values[m]).sum::<f64>() / pairs.len() as f64;
                    let (md, sd) = mean_se(&d);
                    (abs_error[m], abs_error_se[m]) = (md, sd);
                    rel_error[m] = md / base;
                    rel_error_se[m] = sd / base.abs();
                } else {
                    abs_error[m] = a.mean[m] - r.mean[m];
                    abs_error_se[m] = (a.se[m].powi(2) + r.se[m].powi(2)).sqrt();
                    // A variant that only analyses the reference's own traverse differently
                    // (the snapshot cadence) and gets the very same value, as every quantity
                    // of the series does, differs by exactly zero: no noise to combine.
                    if let [(v, q)] = pairs[..]
                        && !v.run.is_empty()
                        && v.run == q.run
                        && v.values[m] == q.values[m]
                    {
                        abs_error_se[m] = 0.0;
                    }
                    rel_error[m] = abs_error[m] / r.mean[m];
                    rel_error_se[m] = abs_error_se[m] / r.mean[m].abs();
                }
            }
            TradeRow {
                variant: a.clone(),
                paired: pairs.len(),
                rel_error,
                rel_error_se,
                abs_error,
                abs_error_se,
                cost_steps: a.particle_steps / r.particle_steps,
                cost_wall: ratio(a.wall_s[0], r.wall_s[0]),
                cost_analysis: ratio(a.wall_s[1], r.wall_s[1]),
            }
        })
        .collect();
    Some((r, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(group: &str, key: &str, x: f64, seed: u64, fd: f64) -> PointResult {
        let mut values = [1.0; METRICS.len()];
        values[0] = fd;
        PointResult {
            label: format!("{group}-{x}-{seed}"),
            group: group.into(),
            varied: BTreeMap::from([(key.to_string(), x.to_string())]),
            seed,
            phi: 0.76,
            v0: 2.7e-3,
            basal_scale: 1.0,
            dt: 3.2e-6,
            young: 4.14e6,
            run: String::new(),
            analysis: String::new(),
            values,
            reach_cell_over_dg: 68.9,
            walls_share: 0.0,
            drag_block_se: [0.01, 0.01],
            particle_steps: 1.0 / x,
            wall_s: [Some(2.0 / x), None],
            stability: Stability {
                residual_end: 0.0,
                residual_max: 0.0,
                max_overlap: 0.0,
                work: 1.0,
            },
        }
    }

    #[test]
    fn seeds_average_with_the_standard_error_of_the_mean() {
        let rows = [
            row("a", "k", 1.0, 1, 0.1),
            row("a", "k", 1.0, 2, 0.3),
            row("a", "k", 2.0, 1, 0.5),
        ];
        let aggs = aggregate(&rows);
        assert_eq!(aggs.len(), 2);
        assert_eq!(aggs[0].seeds, 2);
        assert!((aggs[0].mean[0] - 0.2).abs() < 1e-15);
        // sample sd of {0.1, 0.3} is 0.1414; / sqrt(2) = 0.1
        assert!((aggs[0].se[0] - 0.1).abs() < 1e-12);
        // one seed: the run's own block SE for the drag, none for the rest
        assert_eq!(aggs[1].se[0], 0.01);
        assert!(aggs[1].se[2].is_nan());
    }

    #[test]
    fn trade_errors_and_costs_are_relative_to_the_reference() {
        // One seed: unpaired, the two block SEs combined.
        let rows = [
            row("reference", "k", 1.0, 1, 0.2),
            row("dt", "k", 4.0, 1, 0.21),
        ];
        let (r, t) = trade(&rows, "reference").expect("a reference");
        assert_eq!(r.group, "reference");
        assert_eq!(t[0].paired, 1);
        assert!((t[0].rel_error[0] - 0.05).abs() < 1e-12);
        assert!((t[0].rel_error_se[0] - (2.0f64).sqrt() * 0.01 / 0.2).abs() < 1e-12);
        assert!((t[0].cost_steps - 0.25).abs() < 1e-15);
        assert_eq!(t[0].cost_wall, Some(0.25));
        assert!(trade(&rows, "nothing").is_none());
        // An analysis-only variant of the same traverse: the drag (from the series) is the
        // same number, so its error is 0 ± 0, not the two block SEs combined.
        let mut same = row("cadence", "analyze.snapshot_stride", 5.0, 1, 0.2);
        let mut reference = row("reference", "k", 1.0, 1, 0.2);
        same.run = "abc".into();
        reference.run = "abc".into();
        let (_, t) = trade(&[reference, same], "reference").expect("a reference");
        assert_eq!((t[0].rel_error[0], t[0].rel_error_se[0]), (0.0, 0.0));
        // Two seeds whose packings differ a lot, the variant 10 % up on each: the paired
        // error is 10 %, with the spread of the differences only.
        let rows = [
            row("reference", "k", 1.0, 1, 0.1),
            row("reference", "k", 1.0, 2, 0.3),
            row("dt", "k", 4.0, 1, 0.11),
            row("dt", "k", 4.0, 2, 0.33),
        ];
        let (_, t) = trade(&rows, "reference").expect("a reference");
        assert_eq!(t[0].paired, 2);
        assert!((t[0].rel_error[0] - 0.1).abs() < 1e-12);
        // d = {0.01, 0.03}: sd 0.01414, SE 0.01, over the mean reference 0.2
        assert!((t[0].rel_error_se[0] - 0.05).abs() < 1e-12);
    }

    #[test]
    fn study_checks_follow_the_stated_criteria() {
        let rows = [
            row("basal", "basal.scale", 1.0, 1, 0.2),
            row("basal", "basal.scale", 0.001, 1, 0.02),
            row("speed", "traverse.v0", 0.001, 1, 0.2),
            row("speed", "traverse.v0", 0.01, 1, 0.4),
        ];
        let c = checks(&aggregate(&rows));
        let get = |t: u32| c.iter().find(|c| c.target == t).expect("listed");
        assert_eq!(get(25).pass, Some(true)); // 10× drop
        assert_eq!(get(24).pass, Some(false)); // L unchanged: ratio 1
        assert_eq!(get(7).pass, Some(false)); // 0.2 vs 0.4: ±33 % of the mean
        assert_eq!(get(9).pass, None); // no φ group
        // One speed: not judged, its drag shown.
        let one = checks(&aggregate(&[row("speed", "traverse.v0", 0.0001, 1, 0.18)]));
        let r7 = one.iter().find(|c| c.target == 7).expect("listed");
        assert_eq!(r7.pass, None);
        assert!(
            r7.ours.starts_with("one V0 only, 0.0001: 0.180"),
            "{}",
            r7.ours
        );
        // ⟨L⟩ at 100 % within 5 % of the cell's bound (66 against 68.9): the cell sets it, so
        // row 24 is shown but not judged; at 65 (5.7 % below) it is judged.
        let reach = metric("reach_over_dg");
        for (l_full, judged) in [(66.0, false), (65.0, true)] {
            let mut full = row("basal", "basal.scale", 1.0, 1, 0.2);
            full.values[reach] = l_full;
            let mut least = row("basal", "basal.scale", 0.001, 1, 0.02);
            least.values[reach] = 0.7 * l_full;
            let c = checks(&aggregate(&[full, least]));
            let r24 = c.iter().find(|c| c.target == 24).expect("listed");
            assert_eq!(r24.pass.is_some(), judged, "{}", r24.ours);
            assert_eq!(
                r24.ours.contains("1: the cell allows 68.9"),
                !judged,
                "{}",
                r24.ours
            );
        }
        // Two seeds a point: every mean and ratio carries its seed standard error. Seeds
        // {0.20, 0.22} and {0.020, 0.022}: SEs 0.01 and 0.001 (4.8 % each), so the ratio is
        // 10 ± 10·√2·0.0476 = 10.0 ± 0.7.
        let rows = [
            row("basal", "basal.scale", 1.0, 1, 0.2),
            row("basal", "basal.scale", 1.0, 2, 0.22),
            row("basal", "basal.scale", 0.001, 1, 0.02),
            row("basal", "basal.scale", 0.001, 2, 0.022),
        ];
        let c = checks(&aggregate(&rows));
        let fd = &c.iter().find(|c| c.target == 25).expect("listed").ours;
        assert!(
            fd.contains("1: 0.210 ± 0.010 N") && fd.contains("F(100 %)/F(0.1 %) = 10.0 ± 0.7"),
            "{fd}"
        );
    }

    #[test]
    fn a_ledger_gone_nan_mid_run_shows_in_residual_max() {
        let rows: Vec<crate::artifact::SeriesRow> = (1..=10)
            .map(|i| crate::artifact::SeriesRow {
                work_intruder: i as f64 * 1e-3,
                dissipated_contacts: i as f64 * 9e-4,
                energy_residual: if i == 6 { f64::NAN } else { -1e-5 * i as f64 },
                ..Default::default()
            })
            .collect();
        let s = Stability::of(&rows);
        assert!(s.residual_max.is_nan(), "{}", s.residual_max);
        let mut fine = rows.clone();
        fine[5].energy_residual = -4e-5;
        // The largest |residual|/W of the finite rows: 1e-5 i / 1e-3 i = 1 %.
        assert!((Stability::of(&fine).residual_max - 0.01).abs() < 1e-12);
    }
}
