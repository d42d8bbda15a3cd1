//! A sweep's table (`results.parquet`): one row per run, streamed to Parquet through the
//! `arrow` and `parquet` crates (the arrow rerun already brings), readable as it is by
//! pandas (`pd.read_parquet`) and polars. Columns: `run` (u64, the run's index),
//! `seed` (u64, its sensor noise's seed), `error` (utf8, null when the run succeeded),
//! then each parameter by its path (f64), then each metric (f64, NaN where the run
//! failed). The file's key-value metadata names the sweep (`twin.sweep`, `twin.seed`,
//! `twin.runs`: the sweep's runs in all, `twin.version`), so that shards of one sweep
//! can be recognised and merged.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use crate::sweep::{RunResult, Sample};

/// A table could not be written or read.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct TableError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// The columns of a sweep's table, and what its metadata says.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// The parameters' paths.
    pub parameters: Vec<String>,
    /// The metrics' names.
    pub metrics: Vec<String>,
    /// `twin.*` metadata.
    pub metadata: BTreeMap<String, String>,
}

impl Layout {
    fn schema(&self) -> Arc<Schema> {
        let mut fields = vec![
            Field::new("run", DataType::UInt64, false),
            Field::new("seed", DataType::UInt64, false),
            Field::new("error", DataType::Utf8, true),
        ];
        fields.extend(
            self.parameters
                .iter()
                .chain(&self.metrics)
                .map(|n| Field::new(n, DataType::Float64, false)),
        );
        Arc::new(Schema::new(fields))
    }
}

/// Writes a sweep's rows as they come, one row group per batch.
pub struct TableWriter {
    path: String,
    layout: Layout,
    schema: Arc<Schema>,
    writer: ArrowWriter<File>,
}

impl TableWriter {
    /// Creates `path` for rows of `layout`.
    pub fn create(path: &Path, layout: Layout) -> Result<Self, TableError> {
        let p = path.display().to_string();
        let fail = |message: String| TableError {
            path: p.clone(),
            message,
        };
        let file = File::create(path).map_err(|e| fail(e.to_string()))?;
        let schema = layout.schema();
        let metadata = layout
            .metadata
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata(Some(metadata))
            .build();
        let writer = ArrowWriter::try_new(file, schema.clone(), Some(props))
            .map_err(|e| fail(e.to_string()))?;
        Ok(Self {
            path: p,
            layout,
            schema,
            writer,
        })
    }

    /// Appends `rows`.
    pub fn write(&mut self, rows: &[RunResult]) -> Result<(), TableError> {
        let fail = |message: String| TableError {
            path: self.path.clone(),
            message,
        };
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(UInt64Array::from_iter_values(
                rows.iter().map(|r| r.sample.run as u64),
            )),
            Arc::new(UInt64Array::from_iter_values(
                rows.iter().map(|r| r.sample.seed),
            )),
            Arc::new(StringArray::from_iter(
                rows.iter().map(|r| r.error.as_deref()),
            )),
        ];
        for p in 0..self.layout.parameters.len() {
            columns.push(Arc::new(Float64Array::from_iter_values(
                rows.iter().map(|r| r.sample.values[p]),
            )));
        }
        for m in 0..self.layout.metrics.len() {
            columns.push(Arc::new(Float64Array::from_iter_values(
                rows.iter().map(|r| r.metrics[m]),
            )));
        }
        let batch =
            RecordBatch::try_new(self.schema.clone(), columns).map_err(|e| fail(e.to_string()))?;
        self.writer.write(&batch).map_err(|e| fail(e.to_string()))?;
        self.writer.flush().map_err(|e| fail(e.to_string()))
    }

    /// Writes the footer.
    pub fn finish(self) -> Result<(), TableError> {
        self.writer.close().map(|_| ()).map_err(|e| TableError {
            path: self.path,
            message: e.to_string(),
        })
    }
}

/// Reads a sweep's table whole: its layout and its rows.
pub fn read(path: &Path) -> Result<(Layout, Vec<RunResult>), TableError> {
    let p = path.display().to_string();
    let fail = |message: String| TableError {
        path: p.clone(),
        message,
    };
    let file = File::open(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| fail(format!("not a Parquet table: {e}")))?;
    let metadata: BTreeMap<String, String> = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .into_iter()
        .flatten()
        .filter(|kv| kv.key.starts_with("twin."))
        .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
        .collect();
    if !metadata.contains_key("twin.sweep") {
        return Err(fail(
            "not a twin sweep's table: no `twin.sweep` in its metadata".into(),
        ));
    }
    let schema = builder.schema().clone();
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    if names.len() < 3 || names[..3] != ["run", "seed", "error"] {
        return Err(fail(format!(
            "columns {:?}; expected `run`, `seed`, `error` first",
            &names[..names.len().min(3)]
        )));
    }
    let parameter_count: usize = metadata
        .get("twin.parameters")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| fail("no `twin.parameters` count in its metadata".into()))?;
    let layout = Layout {
        parameters: names[3..3 + parameter_count].to_vec(),
        metrics: names[3 + parameter_count..].to_vec(),
        metadata,
    };
    let reader = builder.build().map_err(|e| fail(e.to_string()))?;
    let mut rows = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| fail(e.to_string()))?;
        let u64s = |k: usize| {
            batch
                .column(k)
                .as_any()
                .downcast_ref::<UInt64Array>()
                .cloned()
        };
        let f64s = |k: usize| {
            batch
                .column(k)
                .as_any()
                .downcast_ref::<Float64Array>()
                .cloned()
        };
        let (Some(run), Some(seed)) = (u64s(0), u64s(1)) else {
            return Err(fail("`run` and `seed` are not u64 columns".into()));
        };
        let error = batch
            .column(2)
            .as_any()
            .downcast_ref::<StringArray>()
            .cloned()
            .ok_or_else(|| fail("`error` is not a utf8 column".into()))?;
        let values: Vec<Float64Array> = (3..batch.num_columns())
            .map(|k| f64s(k).ok_or_else(|| fail(format!("`{}` is not an f64 column", names[k]))))
            .collect::<Result<_, _>>()?;
        for i in 0..batch.num_rows() {
            let column = |k: usize| values[k].value(i);
            rows.push(RunResult {
                sample: Sample {
                    run: run.value(i) as usize,
                    values: (0..parameter_count).map(column).collect(),
                    seed: seed.value(i),
                },
                error: error.is_valid(i).then(|| error.value(i).to_string()),
                metrics: (parameter_count..values.len()).map(column).collect(),
            });
        }
    }
    Ok((layout, rows))
}
