//! Contact networks and their fabric (paper §IV B, Eq. 6; docs/PHYSICS.md §7.3–7.6).
//!
//! A [`Frame`] is one instant: grain centres and radii, the intruder, and every touching contact
//! with its force. [`split`] divides the pair contacts into the bearing (|F| above the
//! instantaneous mean) and dissipative networks (Radjai et al. 1998), and [`fabric`] computes
//! the fabric tensor R of a contact set in a region, with Z = tr R and ρ = R₁ − R₂.

use nalgebra::{Matrix2, SymmetricEigen};
use serde::{Deserialize, Serialize};

/// The other body of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Body {
    /// A grain (its id).
    Grain(u32),
    /// The intruder.
    Intruder,
    /// A lateral wall (0 left, 1 right, 2 bottom, 3 top).
    Wall(u8),
}

/// One touching contact of a frame. `force` is the force on grain `i`; `n` the unit normal
/// from the partner to `i`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrameContact {
    /// Grain.
    pub i: u32,
    /// Partner.
    pub partner: Body,
    /// Unit normal from the partner to i.
    pub n: [f64; 2],
    /// Total contact force on i (N).
    pub force: [f64; 2],
}

impl FrameContact {
    /// |F_ij| (N).
    pub fn magnitude(&self) -> f64 {
        (self.force[0] * self.force[0] + self.force[1] * self.force[1]).sqrt()
    }

    /// Normal component F_n = F·n (N).
    pub fn normal(&self) -> f64 {
        self.force[0] * self.n[0] + self.force[1] * self.n[1]
    }

    /// Whether the partner is a wall.
    pub fn with_wall(&self) -> bool {
        matches!(self.partner, Body::Wall(_))
    }
}

/// One instant of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Time (s).
    pub t: f64,
    /// Grain centres (m).
    pub x: Vec<[f64; 2]>,
    /// Grain radii (m).
    pub radius: Vec<f64>,
    /// Intruder centre (m).
    pub intruder: [f64; 2],
    /// Intruder radius (m).
    pub intruder_radius: f64,
    /// Touching contacts.
    pub contacts: Vec<FrameContact>,
}

/// Which force measure splits the networks, against its mean over which contacts (docs/PHYSICS.md
/// §9 item 11; DECISIONS.md D23 chose the default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SplitMeasure {
    /// |F_ij|, the total force, against its mean over the whole cell's pair contacts.
    Total,
    /// The normal component F_n (Radjai's original).
    Normal,
    /// |F_ij| against the mean over the ROI's pair contacts only (those whose grain lies in
    /// the ROI), so that the weak far field does not lower the threshold (default, D23).
    TotalRoi,
    /// F_n against the mean F_n over the ROI's pair contacts.
    NormalRoi,
}

impl SplitMeasure {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SplitMeasure::Total => "total",
            SplitMeasure::Normal => "normal",
            SplitMeasure::TotalRoi => "total-roi",
            SplitMeasure::NormalRoi => "normal-roi",
        }
    }

    /// All measures, for parsing.
    pub const ALL: [SplitMeasure; 4] = [
        SplitMeasure::Total,
        SplitMeasure::Normal,
        SplitMeasure::TotalRoi,
        SplitMeasure::NormalRoi,
    ];
}

/// Network membership of each contact of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Network {
    /// |F| above the mean.
    Bearing,
    /// |F| at or below the mean.
    Dissipative,
    /// A wall contact: in neither network (docs/PHYSICS.md §7.4).
    Wall,
}

/// Splits the contacts of `frame` by the mean force over all pair contacts (grain–grain and
/// grain–intruder) of the whole domain at this instant, or of the `roi` only for the `*-roi`
/// measures; returns the labels and the threshold.
pub fn split(frame: &Frame, measure: SplitMeasure, roi: &Region) -> (Vec<Network>, f64) {
    let value = |c: &FrameContact| match measure {
        SplitMeasure::Total | SplitMeasure::TotalRoi => c.magnitude(),
        SplitMeasure::Normal | SplitMeasure::NormalRoi => c.normal(),
    };
    let local = matches!(measure, SplitMeasure::TotalRoi | SplitMeasure::NormalRoi);
    let pairs: Vec<f64> = frame
        .contacts
        .iter()
        .filter(|c| !c.with_wall())
        .filter(|c| !local || roi.contains(frame.x[c.i as usize]))
        .map(value)
        .collect();
    let mean = if pairs.is_empty() {
        0.0
    } else {
        pairs.iter().sum::<f64>() / pairs.len() as f64
    };
    let labels = frame
        .contacts
        .iter()
        .map(|c| {
            if c.with_wall() {
                Network::Wall
            } else if value(c) > mean {
                Network::Bearing
            } else {
                Network::Dissipative
            }
        })
        .collect();
    (labels, mean)
}

/// A region of the cell: grains count in it by their centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Name (`all`, `roi`, `I` … `IX`).
    pub name: &'static str,
    /// x range (m).
    pub x: [f64; 2],
    /// y range (m).
    pub y: [f64; 2],
}

impl Region {
    /// Whether a centre lies in the region (closed ranges).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= self.x[0] && p[0] <= self.x[1] && p[1] >= self.y[0] && p[1] <= self.y[1]
    }
}

/// The whole cell, the ROI (central 40 % each way) and the nine regions of Fig. 1(b), numbered
/// row-major from the top left (I, II, III along +y's top row; IV–VI middle; VII–IX bottom;
/// docs/PHYSICS.md §7.6).
pub fn regions(lx: f64, ly: f64) -> Vec<Region> {
    const NAMES: [&str; 9] = ["I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX"];
    let (hx, hy) = (0.5 * lx, 0.5 * ly);
    let mut out = vec![
        Region {
            name: "all",
            x: [-hx, hx],
            y: [-hy, hy],
        },
        Region {
            name: "roi",
            x: [-0.4 * hx, 0.4 * hx],
            y: [-0.4 * hy, 0.4 * hy],
        },
    ];
    for (k, name) in NAMES.iter().enumerate() {
        let (row, col) = (k / 3, k % 3);
        let x0 = -hx + col as f64 * lx / 3.0;
        let y1 = hy - row as f64 * ly / 3.0;
        out.push(Region {
            name,
            x: [x0, x0 + lx / 3.0],
            y: [y1 - ly / 3.0, y1],
        });
    }
    out
}

/// The fabric of one contact set in one region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fabric {
    /// Non-rattlers: grains in the region with at least two contacts of the set.
    pub n: u32,
    /// Z = R₁ + R₂ = tr R, mean contacts per non-rattler.
    pub z: f64,
    /// ρ = R₁ − R₂ (not divided by Z).
    pub rho: f64,
    /// Principal direction of R, ½ atan2(2R_xy, R_xx − R_yy) (rad).
    pub angle: f64,
    /// R_xx, R_xy, R_yy.
    pub tensor: [f64; 3],
}

/// Fabric of the contacts selected by `member` in `region` (paper Eq. 6): grains with centre
/// in the region and at least two selected contacts (walls excluded unless `member` selects
/// them) are the non-rattlers; each selected contact counts once from each of its grains that
/// is a non-rattler. NaN values when there are none.
pub fn fabric(frame: &Frame, member: &dyn Fn(usize) -> bool, region: &Region) -> Fabric {
    let n_grains = frame.x.len();
    let mut count = vec![0u32; n_grains];
    for (k, c) in frame.contacts.iter().enumerate() {
        if !member(k) {
            continue;
        }
        count[c.i as usize] += 1;
        if let Body::Grain(j) = c.partner {
            count[j as usize] += 1;
        }
    }
    let keep: Vec<bool> = (0..n_grains)
        .map(|g| count[g] >= 2 && region.contains(frame.x[g]))
        .collect();
    let n = keep.iter().filter(|&&k| k).count();
    let mut r = [0.0f64; 3];
    for (k, c) in frame.contacts.iter().enumerate() {
        if !member(k) {
            continue;
        }
        let dyad = [c.n[0] * c.n[0], c.n[0] * c.n[1], c.n[1] * c.n[1]];
        let mut add = |g: u32| {
            if keep[g as usize] {
                for a in 0..3 {
                    r[a] += dyad[a];
                }
            }
        };
        add(c.i);
        if let Body::Grain(j) = c.partner {
            add(j);
        }
    }
    if n == 0 {
        return Fabric {
            n: 0,
            z: f64::NAN,
            rho: f64::NAN,
            angle: f64::NAN,
            tensor: [f64::NAN; 3],
        };
    }
    for v in &mut r {
        *v /= n as f64;
    }
    let eig = SymmetricEigen::new(Matrix2::new(r[0], r[1], r[1], r[2]));
    let (a, b) = (eig.eigenvalues[0], eig.eigenvalues[1]);
    Fabric {
        n: n as u32,
        z: a + b,
        rho: (a - b).abs(),
        angle: 0.5 * (2.0 * r[1]).atan2(r[0] - r[2]),
        tensor: r,
    }
}
