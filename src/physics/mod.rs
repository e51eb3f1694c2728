//! The DEM model (docs/PHYSICS.md §1–5): pure contact and basal laws, the neighbour search, the
//! time-step estimate, and the [`world::World`] that steps them with velocity Verlet.

pub mod basal;
pub mod contact;
pub mod lanes;
pub mod neighbor;
pub mod stability;
pub mod world;
