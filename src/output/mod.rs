//! Outputs: [`table`] (Parquet/CSV), [`figures`] (PNG/SVG), [`vtk`] (ParaView), and the grain
//! table of a stored state, one row per grain.
//!
//! Grain-table columns, all SI: `id`, `kind` (0 small, 1 large, 2 listed), `radius` (m),
//! `x`, `y` (m), `vx`, `vy` (m/s, the half-step velocities of the stored pre-force state),
//! `omega` (rad/s), `stuck` (1 if stuck at the last evaluation). With forces
//! ([`add_forces`], re-evaluated from the stored state exactly as the run did):
//! `fx`, `fy` (N, total force: contacts, basal, applied), `torque` (N m), and `fdx`, `fdy` (N,
//! the force the grain exerts on the intruder; summed in row order they are the drag the run
//! recorded at that step, bit for bit).

pub mod analysis_figures;
pub mod analysis_tables;
pub mod figures;
pub mod html;
pub mod liggghts;
pub mod panels;
mod rich_text;
pub mod table;
pub mod vtk;

use std::path::{Path, PathBuf};

use crate::artifact::Bodies;
use crate::physics::world::{DynState, World};
use table::{Column, Table};

/// An output that could not be written: which file, and why.
#[derive(Debug)]
pub struct OutputError {
    /// The file (or directory) being written.
    pub path: PathBuf,
    /// What went wrong.
    pub what: String,
}

impl OutputError {
    /// The error `what` while writing `path`.
    pub fn new(path: &Path, what: impl std::fmt::Display) -> Self {
        OutputError {
            path: path.to_path_buf(),
            what: what.to_string(),
        }
    }
}

impl std::fmt::Display for OutputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}: {}", self.path.display(), self.what)
    }
}

impl std::error::Error for OutputError {}

/// Why a writer that replays stored states (figures, VTK) failed: the store, or the file.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// A stored state could not be read.
    #[error(transparent)]
    Store(#[from] crate::store::StoreError),
    /// A file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The grain table of a stored state (one row per grain).
pub fn grain_table(bodies: &Bodies, state: &DynState) -> Table {
    let mut t = Table::default();
    t.push(
        "id",
        "grain id",
        Column::U32((0..bodies.len() as u32).collect()),
    )
    .push(
        "kind",
        "0 small, 1 large, 2 listed",
        Column::U32(bodies.kind.iter().map(|&k| u32::from(k)).collect()),
    )
    .push("radius", "radius (m)", Column::F64(bodies.radius.clone()))
    .push("x", "centre x (m)", Column::F64(state.x.clone()))
    .push("y", "centre y (m)", Column::F64(state.y.clone()))
    .push(
        "vx",
        "half-step velocity x (m/s)",
        Column::F64(state.vx.clone()),
    )
    .push(
        "vy",
        "half-step velocity y (m/s)",
        Column::F64(state.vy.clone()),
    )
    .push(
        "omega",
        "half-step angular velocity (rad/s)",
        Column::F64(state.omega.clone()),
    )
    .push(
        "stuck",
        "1 if stuck on the plate at the last evaluation",
        Column::U32(state.stuck.iter().map(|&s| u32::from(s)).collect()),
    );
    t
}

/// Adds the force columns of `world`, whose forces must have just been evaluated.
pub fn add_forces(t: &mut Table, world: &World) {
    let n = world.len();
    let mut fdx = vec![0.0; n];
    let mut fdy = vec![0.0; n];
    for (g, f) in world.intruder_contact_forces() {
        fdx[g as usize] = f[0];
        fdy[g as usize] = f[1];
    }
    t.push(
        "fx",
        "total force x (N)",
        Column::F64(world.kin.iter().map(|k| k.f[0]).collect()),
    )
    .push(
        "fy",
        "total force y (N)",
        Column::F64(world.kin.iter().map(|k| k.f[1]).collect()),
    )
    .push(
        "torque",
        "torque (N m)",
        Column::F64(world.kin.iter().map(|k| k.torque).collect()),
    )
    .push(
        "fdx",
        "force of the grain on the intruder x (N)",
        Column::F64(fdx),
    )
    .push(
        "fdy",
        "force of the grain on the intruder y (N)",
        Column::F64(fdy),
    );
}
