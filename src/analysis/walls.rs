//! How much of the intruder's push the walls take (docs/PHYSICS.md §7.7): the paper's
//! bearing network "percolates forces from the intruder toward the walls"; where it does, the
//! walls, not the grains' basal friction, hold the intruder's load, and the drag is the
//! packing's confinement (data/validation/README.md, "session 25": none of it up to φ = 0.77,
//! all of it from φ = 0.79 under full-friction compression).

use super::fabric::{Body, Frame};

/// The x-forces of one frame (the intruder is driven along +x): what the intruder's contacts
/// push the grains with, and what the grains' wall contacts push the walls with, summed over
/// the four walls (the wall ahead takes +x, the wall behind −x, the two others their
/// friction along the motion), in N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pushes {
    /// Σ F_x on the grains from the intruder: the contact drag.
    pub intruder: f64,
    /// Σ −F_x on the grains from the walls: the walls' net load along the motion.
    pub walls: f64,
}

/// The x-pushes of `frame` ([`Pushes`]).
pub fn pushes(frame: &Frame) -> Pushes {
    let mut p = Pushes {
        intruder: 0.0,
        walls: 0.0,
    };
    for c in &frame.contacts {
        match c.partner {
            Body::Intruder => p.intruder += c.force[0],
            Body::Wall(_) => p.walls -= c.force[0],
            Body::Grain(_) => {}
        }
    }
    p
}
