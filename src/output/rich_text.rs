//! Text with subscripts for the figures: the plotting crate draws plain strings only, so axis
//! descriptions and legends (`F_D,total`, `ΔS_k / d_g`) are laid out here run by run.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::figures::Draw;

/// A label split into plain runs and subscripts: `_` starts a subscript that runs over
/// letters, digits and inner commas, so `F_D,total` is F with the subscript "D,total" and
/// `Z_dis/Z_bear` two subscripted Z.
pub(crate) fn rich(text: &str) -> Vec<(String, bool)> {
    let chars: Vec<char> = text.chars().collect();
    let mut out: Vec<(String, bool)> = Vec::new();
    let mut plain = String::new();
    let mut k = 0;
    while k < chars.len() {
        if chars[k] == '_' && chars.get(k + 1).is_some_and(|c| c.is_alphanumeric()) {
            if !plain.is_empty() {
                out.push((std::mem::take(&mut plain), false));
            }
            let mut sub = String::new();
            k += 1;
            while let Some(&c) = chars.get(k) {
                let inner_comma = c == ',' && chars.get(k + 1).is_some_and(|n| n.is_alphanumeric());
                if !(c.is_alphanumeric() || inner_comma) {
                    break;
                }
                sub.push(c);
                k += 1;
            }
            out.push((sub, true));
        } else {
            plain.push(chars[k]);
            k += 1;
        }
    }
    if !plain.is_empty() {
        out.push((plain, false));
    }
    out
}

/// Width (px) of a rich label at font size `size`.
pub(crate) fn rich_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
) -> i32 {
    rich(text)
        .iter()
        .map(|(s, sub)| {
            let f =
                TextStyle::from(("sans-serif", if *sub { 0.72 * size } else { size }).into_font());
            area.estimate_text_size(s, &f).map_or(0, |(w, _)| w as i32)
        })
        .sum()
}

/// Draws a rich label with its top-left corner at `at` (pixels), or, `rotated`, reading upwards
/// with its start at `at` (for a y-axis description).
pub(crate) fn draw_rich<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    at: (i32, i32),
    size: f64,
    rotated: bool,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let (mut x, mut y) = at;
    for (s, sub) in rich(text) {
        let fsize = if sub { 0.72 * size } else { size };
        let drop = if sub { (0.45 * size) as i32 } else { 0 };
        let mut font = ("sans-serif", fsize).into_font();
        if rotated {
            font = font.transform(FontTransform::Rotate270);
        }
        let w = area
            .estimate_text_size(&s, &TextStyle::from(("sans-serif", fsize).into_font()))
            .map_or(0, |(w, _)| w as i32);
        if rotated {
            area.draw(&Text::new(s, (x + drop, y), font))?;
            y -= w;
        } else {
            area.draw(&Text::new(s, (x, y + drop), font))?;
            x += w;
        }
    }
    Ok(())
}

/// How a legend entry is marked.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Mark {
    Line { dashed: bool },
    Dot,
}

/// The axis descriptions (rich text) around a plotting area at `base` of size `dim` (pixels).
pub(crate) fn axis_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (base, dim): ((i32, i32), (u32, u32)),
    x_label: &str,
    y_label: &str,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let (w, h) = (dim.0 as i32, dim.1 as i32);
    let xw = rich_width(root, x_label, 15.0);
    draw_rich(
        root,
        x_label,
        (base.0 + (w - xw) / 2, base.1 + h + 28),
        15.0,
        false,
    )?;
    let yw = rich_width(root, y_label, 15.0);
    draw_rich(
        root,
        y_label,
        (base.0 - 72, base.1 + (h + yw) / 2),
        15.0,
        true,
    )
}

/// A legend box in the upper right corner of the plotting area, its labels in rich text.
pub(crate) fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (base, dim): ((i32, i32), (u32, u32)),
    entries: &[(RGBColor, Mark, &str)],
) -> Draw
where
    DB::ErrorType: 'static,
{
    let size = 13.0;
    let text_w = entries
        .iter()
        .map(|(_, _, l)| rich_width(root, l, size))
        .max()
        .unwrap_or(0);
    let (bw, bh) = (text_w + 48, 20 * entries.len() as i32 + 10);
    let x0 = base.0 + dim.0 as i32 - bw - 10;
    let y0 = base.1 + 10;
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + bw, y0 + bh)],
        WHITE.mix(0.85).filled(),
    ))?;
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + bw, y0 + bh)],
        BLACK.stroke_width(1),
    ))?;
    for (k, (c, mark, label)) in entries.iter().enumerate() {
        let y = y0 + 15 + 20 * k as i32;
        match mark {
            Mark::Line { dashed: false } => root.draw(&PathElement::new(
                vec![(x0 + 8, y), (x0 + 34, y)],
                c.stroke_width(2),
            ))?,
            Mark::Line { dashed: true } => {
                root.draw(&plotters::element::DashedPathElement::new(
                    vec![(x0 + 8, y), (x0 + 34, y)],
                    7,
                    4,
                    c.stroke_width(2),
                ))?
            }
            Mark::Dot => root.draw(&Circle::new((x0 + 21, y), 4, c.filled()))?,
        }
        draw_rich(root, label, (x0 + 42, y - 8), size, false)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::rich;

    #[test]
    fn subscripts_run_over_letters_digits_and_inner_commas() {
        let r = |t: &str| {
            rich(t)
                .into_iter()
                .map(|(s, sub)| format!("{}{s}", if sub { "_" } else { "" }))
                .collect::<Vec<_>>()
        };
        assert_eq!(r("F_D,total (N)"), ["F", "_D,total", " (N)"]);
        assert_eq!(r("Z_dis/Z_bear"), ["Z", "_dis", "/Z", "_bear"]);
        assert_eq!(r("F_D, contact"), ["F", "_D", ", contact"]);
        assert_eq!(r("ΔS_k / d_g"), ["ΔS", "_k", " / d", "_g"]);
        assert_eq!(r("no_ space"), ["no_ space"]);
    }
}
