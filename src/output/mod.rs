//! Tables out of the store: one row per grain of a stored state, as CSV or Parquet (zstd).
//!
//! Columns, all SI: `id` (u32), `kind` (u8: 0 small, 1 large, 2 listed), `radius` (m),
//! `x`, `y` (m), `vx`, `vy` (m/s, the half-step velocities of the stored pre-force state),
//! `omega` (rad/s), `stuck` (bool, basal flag of the last evaluation). With forces
//! ([`GrainTable::with_forces`], re-evaluated from the stored state exactly as the run did):
//! `fx`, `fy` (N, total force: contacts, basal, applied), `torque` (N m), and `fdx`, `fdy` (N,
//! the force the grain exerts on the intruder; summed in row order they are the drag the run
//! recorded at that step, bit for bit).

pub mod figures;
pub mod table;
pub mod vtk;

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, UInt8Array, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;

use crate::physics::model::Bodies;
use crate::physics::world::DynState;

/// A grain table in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct GrainTable {
    /// Column names and values (floats), in output order after `id` and `kind`.
    pub floats: Vec<(&'static str, Vec<f64>)>,
    /// Kind per grain.
    pub kind: Vec<u8>,
    /// Stuck flag per grain.
    pub stuck: Vec<bool>,
}

impl GrainTable {
    /// The table of `state` with `bodies`.
    pub fn new(bodies: &Bodies, state: &DynState) -> Self {
        GrainTable {
            floats: vec![
                ("radius", bodies.radius.clone()),
                ("x", state.x.clone()),
                ("y", state.y.clone()),
                ("vx", state.vx.clone()),
                ("vy", state.vy.clone()),
                ("omega", state.omega.clone()),
            ],
            kind: bodies.kind.clone(),
            stuck: state.stuck.clone(),
        }
    }

    /// Adds the force columns of `world`, whose forces must have just been evaluated.
    pub fn with_forces(mut self, world: &crate::physics::world::World) -> Self {
        let n = world.len();
        let mut fdx = vec![0.0; n];
        let mut fdy = vec![0.0; n];
        for (g, f) in world.intruder_contact_forces() {
            fdx[g as usize] = f[0];
            fdy[g as usize] = f[1];
        }
        self.floats.extend([
            ("fx", world.kin.iter().map(|k| k.f[0]).collect()),
            ("fy", world.kin.iter().map(|k| k.f[1]).collect()),
            ("torque", world.kin.iter().map(|k| k.torque).collect()),
            ("fdx", fdx),
            ("fdy", fdy),
        ]);
        self
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.kind.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.kind.is_empty()
    }

    /// Writes CSV with a header. Floats are written with Rust's shortest round-trip format,
    /// so reading them back gives the same bits.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        use std::io::Write;
        let mut w = std::io::BufWriter::new(File::create(path)?);
        let names: Vec<&str> = self.floats.iter().map(|(n, _)| *n).collect();
        writeln!(w, "id,kind,{},stuck", names.join(","))?;
        for row in 0..self.len() {
            write!(w, "{row},{}", self.kind[row])?;
            for (_, col) in &self.floats {
                write!(w, ",{:?}", col[row])?;
            }
            writeln!(w, ",{}", self.stuck[row] as u8)?;
        }
        w.flush()
    }

    /// Writes Parquet (zstd level 3) with `source` (the object id) in the file metadata.
    pub fn write_parquet(&self, path: &Path, source: &str) -> Result<(), String> {
        let mut fields = vec![
            Field::new("id", DataType::UInt32, false),
            Field::new("kind", DataType::UInt8, false),
        ];
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(UInt32Array::from_iter_values(0..self.len() as u32)),
            Arc::new(UInt8Array::from(self.kind.clone())),
        ];
        for (name, col) in &self.floats {
            fields.push(Field::new(*name, DataType::Float64, false));
            columns.push(Arc::new(Float64Array::from(col.clone())));
        }
        fields.push(Field::new("stuck", DataType::Boolean, false));
        columns.push(Arc::new(BooleanArray::from(self.stuck.clone())));
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| e.to_string())?;
        let props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(
                ZstdLevel::try_new(3).map_err(|e| e.to_string())?,
            ))
            .set_key_value_metadata(Some(vec![parquet::file::metadata::KeyValue::new(
                "dragnet.source".to_string(),
                source.to_string(),
            )]))
            .build();
        let file = File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut writer =
            ArrowWriter::try_new(file, schema, Some(props)).map_err(|e| e.to_string())?;
        writer.write(&batch).map_err(|e| e.to_string())?;
        writer.close().map_err(|e| e.to_string())?;
        Ok(())
    }
}
