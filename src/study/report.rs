//! `dragnet report`: one self-contained HTML page per run or per study, for a reader who has
//! only the page: the headline numbers, the paper's targets beside them, every figure, the
//! scene, the chain of artefacts with their ids and the journal's record of how each was made
//! (when, where, by which version, how long), and the machine.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::run::StudyError;
use super::validate::Check;
use super::{Aggregate, METRICS, PointResult};
use crate::artifact::{Analysis, Run};
use crate::output::html::{self, Section};
use crate::store::{Event, ObjectId, Store};

/// The validation table, each row coloured by its verdict.
fn checks_table(checks: &[Check]) -> String {
    let mut s = String::from(
        "<table>\n<thead><tr><th>row</th><th>quantity</th><th>paper</th><th>ours</th>\
         <th>criterion</th><th>result</th></tr></thead>\n<tbody>\n",
    );
    for c in checks {
        let (class, verdict) = match c.pass {
            Some(true) => ("pass", "pass"),
            Some(false) => ("miss", "miss"),
            None => ("", "not measured"),
        };
        s.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{class}\">{verdict}</td></tr>\n",
            c.target,
            html::escape(&c.quantity),
            html::escape(&c.paper),
            html::escape(&c.ours),
            html::escape(&c.tolerance),
        ));
    }
    s.push_str("</tbody>\n</table>\n");
    s
}

/// What a figure file shows, from its name.
fn caption(stem: &str) -> String {
    let what = match stem {
        "fig1c_network" => "Fig. 1(c): the force network (bearing black, dissipative red)",
        "fig1d_cavity" => "Fig. 1(d): the cavity behind the intruder",
        "fig2a_drag" => "Fig. 2(a): the drag on the intruder against time",
        "fig3a_rho" => "Fig. 3(a): contact anisotropy ρ against time",
        "fig3b_z" => "Fig. 3(b): contacts per particle Z against time",
        "fig4a_rho" => "Fig. 4(a): ρ of the bearing and dissipative networks",
        "fig4b_z" => "Fig. 4(b): Z of the bearing and dissipative networks",
        "fig5_rho_regions" => "Fig. 5: ρ by region",
        "fig6_z_regions" => "Fig. 6: Z by region",
        "fig8_creep_transverse" => "Fig. 8: creep along the longest transverse chain",
        "fig8_creep_parallel" => "Fig. 8: creep along the longest parallel chain",
        "fig8_drag_transverse" => "Fig. 8: the drag while the transverse chain lives",
        "fig8_drag_parallel" => "Fig. 8: the drag while the parallel chain lives",
        "fig9_creep_ensemble" => "Fig. 9: mean creep of the transverse chains",
        _ => "",
    };
    if what.is_empty() {
        stem.replace(['_', '-'], " ")
    } else {
        what.to_string()
    }
}

/// Every PNG of `dir`, in name order, as inline figures.
fn figures(dir: &Path) -> Result<String, StudyError> {
    let mut pngs: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "png"))
            .collect(),
        Err(_) => Vec::new(),
    };
    pngs.sort();
    if pngs.is_empty() {
        return Ok("<p>No figures were written.</p>\n".into());
    }
    let mut s = String::new();
    for p in pngs {
        let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("figure");
        s.push_str(&html::figure(&p, &caption(stem))?);
    }
    Ok(s)
}

/// A Unix time as `YYYY-MM-DD hh:mm:ss UTC` (the civil calendar from days since 1970).
fn utc(unix: f64) -> String {
    let secs = unix.max(0.0) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Howard Hinnant's days-to-civil algorithm.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// The journal's record of the stages that made `outputs` (artefact ids): one row per event
/// of their keys, in journal order.
fn chain(store: &Store, outputs: &[ObjectId]) -> Result<String, StudyError> {
    let wanted: BTreeSet<String> = outputs.iter().map(ObjectId::hex).collect();
    let entries = store.journal().read()?;
    let keys: BTreeSet<String> = entries
        .iter()
        .filter_map(|e| match &e.event {
            Event::StageFinished { key, outputs, .. }
                if outputs.values().any(|v| wanted.contains(v)) =>
            {
                Some(key.clone())
            }
            _ => None,
        })
        .collect();
    let mut rows = Vec::new();
    for e in entries.iter().filter(|e| keys.contains(e.event.key())) {
        let (stage, what) = match &e.event {
            Event::StageStarted {
                stage,
                code_version,
                host,
                pid,
                resumed_from,
                argv,
                ..
            } => (
                stage.clone(),
                format!(
                    "started on {host} (pid {pid}) by dragnet {code_version}{}: {}",
                    resumed_from
                        .as_ref()
                        .map_or(String::new(), |c| format!(", resuming from {c}")),
                    argv.join(" ")
                ),
            ),
            Event::Checkpoint { .. } => continue,
            Event::StageFinished {
                stage,
                outputs,
                wall_s,
                ..
            } => (
                stage.clone(),
                format!(
                    "finished in {wall_s:.1} s (this process's share): {}",
                    outputs
                        .iter()
                        .map(|(k, v)| format!("{k} {v}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ),
            Event::StageFailed { stage, error, .. } => (stage.clone(), format!("failed: {error}")),
        };
        rows.push(vec![utc(e.time), stage, e.event.key().to_string(), what]);
    }
    Ok(html::table(&["time", "stage", "stage key", "event"], &rows))
}

/// The machine writing the report.
fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    html::table(
        &["", ""],
        &[
            vec!["host".into(), crate::stages::hostname()],
            vec![
                "system".into(),
                format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
            ],
            vec!["processor".into(), cpu],
            vec!["cores available".into(), cores.to_string()],
            vec![
                "rayon threads".into(),
                rayon::current_num_threads().to_string(),
            ],
            vec!["dragnet".into(), env!("CARGO_PKG_VERSION").into()],
        ],
    )
}

fn pre_json(value: &impl serde::Serialize) -> String {
    format!(
        "<pre>{}</pre>\n",
        html::escape(&serde_json::to_string_pretty(value).expect("serialises"))
    )
}

/// Writes the report page of run `run_id` and its analysis `analysis_id`, with the figures
/// found in `figures_dir` and the validation `checks`, to `out`.
pub fn write_run_report(
    store: &Store,
    (run_id, run): (ObjectId, &Run),
    (analysis_id, analysis): (ObjectId, &Analysis),
    checks: &[Check],
    figures_dir: &Path,
    out: &Path,
) -> Result<(), StudyError> {
    let a = analysis;
    let sc = &run.scene;
    let d_g = sc.grains.mean_diameter();
    let [all, bearing, dissipative] = a.roi_average;
    let in_roi = run.summary.roi_steps > 0;
    let window = if in_roi {
        "the ROI window (the intruder's centre inside the ROI)"
    } else {
        "the whole run (it never enters the ROI)"
    };
    let summary = html::table(
        &["quantity", "value"],
        &[
            vec!["run".into(), run_id.hex()],
            vec!["packing".into(), run.packing.hex()],
            vec!["analysis".into(), analysis_id.hex()],
            vec![
                "scene".into(),
                format!(
                    "φ = {}, V0 = {} mm/s, basal rule {} at {} %, Δt = {:.2e} s, seed {}",
                    sc.pack.phi,
                    sc.traverse.v0 * 1e3,
                    sc.basal.variant.name(),
                    sc.basal.scale * 100.0,
                    sc.integration.dt,
                    sc.seed
                ),
            ],
            vec![
                "path".into(),
                format!(
                    "{:.1} mm in {} steps ({:.2} s)",
                    sc.traverse.distance * 1e3,
                    run.steps,
                    run.steps as f64 * sc.integration.dt
                ),
            ],
            vec![
                "averaging window".into(),
                format!("t = {:.2}–{:.2} s: {window}", a.window[0], a.window[1]),
            ],
            vec![
                "⟨F_D,total⟩".into(),
                format!(
                    "{:.4} ± {:.4} N (block standard error); peaks {:.2}× the mean",
                    a.drag_total.mean, a.drag_total.block_se, a.drag_total.peak_to_mean
                ),
            ],
            vec![
                "⟨F_D,contact⟩".into(),
                format!(
                    "{:.4} ± {:.4} N",
                    a.drag_contact.mean, a.drag_contact.block_se
                ),
            ],
            vec![
                "ROI ⟨Z⟩, ⟨ρ⟩".into(),
                format!(
                    "all {:.3}, {:.3}; bearing {:.3}, {:.3}; dissipative {:.3}, {:.3} (split: {})",
                    all.z,
                    all.rho,
                    bearing.z,
                    bearing.rho,
                    dissipative.z,
                    dissipative.rho,
                    a.params.split.name()
                ),
            ],
            vec![
                "⟨L⟩/d_g".into(),
                format!(
                    "{:.1} ± {:.1} (the cell allows {:.1}: the intruder's distance to its \
                     farthest corner)",
                    a.reach[0] / d_g,
                    a.reach[1] / d_g,
                    crate::stages::analyze::window_cell_reach(a, sc) / d_g
                ),
            ],
            vec![
                "walls' share of the push".into(),
                if sc.cell.is_some_and(|c| c.walls) {
                    format!(
                        "{:.2} of the contact drag (the walls' net load along the motion, every \
                         {}th stored state of the window)",
                        crate::stages::analyze::walls_share(store, run, super::WALLS_SHARE_EVERY)?,
                        super::WALLS_SHARE_EVERY
                    )
                } else {
                    "no walls (the scene has none)".into()
                },
            ],
            vec![
                "cavity".into(),
                format!(
                    "{:.0} mm² (1 mm probe), {:.0} mm² (2 mm probe)",
                    a.cavity_area[0] * 1e6,
                    a.cavity_area[1] * 1e6
                ),
            ],
            vec!["chains tracked".into(), a.chains.len().to_string()],
        ],
    );
    let sections = [
        Section {
            title: "Summary".into(),
            body: summary,
        },
        Section {
            title: "Validation against the paper (docs/PHYSICS.md §8)".into(),
            body: checks_table(checks),
        },
        Section {
            title: "Figures".into(),
            body: figures(figures_dir)?,
        },
        Section {
            title: "Scene (as it determines the run)".into(),
            body: pre_json(sc),
        },
        Section {
            title: "Artefact chain (from the store's journal)".into(),
            body: chain(store, &[run.packing, run_id, analysis_id])?,
        },
        Section {
            title: "Machine (writing this report)".into(),
            body: machine(),
        },
    ];
    html::write_page(
        out,
        &format!("dragnet run {}", &run_id.hex()[..12]),
        &sections,
    )?;
    Ok(())
}

/// Writes the report page of a study: its validation, the aggregate over seeds, every point
/// with its run, the figures of `dir` and the chain of its runs.
pub fn write_study_report(
    store: &Store,
    title: &str,
    rows: &[PointResult],
    aggs: &[Aggregate],
    checks: &[Check],
    dir: &Path,
    out: &Path,
) -> Result<(), StudyError> {
    let mut header = vec!["group".to_string(), "varied".into(), "seeds".into()];
    for m in METRICS {
        header.push(format!("{} ({})", m.name, m.doc));
    }
    let agg_rows: Vec<Vec<String>> = aggs
        .iter()
        .map(|a| {
            let mut r = vec![a.group.clone(), a.varied_text(), a.seeds.to_string()];
            for k in 0..METRICS.len() {
                r.push(if a.se[k].is_finite() {
                    format!("{:.4} ± {:.4}", a.mean[k], a.se[k])
                } else {
                    format!("{:.4}", a.mean[k])
                });
            }
            r
        })
        .collect();
    let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
    let point_rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.label.clone(),
                r.group.clone(),
                r.seed.to_string(),
                r.run.clone(),
                format!("{:.4}", r.values[0]),
            ]
        })
        .collect();
    let runs: Vec<ObjectId> = rows.iter().filter_map(|r| r.run.parse().ok()).collect();
    let sections = [
        Section {
            title: "Validation against the paper (docs/PHYSICS.md §8)".into(),
            body: checks_table(checks),
        },
        Section {
            title: "Aggregate over seeds".into(),
            body: html::table(&header_refs, &agg_rows),
        },
        Section {
            title: "Figures".into(),
            body: figures(dir)?,
        },
        Section {
            title: "Points".into(),
            body: html::table(
                &["point", "group", "seed", "run", "⟨F_D,total⟩ (N)"],
                &point_rows,
            ),
        },
        Section {
            title: "Artefact chain (from the store's journal)".into(),
            body: chain(store, &runs)?,
        },
        Section {
            title: "Machine (writing this report)".into(),
            body: machine(),
        },
    ];
    html::write_page(out, title, &sections)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::utc;

    #[test]
    fn utc_follows_the_civil_calendar() {
        assert_eq!(utc(0.0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc(951_782_400.0), "2000-02-29 00:00:00 UTC");
        assert_eq!(utc(1_797_379_200.0 + 3_723.0), "2026-12-16 01:02:03 UTC");
    }
}
