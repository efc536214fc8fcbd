//! A recording's trials as an Arrow table ([`Table`], `cgrail.Table` in
//! Python), handed to pyarrow, polars and any other Arrow reader through the
//! Arrow PyCapsule interface (`__arrow_c_stream__`), without copying and
//! without pyarrow being installed.
//!
//! # Columns
//!
//! First the columns of `cgrail export --format csv`, in its order and with
//! its values ([`cgrail::export::CSV_COLUMNS`]; an empty CSV cell is a
//! null), then the fields the CSV flattens or leaves out, as Arrow lists
//! ([`LIST_COLUMNS`]).
//!
//! # Design
//!
//! A table holds the file's bytes, compressed as they were read (so the
//! file changing on disk later cannot change the table), and the library's
//! index of them ([`cgrail::record::Index`]: the reader's checks, damage
//! and trial ranges, and which chunks hold the intact trials), never the
//! decoded trials. [`cgrail::record::read_index`] checks the whole file
//! when `cgrail.read` is called, holding at most one chunk's records at a
//! time, so damage is reported then, with the CLI's message.
//!
//! Each `__arrow_c_stream__` streams the rows afresh: as the consumer asks
//! for the next record batch, the stream decompresses and decodes the next
//! used chunks ([`cgrail::record::Index::chunk_trials`]), feeds their
//! records to the export annotations ([`cgrail::export::Tracker`]) and the
//! batch builder, and hands over a batch of [`BATCH_ROWS`] trials (the last
//! one shorter). So a table is the CSV export in Arrow form, not a second
//! reading of the file, and reading one holds the file, one batch being
//! built and what the consumer keeps of the batches (`pa.table` keeps them
//! all, zero-copy): a 50,000-trial recording never sits in memory twice.
//! Streaming twice gives the same batches.

use std::sync::Arc;

use arrow_array::ffi::FFI_ArrowSchema;
use arrow_array::ffi_stream::FFI_ArrowArrayStream;
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, ListArray, RecordBatch, RecordBatchReader,
    StringArray, StructArray, UInt8Array, UInt16Array, UInt32Array, UInt64Array,
};
use arrow_buffer::OffsetBuffer;
use arrow_schema::{ArrowError, DataType, Field, FieldRef, Fields, Schema, SchemaRef};
use cgrail::experiment::{Outcome, TrialRecord};
use cgrail::export::{CSV_COLUMNS, Tracker};
use cgrail::record::Index;
use pyo3::prelude::*;
use pyo3::types::PyCapsule;

/// Trials per record batch.
pub const BATCH_ROWS: usize = 16_384;

/// The columns after the CSV's, in order.
pub const LIST_COLUMNS: [&str; 7] = [
    "goal_contexts",
    "goal_probabilities",
    "expert_probabilities",
    "new_context_list",
    "rcf_added_list",
    "discovered_goals",
    "transfer_teacher_context",
];

fn list_of(item: DataType) -> DataType {
    DataType::List(Arc::new(Field::new("item", item, true)))
}

fn new_context_fields() -> Fields {
    Fields::from(vec![
        Field::new("goal", DataType::UInt8, false),
        Field::new("context", DataType::UInt16, false),
        Field::new("experts", list_of(DataType::UInt32), false),
        Field::new("initialised_from", DataType::UInt16, true),
    ])
}

fn pair_fields(a: &str, b: &str, bt: DataType) -> Fields {
    Fields::from(vec![
        Field::new(a, DataType::UInt8, false),
        Field::new(b, bt, false),
    ])
}

/// The table's schema: the CSV columns, then [`LIST_COLUMNS`].
pub fn schema() -> SchemaRef {
    use DataType::*;
    let csv: [(DataType, bool); 26] = [
        (UInt64, false),  // trial
        (UInt16, false),  // context
        (UInt8, true),    // goal
        (UInt8, true),    // sphere
        (UInt8, false),   // arm
        (UInt32, true),   // expert
        (Float64, false), // prior
        (Float64, false), // posterior
        (Float64, false), // delta_c
        (Float64, false), // goal_value
        (UInt32, true),   // transfer_teacher
        (Boolean, true),  // transfer_copied
        (Utf8, false),    // outcome
        (UInt8, true),    // object
        (Boolean, false), // success
        (UInt32, false),  // steps
        (UInt32, false),  // new_contexts (how many)
        (Utf8, false),    // rcf_added ("goal:bits ...")
        (UInt8, true),    // discovered_sphere
        (Float64, false), // noise_sd
        (UInt32, false),  // contexts_total
        (UInt32, false),  // experts_total
        (Float64, false), // perf_left
        (Float64, false), // perf_centre
        (Float64, false), // perf_right
        (Utf8, false),    // state_digest (16 hex digits)
    ];
    let mut fields: Vec<Field> = CSV_COLUMNS
        .iter()
        .zip(csv)
        .map(|(name, (t, null))| Field::new(*name, t, null))
        .collect();
    let lists = [
        list_of(UInt16),
        list_of(Float64),
        list_of(Float64),
        list_of(Struct(new_context_fields())),
        list_of(Struct(pair_fields("goal", "bits", UInt16))),
        list_of(Struct(pair_fields("goal", "sphere", UInt8))),
    ];
    for (name, t) in LIST_COLUMNS.iter().zip(lists) {
        fields.push(Field::new(*name, t, false));
    }
    fields.push(Field::new(LIST_COLUMNS[6], UInt16, true));
    Arc::new(Schema::new(fields))
}

/// A list column from one `Vec` of items per row.
fn list(items: ArrayRef, lengths: impl IntoIterator<Item = usize>) -> Result<ArrayRef, ArrowError> {
    let field: FieldRef = Arc::new(Field::new("item", items.data_type().clone(), true));
    let offsets = OffsetBuffer::<i32>::from_lengths(lengths);
    Ok(Arc::new(ListArray::try_new(field, offsets, items, None)?))
}

fn structs(fields: Fields, arrays: Vec<ArrayRef>) -> Result<ArrayRef, ArrowError> {
    Ok(Arc::new(StructArray::try_new(fields, arrays, None)?))
}

/// One record batch of `records`, the tracker having seen every record before them.
fn batch(
    schema: &SchemaRef,
    tracker: &mut Tracker,
    records: &[TrialRecord],
) -> Result<RecordBatch, ArrowError> {
    let n = records.len();
    let mut perf = Vec::with_capacity(n);
    let mut sphere = Vec::with_capacity(n);
    for r in records {
        perf.push(tracker.observe(r));
        sphere.push(tracker.sphere(r.goal));
    }
    let col = |f: &dyn Fn(&TrialRecord) -> Option<f64>| -> ArrayRef {
        Arc::new(records.iter().map(f).collect::<Float64Array>())
    };
    let (outcome, object): (Vec<&str>, Vec<Option<u8>>) = records
        .iter()
        .map(|r| match r.outcome {
            Outcome::Sphere(i) => ("sphere", Some(i)),
            Outcome::Obstacle(i) => ("obstacle", Some(i)),
            Outcome::Timeout => ("timeout", None),
        })
        .unzip();
    let rcf_text: Vec<String> = records
        .iter()
        .map(|r| {
            r.rcf_added
                .iter()
                .map(|(g, b)| format!("{g}:{b}"))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    let u32s = |f: &dyn Fn(&TrialRecord) -> Option<u32>| -> ArrayRef {
        Arc::new(records.iter().map(f).collect::<UInt32Array>())
    };
    let u8s = |v: Vec<Option<u8>>| -> ArrayRef { Arc::new(UInt8Array::from(v)) };
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(
            records.iter().map(|r| r.trial),
        )),
        Arc::new(UInt16Array::from_iter_values(
            records.iter().map(|r| r.context),
        )),
        u8s(records.iter().map(|r| r.goal).collect()),
        u8s(sphere),
        u8s(records.iter().map(|r| Some(r.arm)).collect()),
        u32s(&|r| r.expert),
        col(&|r| Some(r.prior)),
        col(&|r| Some(r.posterior)),
        col(&|r| Some(r.delta_c)),
        col(&|r| Some(r.goal_value)),
        u32s(&|r| r.transfer.as_ref().map(|t| t.teacher)),
        Arc::new(BooleanArray::from(
            records
                .iter()
                .map(|r| r.transfer.as_ref().map(|t| t.copied))
                .collect::<Vec<_>>(),
        )),
        Arc::new(StringArray::from(outcome)),
        u8s(object),
        Arc::new(BooleanArray::from(
            records.iter().map(|r| r.success).collect::<Vec<_>>(),
        )),
        u32s(&|r| Some(r.steps)),
        u32s(&|r| Some(r.new_contexts.len() as u32)),
        Arc::new(StringArray::from(rcf_text)),
        u8s(records
            .iter()
            .map(|r| r.discovered_goals.first().map(|&(_, s)| s))
            .collect()),
        col(&|r| Some(r.noise_sd)),
        u32s(&|r| Some(r.contexts_total)),
        u32s(&|r| Some(r.experts_total)),
        Arc::new(Float64Array::from_iter_values(perf.iter().map(|p| p[0]))),
        Arc::new(Float64Array::from_iter_values(perf.iter().map(|p| p[1]))),
        Arc::new(Float64Array::from_iter_values(perf.iter().map(|p| p[2]))),
        Arc::new(StringArray::from_iter_values(
            records.iter().map(|r| format!("{:016x}", r.state_digest)),
        )),
    ];
    // The list columns.
    columns.push(list(
        Arc::new(UInt16Array::from_iter_values(
            records.iter().flat_map(|r| r.goal_contexts.iter().copied()),
        )),
        records.iter().map(|r| r.goal_contexts.len()),
    )?);
    let floats = |probs: &dyn Fn(&TrialRecord) -> &[f64]| {
        list(
            Arc::new(Float64Array::from_iter_values(
                records.iter().flat_map(|r| probs(r).iter().copied()),
            )),
            records.iter().map(|r| probs(r).len()),
        )
    };
    columns.push(floats(&|r| &r.goal_probabilities)?);
    columns.push(floats(&|r| &r.expert_probabilities)?);
    let nc: Vec<_> = records.iter().flat_map(|r| r.new_contexts.iter()).collect();
    let new_contexts = structs(
        new_context_fields(),
        vec![
            Arc::new(UInt8Array::from_iter_values(nc.iter().map(|c| c.goal))),
            Arc::new(UInt16Array::from_iter_values(nc.iter().map(|c| c.context))),
            list(
                Arc::new(UInt32Array::from_iter_values(
                    nc.iter().flat_map(|c| c.experts.iter().copied()),
                )),
                nc.iter().map(|c| c.experts.len()),
            )?,
            Arc::new(
                nc.iter()
                    .map(|c| c.initialised_from)
                    .collect::<UInt16Array>(),
            ),
        ],
    )?;
    columns.push(list(
        new_contexts,
        records.iter().map(|r| r.new_contexts.len()),
    )?);
    let rcf = records.iter().flat_map(|r| r.rcf_added.iter());
    columns.push(list(
        structs(
            pair_fields("goal", "bits", DataType::UInt16),
            vec![
                Arc::new(UInt8Array::from_iter_values(rcf.clone().map(|p| p.0))),
                Arc::new(UInt16Array::from_iter_values(rcf.map(|p| p.1))),
            ],
        )?,
        records.iter().map(|r| r.rcf_added.len()),
    )?);
    let found = records.iter().flat_map(|r| r.discovered_goals.iter());
    columns.push(list(
        structs(
            pair_fields("goal", "sphere", DataType::UInt8),
            vec![
                Arc::new(UInt8Array::from_iter_values(found.clone().map(|p| p.0))),
                Arc::new(UInt8Array::from_iter_values(found.map(|p| p.1))),
            ],
        )?,
        records.iter().map(|r| r.discovered_goals.len()),
    )?);
    columns.push(Arc::new(
        records
            .iter()
            .map(|r| r.transfer.as_ref().map(|t| t.teacher_context))
            .collect::<UInt16Array>(),
    ));
    RecordBatch::try_new(schema.clone(), columns)
}

/// A recording's bytes and their index, shared by a [`Table`] and its streams.
pub struct Source {
    bytes: Vec<u8>,
    index: Index,
}

impl Source {
    /// `bytes` (a file as read) and [`cgrail::record::read_index`] of them.
    pub fn new(bytes: Vec<u8>, index: Index) -> Self {
        Source { bytes, index }
    }
}

/// The record batches of a [`Source`]'s intact trials, in trial order,
/// built as they are asked for (see the module doc).
struct Batches {
    schema: SchemaRef,
    source: Arc<Source>,
    /// The next used chunk to read.
    chunk: usize,
    /// Trials read and not yet in a batch (fewer than [`BATCH_ROWS`] and
    /// one chunk's).
    pending: Vec<TrialRecord>,
    tracker: Tracker,
}

impl Iterator for Batches {
    type Item = Result<RecordBatch, ArrowError>;

    fn next(&mut self) -> Option<Self::Item> {
        let chunks = self.source.index.chunks.len();
        while self.pending.len() < BATCH_ROWS && self.chunk < chunks {
            match self
                .source
                .index
                .chunk_trials(&self.source.bytes, self.chunk)
            {
                Ok(trials) => self.pending.extend(trials),
                Err(e) => {
                    self.chunk = chunks;
                    self.pending = Vec::new();
                    return Some(Err(ArrowError::ExternalError(Box::new(e))));
                }
            }
            self.chunk += 1;
        }
        if self.pending.is_empty() {
            return None;
        }
        let rest = self.pending.split_off(BATCH_ROWS.min(self.pending.len()));
        let rows = std::mem::replace(&mut self.pending, rest);
        Some(batch(&self.schema, &mut self.tracker, &rows))
    }
}

impl RecordBatchReader for Batches {
    fn schema(&self) -> SchemaRef {
        self.schema.clone()
    }
}

/// The trials of a recording, one row per trial (`cgrail.read`). Any Arrow
/// reader takes it through the Arrow PyCapsule interface:
/// `pyarrow.table(t)`, `polars.DataFrame(t)`.
#[pyclass(module = "cgrail", name = "Table", frozen)]
pub struct Table {
    schema: SchemaRef,
    source: Arc<Source>,
    path: String,
    warning: Option<String>,
}

impl Table {
    /// The table of `source`'s intact trials, read from `path`.
    pub fn new(source: Source, path: String) -> Self {
        Table {
            schema: schema(),
            warning: source.index.warning(),
            source: Arc::new(source),
            path,
        }
    }
}

#[pymethods]
impl Table {
    /// The Arrow C stream of the record batches (Arrow PyCapsule interface):
    /// a capsule named `arrow_array_stream` holding an `ArrowArrayStream`
    /// that the consumer moves out; each batch is built when the consumer
    /// asks for it (module doc). A `requested_schema` is ignored, as the
    /// interface allows: the table has one schema.
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyCapsule>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        let reader = Batches {
            schema: self.schema.clone(),
            source: self.source.clone(),
            chunk: 0,
            pending: Vec::new(),
            tracker: Tracker::new(),
        };
        let stream = FFI_ArrowArrayStream::new(Box::new(reader));
        // The capsule owns the stream; a consumer takes it by moving the
        // struct out and marking it released, so the drop then releases
        // nothing (the C stream interface's rule).
        PyCapsule::new_with_value(py, stream, c"arrow_array_stream")
    }

    /// The Arrow C schema of the table (Arrow PyCapsule interface): a
    /// capsule named `arrow_schema`.
    fn __arrow_c_schema__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyCapsule>> {
        let schema = FFI_ArrowSchema::try_from(self.schema.as_ref()).map_err(crate::arrow_err)?;
        PyCapsule::new_with_value(py, schema, c"arrow_schema")
    }

    fn __len__(&self) -> usize {
        self.num_rows()
    }

    /// Number of rows (intact trials).
    #[getter]
    fn num_rows(&self) -> usize {
        self.source.index.trials as usize
    }

    /// The column names, in order.
    #[getter]
    fn column_names(&self) -> Vec<String> {
        self.schema
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect()
    }

    /// The recording the table was read from.
    #[getter]
    fn path(&self) -> &str {
        &self.path
    }

    /// What is missing from a cut, damaged or interrupted recording (the
    /// CLI's warning), or None when every trial asked for is there.
    #[getter]
    fn warning(&self) -> Option<&str> {
        self.warning.as_deref()
    }

    fn __repr__(&self) -> String {
        format!(
            "cgrail.Table({} trials of {}, columns: {})",
            self.num_rows(),
            self.path,
            self.column_names().join(", ")
        )
    }
}
