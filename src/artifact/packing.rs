//! The packing artefact (stage `pack`): the grains, their state at rest, the walls and the
//! intruder's start; and the checkpoint of a packing in progress.

use serde::{Deserialize, Serialize};

use crate::physics::world::{DynState, WallMotion};

/// Grain kinds as stored.
pub mod kind {
    /// A small grain of a packed scene.
    pub const SMALL: u8 = 0;
    /// A large grain of a packed scene.
    pub const LARGE: u8 = 1;
    /// An explicitly listed grain.
    pub const LISTED: u8 = 2;
}

/// The static description of the grains, stored with every packing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bodies {
    /// Radius of each grain (m).
    pub radius: Vec<f64>,
    /// Thickness of each grain (m).
    pub thickness: Vec<f64>,
    /// Kind of each grain ([`kind`]).
    pub kind: Vec<u8>,
    /// Steady applied force of each grain (N); empty when none has one.
    pub applied: Vec<[f64; 2]>,
}

impl Bodies {
    /// Number of grains.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }
}

/// What `pack` reports about its result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PackReport {
    /// Achieved φ (Eq. 5).
    pub phi: f64,
    /// N_s.
    pub n_small: u32,
    /// N_l.
    pub n_large: u32,
    /// Mean contacts per grain, 2 N_gg / N (grain–grain only).
    pub z_grains: f64,
    /// Mean contacts per grain counting intruder and wall contacts, (2 N_gg + N_gi + N_gw)/N.
    pub z_all: f64,
    /// Grain–grain contacts.
    pub n_contacts: u64,
    /// Largest overlap (m).
    pub max_overlap: f64,
    /// Translational kinetic energy (J).
    pub kinetic_energy: f64,
    /// Rotational kinetic energy (J).
    pub rotational_energy: f64,
    /// Fraction of grains with the basal `stuck` flag.
    pub stuck_fraction: f64,
    /// Whether every grain came to rest before `pack.relax_max_time`.
    pub settled: bool,
    /// Simulated compression time (s).
    pub compress_time: f64,
    /// Simulated relaxation time (s).
    pub relax_time: f64,
    /// Steps taken.
    pub steps: u64,
}

/// A finished packing: bodies, the state at rest, where the walls and intruder are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Packing {
    /// Grains.
    pub bodies: Bodies,
    /// Wall half-widths (m), if the scene has walls.
    pub walls: Option<[f64; 2]>,
    /// Intruder position (m), if the scene has one.
    pub intruder: Option<[f64; 2]>,
    /// The state at rest.
    pub state: DynState,
    /// The report.
    pub report: PackReport,
}

/// A packing in progress.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PackCheckpoint {
    pub(crate) bodies: Bodies,
    pub(crate) walls: WallMotion,
    pub(crate) state: DynState,
    /// Step at which the walls arrived and relaxation began, once known.
    pub(crate) relax_start: Option<u64>,
}
