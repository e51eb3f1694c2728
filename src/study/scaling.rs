//! Larger and smaller packings made from a stored one, for the cost-per-grain scaling study of
//! `dragnet bench --scale` (issue: performance, item 3).
//!
//! Packing a 128k-grain cell with the full protocol would take an hour on this machine; the
//! step's cost depends on the number of grains, their contacts and the neighbour lists, not on
//! how the packing was made. So a cell `s` times wider is `s × s` copies of the packing side by
//! side (same φ, same Z, every tangential history kept), and a cell half as wide is the grains
//! that lie wholly inside its central quarter. The seams where two copies meet carry the
//! packing's wall layers, slightly looser than the bulk; the cost is per grain either way.

use crate::artifact::Bodies;
use crate::artifact::Packing;
use crate::physics::world::{BodyHistory, DynState, PairHistory};

/// `tiles × tiles` copies of a walled packing in a cell `tiles` times wider and taller. Grain
/// `k` of copy `(a, b)` (column `a` from the left, row `b` from the bottom) is grain
/// `k + (b · tiles + a) N`. The intruder sits in copy (0, 0) where the packing had it; wall
/// contacts are kept only on the copies that touch that wall. Panics on a packing without
/// walls or at rest only in a periodic cell (none exists yet).
pub fn tile(packing: &Packing, tiles: usize) -> Packing {
    assert!(tiles >= 1);
    let h = packing.walls.expect("tiling needs a walled cell");
    let n = packing.bodies.len();
    let s = &packing.state;
    let copies = tiles * tiles;
    let offset = |a: usize, b: usize| {
        [
            (2.0 * a as f64 + 1.0 - tiles as f64) * h[0],
            (2.0 * b as f64 + 1.0 - tiles as f64) * h[1],
        ]
    };
    fn rep<T: Copy>(v: &[T], copies: usize) -> Vec<T> {
        (0..copies).flat_map(|_| v.iter().copied()).collect()
    }
    let mut x = Vec::with_capacity(n * copies);
    let mut y = Vec::with_capacity(n * copies);
    let mut pairs = Vec::with_capacity(s.pairs.len() * copies);
    let mut walls = Vec::new();
    for b in 0..tiles {
        for a in 0..tiles {
            let o = offset(a, b);
            let base = ((b * tiles + a) * n) as u32;
            x.extend(s.x.iter().map(|v| v + o[0]));
            y.extend(s.y.iter().map(|v| v + o[1]));
            pairs.extend(s.pairs.iter().map(|p| PairHistory {
                i: p.i + base,
                j: p.j + base,
                xi: p.xi,
            }));
            let outer = [a == 0, a + 1 == tiles, b == 0, b + 1 == tiles];
            walls.extend(
                s.walls
                    .iter()
                    .filter(|c| outer[c.wall as usize])
                    .map(|c| BodyHistory {
                        grain: c.grain + base,
                        ..*c
                    }),
            );
        }
    }
    // Sorted by (grain, wall), as a checkpoint holds them.
    walls.sort_by_key(|c| (c.grain, c.wall));
    let o = offset(0, 0);
    Packing {
        bodies: Bodies {
            radius: rep(&packing.bodies.radius, copies),
            thickness: rep(&packing.bodies.thickness, copies),
            kind: rep(&packing.bodies.kind, copies),
            applied: rep(&packing.bodies.applied, copies),
        },
        walls: Some([h[0] * tiles as f64, h[1] * tiles as f64]),
        intruder: packing.intruder.map(|p| [p[0] + o[0], p[1] + o[1]]),
        state: DynState {
            step: s.step,
            x,
            y,
            vx: rep(&s.vx, copies),
            vy: rep(&s.vy, copies),
            omega: rep(&s.omega, copies),
            stuck: rep(&s.stuck, copies),
            pairs,
            intruder: s.intruder.clone(),
            walls,
        },
        report: packing.report.clone(),
    }
}

/// The grains of a walled packing that lie wholly inside the central `fraction` of its width
/// and height (0 < fraction ≤ 1), in a cell of that size, with the histories of the contacts
/// among them. Walls the cut leaves loose hold no contacts; the intruder is kept if its centre
/// is inside.
pub fn crop(packing: &Packing, fraction: f64) -> Packing {
    assert!(fraction > 0.0 && fraction <= 1.0);
    let h0 = packing.walls.expect("cropping needs a walled cell");
    let h = [h0[0] * fraction, h0[1] * fraction];
    let s = &packing.state;
    let b = &packing.bodies;
    let keep: Vec<usize> = (0..b.len())
        .filter(|&k| s.x[k].abs() + b.radius[k] <= h[0] && s.y[k].abs() + b.radius[k] <= h[1])
        .collect();
    let mut new_id = vec![u32::MAX; b.len()];
    for (new, &old) in keep.iter().enumerate() {
        new_id[old] = new as u32;
    }
    let pick = |v: &[f64]| -> Vec<f64> { keep.iter().map(|&k| v[k]).collect() };
    let kept = |g: u32| new_id[g as usize] != u32::MAX;
    let intruder = packing
        .intruder
        .filter(|p| p[0].abs() <= h[0] && p[1].abs() <= h[1]);
    Packing {
        bodies: Bodies {
            radius: pick(&b.radius),
            thickness: pick(&b.thickness),
            kind: keep.iter().map(|&k| b.kind[k]).collect(),
            applied: if b.applied.is_empty() {
                Vec::new()
            } else {
                keep.iter().map(|&k| b.applied[k]).collect()
            },
        },
        walls: Some(h),
        intruder,
        state: DynState {
            step: s.step,
            x: pick(&s.x),
            y: pick(&s.y),
            vx: pick(&s.vx),
            vy: pick(&s.vy),
            omega: pick(&s.omega),
            stuck: keep.iter().map(|&k| s.stuck[k]).collect(),
            // Renumbering keeps the order of kept grains, so (i, j) stays sorted.
            pairs: s
                .pairs
                .iter()
                .filter(|p| kept(p.i) && kept(p.j))
                .map(|p| PairHistory {
                    i: new_id[p.i as usize],
                    j: new_id[p.j as usize],
                    xi: p.xi,
                })
                .collect(),
            intruder: if intruder.is_some() {
                s.intruder
                    .iter()
                    .filter(|c| kept(c.grain))
                    .map(|c| BodyHistory {
                        grain: new_id[c.grain as usize],
                        ..*c
                    })
                    .collect()
            } else {
                Vec::new()
            },
            walls: Vec::new(),
        },
        report: packing.report.clone(),
    }
}
