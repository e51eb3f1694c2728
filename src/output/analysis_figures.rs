//! The figures of an analysis: the paper's Figs. 1(c), 1(d), 2(a), 3–6 and 8–9 for one run.

use std::path::Path;

use crate::analysis::fabric::{self, Frame, Network};
use crate::analysis::frame_of;
use crate::analysis::reach::{self, Cavity, CavityMask, CavityParams};
use crate::analysis::tracking::{FRACTIONS, creep_at};
use crate::artifact::ChainTrack;
use crate::artifact::{Analysis, Run};
use crate::output::OutputError;
use crate::output::WriteError;
use crate::output::figures;
use crate::stages::analyze::roi_of;
use crate::stages::traverse;
use crate::store::Store;

/// The time of a run's snapshot figures: the paper's t = 53.54 s (Figs. 1c, 10), or the middle
/// of the ROI window for a run whose window does not hold it (another V0, say).
pub fn figure_time(run: &Run) -> f64 {
    if (run.summary.roi_window[0]..=run.summary.roi_window[1]).contains(&53.54) {
        53.54
    } else {
        0.5 * (run.summary.roi_window[0] + run.summary.roi_window[1])
    }
}

/// A stored state of a run with its forces evaluated: the contact network split as the
/// analysis splits it, the window of a network figure, and the cavity behind the intruder.
pub struct Snapshot {
    /// The contacts and grains.
    pub frame: Frame,
    /// Each contact's network.
    pub labels: Vec<Network>,
    /// The bearing threshold (N).
    pub threshold: f64,
    /// The whole cell, its walls and ROI.
    pub view: figures::NetworkView,
    /// The cavity, found with the analysis's first probe.
    pub mask: CavityMask,
    /// Its area and length.
    pub cavity: Cavity,
    /// The probe diameter (m).
    pub probe: f64,
}

/// The stored state of `run` closest to `t`, evaluated and split with `analysis`'s settings;
/// `None` if the run stored no state.
pub fn snapshot_near(
    store: &Store,
    run: &Run,
    analysis: &Analysis,
    t: f64,
) -> Result<Option<Snapshot>, WriteError> {
    let Some(snap) = run.snapshot_near(t) else {
        return Ok(None);
    };
    let mut world = traverse::world_at(store, run, snap)?;
    world.evaluate_forces();
    let frame = frame_of(&world);
    let roi = roi_of(run);
    let (labels, threshold) = fabric::split(&frame, analysis.params.split, &roi);
    let cell = run.scene.cell.expect("validated: a traverse has a cell");
    let (hx, hy) = (0.5 * cell.lx, 0.5 * cell.ly);
    let walls = cell.walls.then_some([hx, hy]);
    let view = figures::NetworkView {
        x: [-1.02 * hx, 1.02 * hx],
        y: [-1.02 * hy, 1.02 * hy],
        walls,
        roi: Some([roi.x, roi.y]),
    };
    let params = CavityParams {
        probe: analysis.params.probes[0],
        pixel: analysis.params.pixel,
        ..CavityParams::default()
    };
    let mask = reach::cavity_mask(&frame, walls, &params);
    let cavity = reach::cavity_of(&frame, &mask);
    Ok(Some(Snapshot {
        frame,
        labels,
        threshold,
        view,
        mask,
        cavity,
        probe: params.probe,
    }))
}

/// Writes the single-run figures into `dir/figures` (PNG and SVG each): Fig. 2(a) F_D(t),
/// Fig. 3 ρ(t), Z(t) of all contacts, Fig. 4 the same for the bearing and dissipative
/// networks, Figs. 5 and 6 by region, Fig. 1(c) the force network at the stored state closest
/// to [`figure_time`] and Fig. 1(d) the cavity there.
pub fn write_figures(
    store: &Store,
    run: &Run,
    analysis: &Analysis,
    dir: &Path,
) -> Result<Vec<String>, WriteError> {
    use crate::output::figures::Line;
    let out = dir.join("figures");
    std::fs::create_dir_all(&out).map_err(|e| OutputError::new(&out, e))?;
    let mut written = Vec::new();
    let mut chart =
        |name: &str, title: &str, y: &str, lines: Vec<Line>| -> Result<(), WriteError> {
            figures::line_chart(&out.join(name), title, "t (s)", y, &lines)?;
            written.push(name.to_string());
            Ok(())
        };
    let s = &run.series;
    // The paper's values (docs/PHYSICS.md §8) are drawn dashed over the ROI window, where the
    // paper averages, when the run has one: over the part of it the run covers (its analysis
    // window), so that a shortened run's mean is not drawn over times it never reached.
    let window = analysis.window;
    let in_roi = run.summary.roi_steps > 0;
    // Each reference is drawn in the colour of the measured line (its index) it compares with.
    let with_paper = |mut lines: Vec<Line>, refs: &[(&str, f64, usize)]| {
        if in_roi {
            for (label, y, like) in refs {
                lines.push(Line::reference((*label).to_string(), window, *y).like(*like));
            }
        }
        lines
    };
    let mut drag = vec![
        Line::new(
            "F_D,total (contacts and the intruder's basal friction)".into(),
            s.iter().map(|r| (r.t, r.ft)).collect(),
        ),
        Line::new(
            "F_D,contact".into(),
            s.iter().map(|r| (r.t, r.fc)).collect(),
        ),
    ];
    if in_roi {
        drag.push(
            Line::reference(
                format!(
                    "this run: ⟨F_D,total⟩ = {:.3} N over t = {:.1}–{:.1} s",
                    analysis.drag_total.mean, window[0], window[1]
                ),
                window,
                analysis.drag_total.mean,
            )
            .like(0),
        );
        drag.push(Line::reference(
            "paper: ⟨F_D⟩ ≈ 0.21 N".into(),
            window,
            0.21,
        ));
    }
    chart(
        "fig2a_drag",
        "Fig. 2(a): drag on the intruder",
        "F_D (N)",
        drag,
    )?;
    let series = |net: u8, region: u8, z: bool| -> Vec<(f64, f64)> {
        analysis
            .fabric
            .iter()
            .filter(|r| r.network == net && r.region == region)
            .map(|r| (r.t, if z { r.fabric.z } else { r.fabric.rho }))
            .collect()
    };
    const RHO: &str = "ρ (contact anisotropy)";
    const Z: &str = "Z (contacts per particle)";
    for (name, title, z, paper) in [
        (
            "fig3a_rho",
            "Fig. 3(a): contact anisotropy ρ",
            false,
            ("paper: ROI ⟨ρ⟩ = 0.041", 0.041, 1),
        ),
        (
            "fig3b_z",
            "Fig. 3(b): contacts per particle Z",
            true,
            ("paper: ROI ⟨Z⟩ = 2.903", 2.903, 1),
        ),
    ] {
        chart(
            name,
            title,
            if z { Z } else { RHO },
            with_paper(
                vec![
                    Line::new("whole system".into(), series(0, 0, z)),
                    Line::new("ROI".into(), series(0, 1, z)),
                ],
                &[paper],
            ),
        )?;
    }
    for (name, title, z, paper) in [
        (
            "fig4a_rho",
            "Fig. 4(a): ρ of the bearing and dissipative networks, entire domain",
            false,
            [
                ("paper: bearing ⟨ρ⟩ = 0.107", 0.107, 0),
                ("paper: dissipative ⟨ρ⟩ = 0.060", 0.060, 1),
            ],
        ),
        (
            "fig4b_z",
            "Fig. 4(b): Z of the bearing and dissipative networks, entire domain",
            true,
            [
                ("paper: bearing ⟨Z⟩ = 2.592", 2.592, 0),
                ("paper: dissipative ⟨Z⟩ = 2.711", 2.711, 1),
            ],
        ),
    ] {
        chart(
            name,
            title,
            if z { Z } else { RHO },
            with_paper(
                vec![
                    Line::new("bearing".into(), series(1, 0, z)),
                    Line::new("dissipative".into(), series(2, 0, z)),
                ],
                &paper,
            ),
        )?;
    }
    const NAMES: [&str; 9] = ["I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX"];
    for (name, title, z) in [
        (
            "fig5_rho_regions",
            "Fig. 5: ρ by region (I–III top row, IV–VI middle, VII–IX bottom; left to right)",
            false,
        ),
        (
            "fig6_z_regions",
            "Fig. 6: Z by region (I–III top row, IV–VI middle, VII–IX bottom; left to right)",
            true,
        ),
    ] {
        let lines = (0..9)
            .map(|k| Line::new(NAMES[k].into(), series(0, k as u8 + 2, z)))
            .collect();
        chart(name, title, if z { Z } else { RHO }, lines)?;
    }
    if let Some(snap) = snapshot_near(store, run, analysis, figure_time(run))? {
        figures::network(
            &out.join("fig1c_network"),
            &snap.frame,
            &snap.labels,
            snap.threshold,
            snap.view,
        )?;
        written.push("fig1c_network".into());
        figures::cavity(
            &out.join("fig1d_cavity"),
            &snap.frame,
            &snap.mask,
            &format!(
                "cavity behind the intruder, t = {:.2} s, {:.1} mm probe: area {:.0} mm², length {:.1} mm",
                snap.frame.t,
                snap.probe * 1e3,
                snap.cavity.area * 1e6,
                snap.cavity.length * 1e3
            ),
        )?;
        written.push("fig1d_cavity".into());
    }
    written.extend(write_chain_figures(analysis, dir)?);
    Ok(written)
}

/// Figs. 8 and 9: creep along the longest transverse and parallel chains at four instants of
/// their lives, F_D around their lives, and the mean over all transverse chains.
pub fn write_chain_figures(analysis: &Analysis, dir: &Path) -> Result<Vec<String>, OutputError> {
    use crate::analysis::chains::Orientation;
    use crate::output::figures::Line;
    let out = dir.join("figures");
    let mut written = Vec::new();
    let longest = |o: Orientation| {
        analysis
            .chains
            .iter()
            .filter(|c| c.orientation == o && c.broke)
            .max_by_key(|c| c.grains.len())
    };
    for (o, tag) in [
        (Orientation::Transverse, "transverse"),
        (Orientation::Parallel, "parallel"),
    ] {
        let Some(c) = longest(o) else { continue };
        let lines = FRACTIONS
            .iter()
            .filter_map(|&f| {
                creep_at(c, f).map(|d| {
                    Line::new(
                        format!("{:.0} % of life", 100.0 * f),
                        d.iter()
                            .enumerate()
                            .map(|(k, v)| (k as f64 + 1.0, *v))
                            .collect(),
                    )
                })
            })
            .collect::<Vec<_>>();
        let name = format!("fig8_creep_{tag}");
        figures::line_chart(
            &out.join(&name),
            &format!("Fig. 8: creep along a {tag} chain"),
            "grain k",
            "ΔS_k / d_g",
            &lines,
        )?;
        written.push(name);
        let name = format!("fig8_drag_{tag}");
        figures::line_chart(
            &out.join(&name),
            &format!(
                "Fig. 8: F_D while the {tag} chain lives (breaks at {:.3} s)",
                c.t_break
            ),
            "t (s)",
            "F_D (N)",
            &[Line::new(
                "F_D".into(),
                c.times
                    .iter()
                    .copied()
                    .zip(c.drag.iter().copied())
                    .collect(),
            )],
        )?;
        written.push(name);
    }
    let transverse: Vec<&ChainTrack> = analysis
        .chains
        .iter()
        .filter(|c| c.orientation == Orientation::Transverse && c.broke)
        .collect();
    if !transverse.is_empty() {
        let n = transverse.iter().map(|c| c.grains.len()).min().unwrap_or(0);
        let lines = FRACTIONS
            .iter()
            .map(|&f| {
                let mean: Vec<(f64, f64)> = (0..n)
                    .map(|k| {
                        let v: Vec<f64> = transverse
                            .iter()
                            .filter_map(|c| creep_at(c, f).map(|d| d[k]))
                            .collect();
                        (
                            k as f64 + 1.0,
                            v.iter().sum::<f64>() / v.len().max(1) as f64,
                        )
                    })
                    .collect();
                Line::new(format!("{:.0} % of life", 100.0 * f), mean)
            })
            .collect::<Vec<_>>();
        figures::line_chart(
            &out.join("fig9_creep_ensemble"),
            &format!(
                "Fig. 9: mean creep over {} transverse chains",
                transverse.len()
            ),
            "grain k",
            "ΔS_k / d_g",
            &lines,
        )?;
        written.push("fig9_creep_ensemble".into());
    }
    Ok(written)
}
