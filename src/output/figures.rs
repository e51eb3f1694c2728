//! The paper's single-run figures as PNG and SVG (plotters with an embedded DejaVu Sans, so no
//! system fonts are needed): F_D(t) (Fig. 2a), ρ(t) and Z(t) of the whole system (Fig. 3), of
//! the bearing and dissipative networks (Fig. 4), by region (Figs. 5, 6), and the force network
//! around the intruder (Fig. 1c).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::OutputError;
use super::rich_text::{Mark, axis_labels, legend};
use crate::analysis::fabric::{Body, Frame, Network};

/// What a drawing function returns: plotters' error, given its file by the caller.
pub(crate) type Draw = Result<(), Box<dyn std::error::Error + Send + Sync>>;

static FONT: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");

pub(super) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A named line.
pub struct Line {
    /// Legend label.
    pub label: String,
    /// (x, y) points; non-finite y are skipped.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed: a reference value (the paper's, or a mean) rather than a measurement.
    pub dashed: bool,
    /// Its colour: the palette's next by default, or that of the line it refers to.
    pub tone: Tone,
}

/// The colour of a [`Line`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tone {
    /// The palette's colour for the line's position.
    Auto,
    /// The palette's colour of the `k`-th line (to pair a reference with its measurement).
    Like(usize),
    /// Black (the paper's values where no measured line is their counterpart).
    Black,
}

impl Line {
    /// A measured line.
    pub fn new(label: String, points: Vec<(f64, f64)>) -> Self {
        Line {
            label,
            points,
            dashed: false,
            tone: Tone::Auto,
        }
    }

    /// A dashed horizontal reference at `y` over `x` (a value the paper reports, say).
    pub fn reference(label: String, x: [f64; 2], y: f64) -> Self {
        Line {
            label,
            points: vec![(x[0], y), (x[1], y)],
            dashed: true,
            tone: Tone::Black,
        }
    }

    /// The same line in the colour of the `k`-th line of its chart.
    pub fn like(self, k: usize) -> Self {
        Line {
            tone: Tone::Like(k),
            ..self
        }
    }
}

const COLOURS: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];

fn draw_lines<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
) -> Draw
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let pts = lines
        .iter()
        .flat_map(|l| l.points.iter())
        .filter(|p| p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    // No finite points, or a flat line: a unit range keeps the axes drawable.
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        (x0, x1) = if x0.is_finite() {
            (x0, x0 + 1.0)
        } else {
            (0.0, 1.0)
        };
    }
    if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
        (y0, y1) = if y0.is_finite() {
            (y0, y0 + 1.0)
        } else {
            (0.0, 1.0)
        };
    }
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .draw()?;
    let area = pixel_bounds(chart.plotting_area());
    axis_labels(&root, area, x_label, y_label)?;
    let mut entries = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        let c = match l.tone {
            Tone::Auto => COLOURS[k % COLOURS.len()],
            Tone::Like(j) => COLOURS[j % COLOURS.len()],
            Tone::Black => BLACK,
        };
        let points = l.points.iter().copied().filter(|p| p.1.is_finite());
        if l.dashed {
            chart.draw_series(DashedLineSeries::new(points, 10, 6, c.stroke_width(2)))?;
        } else {
            chart.draw_series(LineSeries::new(points, c.stroke_width(2)))?;
        }
        entries.push((c, Mark::Line { dashed: l.dashed }, l.label.as_str()));
    }
    if lines.len() > 1 {
        legend(&root, area, &entries)?;
    }
    root.present()?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg` with a line chart.
pub fn line_chart(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
) -> Result<(), OutputError> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw_lines(
        BitMapBackend::new(&png, (900, 540)).into_drawing_area(),
        title,
        x_label,
        y_label,
        lines,
    )
    .map_err(|e| OutputError::new(&png, e))?;
    draw_lines(
        SVGBackend::new(&svg, (900, 540)).into_drawing_area(),
        title,
        x_label,
        y_label,
        lines,
    )
    .map_err(|e| OutputError::new(&svg, e))
}

/// What a network figure frames: the window (m), the walls' half-widths and the ROI, if any.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetworkView {
    /// x range shown (m).
    pub x: [f64; 2],
    /// y range shown (m).
    pub y: [f64; 2],
    /// Wall half-widths (m): the walls are drawn.
    pub walls: Option<[f64; 2]>,
    /// The ROI's x and y ranges (m): drawn dashed.
    pub roi: Option<[[f64; 2]; 2]>,
}

/// Line width (px) of a contact carrying |F| = `ratio` × ⟨F⟩: √ratio × 2, from 1 to 8.
fn force_width(ratio: f64) -> u32 {
    (ratio.sqrt() * 2.0).clamp(1.0, 8.0) as u32
}

/// Draws the network into `root` without presenting it (the caller presents the whole
/// drawing, which for a bitmap writes the file).
pub(super) fn draw_network<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    caption: &str,
    frame: &Frame,
    labels: &[Network],
    threshold: f64,
    view: NetworkView,
) -> Draw
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    // The plot on the left, its key in a column of its own on the right (never over grains).
    let (w_root, _) = root.dim_in_pixel();
    let (plot, key) = root.split_horizontally(w_root.saturating_sub(250));
    let mm = |r: [f64; 2]| [r[0] * 1e3, r[1] * 1e3];
    let (vx, vy) = (mm(view.x), mm(view.y));
    let mut chart = ChartBuilder::on(&plot)
        .caption(caption, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(vx[0]..vx[1], vy[0]..vy[1])?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .label_style(("sans-serif", 14))
        .draw()?;
    let (w, _) = chart.plotting_area().dim_in_pixel();
    let px_per_mm = f64::from(w) / (vx[1] - vx[0]);
    let inside = |p: [f64; 2]| {
        (vx[0]..=vx[1]).contains(&(p[0] * 1e3)) && (vy[0]..=vy[1]).contains(&(p[1] * 1e3))
    };
    let grey = RGBColor(190, 190, 190);
    chart.draw_series(
        frame
            .x
            .iter()
            .zip(&frame.radius)
            .filter(|(p, _)| inside(**p))
            .map(|(p, r)| {
                Circle::new(
                    (p[0] * 1e3, p[1] * 1e3),
                    ((r * 1e3 * px_per_mm) as i32).max(1),
                    grey.stroke_width(1),
                )
            }),
    )?;
    chart.draw_series(std::iter::once(Circle::new(
        (frame.intruder[0] * 1e3, frame.intruder[1] * 1e3),
        (frame.intruder_radius * 1e3 * px_per_mm) as i32,
        RGBColor(90, 90, 90).filled(),
    )))?;
    let scale = if threshold > 0.0 {
        1.0 / threshold
    } else {
        1.0
    };
    let bearing = RGBColor(20, 20, 20);
    let dissipative = RGBColor(214, 39, 40);
    let blue = RGBColor(31, 119, 180);
    for net in [Network::Dissipative, Network::Bearing] {
        let colour = if net == Network::Bearing {
            bearing
        } else {
            dissipative
        };
        let segments = frame.contacts.iter().zip(labels).filter_map(|(c, l)| {
            if (*l == Network::Bearing) != (net == Network::Bearing) {
                return None;
            }
            let a = frame.x[c.i as usize];
            let b = match c.partner {
                Body::Grain(j) => frame.x[j as usize],
                Body::Intruder => frame.intruder,
                Body::Wall(_) => return None,
            };
            if !inside(a) && !inside(b) {
                return None;
            }
            Some(PathElement::new(
                vec![(a[0] * 1e3, a[1] * 1e3), (b[0] * 1e3, b[1] * 1e3)],
                colour.stroke_width(force_width(c.magnitude() * scale)),
            ))
        });
        chart.draw_series(segments)?;
    }
    if let Some(h) = view.walls {
        let (hx, hy) = (h[0] * 1e3, h[1] * 1e3);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(-hx, -hy), (hx, hy)],
            BLACK.stroke_width(4),
        )))?;
    }
    if let Some(r) = view.roi {
        let (x, y) = (mm(r[0]), mm(r[1]));
        chart.draw_series(std::iter::once(plotters::element::DashedPathElement::new(
            vec![
                (x[0], y[0]),
                (x[1], y[0]),
                (x[1], y[1]),
                (x[0], y[1]),
                (x[0], y[0]),
            ],
            10,
            6,
            blue.stroke_width(2),
        )))?;
    }
    // The key: what each line is, and the width of a contact at 1, 4 and 16 mean forces.
    let font = ("sans-serif", 15).into_font();
    let mut y = 70;
    let mut entry = |style: ShapeStyle, dashed: bool, label: &str| -> Draw {
        let line = vec![(12, y), (48, y)];
        if dashed {
            key.draw(&plotters::element::DashedPathElement::new(
                line, 8, 5, style,
            ))?;
        } else {
            key.draw(&PathElement::new(line, style))?;
        }
        key.draw(&Text::new(label.to_string(), (58, y - 8), font.clone()))?;
        y += 30;
        Ok(())
    };
    entry(bearing.stroke_width(3), false, "bearing: |F| > ⟨F⟩")?;
    entry(dissipative.stroke_width(3), false, "dissipative: |F| ≤ ⟨F⟩")?;
    for ratio in [1.0, 4.0, 16.0] {
        entry(
            BLACK.stroke_width(force_width(ratio)),
            false,
            &format!("|F| = {ratio} ⟨F⟩"),
        )?;
    }
    if view.walls.is_some() {
        entry(BLACK.stroke_width(4), false, "walls")?;
    }
    if view.roi.is_some() {
        entry(blue.stroke_width(2), true, "ROI")?;
    }
    key.draw(&Text::new(
        format!("⟨F⟩ = {:.2} mN", threshold * 1e3),
        (12, y),
        font.clone(),
    ))?;
    key.draw(&Text::new(
        "(the bearing threshold: the".to_string(),
        (12, y + 22),
        font.clone(),
    ))?;
    key.draw(&Text::new(
        "mean contact force, this frame)".to_string(),
        (12, y + 44),
        font,
    ))?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg`: the contact network in `view` (the cell, its walls and
/// ROI), bearing contacts black and dissipative red, line width growing with |F|/f̄, with
/// axes in mm and a key.
pub fn network(
    stem: &Path,
    frame: &Frame,
    labels: &[Network],
    threshold: f64,
    view: NetworkView,
) -> Result<(), OutputError> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let aspect = (view.y[1] - view.y[0]) / (view.x[1] - view.x[0]);
    let size = (1300, (1000.0 * aspect + 100.0).round() as u32);
    let caption = format!("Fig. 1(c): force network at t = {:.2} s", frame.t);
    let bitmap = BitMapBackend::new(&png, size).into_drawing_area();
    draw_network(bitmap.clone(), &caption, frame, labels, threshold, view)
        .and_then(|()| present(&bitmap))
        .map_err(|e| OutputError::new(&png, e))?;
    let vector = SVGBackend::new(&svg, size).into_drawing_area();
    draw_network(vector.clone(), &caption, frame, labels, threshold, view)
        .and_then(|()| present(&vector))
        .map_err(|e| OutputError::new(&svg, e))
}

/// Presents a drawing (for a bitmap: writes the file), once everything is drawn into it.
pub(super) fn present<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    root.present()?;
    Ok(())
}

/// A named series of points with error bars: (x, y, ±err); a NaN err draws no bar.
pub struct ErrorSeries {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64, f64)>,
    /// Whether a line joins the points (not for values known only where they are drawn, such
    /// as a paper's stated figures at a few points of a curve).
    pub joined: bool,
}

/// Data range of the finite values, widened to a unit range when flat or empty.
fn finite_range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return if lo.is_finite() {
            (lo - 0.5, lo + 0.5)
        } else {
            (0.0, 1.0)
        };
    }
    (lo, hi)
}

/// Tick label of an axis drawn in log10 space: the value itself, to three significant digits
/// (the ticks fall at arbitrary values, 398.1072… is noise).
fn log_tick(v: &f64) -> String {
    let x = 10f64.powf(*v);
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = 3 - 1 - x.abs().log10().floor() as i32;
    let rounded = if digits >= 0 {
        let m = 10f64.powi(digits);
        (x * m).round() / m
    } else {
        let m = 10f64.powi(-digits);
        (x / m).round() * m
    };
    if (1e-3..1e6).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{x:.2e}")
    }
}

fn draw_points<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    labels: (&str, &str),
    series: &[ErrorSeries],
    log_x: bool,
    annotations: &[(f64, f64, String)],
) -> Draw
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let tx = |x: f64| if log_x { x.log10() } else { x };
    let all = || series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = finite_range(all().map(|p| tx(p.0)));
    let (y0, y1) = finite_range(all().flat_map(|p| {
        let e = if p.2.is_finite() { p.2 } else { 0.0 };
        [p.1 - e, p.1 + e]
    }));
    let (px, py) = (0.06 * (x1 - x0), 0.08 * (y1 - y0));
    // Room above the data for the legend (top right, ≈ 7 % of the plot's height an entry),
    // so that it covers no point.
    let legend_room = if series.len() > 1 {
        0.07 * series.len() as f64 * (y1 - y0)
    } else {
        0.0
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py + legend_room))?;
    let plain = |v: &f64| format!("{}", (v * 1e4).round() / 1e4);
    chart
        .configure_mesh()
        .x_label_formatter(if log_x { &log_tick } else { &plain })
        .label_style(("sans-serif", 14))
        .draw()?;
    let area = pixel_bounds(chart.plotting_area());
    axis_labels(&root, area, labels.0, labels.1)?;
    let mut entries = Vec::new();
    for (k, s) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let pts: Vec<(f64, f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite() && (!log_x || p.0 > 0.0))
            .map(|p| (tx(p.0), p.1, p.2))
            .collect();
        if s.joined {
            chart.draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, p.1)),
                c.stroke_width(1),
            ))?;
        }
        entries.push((c, Mark::Dot, s.label.as_str()));
        chart.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 4, c.filled())))?;
        chart.draw_series(
            pts.iter()
                .filter(|p| p.2.is_finite() && p.2 > 0.0)
                .map(|p| {
                    ErrorBar::new_vertical(p.0, p.1 - p.2, p.1, p.1 + p.2, c.stroke_width(1), 8)
                }),
        )?;
    }
    chart.draw_series(
        annotations
            .iter()
            .map(|(x, y, t)| Text::new(t.clone(), (tx(*x), *y), ("sans-serif", 12).into_font())),
    )?;
    if series.len() > 1 {
        legend(&root, area, &entries)?;
    }
    root.present()?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg`: points with error bars against x (log-scaled if `log_x`,
/// the ticks still showing x), with optional text annotations at (x, y).
pub fn points_chart(
    stem: &Path,
    title: &str,
    labels: (&str, &str),
    series: &[ErrorSeries],
    log_x: bool,
    annotations: &[(f64, f64, String)],
) -> Result<(), OutputError> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw_points(
        BitMapBackend::new(&png, (900, 560)).into_drawing_area(),
        title,
        labels,
        series,
        log_x,
        annotations,
    )
    .map_err(|e| OutputError::new(&png, e))?;
    draw_points(
        SVGBackend::new(&svg, (900, 560)).into_drawing_area(),
        title,
        labels,
        series,
        log_x,
        annotations,
    )
    .map_err(|e| OutputError::new(&svg, e))
}

/// Draws the cavity view into `root` without presenting it.
pub(super) fn draw_cavity<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    frame: &Frame,
    mask: &crate::analysis::reach::CavityMask,
    title: &str,
) -> Draw
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (cx, cy) = (frame.intruder[0], frame.intruder[1]);
    let (title_area, area) = root.split_vertically(36);
    title_area.draw(&Text::new(
        title.to_string(),
        (10, 8),
        ("sans-serif", 18).into_font(),
    ))?;
    // Equal scales on both axes, so that grains are circles of their true size: the y range
    // follows from the plotting area's aspect.
    let (margin, x_labels, y_labels) = (10u32, 36u32, 56u32);
    let (w, h) = area.dim_in_pixel();
    let (pw, ph) = (
        f64::from(w - y_labels - 2 * margin),
        f64::from(h - x_labels - 2 * margin),
    );
    // The cavity window (behind the intruder) plus a little in front of it.
    let x0 = mask.origin[0];
    let x1 = cx + 4.0 * frame.intruder_radius;
    let half_y = 0.5 * (x1 - x0) * ph / pw;
    let (y0, y1) = (cy - half_y, cy + half_y);
    let mut chart = ChartBuilder::on(&area)
        .margin(margin)
        .x_label_area_size(x_labels)
        .y_label_area_size(y_labels)
        .build_cartesian_2d(x0 * 1e3..x1 * 1e3, y0 * 1e3..y1 * 1e3)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .label_style(("sans-serif", 13))
        .draw()?;
    let p = mask.pixel * 1e3;
    chart.draw_series((0..mask.ny).flat_map(|iy| {
        (0..mask.nx)
            .filter(move |ix| mask.void[iy * mask.nx + ix])
            .map(move |ix| {
                let a = (
                    mask.origin[0] * 1e3 + ix as f64 * p,
                    mask.origin[1] * 1e3 + iy as f64 * p,
                );
                Rectangle::new([a, (a.0 + p, a.1 + p)], RGBColor(90, 160, 230).filled())
            })
    }))?;
    let px_per_m = pw / (x1 - x0);
    chart.draw_series(
        frame
            .x
            .iter()
            .zip(&frame.radius)
            .filter(|(q, r)| {
                q[0] + **r > x0 && q[0] - **r < x1 && q[1] + **r > y0 && q[1] - **r < y1
            })
            .map(|(q, r)| {
                Circle::new(
                    (q[0] * 1e3, q[1] * 1e3),
                    ((r * px_per_m) as i32).max(1),
                    RGBColor(60, 60, 60).stroke_width(1),
                )
            }),
    )?;
    chart.draw_series(std::iter::once(Circle::new(
        (cx * 1e3, cy * 1e3),
        (frame.intruder_radius * px_per_m) as i32,
        RGBColor(150, 150, 150).filled(),
    )))?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg`: the grains behind the intruder with the cavity of
/// `mask` shaded (Fig. 1d's view of one run).
pub fn cavity(
    stem: &Path,
    frame: &Frame,
    mask: &crate::analysis::reach::CavityMask,
    title: &str,
) -> Result<(), OutputError> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let bitmap = BitMapBackend::new(&png, (1000, 880)).into_drawing_area();
    draw_cavity(bitmap.clone(), frame, mask, title)
        .and_then(|()| present(&bitmap))
        .map_err(|e| OutputError::new(&png, e))?;
    let vector = SVGBackend::new(&svg, (1000, 880)).into_drawing_area();
    draw_cavity(vector.clone(), frame, mask, title)
        .and_then(|()| present(&vector))
        .map_err(|e| OutputError::new(&svg, e))
}

/// The top-left corner and the size (pixels) of a chart's plotting area: where the rich-text
/// axis descriptions and legend ([`super::rich_text`]) are placed.
fn pixel_bounds<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
) -> ((i32, i32), (u32, u32)) {
    (area.get_base_pixel(), area.dim_in_pixel())
}
