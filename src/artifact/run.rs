//! The run artefact (stage `traverse`): the time series, the drag summary, the stored states;
//! and the checkpoint of a traverse in progress.

use serde::{Deserialize, Serialize};

use crate::scene::Scene;
use crate::store::ObjectId;

/// One sample of the time series (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct SeriesRow {
    /// Step.
    pub step: u64,
    /// Time since the start of the traverse (s).
    pub t: f64,
    /// Intruder position x (m).
    pub x_intruder: f64,
    /// Contact force on the intruder, x (N).
    pub fc_x: f64,
    /// Contact force on the intruder, y (N).
    pub fc_y: f64,
    /// |F_D,contact| (N).
    pub fc: f64,
    /// Intruder basal friction, x (N) (docs/PHYSICS.md §4.5; never moves the intruder).
    pub fb_x: f64,
    /// |F_D,total| = |F_contact + F_basal| (N) (§7.1).
    pub ft: f64,
    /// Mean |F_D,contact| over the steps since the previous sample (N).
    pub fc_mean: f64,
    /// Mean |F_D,total| over the steps since the previous sample (N).
    pub ft_mean: f64,
    /// Grain–grain contacts.
    pub contacts: u32,
    /// Grain–intruder contacts.
    pub intruder_contacts: u32,
    /// Grain–wall contacts.
    pub wall_contacts: u32,
    /// Fraction of grains with the basal `stuck` flag.
    pub stuck_fraction: f64,
    /// Translational kinetic energy (J).
    pub kinetic_energy: f64,
    /// Rotational kinetic energy (J).
    pub rotational_energy: f64,
    /// Largest overlap (m).
    pub max_overlap: f64,
    /// Elastic energy in the contacts (J).
    pub elastic_energy: f64,
    /// Work done on the grains by the intruder since the start (J).
    pub work_intruder: f64,
    /// Energy dissipated in the contacts since the start (J).
    pub dissipated_contacts: f64,
    /// Energy dissipated by basal friction since the start (J).
    pub dissipated_basal: f64,
    /// Energy added by the tangential history model since the start (J).
    pub history_work: f64,
    /// The budget's residual W + H − D − Δ(K + U) (J); its ratio to W is the closure error.
    pub energy_residual: f64,
}

/// Drag statistics accumulated every step (checkpointed, so a resume continues them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct DragStats {
    /// Steps in the ROI window.
    pub roi_steps: u64,
    /// Σ |F_contact| over the ROI window.
    pub roi_sum_fc: f64,
    /// Σ |F_contact|².
    pub roi_sum_fc2: f64,
    /// Σ |F_total|.
    pub roi_sum_ft: f64,
    /// Σ |F_total|².
    pub roi_sum_ft2: f64,
    /// Largest |F_total| in the ROI window.
    pub roi_max_ft: f64,
    /// Steps in the whole run.
    pub steps: u64,
    /// Σ |F_contact| over the run.
    pub sum_fc: f64,
    /// Σ |F_total| over the run.
    pub sum_ft: f64,
    /// Work by the intruder (J).
    pub work: f64,
    /// Contact dissipation (J).
    pub dissipated_contacts: f64,
    /// Basal dissipation (J).
    pub dissipated_basal: f64,
    /// History-model work (J).
    pub history_work: f64,
    /// K + U at step 0 (J).
    pub energy0: f64,
    pub(crate) interval_steps: u64,
    pub(crate) interval_fc: f64,
    pub(crate) interval_ft: f64,
}

/// A stored state of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SnapshotRef {
    /// Step.
    pub step: u64,
    /// Time (s).
    pub t: f64,
    /// Object: a full `state` (at checkpoints) or a `snapshot` delta.
    pub object: ObjectId,
    /// Whether `object` is a full state.
    pub full: bool,
}

/// A traverse in progress.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraverseCheckpoint {
    /// The state to resume from.
    pub(crate) state: ObjectId,
    /// The state of the latest regular (cadence) checkpoint, the base of later snapshot
    /// deltas. It differs from `state` only for a checkpoint written on a signal, whose timing
    /// must not leak into any stored object.
    pub(crate) base: ObjectId,
    pub(crate) stats: DragStats,
    pub(crate) series: Vec<ObjectId>,
    pub(crate) snapshots: Vec<SnapshotRef>,
}

/// Summary of a finished run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// ROI window [t_in, t_out] (s): the intruder centre inside the ROI.
    pub roi_window: [f64; 2],
    /// ⟨F_D,contact⟩ over the ROI window, every step (N).
    pub mean_fd_contact: f64,
    /// ⟨F_D,total⟩ over the ROI window (N).
    pub mean_fd_total: f64,
    /// Per-step standard deviation of F_D,contact in the window (N).
    pub std_fd_contact: f64,
    /// Per-step standard deviation of F_D,total (N).
    pub std_fd_total: f64,
    /// Largest F_D,total in the window over its mean.
    pub peak_to_mean_total: f64,
    /// Steps in the window.
    pub roi_steps: u64,
    /// ⟨F_D,contact⟩ over the whole run (N).
    pub mean_fd_contact_all: f64,
    /// ⟨F_D,total⟩ over the whole run (N).
    pub mean_fd_total_all: f64,
}

/// Where a continued traverse starts: a state of another run, at its time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Continuation {
    /// The state object (kind `state`) it starts from.
    pub state: ObjectId,
    /// The simulated time of that state (s).
    pub t0: f64,
}

/// A finished traverse: the artefact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// The packing it started from.
    pub packing: ObjectId,
    /// Set when the run continues another run's state (e.g. with a smaller Δt after an
    /// instability); its series and snapshots then start at `t0`.
    pub continued: Option<Continuation>,
    /// The scene as it determines the run (skin zeroed: it never changes a result).
    pub scene: Scene,
    /// Steps taken.
    pub steps: u64,
    /// The time series, in order.
    pub series: Vec<SeriesRow>,
    /// Stored states in order (checkpoints are full states).
    pub snapshots: Vec<SnapshotRef>,
    /// The final state (full).
    pub final_state: ObjectId,
    /// Drag summary.
    pub summary: RunSummary,
}

/// Whether a series booked the energy ledger (`integration.energy_ledger`): its ledger columns
/// are numbers, not NaN. An empty series counts as booked.
pub fn energy_booked(series: &[SeriesRow]) -> bool {
    series
        .first()
        .is_none_or(|r| !r.dissipated_contacts.is_nan())
}

impl Run {
    /// Whether the run booked its energy ledger ([`energy_booked`]); a stored scene always
    /// reads `integration.energy_ledger = true`, since the switch is not in its bytes.
    pub fn energy_booked(&self) -> bool {
        energy_booked(&self.series)
    }

    /// The stored state closest to time `t` (s), or `None` if the run stored none.
    pub fn snapshot_near(&self, t: f64) -> Option<&SnapshotRef> {
        self.snapshots
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
    }
}
