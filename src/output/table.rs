//! A small column table written to Parquet (zstd) or CSV; the shape of every analysis output.

use super::OutputError;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;

/// One column.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Floating point.
    F64(Vec<f64>),
    /// Unsigned 64-bit.
    U64(Vec<u64>),
    /// Unsigned 32-bit.
    U32(Vec<u32>),
    /// Text.
    Str(Vec<String>),
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::U64(v) => v.len(),
            Column::U32(v) => v.len(),
            Column::Str(v) => v.len(),
        }
    }
}

/// A named table: columns of equal length, with a description of each (unit included).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// (name, description, values).
    pub columns: Vec<(String, String, Column)>,
}

impl Table {
    /// Adds a column.
    pub fn push(&mut self, name: &str, doc: &str, values: Column) -> &mut Self {
        self.columns.push((name.into(), doc.into(), values));
        self
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.2.len())
    }

    /// Writes Parquet with zstd; each column's description is stored as field metadata
    /// (`doc`), and `source` (the artefact id) in the file metadata.
    pub fn write_parquet(&self, path: &Path, source: &str) -> Result<(), OutputError> {
        let fail = |e: &dyn std::fmt::Display| OutputError::new(path, e);
        let mut fields = Vec::new();
        let mut arrays: Vec<ArrayRef> = Vec::new();
        for (name, doc, col) in &self.columns {
            let (dt, arr): (DataType, ArrayRef) = match col {
                Column::F64(v) => (DataType::Float64, Arc::new(Float64Array::from(v.clone()))),
                Column::U64(v) => (DataType::UInt64, Arc::new(UInt64Array::from(v.clone()))),
                Column::U32(v) => (DataType::UInt32, Arc::new(UInt32Array::from(v.clone()))),
                Column::Str(v) => (DataType::Utf8, Arc::new(StringArray::from(v.clone()))),
            };
            fields.push(Field::new(name, dt, false).with_metadata(
                std::collections::HashMap::from([("doc".to_string(), doc.clone())]),
            ));
            arrays.push(arr);
        }
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| fail(&e))?;
        let props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(
                ZstdLevel::try_new(3).map_err(|e| fail(&e))?,
            ))
            .set_key_value_metadata(Some(vec![parquet::file::metadata::KeyValue::new(
                "dragnet.source".to_string(),
                source.to_string(),
            )]))
            .build();
        let file = File::create(path).map_err(|e| fail(&e))?;
        let mut w = ArrowWriter::try_new(file, schema, Some(props)).map_err(|e| fail(&e))?;
        w.write(&batch).map_err(|e| fail(&e))?;
        w.close().map_err(|e| fail(&e))?;
        Ok(())
    }

    /// Writes CSV (floats in shortest round-trip form).
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        use std::io::Write;
        let mut w = std::io::BufWriter::new(File::create(path)?);
        let names: Vec<&str> = self.columns.iter().map(|c| c.0.as_str()).collect();
        writeln!(w, "{}", names.join(","))?;
        for r in 0..self.rows() {
            for (k, (_, _, col)) in self.columns.iter().enumerate() {
                if k > 0 {
                    write!(w, ",")?;
                }
                match col {
                    Column::F64(v) => write!(w, "{:?}", v[r])?,
                    Column::U64(v) => write!(w, "{}", v[r])?,
                    Column::U32(v) => write!(w, "{}", v[r])?,
                    Column::Str(v) => write!(w, "{}", v[r])?,
                }
            }
            writeln!(w)?;
        }
        w.flush()
    }
}
