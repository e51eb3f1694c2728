//! Bearing chains from the intruder: selection, presence and creep (paper §IV B 3, Figs. 7–9;
//! docs/PHYSICS.md §7.9).
//!
//! A chain is grown greedily from each grain with a bearing contact to the intruder: the next
//! grain is the unvisited bearing neighbour with the largest |F| among those farther from the
//! intruder. Chains of at least `min_len` grains are kept and classified by the direction from
//! the intruder centre to their last grain. A chain is present while every one of its links
//! (intruder–1, k–k+1) is still a bearing contact; its creep is the displacement of each labelled
//! grain since selection, in mean diameters.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use super::fabric::{Body, Frame, Network};

/// Orientation of a chain relative to the motion (+x).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Orientation {
    /// |ê·x̂| ≥ cos 30°.
    Parallel,
    /// |ê·x̂| ≤ cos 60°.
    Transverse,
    /// In between.
    Oblique,
}

/// A selected chain: grain ids in path order (grain 1 touches the intruder).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// Grains, k = 1 … n.
    pub grains: Vec<u32>,
    /// Orientation of the end-to-end vector.
    pub orientation: Orientation,
}

/// The bearing links of a frame as (low id, high id) pairs, the intruder as `u32::MAX`.
pub fn bearing_links(frame: &Frame, labels: &[Network]) -> BTreeSet<(u32, u32)> {
    let mut set = BTreeSet::new();
    for (c, l) in frame.contacts.iter().zip(labels) {
        if *l != Network::Bearing {
            continue;
        }
        let other = match c.partner {
            Body::Grain(j) => j,
            Body::Intruder => u32::MAX,
            Body::Wall(_) => continue,
        };
        set.insert((c.i.min(other), c.i.max(other)));
    }
    set
}

/// Selects the chains of at least `min_len` grains (docs/PHYSICS.md §7.9 step 1).
pub fn select(frame: &Frame, labels: &[Network], min_len: usize) -> Vec<Chain> {
    let n = frame.x.len();
    let mut adj: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    let mut roots: Vec<(u32, f64)> = Vec::new();
    for (c, l) in frame.contacts.iter().zip(labels) {
        if *l != Network::Bearing {
            continue;
        }
        match c.partner {
            Body::Grain(j) => {
                adj[c.i as usize].push((j, c.magnitude()));
                adj[j as usize].push((c.i, c.magnitude()));
            }
            Body::Intruder => roots.push((c.i, c.magnitude())),
            Body::Wall(_) => {}
        }
    }
    roots.sort_by_key(|r| r.0);
    let dist = |g: u32| {
        let p = frame.x[g as usize];
        ((p[0] - frame.intruder[0]).powi(2) + (p[1] - frame.intruder[1]).powi(2)).sqrt()
    };
    let mut out = Vec::new();
    for (root, _) in roots {
        let mut path = vec![root];
        let mut visited = BTreeSet::from([root]);
        loop {
            let here = *path.last().expect("non-empty");
            let next = adj[here as usize]
                .iter()
                .filter(|(j, _)| !visited.contains(j) && dist(*j) > dist(here))
                // Largest force; ties broken by the lower id, so the choice is deterministic.
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
            match next {
                Some(&(j, _)) => {
                    visited.insert(j);
                    path.push(j);
                }
                None => break,
            }
        }
        if path.len() >= min_len {
            let last = frame.x[*path.last().expect("non-empty") as usize];
            let e = [last[0] - frame.intruder[0], last[1] - frame.intruder[1]];
            let cos = (e[0] / (e[0] * e[0] + e[1] * e[1]).sqrt()).abs();
            let orientation = if cos >= 30f64.to_radians().cos() {
                Orientation::Parallel
            } else if cos <= 60f64.to_radians().cos() {
                Orientation::Transverse
            } else {
                Orientation::Oblique
            };
            out.push(Chain {
                grains: path,
                orientation,
            });
        }
    }
    out
}

/// Whether every link of `chain` is a bearing link of this frame (docs/PHYSICS.md §7.9 step 3).
pub fn present(links: &BTreeSet<(u32, u32)>, chain: &Chain) -> bool {
    let first = chain.grains[0];
    links.contains(&(first, u32::MAX))
        && chain
            .grains
            .windows(2)
            .all(|w| links.contains(&(w[0].min(w[1]), w[0].max(w[1]))))
}

/// ΔS_k = |x_k(t) − x_k(t_f)| / d_g for each grain of the chain (step 4).
pub fn displacements(chain: &Chain, at_selection: &[[f64; 2]], now: &Frame, d_g: f64) -> Vec<f64> {
    chain
        .grains
        .iter()
        .zip(at_selection)
        .map(|(&g, p0)| {
            let p = now.x[g as usize];
            ((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2)).sqrt() / d_g
        })
        .collect()
}
