//! dragnet: an event-sourced DEM pipeline for a disk intruder dragged through a bidisperse
//! granular monolayer on a plate with basal friction (Carvalho, Lima & Franklin, Phys. Rev. E
//! 105, 034903, 2022).
//!
//! Data flow (DESIGN.md):
//!
//! ```text
//! scene.toml ──pack──▶ Packing ──traverse──▶ Run ──analyze──▶ tables, figures, VTK
//! ```
//!
//! - [`scene`]: TOML → validated [`scene::Scene`] (every error names field, value, range).
//! - [`physics`]: the contact and basal laws as pure functions and the [`physics::world::World`]
//!   that steps them, deterministic on any thread count.
//! - [`store`]: content-addressed objects (sha256 of the canonical encoding, zstd on disk) and
//!   the hash-chained journal.
//! - [`stages`]: each stage a pure function of its key; cached, locked, resumable.
//! - [`output`]: CSV and Parquet exports.

pub mod analysis;
pub mod output;
pub mod physics;
pub mod rng;
pub mod scene;
pub mod stages;
pub mod store;
