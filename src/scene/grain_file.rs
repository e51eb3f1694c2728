//! Explicitly listed grains: one `[[grains.list]]` entry or one row of a grain CSV file.

use super::resolve::{check, positive};
use super::*;

pub(super) fn grain_init(
    field: &str,
    g: &raw::RawGrain,
    small_diameter: f64,
    thickness: f64,
) -> Result<GrainInit, SceneError> {
    let f = |name: &str, v: f64| check(&format!("{field}.{name}"), v, true, "must be finite");
    Ok(GrainInit {
        x: [f("x", g.x)?, f("y", g.y)?],
        v: [f("vx", g.vx.unwrap_or(0.0))?, f("vy", g.vy.unwrap_or(0.0))?],
        omega: f("omega", g.omega.unwrap_or(0.0))?,
        diameter: positive(
            &format!("{field}.diameter"),
            g.diameter.unwrap_or(small_diameter),
        )?,
        thickness: positive(
            &format!("{field}.thickness"),
            g.thickness.unwrap_or(thickness),
        )?,
        applied_force: [f("fx", g.fx.unwrap_or(0.0))?, f("fy", g.fy.unwrap_or(0.0))?],
    })
}

/// Reads grains from CSV: a header naming columns among x, y, vx, vy, omega, diameter,
/// thickness, fx, fy (x and y required).
pub(super) fn read_grain_csv(
    path: &PathBuf,
    small_diameter: f64,
    thickness: f64,
) -> Result<Vec<GrainInit>, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::File {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    const KNOWN: [&str; 9] = [
        "x",
        "y",
        "vx",
        "vy",
        "omega",
        "diameter",
        "thickness",
        "fx",
        "fy",
    ];
    for h in &header {
        if !KNOWN.contains(&h.as_str()) {
            return Err(invalid(
                "grains.csv",
                h,
                format!("unknown column; allowed {}", KNOWN.join(", ")),
            ));
        }
    }
    if !header.iter().any(|h| h == "x") || !header.iter().any(|h| h == "y") {
        return Err(invalid(
            "grains.csv",
            header.join(","),
            "the header must name columns x and y",
        ));
    }
    let mut out = Vec::new();
    for (row, line) in lines.enumerate() {
        let mut g = raw::RawGrain::default();
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            return Err(invalid(
                &format!("grains.csv row {}", row + 1),
                line,
                format!("expected {} columns", header.len()),
            ));
        }
        for (h, c) in header.iter().zip(cells) {
            let v: f64 = c.trim().parse().map_err(|_| {
                invalid(
                    &format!("grains.csv row {} column {h}", row + 1),
                    c,
                    "must be a number",
                )
            })?;
            match h.as_str() {
                "x" => g.x = v,
                "y" => g.y = v,
                "vx" => g.vx = Some(v),
                "vy" => g.vy = Some(v),
                "omega" => g.omega = Some(v),
                "diameter" => g.diameter = Some(v),
                "thickness" => g.thickness = Some(v),
                "fx" => g.fx = Some(v),
                _ => g.fy = Some(v),
            }
        }
        out.push(grain_init(
            &format!("grains.csv row {}", row + 1),
            &g,
            small_diameter,
            thickness,
        )?);
    }
    Ok(out)
}
