//! The reach of the bearing network from the intruder (paper §IV C, Fig. 11a; docs/PHYSICS.md §7.7)
//! and the cavity behind it (Fig. 1d, 12; §7.8).

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::fabric::{Body, Frame, Network};

/// Grains connected to the intruder through contacts labelled `Bearing`, in BFS order.
pub fn bearing_component(frame: &Frame, labels: &[Network]) -> Vec<u32> {
    let n = frame.x.len();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut seeds = Vec::new();
    for (c, l) in frame.contacts.iter().zip(labels) {
        if *l != Network::Bearing {
            continue;
        }
        match c.partner {
            Body::Grain(j) => {
                adj[c.i as usize].push(j);
                adj[j as usize].push(c.i);
            }
            Body::Intruder => seeds.push(c.i),
            Body::Wall(_) => {}
        }
    }
    let mut seen = vec![false; n];
    let mut order = Vec::new();
    let mut queue: VecDeque<u32> = VecDeque::new();
    seeds.sort_unstable();
    for s in seeds {
        if !seen[s as usize] {
            seen[s as usize] = true;
            queue.push_back(s);
        }
    }
    while let Some(g) = queue.pop_front() {
        order.push(g);
        for &h in &adj[g as usize] {
            if !seen[h as usize] {
                seen[h as usize] = true;
                queue.push_back(h);
            }
        }
    }
    order
}

/// L(t): the largest distance from the intruder centre to a grain centre of the bearing
/// component attached to the intruder (0 if none); with `to_far_edge` the grain's radius is
/// added.
pub fn chain_reach(frame: &Frame, labels: &[Network], to_far_edge: bool) -> f64 {
    bearing_component(frame, labels)
        .into_iter()
        .map(|g| {
            let p = frame.x[g as usize];
            let d =
                ((p[0] - frame.intruder[0]).powi(2) + (p[1] - frame.intruder[1]).powi(2)).sqrt();
            if to_far_edge {
                d + frame.radius[g as usize]
            } else {
                d
            }
        })
        .fold(0.0, f64::max)
}

/// The largest L the cell allows an intruder centred at `intruder`: the distance to the
/// farthest place a grain centre can be, the cell's farthest corner inset by `radius` (the
/// smallest grain radius) along both axes; `half` is the cell's half-lengths (m). A bearing
/// component that spans the whole cell has an L close to this; where the window mean of L
/// meets the window mean of this bound, ⟨L⟩ measures the cell, not the chains
/// (docs/PHYSICS.md §7.7).
pub fn cell_reach(half: [f64; 2], intruder: [f64; 2], radius: f64) -> f64 {
    let dx = intruder[0].abs() + (half[0] - radius);
    let dy = intruder[1].abs() + (half[1] - radius);
    dx.hypot(dy)
}

/// Settings of the cavity measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CavityParams {
    /// Probe radius r_o (m).
    pub probe: f64,
    /// Raster pixel (m).
    pub pixel: f64,
    /// How far behind the intruder centre the window reaches (m).
    pub behind: f64,
    /// Half-height of the window (m).
    pub half_height: f64,
}

impl Default for CavityParams {
    fn default() -> Self {
        CavityParams {
            probe: 1.0e-3,
            pixel: 0.25e-3,
            behind: 0.100,
            half_height: 0.050,
        }
    }
}

/// The cavity behind the intruder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cavity {
    /// Area (m²).
    pub area: f64,
    /// Area over the intruder's area π R_I².
    pub area_ratio: f64,
    /// Length: the furthest cavity point behind the intruder's rear edge (m).
    pub length: f64,
    /// Width: the y extent (m).
    pub width: f64,
}

/// The cavity as a raster: `void[iy * nx + ix]` for the pixel centred at
/// (x0 + (ix + ½) pixel, y0 + (iy + ½) pixel), the intruder's own disk excluded.
#[derive(Debug, Clone, PartialEq)]
pub struct CavityMask {
    /// Lower-left corner of the window (m).
    pub origin: [f64; 2],
    /// Pixel side (m).
    pub pixel: f64,
    /// Pixels along x.
    pub nx: usize,
    /// Pixels along y.
    pub ny: usize,
    /// Cavity pixels.
    pub void: Vec<bool>,
}

/// The cavity by the probe method (docs/PHYSICS.md §7.8): pixels where a disk of radius r_o fits
/// between the grains, connected (8-neighbours) to the rear half of the intruder, then dilated
/// by r_o to restore the void (the morphological opening of the free space). The intruder
/// moves along +x, so "behind" is −x. `walls` are the cell half-widths, if any.
pub fn cavity(frame: &Frame, walls: Option<[f64; 2]>, p: &CavityParams) -> Cavity {
    cavity_of(frame, &cavity_mask(frame, walls, p))
}

/// Area, length and width of a cavity raster.
pub fn cavity_of(frame: &Frame, m: &CavityMask) -> Cavity {
    let xi = frame.intruder;
    let ri = frame.intruder_radius;
    let (mut count, mut xmin, mut ylo, mut yhi) =
        (0usize, f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for iy in 0..m.ny {
        for ix in 0..m.nx {
            if !m.void[iy * m.nx + ix] {
                continue;
            }
            let q = [
                m.origin[0] + (ix as f64 + 0.5) * m.pixel,
                m.origin[1] + (iy as f64 + 0.5) * m.pixel,
            ];
            count += 1;
            xmin = xmin.min(q[0]);
            ylo = ylo.min(q[1]);
            yhi = yhi.max(q[1]);
        }
    }
    let area = count as f64 * m.pixel * m.pixel;
    Cavity {
        area,
        area_ratio: area / (std::f64::consts::PI * ri * ri),
        length: if count > 0 {
            (xi[0] - ri - xmin + 0.5 * m.pixel).max(0.0)
        } else {
            0.0
        },
        width: if count > 0 { yhi - ylo + m.pixel } else { 0.0 },
    }
}

/// The cavity raster of [`cavity`].
pub fn cavity_mask(frame: &Frame, walls: Option<[f64; 2]>, p: &CavityParams) -> CavityMask {
    let xi = frame.intruder;
    let ri = frame.intruder_radius;
    let mut x0 = xi[0] - p.behind;
    let mut x1 = xi[0];
    let mut y0 = xi[1] - p.half_height;
    let mut y1 = xi[1] + p.half_height;
    if let Some(h) = walls {
        x0 = x0.max(-h[0]);
        x1 = x1.min(h[0]);
        y0 = y0.max(-h[1]);
        y1 = y1.min(h[1]);
    }
    let nx = ((x1 - x0) / p.pixel).ceil().max(1.0) as usize;
    let ny = ((y1 - y0) / p.pixel).ceil().max(1.0) as usize;
    let centre = |ix: usize, iy: usize| {
        [
            x0 + (ix as f64 + 0.5) * p.pixel,
            y0 + (iy as f64 + 0.5) * p.pixel,
        ]
    };
    // Probe-free pixels: blocked by every disk grown by r_o.
    let mut free = vec![true; nx * ny];
    let mut block = |c: [f64; 2], r: f64| {
        let rr = r + p.probe;
        let ix0 = (((c[0] - rr - x0) / p.pixel).floor().max(0.0)) as usize;
        let iy0 = (((c[1] - rr - y0) / p.pixel).floor().max(0.0)) as usize;
        let ix1 = (((c[0] + rr - x0) / p.pixel).ceil()).min(nx as f64) as usize;
        let iy1 = (((c[1] + rr - y0) / p.pixel).ceil()).min(ny as f64) as usize;
        for iy in iy0..iy1 {
            for ix in ix0..ix1 {
                let q = centre(ix, iy);
                if (q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2) < rr * rr {
                    free[iy * nx + ix] = false;
                }
            }
        }
    };
    for (g, c) in frame.x.iter().enumerate() {
        if c[0] + frame.radius[g] + p.probe >= x0 && c[0] - frame.radius[g] - p.probe <= x1 {
            block(*c, frame.radius[g]);
        }
    }
    block(xi, ri);
    if let Some(h) = walls {
        for iy in 0..ny {
            for ix in 0..nx {
                let q = centre(ix, iy);
                if h[0] - q[0].abs() < p.probe || h[1] - q[1].abs() < p.probe {
                    free[iy * nx + ix] = false;
                }
            }
        }
    }
    // Seeds: free pixels touching the rear half of the circle |q − x_I| = R_I + r_o.
    let ring = ri + p.probe;
    let mut inside = vec![false; nx * ny];
    let mut queue = VecDeque::new();
    for iy in 0..ny {
        for ix in 0..nx {
            let k = iy * nx + ix;
            let q = centre(ix, iy);
            let d = ((q[0] - xi[0]).powi(2) + (q[1] - xi[1]).powi(2)).sqrt();
            if free[k] && q[0] < xi[0] && d < ring + 1.5 * p.pixel {
                inside[k] = true;
                queue.push_back((ix, iy));
            }
        }
    }
    while let Some((ix, iy)) = queue.pop_front() {
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let (jx, jy) = (ix as i64 + dx, iy as i64 + dy);
                if jx < 0 || jy < 0 || jx >= nx as i64 || jy >= ny as i64 {
                    continue;
                }
                let k = jy as usize * nx + jx as usize;
                if free[k] && !inside[k] {
                    inside[k] = true;
                    queue.push_back((jx as usize, jy as usize));
                }
            }
        }
    }
    // Dilate by r_o: every pixel within r_o of a cavity probe centre, outside the intruder.
    let reach = (p.probe / p.pixel).ceil() as i64;
    let mut void = vec![false; nx * ny];
    for iy in 0..ny {
        for ix in 0..nx {
            if !inside[iy * nx + ix] {
                continue;
            }
            let q = centre(ix, iy);
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let (jx, jy) = (ix as i64 + dx, iy as i64 + dy);
                    if jx < 0 || jy < 0 || jx >= nx as i64 || jy >= ny as i64 {
                        continue;
                    }
                    let s = centre(jx as usize, jy as usize);
                    if (s[0] - q[0]).powi(2) + (s[1] - q[1]).powi(2) <= p.probe * p.probe {
                        void[jy as usize * nx + jx as usize] = true;
                    }
                }
            }
        }
    }
    // The intruder's own disk is not cavity.
    for iy in 0..ny {
        for ix in 0..nx {
            let q = centre(ix, iy);
            if (q[0] - xi[0]).powi(2) + (q[1] - xi[1]).powi(2) < ri * ri {
                void[iy * nx + ix] = false;
            }
        }
    }
    CavityMask {
        origin: [x0, y0],
        pixel: p.pixel,
        nx,
        ny,
        void,
    }
}
