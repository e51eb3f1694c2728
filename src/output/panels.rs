//! Multi-panel figures: one network or cavity view per sweep point, side by side, as the
//! paper sets its Figs. 1(d), 10 and 12 (a parameter's values in a row, one snapshot each).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::OutputError;
use super::figures::{Draw, NetworkView, draw_cavity, draw_network, present, register_font};
use crate::analysis::fabric::{Frame, Network};
use crate::analysis::reach::CavityMask;

/// One panel: what [`super::figures::network`] or [`super::figures::cavity`] draws for one run.
pub enum Panel<'a> {
    /// The bearing (black) and dissipative (red) networks.
    Network {
        /// The panel's caption (the point's value and the snapshot's time).
        caption: String,
        /// The contacts.
        frame: &'a Frame,
        /// Each contact's network.
        labels: &'a [Network],
        /// The bearing threshold (N).
        threshold: f64,
        /// The window shown.
        view: NetworkView,
    },
    /// The grains behind the intruder with the cavity shaded.
    Cavity {
        /// The panel's caption.
        caption: String,
        /// The grains.
        frame: &'a Frame,
        /// The cavity.
        mask: &'a CavityMask,
    },
}

/// Pixels of one panel of each kind: those of the single-run figures.
fn panel_size(p: &Panel) -> (u32, u32) {
    match p {
        Panel::Network { view, .. } => {
            let aspect = (view.y[1] - view.y[0]) / (view.x[1] - view.x[0]);
            (1300, (1000.0 * aspect + 100.0).round() as u32)
        }
        Panel::Cavity { .. } => (1000, 880),
    }
}

fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    cols: usize,
    panels: &[Panel],
) -> Draw
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let rows = panels.len().div_ceil(cols);
    for (area, p) in root.split_evenly((rows, cols)).into_iter().zip(panels) {
        match p {
            Panel::Network {
                caption,
                frame,
                labels,
                threshold,
                view,
            } => draw_network(area, caption, frame, labels, *threshold, *view)?,
            Panel::Cavity {
                caption,
                frame,
                mask,
            } => draw_cavity(area, frame, mask, caption)?,
        }
    }
    Ok(())
}

/// Writes `stem.png` and `stem.svg`: `panels` in rows of `cols`, each at the size of its
/// single-run figure. Nothing is written for no panels.
pub fn panels(stem: &Path, cols: usize, panels: &[Panel]) -> Result<(), OutputError> {
    let Some(first) = panels.first() else {
        return Ok(());
    };
    register_font();
    let cols = cols.clamp(1, panels.len());
    let rows = panels.len().div_ceil(cols);
    let (w, h) = panel_size(first);
    let size = (w * cols as u32, h * rows as u32);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let bitmap = BitMapBackend::new(&png, size).into_drawing_area();
    draw_panels(bitmap.clone(), cols, panels)
        .and_then(|()| present(&bitmap))
        .map_err(|e| OutputError::new(&png, e))?;
    let vector = SVGBackend::new(&svg, size).into_drawing_area();
    draw_panels(vector.clone(), cols, panels)
        .and_then(|()| present(&vector))
        .map_err(|e| OutputError::new(&svg, e))
}
