//! dragnet: an event-sourced DEM pipeline for a disk intruder dragged through a bidisperse
//! granular monolayer on a plate with basal friction (Carvalho, Lima & Franklin, Phys. Rev. E
//! 105, 034903, 2022).
//!
//! Data flow (ARCHITECTURE.md):
//!
//! ```text
//! scene.toml ──pack──▶ Packing ──traverse──▶ Run ──analyze──▶ tables, figures, VTK
//! ```
//!
//! The modules, lowest layer first (each uses only those before it; ARCHITECTURE.md, "Layers"):
//!
//! - [`rng`]: the seeded generator.
//! - [`physics`]: the contact and basal laws as pure functions and the [`physics::world::World`]
//!   that steps them, deterministic on any thread count.
//! - [`scene`]: TOML → validated [`scene::Scene`] (every error names field, value, range).
//! - [`analysis`]: drag statistics, fabric and networks, reach, cavity, chain tracking.
//! - [`store`]: content-addressed objects (sha256 of the canonical encoding, zstd on disk) and
//!   the hash-chained journal.
//! - [`artifact`]: every stored type, each naming its object kind.
//! - [`stages`]: pack, traverse, analyze; each a pure function of its key; cached, locked,
//!   resumable.
//! - [`output`]: tables (Parquet, CSV), figures (PNG, SVG), VTK, the LIGGGHTS data file.
//! - [`study`]: sweeps over many runs, validation against the paper, the speed–accuracy trade.

pub mod analysis;
pub mod artifact;
pub mod output;
pub mod physics;
pub mod rng;
pub mod scene;
pub mod stages;
pub mod store;
pub mod study;
