//! Analysis of stored states: pure functions of a [`fabric::Frame`] (docs/PHYSICS.md §7). The
//! `analyze` stage ([`crate::stages::analyze`]) builds frames from a run's snapshots by
//! re-evaluating their forces exactly as the run did.

pub mod chains;
pub mod drag;
pub mod fabric;
pub mod reach;
pub mod tracking;
pub mod walls;

use crate::physics::world::{Partner, World};
use fabric::{Body, Frame, FrameContact};

/// The frame of a world whose forces have just been evaluated.
pub fn frame_of(world: &World) -> Frame {
    let (intruder, intruder_radius) = match (world.intruder_state(), world.intruder) {
        (Some((p, _)), Some(b)) => (p, b.radius),
        _ => ([f64::NAN; 2], 0.0),
    };
    Frame {
        t: world.time(),
        x: world.kin.iter().map(|k| k.x).collect(),
        radius: world.props.iter().map(|p| p.radius).collect(),
        intruder,
        intruder_radius,
        contacts: world
            .contacts()
            .into_iter()
            .map(|c| FrameContact {
                i: c.i,
                partner: match c.partner {
                    Partner::Grain(j) => Body::Grain(j),
                    Partner::Intruder => Body::Intruder,
                    Partner::Wall(w) => Body::Wall(w),
                },
                n: c.n,
                force: c.force,
            })
            .collect(),
    }
}
