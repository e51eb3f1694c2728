//! Timing the step (`dragnet bench`): a traverse world built from a packing, stepped in timed
//! blocks after a warm-up, with what the cost per particle-step depends on (contacts, list
//! rebuilds) and the final state's id, so that two timings can be shown to compute the same.

use crate::artifact::{DynState, Packing};
use crate::physics::world::World;
use crate::scene::Scene;
use crate::stages::build;
use crate::store::{ObjectId, Store, Stored};

/// What [`time_steps`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct StepTiming {
    /// Wall time of each block of steps (s).
    pub blocks: Vec<f64>,
    /// Contacts per grain at the end, (2 N_gg + N_gi + N_gw)/N.
    pub z: f64,
    /// Verlet-list rebuilds during the timed blocks.
    pub rebuilds: u64,
    /// Exact displacement checks of the list's trigger during the timed blocks (each one a
    /// pass over the grains; [`crate::physics::world::World::trigger_checks`]).
    pub trigger_checks: u64,
    /// Listed pairs at the end.
    pub listed_pairs: usize,
    /// Touching grain–grain pairs at the end.
    pub touching: usize,
    /// Id of the final state (what a `state` object of it would be).
    pub final_state: ObjectId,
}

/// Steps the traverse world of `scene` from `packing` `warmup` times, then `repeat` timed
/// blocks of `steps` steps each, on the current rayon pool.
pub fn time_steps(
    scene: &Scene,
    packing: &Packing,
    warmup: u64,
    repeat: u32,
    steps: u64,
) -> StepTiming {
    time_world(build::traverse_world(scene, packing), warmup, repeat, steps)
}

/// Steps `w` (a packing's traverse world, or a stored state of a run: what the step costs
/// depends on how many contacts the state has) `warmup` times, then `repeat` timed blocks of
/// `steps` steps each, on the current rayon pool.
pub fn time_world(mut w: World, warmup: u64, repeat: u32, steps: u64) -> StepTiming {
    let n = w.len();
    for _ in 0..warmup {
        w.step();
    }
    let (r0, c0) = (w.rebuilds, w.trigger_checks);
    let mut blocks = Vec::with_capacity(repeat as usize);
    for _ in 0..repeat {
        let t = std::time::Instant::now();
        for _ in 0..steps {
            w.step();
        }
        blocks.push(t.elapsed().as_secs_f64());
    }
    let (gg, gi, gw) = w.contact_counts();
    let state = Store::canonical_bytes(DynState::KIND, &w.dyn_state());
    StepTiming {
        blocks,
        z: (2 * gg + gi + gw) as f64 / n as f64,
        rebuilds: w.rebuilds - r0,
        trigger_checks: w.trigger_checks - c0,
        listed_pairs: w.listed_pairs(),
        touching: gg,
        final_state: ObjectId::of(&state),
    }
}
