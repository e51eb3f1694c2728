//! The append-only, hash-chained journal (`journal.jsonl`). The state of every stage is a fold
//! over it ([`crate::stages::StageStatus`]); nothing else is authoritative.
//!
//! Each line is one JSON object whose `prev` field is the sha256 of the previous line's bytes
//! (64 zeros for the first). Appends hold an exclusive lock on `journal.lock` and are fsynced,
//! always after the objects they name are durable. A crash mid-append leaves a torn last line
//! (no final newline): readers report it and ignore it, and the next append moves the fragment
//! to `journal.torn.N` before writing, so nothing else is lost.

use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::{ObjectId, Result, StoreError, hex, io_err};

/// One event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Event {
    /// A process took ownership of a stage key and started (or resumed) it.
    StageStarted {
        /// Stage key (hex sha256).
        key: String,
        /// Stage name (`pack`, `traverse`, …).
        stage: String,
        /// Input artefact ids.
        inputs: Vec<String>,
        /// Canonical resolved parameters.
        params: serde_json::Value,
        /// Crate version.
        code_version: String,
        /// Command line.
        argv: Vec<String>,
        /// Host name.
        host: String,
        /// Process id.
        pid: u32,
        /// The checkpoint it resumed from, if any.
        resumed_from: Option<String>,
    },
    /// A checkpoint or snapshot object became durable.
    Checkpoint {
        /// Stage key.
        key: String,
        /// `checkpoint` (resumable) or `snapshot` (for analysis).
        label: String,
        /// Step of the state.
        step: u64,
        /// Simulated time (s).
        t: f64,
        /// Object id.
        object: String,
    },
    /// A stage finished; its outputs are durable.
    StageFinished {
        /// Stage key.
        key: String,
        /// Stage name.
        stage: String,
        /// Named output objects; `artifact` is the stage's result.
        outputs: BTreeMap<String, String>,
        /// Wall time of this process's share of the work (s).
        wall_s: f64,
    },
    /// A stage stopped with an error (or was interrupted); it can be resumed.
    StageFailed {
        /// Stage key.
        key: String,
        /// Stage name.
        stage: String,
        /// What happened.
        error: String,
    },
}

impl Event {
    /// The stage key the event is about.
    pub fn key(&self) -> &str {
        match self {
            Event::StageStarted { key, .. }
            | Event::Checkpoint { key, .. }
            | Event::StageFinished { key, .. }
            | Event::StageFailed { key, .. } => key,
        }
    }

    /// Short name of the event type.
    pub fn type_name(&self) -> &'static str {
        match self {
            Event::StageStarted { .. } => "stage_started",
            Event::Checkpoint { .. } => "checkpoint",
            Event::StageFinished { .. } => "stage_finished",
            Event::StageFailed { .. } => "stage_failed",
        }
    }

    /// Objects the event names.
    pub fn objects(&self) -> Vec<ObjectId> {
        let parse = |s: &String| s.parse::<ObjectId>().ok();
        match self {
            Event::StageStarted {
                inputs,
                resumed_from,
                ..
            } => inputs
                .iter()
                .chain(resumed_from.iter())
                .filter_map(parse)
                .collect(),
            Event::Checkpoint { object, .. } => parse(object).into_iter().collect(),
            Event::StageFinished { outputs, .. } => outputs.values().filter_map(parse).collect(),
            Event::StageFailed { .. } => Vec::new(),
        }
    }
}

/// A journal line as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JournalEntry {
    /// sha256 of the previous line.
    pub prev: String,
    /// Unix time (s).
    pub time: f64,
    /// The event.
    #[serde(flatten)]
    pub event: Event,
}

/// The result of reading the journal with its checks.
#[derive(Debug, Default)]
pub struct JournalRead {
    /// Valid entries in order.
    pub entries: Vec<JournalEntry>,
    /// Things worth reporting that lose nothing (a torn last line).
    pub notes: Vec<String>,
    /// Damage before the last line (a broken chain, an unparsable line).
    pub errors: Vec<String>,
    /// The 1-based line of each entry of `errors` (0 where the file could not be read).
    pub error_lines: Vec<usize>,
}

/// Handle on a store's journal.
#[derive(Debug, Clone)]
pub struct Journal {
    path: PathBuf,
    lock_path: PathBuf,
}

const GENESIS: &str = "0000000000000000000000000000000000000000000000000000000000000000";

fn line_hash(line: &[u8]) -> String {
    hex(&Sha256::digest(line))
}

impl Journal {
    /// The journal of the store at `root`.
    pub fn new(root: &Path) -> Self {
        Journal {
            path: root.join("journal.jsonl"),
            lock_path: root.join("journal.lock"),
        }
    }

    /// Path of the journal file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one event under the journal lock, fsynced.
    pub fn append(&self, event: Event) -> Result<()> {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0);
        self.append_entries([(now, event)])
    }

    /// Appends events with the times they carry (an import keeps the source's), chained
    /// after the last line, in one write under the journal lock, fsynced once.
    pub fn append_entries(&self, events: impl IntoIterator<Item = (f64, Event)>) -> Result<()> {
        let lock = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&self.lock_path)
            .map_err(io_err("open", &self.lock_path))?;
        lock.lock().map_err(io_err("lock", &self.lock_path))?;
        let mut f = OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&self.path)
            .map_err(io_err("open", &self.path))?;
        let (mut prev, end) = self.tail(&mut f)?;
        f.seek(SeekFrom::Start(end))
            .map_err(io_err("seek", &self.path))?;
        let mut lines = Vec::new();
        for (time, event) in events {
            let entry = JournalEntry { prev, time, event };
            let line = serde_json::to_vec(&entry).expect("events serialise");
            prev = line_hash(&line);
            lines.extend_from_slice(&line);
            lines.push(b'\n');
        }
        f.write_all(&lines)
            .map_err(io_err("append to", &self.path))?;
        f.sync_data().map_err(io_err("fsync", &self.path))?;
        drop(lock);
        Ok(())
    }

    /// Hash of the last complete line and the offset just after it. A torn fragment after it
    /// is moved to `journal.torn.N` and cut off.
    fn tail(&self, f: &mut File) -> Result<(String, u64)> {
        let len = f.metadata().map_err(io_err("stat", &self.path))?.len();
        if len == 0 {
            return Ok((GENESIS.to_string(), 0));
        }
        // Read backwards in growing windows until a complete last line is in view.
        let mut window = 64 * 1024u64;
        loop {
            let start = len.saturating_sub(window);
            f.seek(SeekFrom::Start(start))
                .map_err(io_err("seek", &self.path))?;
            let mut buf = Vec::new();
            f.read_to_end(&mut buf)
                .map_err(io_err("read", &self.path))?;
            // End of the last complete line.
            let complete_end = match buf.iter().rposition(|&b| b == b'\n') {
                Some(p) => p + 1,
                None if start == 0 => 0,
                None => {
                    window *= 4;
                    continue;
                }
            };
            if complete_end < buf.len() {
                let torn = &buf[complete_end..];
                let mut k = 0;
                let torn_path = loop {
                    let p = self.path.with_file_name(format!("journal.torn.{k}"));
                    if !p.exists() {
                        break p;
                    }
                    k += 1;
                };
                fs::write(&torn_path, torn).map_err(io_err("save torn line to", &torn_path))?;
                f.set_len(start + complete_end as u64)
                    .map_err(io_err("truncate torn line of", &self.path))?;
            }
            if complete_end == 0 {
                return Ok((GENESIS.to_string(), 0));
            }
            let body = &buf[..complete_end - 1];
            let line_start = match body.iter().rposition(|&b| b == b'\n') {
                Some(p) => p + 1,
                None if start == 0 => 0,
                None => {
                    window *= 4;
                    continue;
                }
            };
            return Ok((line_hash(&body[line_start..]), start + complete_end as u64));
        }
    }

    /// Reads every valid entry, checking the chain; damage is reported, not fatal.
    pub fn read_checked(&self) -> JournalRead {
        let mut out = JournalRead::default();
        let data = match fs::read(&self.path) {
            Ok(d) => d,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return out,
            Err(e) => {
                out.errors.push(format!("{}: {e}", self.path.display()));
                out.error_lines.push(0);
                return out;
            }
        };
        let mut prev = GENESIS.to_string();
        let mut pos = 0;
        let mut lineno = 0;
        while pos < data.len() {
            lineno += 1;
            let Some(nl) = data[pos..].iter().position(|&b| b == b'\n') else {
                out.notes.push(format!(
                    "journal line {lineno} is torn ({} bytes without a newline, a write cut \
                     short): ignored",
                    data.len() - pos
                ));
                break;
            };
            let line = &data[pos..pos + nl];
            pos += nl + 1;
            match serde_json::from_slice::<JournalEntry>(line) {
                Ok(e) => {
                    if e.prev != prev {
                        out.error_lines.push(lineno);
                        out.errors.push(format!(
                            "journal line {lineno}: hash chain broken (prev {} ≠ {})",
                            &e.prev[..12.min(e.prev.len())],
                            &prev[..12]
                        ));
                    }
                    out.entries.push(e);
                }
                Err(err) => {
                    out.error_lines.push(lineno);
                    out.errors
                        .push(format!("journal line {lineno} does not parse: {err}"));
                }
            }
            prev = line_hash(line);
        }
        out
    }

    /// Reads the entries, failing on damage before the last line.
    pub fn read(&self) -> Result<Vec<JournalEntry>> {
        let r = self.read_checked();
        if let Some(first) = r.errors.first() {
            let line = r.error_lines.first().copied().unwrap_or(0);
            // The line is in the error's own field: strip it from the reason.
            let reason = first
                .strip_prefix(&format!("journal line {line}"))
                .map(|r| r.trim_start_matches(':').trim().to_string())
                .unwrap_or_else(|| first.clone());
            return Err(StoreError::Journal {
                path: self.path.clone(),
                line,
                reason: format!(
                    "{reason}{}; `dragnet verify` lists the damage",
                    if r.errors.len() > 1 {
                        format!(" (and {} more damaged lines)", r.errors.len() - 1)
                    } else {
                        String::new()
                    }
                ),
            });
        }
        Ok(r.entries)
    }
}
