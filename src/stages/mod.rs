//! Stages: pure functions of their key (ARCHITECTURE.md, "Data flow").
//!
//! `key = sha256(stage name, canonical resolved parameters, input artefact ids, format
//! version)`. [`begin`] folds the journal: a finished key is returned as cached; otherwise it
//! takes the key's lock (two processes never run one key at once), finds the newest checkpoint
//! that still reads back intact, and records `stage_started`. The stage then calls
//! [`Running::checkpoint`] as it goes and [`Running::finish`] at the end.

pub mod analyze;
pub mod build;
mod energy_watch;
pub mod fingerprint;
pub mod pack;
pub mod traverse;

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::store::{Event, FORMAT_VERSION, ObjectId, Store, StoreError, Stored, hex};

/// The objects a stored object names, for `verify`'s and `gc`'s reachability: an analysis
/// its run, and the traverse objects' parts ([`traverse::references`]). `body` is the encoded
/// value, as [`Store::read_raw`] returns it.
pub fn references(kind: &str, body: &[u8]) -> Vec<ObjectId> {
    if kind == crate::artifact::Analysis::KIND {
        crate::store::codec::decode::<crate::artifact::Analysis>(body)
            .map_or(Vec::new(), |a| vec![a.run])
    } else {
        traverse::references(kind, body)
    }
}

/// A stage key.
pub fn stage_key(stage: &str, params: &serde_json::Value, inputs: &[ObjectId]) -> String {
    let mut h = Sha256::new();
    h.update(b"dragnet-stage\n");
    h.update(stage.as_bytes());
    h.update(b"\n");
    h.update(serde_json::to_vec(params).expect("params serialise"));
    h.update(b"\n");
    for i in inputs {
        h.update(i.hex().as_bytes());
        h.update(b",");
    }
    h.update(format!("\nformat {FORMAT_VERSION}").as_bytes());
    hex(&h.finalize())
}

/// Canonical JSON of resolved parameters (struct fields in declaration order).
pub fn canonical_params<T: Serialize>(params: &T) -> serde_json::Value {
    serde_json::to_value(params).expect("params serialise")
}

/// What the journal says about one key.
#[derive(Debug, Default, Clone)]
pub struct StageStatus {
    /// Outputs, if finished.
    pub finished: Option<BTreeMap<String, String>>,
    /// Checkpoint objects in journal order (oldest first), with step.
    pub checkpoints: Vec<(u64, ObjectId)>,
    /// Wall-clock time (s since the epoch) and step of each checkpoint, in journal order:
    /// how fast the stage ran (`study::progress`).
    pub checkpoint_times: Vec<(f64, u64)>,
    /// Snapshot objects in journal order, with step and time.
    pub snapshots: Vec<(u64, f64, ObjectId)>,
    /// How many times the stage was started (a resume counts).
    pub starts: usize,
    /// Failures and interruptions recorded.
    pub failures: Vec<String>,
    /// Wall time of the finishing process's share of the work (s), if finished.
    pub wall_s: Option<f64>,
}

/// Folds the journal for `key`.
pub fn status(store: &Store, key: &str) -> Result<StageStatus, StoreError> {
    let mut s = StageStatus::default();
    for e in store.journal().read()? {
        if e.event.key() == key {
            fold(&mut s, e);
        }
    }
    Ok(s)
}

/// What [`status`] gives for every key of the journal, from one read: for walking many
/// stages (a sweep's points) without reading the journal once per key.
#[derive(Debug, Default)]
pub struct Statuses {
    by_key: BTreeMap<String, StageStatus>,
    /// What a key the journal never names has: nothing recorded.
    none: StageStatus,
}

impl Statuses {
    /// Reads and folds the whole journal.
    pub fn read(store: &Store) -> Result<Self, StoreError> {
        let mut all: BTreeMap<String, StageStatus> = BTreeMap::new();
        for e in store.journal().read()? {
            let key = e.event.key().to_string();
            fold(all.entry(key).or_default(), e);
        }
        Ok(Statuses {
            by_key: all,
            none: StageStatus::default(),
        })
    }

    /// The status of `key` (that of a key the journal never names: nothing recorded).
    pub fn get(&self, key: &str) -> &StageStatus {
        self.by_key.get(key).unwrap_or(&self.none)
    }
}

/// Adds one journal entry of a key to its status.
fn fold(s: &mut StageStatus, e: crate::store::JournalEntry) {
    match e.event {
        Event::StageStarted { .. } => s.starts += 1,
        Event::Checkpoint {
            label,
            step,
            t,
            object,
            ..
        } => {
            if let Ok(id) = object.parse() {
                if label == "checkpoint" {
                    s.checkpoints.push((step, id));
                    s.checkpoint_times.push((e.time, step));
                } else {
                    s.snapshots.push((step, t, id));
                }
            }
        }
        Event::StageFinished {
            outputs, wall_s, ..
        } => {
            s.finished = Some(outputs);
            s.wall_s = Some(wall_s);
        }
        Event::StageFailed { error, .. } => s.failures.push(error),
    }
}

/// The outcome of [`begin`].
pub enum Begin {
    /// Already finished: the outputs.
    Cached(BTreeMap<String, String>),
    /// This process owns the key now.
    Run(Running),
}

/// A stage being run by this process (holds the key's lock).
pub struct Running {
    store: Store,
    /// Stage key.
    pub key: String,
    /// Stage name.
    pub stage: String,
    /// Newest intact checkpoint to resume from.
    pub resume: Option<ObjectId>,
    _lock: File,
    started: std::time::Instant,
    /// Set once the stage journaled its end (finished or failed).
    ended: std::cell::Cell<bool>,
}

impl Drop for Running {
    /// A stage that returns an error before journaling its end (an I/O error, a store error
    /// mid-run) still leaves a `stage_failed` event, so the journal says the stage stopped;
    /// the command prints the error itself. Best effort: a journal that cannot be written
    /// (a full disk) gets nothing.
    fn drop(&mut self) {
        if !self.ended.get() {
            let _ = self.store.journal().append(Event::StageFailed {
                key: self.key.clone(),
                stage: self.stage.clone(),
                error: "stopped with an error before finishing (the command printed it); \
                        its checkpoints are intact: rerun the same command to resume"
                    .into(),
            });
        }
    }
}

/// Set by SIGINT/SIGTERM; long stages poll it between blocks of steps, write a checkpoint and
/// stop.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            let _ = signal_hook::flag::register(sig, Arc::clone(&flag));
        }
        flag
    })
    .clone()
}

/// Whether an interrupt was requested.
pub fn interrupted() -> bool {
    interrupt_flag().load(Ordering::Relaxed)
}

/// The journal's `stage_failed` error of a stage that stopped on a signal after writing a
/// checkpoint: it resumes when rerun, so `sweep --status` calls it interrupted, not failed.
pub const INTERRUPTED_BY_SIGNAL: &str = "interrupted by a signal; checkpoint written";

/// Error of a stage: the store, or the stage's own failure.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    /// Store failure.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The run stopped on a signal after writing a checkpoint.
    #[error("stage {stage} {key} interrupted at step {step}: checkpoint written, rerun to resume")]
    Interrupted {
        /// Stage name.
        stage: String,
        /// Key.
        key: String,
        /// Step of the checkpoint.
        step: u64,
    },
    /// The integration became unstable: what went wrong and when, and the last good
    /// checkpoint to continue from with a smaller step.
    #[error(
        "stage traverse: unstable: {what}. integration.dt is too large for these contacts (or \
         the scene is extreme). The last good checkpoint is {last_good} at t = {last_good_t:.5} \
         s; continue from it with a smaller step: dragnet traverse SCENE --from {last_good} \
         --set integration.dt=<smaller>"
    )]
    Unstable {
        /// Step at which it was detected.
        step: u64,
        /// Time at which it was detected (s).
        t: f64,
        /// What was seen (non-finite state, energy from nowhere, an overlap too deep).
        what: String,
        /// The last checkpoint written before it.
        last_good: ObjectId,
        /// Its time (s).
        last_good_t: f64,
    },
    /// The physics failed (a packing that cannot be made, a non-finite packing).
    #[error("stage {stage}: {message}")]
    Failed {
        /// Stage name.
        stage: String,
        /// What happened, where, and what to change.
        message: String,
    },
}

/// The artefact id a finished stage recorded under `name` in its outputs; a value that is not
/// an id is journal damage.
pub fn output_id(
    outputs: &BTreeMap<String, String>,
    name: &str,
    key: &str,
) -> Result<ObjectId, StoreError> {
    let text = outputs.get(name).map_or("", String::as_str);
    text.parse().map_err(|e| StoreError::Corrupt {
        id: key.to_string(),
        reason: format!("the journal's `{name}` output of this stage key: {e}"),
    })
}

/// Starts or resumes `stage` with canonical `params` and `inputs`, or returns its cached
/// outputs. Blocks while another process runs the same key, then re-reads the journal.
pub fn begin(
    store: &Store,
    stage: &str,
    params: &serde_json::Value,
    inputs: &[ObjectId],
) -> Result<Begin, StageError> {
    let key = stage_key(stage, params, inputs);
    if let Some(out) = cached_outputs(store, &key)? {
        return Ok(Begin::Cached(out));
    }
    let lock_path: PathBuf = store.root().join("locks").join(format!("{key}.lock"));
    let lock = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .map_err(crate::store::io_err("open", &lock_path))?;
    lock.lock()
        .map_err(crate::store::io_err("lock", &lock_path))?;
    // Another process may have finished it while we waited.
    if let Some(out) = cached_outputs(store, &key)? {
        return Ok(Begin::Cached(out));
    }
    let st = status(store, &key)?;
    let resume = st
        .checkpoints
        .iter()
        .rev()
        .map(|(_, id)| *id)
        .find(|id| store.read_raw(id).is_ok());
    store.journal().append(Event::StageStarted {
        key: key.clone(),
        stage: stage.to_string(),
        inputs: inputs.iter().map(|i| i.hex()).collect(),
        params: params.clone(),
        code_version: env!("CARGO_PKG_VERSION").to_string(),
        argv: std::env::args().collect(),
        host: hostname(),
        pid: std::process::id(),
        resumed_from: resume.map(|i| i.hex()),
    })?;
    Ok(Begin::Run(Running {
        store: store.clone(),
        key,
        stage: stage.to_string(),
        resume,
        _lock: lock,
        started: std::time::Instant::now(),
        ended: std::cell::Cell::new(false),
    }))
}

fn cached_outputs(
    store: &Store,
    key: &str,
) -> Result<Option<BTreeMap<String, String>>, StoreError> {
    let st = status(store, key)?;
    Ok(st.finished.filter(|outs| {
        outs.values()
            .all(|id| id.parse().is_ok_and(|id| store.read_raw(&id).is_ok()))
    }))
}

impl Running {
    /// The store.
    pub fn store(&self) -> &Store {
        &self.store
    }

    /// Stores `value` as a checkpoint (`label = "checkpoint"`) or snapshot and journals it.
    pub fn checkpoint<T: Stored>(
        &self,
        label: &str,
        step: u64,
        t: f64,
        value: &T,
    ) -> Result<ObjectId, StoreError> {
        let id = self.store.save(value)?;
        self.store.journal().append(Event::Checkpoint {
            key: self.key.clone(),
            label: label.to_string(),
            step,
            t,
            object: id.hex(),
        })?;
        Ok(id)
    }

    /// Records the outputs; the stage is done.
    pub fn finish(self, outputs: BTreeMap<String, String>) -> Result<(), StoreError> {
        self.ended.set(true);
        self.store.journal().append(Event::StageFinished {
            key: self.key.clone(),
            stage: self.stage.clone(),
            outputs,
            wall_s: self.started.elapsed().as_secs_f64(),
        })
    }

    /// Records a failure or interruption; the checkpoints stay valid for a resume.
    pub fn fail(&self, error: &str) -> Result<(), StoreError> {
        self.ended.set(true);
        self.store.journal().append(Event::StageFailed {
            key: self.key.clone(),
            stage: self.stage.clone(),
            error: error.to_string(),
        })
    }
}

/// This machine's host name, as the journal records it.
pub fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}
