//! Chain tracking (paper §IV B 3, Figs. 7–9; docs/PHYSICS.md §7.9): bearing chains selected
//! at a stored state and followed by replaying the run at a fine cadence until they break,
//! with each grain's displacement ΔS_k and the drag along the way.

use serde::{Deserialize, Serialize};

use crate::analysis::chains::{self, Orientation};
use crate::analysis::fabric::{self, Region, SplitMeasure};
use crate::analysis::frame_of;
use crate::physics::world::World;

/// One tracked chain: selected at a stored state, followed by replaying the run from that
/// state at a fine cadence until the chain breaks (docs/PHYSICS.md §7.9, Figs. 7–9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainTrack {
    /// Selection time t_f (s).
    pub t_select: f64,
    /// Orientation.
    pub orientation: Orientation,
    /// Grains in path order.
    pub grains: Vec<u32>,
    /// Last sampled time at which the chain was present, t_b (s).
    pub t_break: f64,
    /// Whether it broke before the replay window ended.
    pub broke: bool,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// ΔS_k/d_g for each grain at each sample.
    pub displacement: Vec<Vec<f64>>,
    /// |F_D,total| at each sample (N).
    pub drag: Vec<f64>,
}

/// Which chains [`track`] follows and how finely.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainSelection {
    /// Shortest chain kept (grains).
    pub min_len: usize,
    /// Steps between samples of the replay.
    pub every: u64,
    /// Longest replay (steps).
    pub max_steps: u64,
    /// Force measure of the bearing/dissipative split.
    pub split: SplitMeasure,
}

/// Selects the chains of at least `min_len` grains in `world` (a stored state of a run, at
/// run time `t0`) and follows them by stepping the world every `every` steps for at most
/// `max_steps` steps, deterministically: the replay is the run itself, same state and laws
/// (docs/PHYSICS.md §7.9). `d_g` is the mean grain diameter that scales ΔS_k.
pub fn track(
    mut world: World,
    t0: f64,
    roi: &Region,
    d_g: f64,
    select: ChainSelection,
) -> Vec<ChainTrack> {
    let ChainSelection {
        min_len,
        every,
        max_steps,
        split,
    } = select;
    let step0 = world.step;
    let basal = world.laws.basal.map_or(0.0, |b| b.intruder_force);
    // Select on the forces of the stored state itself (a scratch copy evaluates them).
    let mut probe = world.clone();
    probe.evaluate_forces();
    let frame0 = frame_of(&probe);
    let (labels0, _) = fabric::split(&frame0, split, roi);
    let selected = chains::select(&frame0, &labels0, min_len);
    let start: Vec<Vec<[f64; 2]>> = selected
        .iter()
        .map(|c| c.grains.iter().map(|&g| frame0.x[g as usize]).collect())
        .collect();
    let mut tracks: Vec<ChainTrack> = selected
        .iter()
        .map(|c| ChainTrack {
            t_select: t0,
            orientation: c.orientation,
            grains: c.grains.clone(),
            t_break: t0,
            broke: false,
            times: Vec::new(),
            displacement: Vec::new(),
            drag: Vec::new(),
        })
        .collect();
    let offset = t0 - world.time();
    for _ in 0..max_steps {
        if tracks.iter().all(|t| t.broke) {
            break;
        }
        world.step_observed(&mut |w| {
            if !(w.step - step0).is_multiple_of(every) {
                return;
            }
            let frame = frame_of(w);
            let (labels, _) = fabric::split(&frame, split, roi);
            let links = chains::bearing_links(&frame, &labels);
            let fd = {
                let f = w.intruder_force;
                ((f[0] - basal).powi(2) + f[1] * f[1]).sqrt()
            };
            for ((track, chain), p0) in tracks.iter_mut().zip(&selected).zip(&start) {
                if track.broke {
                    continue;
                }
                let t = offset + w.time();
                if chains::present(&links, chain) {
                    track.t_break = t;
                } else {
                    track.broke = true;
                }
                track.times.push(t);
                track
                    .displacement
                    .push(chains::displacements(chain, p0, &frame, d_g));
                track.drag.push(fd);
            }
        });
    }
    tracks
}

/// ΔS_k at the sample closest to t_f + `fraction` × (t_b − t_f).
pub fn creep_at(track: &ChainTrack, fraction: f64) -> Option<&Vec<f64>> {
    let target = track.t_select + fraction * (track.t_break - track.t_select);
    track
        .times
        .iter()
        .zip(&track.displacement)
        .filter(|(t, _)| **t <= track.t_break + 1e-12)
        .min_by(|a, b| (a.0 - target).abs().total_cmp(&(b.0 - target).abs()))
        .map(|(_, d)| d)
}

/// Creep onset: the first sample at which grain 1 has moved 0.01 d_g (docs/PHYSICS.md §7.9 step 7).
pub fn creep_onset(track: &ChainTrack) -> Option<f64> {
    track
        .times
        .iter()
        .zip(&track.displacement)
        .find(|(_, d)| d.first().is_some_and(|&d1| d1 > 0.01))
        .map(|(t, _)| *t)
}

/// Fractions of a chain's life at which its creep profile is reported (Fig. 8).
pub const FRACTIONS: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// Creep duration t_b − t_on, or NaN when the chain broke before its first grain crept.
pub fn creep(track: &ChainTrack, onset: f64) -> f64 {
    if onset <= track.t_break {
        track.t_break - onset
    } else {
        f64::NAN
    }
}
