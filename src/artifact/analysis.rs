//! The analysis artefact (stage `analyze`): per-frame rows, fabric by network and region,
//! the window averages and the tracked chains.

use serde::{Deserialize, Serialize};

use crate::analysis::drag::MeanError;
use crate::analysis::fabric::{self, SplitMeasure};
pub use crate::analysis::tracking::ChainTrack;
use crate::store::ObjectId;

/// Analysis parameters (docs/PHYSICS.md §9 items 10–13).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnalyzeParams {
    /// Force measure of the bearing/dissipative split.
    pub split: SplitMeasure,
    /// Probe radii of the cavity measurement (m).
    pub probes: [f64; 2],
    /// Raster pixel of the cavity (m).
    pub pixel: f64,
    /// Stored states, spread evenly over the ROI window, at which chains are selected and
    /// followed (0: no chain analysis).
    pub chain_frames: u32,
    /// Shortest chain kept (grains; the paper's example has 23, docs/PHYSICS.md §7.9 keeps ≥ 15).
    pub chain_min: u32,
    /// Replay cadence of chain tracking (s; 2 ms in docs/PHYSICS.md §7.9).
    pub chain_cadence: f64,
    /// Longest replay per selection (s).
    pub chain_window: f64,
    /// Analyse every k-th stored state only (1: all): the effect of a coarser snapshot cadence,
    /// measured without re-simulating (the speed–accuracy study).
    pub snapshot_stride: u32,
}

impl Default for AnalyzeParams {
    fn default() -> Self {
        AnalyzeParams {
            // The threshold from the ROI's own contacts (DECISIONS.md D23).
            split: SplitMeasure::TotalRoi,
            probes: [1.0e-3, 2.0e-3],
            pixel: 0.25e-3,
            chain_frames: 11,
            chain_min: 15,
            chain_cadence: 2e-3,
            chain_window: 1.0,
            snapshot_stride: 1,
        }
    }
}

/// Per-frame results.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrameRow {
    /// Step.
    pub step: u64,
    /// Time (s).
    pub t: f64,
    /// Intruder x (m).
    pub x_intruder: f64,
    /// Mean pair-contact force f̄, the bearing threshold (N).
    pub threshold: f64,
    /// Pair contacts (grain–grain and grain–intruder).
    pub contacts: u32,
    /// Bearing contacts.
    pub bearing: u32,
    /// L: reach of the intruder's bearing component to grain centres (m).
    pub reach: f64,
    /// L to the far edge of the farthest grain (m).
    pub reach_edge: f64,
    /// Cavity area, length, width with the first probe (m², m, m).
    pub cavity_small: [f64; 3],
    /// The same with the second probe.
    pub cavity_large: [f64; 3],
}

/// Per-frame fabric of one network in one region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FabricRow {
    /// Step.
    pub step: u64,
    /// Time (s).
    pub t: f64,
    /// 0 all pair contacts, 1 bearing, 2 dissipative.
    pub network: u8,
    /// Index into [`fabric::regions`] (0 all, 1 roi, 2–10 regions I–IX).
    pub region: u8,
    /// The fabric.
    pub fabric: fabric::Fabric,
}

/// Time averages over the ROI window (spatial ROI region), per network.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NetworkAverage {
    /// ⟨Z⟩.
    pub z: f64,
    /// ⟨ρ⟩.
    pub rho: f64,
    /// Frames averaged.
    pub frames: u32,
}

/// The analysis artefact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    /// The run analysed.
    pub run: ObjectId,
    /// Parameters.
    pub params: AnalyzeParams,
    /// ⟨F_D,contact⟩ over the ROI window, from the per-interval means of every step.
    pub drag_contact: MeanError,
    /// ⟨F_D,total⟩ over the ROI window.
    pub drag_total: MeanError,
    /// Frames.
    pub frames: Vec<FrameRow>,
    /// Fabric rows.
    pub fabric: Vec<FabricRow>,
    /// The time window of every average (s): the ROI window (the intruder centre inside the
    /// ROI, docs/PHYSICS.md §7.2), or the whole run when the run never reaches it.
    pub window: [f64; 2],
    /// Window averages for all, bearing, dissipative (spatial ROI).
    pub roi_average: [NetworkAverage; 3],
    /// ⟨L⟩ over the ROI window (m) and its standard deviation.
    pub reach: [f64; 2],
    /// ⟨cavity area⟩ over the ROI window with each probe (m²).
    pub cavity_area: [f64; 2],
    /// Tracked chains (Figs. 7–9).
    pub chains: Vec<ChainTrack>,
}
