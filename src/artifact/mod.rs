//! The artefacts: every value a stage writes to the store and a later stage (or command)
//! reads back. Each type names its object kind through [`Stored`], so a kind is written in one
//! place and a read of the wrong kind is refused by the store.
//!
//! | kind | type | written by |
//! |---|---|---|
//! | `packing` | [`Packing`] | `pack` |
//! | `pack-checkpoint` | [`PackCheckpoint`] | `pack`, while it runs |
//! | `run` | [`Run`] | `traverse` |
//! | `traverse-checkpoint` | [`TraverseCheckpoint`] | `traverse`, while it runs |
//! | `series-chunk` | `Vec<`[`SeriesRow`]`>` | `traverse`, at each checkpoint |
//! | `state` | [`DynState`] | `traverse`: checkpoints and the final state |
//! | `snapshot` | [`StateDelta`] | `traverse`: analysis snapshots between checkpoints |
//! | `analysis` | [`Analysis`] | `analyze` |

pub mod analysis;
pub mod delta;
pub mod packing;
pub mod run;

pub use analysis::{Analysis, AnalyzeParams, ChainTrack, FabricRow, FrameRow, NetworkAverage};
pub use delta::StateDelta;
pub use packing::{Bodies, PackCheckpoint, PackReport, Packing, kind};
pub use run::{
    Continuation, DragStats, Run, RunSummary, SeriesRow, SnapshotRef, TraverseCheckpoint,
    energy_booked,
};

pub use crate::physics::world::DynState;
use crate::store::Stored;

impl Stored for Packing {
    const KIND: &'static str = "packing";
}
impl Stored for PackCheckpoint {
    const KIND: &'static str = "pack-checkpoint";
}
impl Stored for Run {
    const KIND: &'static str = "run";
}
impl Stored for TraverseCheckpoint {
    const KIND: &'static str = "traverse-checkpoint";
}
impl Stored for Vec<SeriesRow> {
    const KIND: &'static str = "series-chunk";
}
impl Stored for DynState {
    const KIND: &'static str = "state";
}
impl Stored for StateDelta {
    const KIND: &'static str = "snapshot";
}
impl Stored for Analysis {
    const KIND: &'static str = "analysis";
}
