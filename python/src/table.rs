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
//! one shorter), its columns filled a trial at a time. So a
//! table is the CSV export in Arrow form, not a second reading of the file,
//! and reading one holds the file, one chunk's decoded trials, the batch
//! being built and what the consumer keeps of the batches (`pa.table` keeps
//! them all, zero-copy): the trials never sit in memory twice. Streaming
//! twice gives the same batches. `python/benches/read_memory.py` measures
//! it.

use std::sync::Arc;

use arrow_array::builder::StringBuilder;
use arrow_array::ffi::FFI_ArrowSchema;
use arrow_array::ffi_stream::FFI_ArrowArrayStream;
use arrow_array::types::{ArrowPrimitiveType, UInt8Type, UInt16Type};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, ListArray, PrimitiveArray, RecordBatch,
    RecordBatchReader, StructArray, UInt8Array, UInt16Array, UInt32Array, UInt64Array,
};
use arrow_buffer::OffsetBuffer;
use arrow_schema::{ArrowError, DataType, Field, FieldRef, Fields, Schema, SchemaRef};
use cgrail::experiment::TrialRecord;
use cgrail::export::{
    CSV_COLUMNS, OWN_ONLY_COLUMNS, Tracker, digest_text, outcome_parts, outcome_text, rcf_text,
};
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
/// [`schema`] of an outside agent's recording (`open`): the columns it
/// does not have ([`OWN_ONLY_COLUMNS`]) are nullable, and null.
pub fn schema_of(open: bool) -> SchemaRef {
    let s = schema();
    if !open {
        return s;
    }
    let fields: Vec<Field> = s
        .fields()
        .iter()
        .map(|f| {
            let f = f.as_ref().clone();
            if OWN_ONLY_COLUMNS.contains(&f.name().as_str()) {
                f.with_nullable(true)
            } else {
                f
            }
        })
        .collect();
    Arc::new(Schema::new(fields))
}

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
        (Utf8, true),     // rcf_added ("goal:bits ...", null when none)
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

/// A list column of `{goal, <second>}` structs from `(goal, value)` items.
fn goal_pairs<T: ArrowPrimitiveType>(
    pairs: Items<(u8, T::Native)>,
    second: &str,
) -> Result<ArrayRef, ArrowError> {
    let (pairs, per_row) = pairs.finish();
    let (goals, values): (Vec<u8>, Vec<T::Native>) = pairs.into_iter().unzip();
    list(
        structs(
            pair_fields("goal", second, T::DATA_TYPE),
            vec![
                Arc::new(UInt8Array::from(goals)),
                Arc::new(PrimitiveArray::<T>::from_iter_values(values)),
            ],
        )?,
        per_row,
    )
}

/// A list column's items, and how many each row has.
struct Items<T> {
    items: Vec<T>,
    lengths: Vec<usize>,
}

impl<T: Copy> Items<T> {
    fn new(rows: usize) -> Self {
        Items {
            items: Vec::new(),
            lengths: Vec::with_capacity(rows),
        }
    }

    fn push(&mut self, row: &[T]) {
        self.items.extend_from_slice(row);
        self.lengths.push(row.len());
    }

    /// The items, and the list offsets of the rows.
    fn finish(mut self) -> (Vec<T>, Vec<usize>) {
        self.items.shrink_to_fit();
        (self.items, self.lengths)
    }
}

/// The columns of one record batch, filled one trial at a time: the
/// values of [`schema`]'s columns, in its order.
struct Rows {
    trial: Vec<u64>,
    context: Vec<u16>,
    goal: Vec<Option<u8>>,
    sphere: Vec<Option<u8>>,
    arm: Vec<u8>,
    expert: Vec<Option<u32>>,
    prior: Vec<f64>,
    posterior: Vec<f64>,
    delta_c: Vec<f64>,
    goal_value: Vec<f64>,
    transfer_teacher: Vec<Option<u32>>,
    transfer_copied: Vec<Option<bool>>,
    outcome: StringBuilder,
    object: Vec<Option<u8>>,
    success: Vec<bool>,
    steps: Vec<u32>,
    new_contexts: Vec<u32>,
    rcf_added: StringBuilder,
    discovered_sphere: Vec<Option<u8>>,
    noise_sd: Vec<f64>,
    contexts_total: Vec<u32>,
    experts_total: Vec<u32>,
    perf: [Vec<f64>; 3],
    state_digest: StringBuilder,
    goal_contexts: Items<u16>,
    goal_probabilities: Items<f64>,
    expert_probabilities: Items<f64>,
    /// `new_context_list`: how many new contexts each row has, then their fields.
    new_context_list: Vec<usize>,
    nc_goal: Vec<u8>,
    nc_context: Vec<u16>,
    nc_experts: Items<u32>,
    nc_initialised_from: Vec<Option<u16>>,
    rcf_added_list: Items<(u8, u16)>,
    discovered_goals: Items<(u8, u8)>,
    transfer_teacher_context: Vec<Option<u16>>,
}

impl Rows {
    /// Room for `n` rows.
    fn new(n: usize) -> Self {
        fn v<T>(n: usize) -> Vec<T> {
            Vec::with_capacity(n)
        }
        Rows {
            trial: v(n),
            context: v(n),
            goal: v(n),
            sphere: v(n),
            arm: v(n),
            expert: v(n),
            prior: v(n),
            posterior: v(n),
            delta_c: v(n),
            goal_value: v(n),
            transfer_teacher: v(n),
            transfer_copied: v(n),
            outcome: StringBuilder::with_capacity(n, 8 * n),
            object: v(n),
            success: v(n),
            steps: v(n),
            new_contexts: v(n),
            rcf_added: StringBuilder::with_capacity(n, 0),
            discovered_sphere: v(n),
            noise_sd: v(n),
            contexts_total: v(n),
            experts_total: v(n),
            perf: [v(n), v(n), v(n)],
            state_digest: StringBuilder::with_capacity(n, 16 * n),
            goal_contexts: Items::new(n),
            goal_probabilities: Items::new(n),
            expert_probabilities: Items::new(n),
            new_context_list: v(n),
            nc_goal: Vec::new(),
            nc_context: Vec::new(),
            nc_experts: Items::new(0),
            nc_initialised_from: Vec::new(),
            rcf_added_list: Items::new(n),
            discovered_goals: Items::new(n),
            transfer_teacher_context: v(n),
        }
    }

    fn len(&self) -> usize {
        self.trial.len()
    }

    /// Add `r`'s row; `perf` and `sphere` are the export annotations
    /// ([`Tracker::observe`] of `r`, then [`Tracker::sphere`] of its goal).
    fn push(
        &mut self,
        header: &cgrail::record::RecordingHeader,
        r: &TrialRecord,
        perf: [f64; 3],
        sphere: Option<u8>,
    ) {
        self.trial.push(r.trial);
        self.context.push(r.context);
        self.goal.push(r.goal);
        self.sphere.push(sphere);
        self.arm.push(r.arm);
        self.expert.push(r.expert);
        self.prior.push(r.prior);
        self.posterior.push(r.posterior);
        self.delta_c.push(r.delta_c);
        self.goal_value.push(r.goal_value);
        self.transfer_teacher
            .push(r.transfer.as_ref().map(|t| t.teacher));
        self.transfer_copied
            .push(r.transfer.as_ref().map(|t| t.copied));
        let (_, object) = outcome_parts(r.outcome);
        self.outcome.append_value(outcome_text(header, r));
        self.object.push(object);
        self.success.push(r.success);
        self.steps.push(r.steps);
        self.new_contexts.push(r.new_contexts.len() as u32);
        // The CSV's empty cell: null, not "".
        if r.rcf_added.is_empty() {
            self.rcf_added.append_null();
        } else {
            self.rcf_added.append_value(rcf_text(&r.rcf_added));
        }
        self.discovered_sphere
            .push(r.discovered_goals.first().map(|&(_, s)| s));
        self.noise_sd.push(r.noise_sd);
        self.contexts_total.push(r.contexts_total);
        self.experts_total.push(r.experts_total);
        for (column, p) in self.perf.iter_mut().zip(perf) {
            column.push(p);
        }
        self.state_digest.append_value(digest_text(r.state_digest));
        self.goal_contexts.push(&r.goal_contexts);
        self.goal_probabilities.push(&r.goal_probabilities);
        self.expert_probabilities.push(&r.expert_probabilities);
        self.new_context_list.push(r.new_contexts.len());
        for c in &r.new_contexts {
            self.nc_goal.push(c.goal);
            self.nc_context.push(c.context);
            self.nc_experts.push(&c.experts);
            self.nc_initialised_from.push(c.initialised_from);
        }
        self.rcf_added_list.push(&r.rcf_added);
        self.discovered_goals.push(&r.discovered_goals);
        self.transfer_teacher_context
            .push(r.transfer.as_ref().map(|t| t.teacher_context));
    }

    /// The record batch of the rows pushed.
    fn finish(mut self, schema: &SchemaRef) -> Result<RecordBatch, ArrowError> {
        fn a<T: Into<A>, A: Array + 'static>(v: T) -> ArrayRef {
            Arc::new(v.into())
        }
        let [left, centre, right] = self.perf;
        let mut columns: Vec<ArrayRef> = vec![
            a::<_, UInt64Array>(self.trial),
            a::<_, UInt16Array>(self.context),
            a::<_, UInt8Array>(self.goal),
            a::<_, UInt8Array>(self.sphere),
            a::<_, UInt8Array>(self.arm),
            a::<_, UInt32Array>(self.expert),
            a::<_, Float64Array>(self.prior),
            a::<_, Float64Array>(self.posterior),
            a::<_, Float64Array>(self.delta_c),
            a::<_, Float64Array>(self.goal_value),
            a::<_, UInt32Array>(self.transfer_teacher),
            a::<_, BooleanArray>(self.transfer_copied),
            Arc::new(self.outcome.finish()),
            a::<_, UInt8Array>(self.object),
            a::<_, BooleanArray>(self.success),
            a::<_, UInt32Array>(self.steps),
            a::<_, UInt32Array>(self.new_contexts),
            Arc::new(self.rcf_added.finish()),
            a::<_, UInt8Array>(self.discovered_sphere),
            a::<_, Float64Array>(self.noise_sd),
            a::<_, UInt32Array>(self.contexts_total),
            a::<_, UInt32Array>(self.experts_total),
            a::<_, Float64Array>(left),
            a::<_, Float64Array>(centre),
            a::<_, Float64Array>(right),
            Arc::new(self.state_digest.finish()),
        ];
        // The list columns.
        let (items, lengths) = self.goal_contexts.finish();
        columns.push(list(a::<_, UInt16Array>(items), lengths)?);
        for probs in [self.goal_probabilities, self.expert_probabilities] {
            let (items, lengths) = probs.finish();
            columns.push(list(a::<_, Float64Array>(items), lengths)?);
        }
        let (experts, per_context) = self.nc_experts.finish();
        let new_contexts = structs(
            new_context_fields(),
            vec![
                a::<_, UInt8Array>(self.nc_goal),
                a::<_, UInt16Array>(self.nc_context),
                list(a::<_, UInt32Array>(experts), per_context)?,
                a::<_, UInt16Array>(self.nc_initialised_from),
            ],
        )?;
        columns.push(list(new_contexts, self.new_context_list)?);
        columns.push(goal_pairs::<UInt16Type>(self.rcf_added_list, "bits")?);
        columns.push(goal_pairs::<UInt8Type>(self.discovered_goals, "sphere")?);
        columns.push(a::<_, UInt16Array>(self.transfer_teacher_context));
        // An outside agent's: what it does not have is null.
        for (column, field) in columns.iter_mut().zip(schema.fields()) {
            if field.is_nullable() && OWN_ONLY_COLUMNS.contains(&field.name().as_str()) {
                *column = arrow_array::new_null_array(field.data_type(), column.len());
            }
        }
        RecordBatch::try_new(schema.clone(), columns)
    }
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
    /// The trials of the chunk read last that are not yet in a batch.
    trials: std::vec::IntoIter<TrialRecord>,
    /// The batch being built.
    rows: Rows,
    /// Rows of the table not yet handed over in a batch.
    left: usize,
    tracker: Tracker,
}

impl Batches {
    fn new(schema: SchemaRef, source: Arc<Source>) -> Self {
        let left = source.index.trials as usize;
        Batches {
            schema,
            source,
            chunk: 0,
            trials: Vec::new().into_iter(),
            rows: Rows::new(left.min(BATCH_ROWS)),
            left,
            tracker: Tracker::new(),
        }
    }

    /// The batch of the rows built, making room for the next one.
    fn hand_over(&mut self) -> Result<RecordBatch, ArrowError> {
        self.left = self.left.saturating_sub(self.rows.len());
        let next = Rows::new(self.left.min(BATCH_ROWS));
        std::mem::replace(&mut self.rows, next).finish(&self.schema)
    }
}

impl Iterator for Batches {
    type Item = Result<RecordBatch, ArrowError>;

    fn next(&mut self) -> Option<Self::Item> {
        let chunks = self.source.index.chunks.len();
        loop {
            while let Some(r) = self.trials.next() {
                let perf = self.tracker.observe(&r);
                let sphere = self.tracker.sphere(r.goal);
                self.rows.push(&self.source.index.header, &r, perf, sphere);
                if self.rows.len() == BATCH_ROWS {
                    return Some(self.hand_over());
                }
            }
            if self.chunk == chunks {
                return (self.rows.len() > 0).then(|| self.hand_over());
            }
            match self
                .source
                .index
                .chunk_trials(&self.source.bytes, self.chunk)
            {
                Ok(trials) => self.trials = trials.into_iter(),
                Err(e) => {
                    self.chunk = chunks;
                    self.rows = Rows::new(0);
                    return Some(Err(ArrowError::ExternalError(Box::new(e))));
                }
            }
            self.chunk += 1;
        }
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

/// The run a table's trials come from, as the schema's metadata: the keys
/// `cgrail.system`, `cgrail.seed`, `cgrail.trials` (asked for),
/// `cgrail.config_fingerprint` ([`cgrail::Config::fingerprint`]),
/// `cgrail.config` (its TOML), `cgrail.version` (of the cgrail that
/// recorded it), `cgrail.format_version`, `cgrail.path`, for an outside
/// agent's recording `cgrail.outside` (`true`) and, for a cut, damaged or
/// interrupted file, `cgrail.warning`.
fn run_metadata(index: &Index, path: &str) -> std::collections::HashMap<String, String> {
    let h = &index.header;
    let mut m = std::collections::HashMap::new();
    let mut put = |k: &str, v: String| m.insert(format!("cgrail.{k}"), v);
    put("system", h.system_name().to_string());
    put("seed", h.spec.seed.to_string());
    put("trials", h.spec.trials.to_string());
    put("config_fingerprint", h.spec.config.fingerprint());
    put("config", h.config_text());
    put("version", h.cgrail_version.clone());
    put("format_version", h.format_version.to_string());
    put("path", path.to_string());
    if h.is_open() {
        put("outside", "true".to_string());
    }
    if let Some(w) = index.warning() {
        put("warning", w);
    }
    m
}

impl Table {
    /// The table of `source`'s intact trials, read from `path`.
    pub fn new(source: Source, path: String) -> Self {
        let meta = run_metadata(&source.index, &path);
        let fields = schema_of(source.index.header.is_open()).fields().clone();
        Table {
            schema: Arc::new(Schema::new_with_metadata(fields, meta)),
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
        let reader = Batches::new(self.schema.clone(), self.source.clone());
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
