//! `import`: another store's finished stages copied into this one: the stores of a sweep
//! split across machines, or a side study merged into the main one, so that a later sweep
//! or report finds those stages cached instead of simulating them again.
//!
//! It loses nothing on either side. The source is only read (its temporary files are not
//! even swept). Every object is decoded and re-hashed, then hard-linked (on the same file
//! system: object files are immutable, so two stores may share one) or copied, through
//! `tmp/` and a rename; all of them are durable before one locked
//! journal write names them, so an interrupted import leaves at most orphans (which `gc`
//! removes) and never a journal that names a missing object. The events are the source's
//! own (the command line, host and process that ran each stage), appended in their order
//! and with their original times, so that `dragnet log` and a sweep's rate estimate read
//! them as they happened. A stage that this store has finished, or that a process runs here
//! now, is left alone; a source that `verify` would call damaged is refused.

use std::collections::BTreeSet;
use std::fs;

use super::journal::JournalEntry;
use super::{Event, ObjectId, Store, StoreError, walk_references};

/// What an import found, and copied unless it was a dry run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportReport {
    /// The stages imported, (key, stage name), in the source journal's order.
    pub stages: Vec<(String, String)>,
    /// Stages finished in the source that this store had finished already.
    pub already: usize,
    /// Stages finished in the source that a process here holds the lock of (left alone).
    pub running: Vec<String>,
    /// Objects brought in (or, for a dry run, to bring in).
    pub copied: usize,
    /// Of those, how many are hard links to the source's files (same file system; an object
    /// file is never modified, so the two stores may share it) rather than copies.
    pub linked: usize,
    /// Bytes of the copied objects' files.
    pub bytes: u64,
    /// Objects the imported stages need that this store held intact already.
    pub present: usize,
    /// Journal events appended (or, for a dry run, to append).
    pub events: usize,
    /// Nothing was written.
    pub dry_run: bool,
}

/// Why an import did not run.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The source is this store.
    #[error("{0} is this store itself: import reads another store")]
    SameStore(String),
    /// The source is damaged.
    #[error(
        "the source store {root} is damaged ({first}): nothing was imported; \
         `dragnet verify --store {root}` lists the damage"
    )]
    SourceDamaged {
        /// The source's root.
        root: String,
        /// The first problem found.
        first: String,
    },
    /// A store could not be read or written.
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl Store {
    /// Copies every stage that `source` has finished and this store has not into this store
    /// (see the module's documentation); `references` is [`Store::verify_with`]'s, giving the
    /// objects an object names. With `dry_run`, reports what it would copy and writes
    /// nothing.
    pub fn import_from(
        &self,
        source: &Store,
        references: &dyn Fn(&str, &[u8]) -> Vec<ObjectId>,
        dry_run: bool,
    ) -> std::result::Result<ImportReport, ImportError> {
        let canonical = |s: &Store| fs::canonicalize(s.root()).unwrap_or(s.root().to_path_buf());
        if canonical(self) == canonical(source) {
            return Err(ImportError::SameStore(source.root().display().to_string()));
        }
        let damaged = |first: String| ImportError::SourceDamaged {
            root: source.root().display().to_string(),
            first,
        };
        let read = source.journal().read_checked();
        if let Some(first) = read.errors.first() {
            return Err(damaged(first.clone()));
        }
        let here = self.journal().read()?;
        let finished_here: BTreeSet<&str> = here
            .iter()
            .filter(|e| matches!(e.event, Event::StageFinished { .. }))
            .map(|e| e.event.key())
            .collect();
        let finished_there: BTreeSet<&str> = read
            .entries
            .iter()
            .filter(|e| matches!(e.event, Event::StageFinished { .. }))
            .map(|e| e.event.key())
            .collect();
        let mut report = ImportReport {
            dry_run,
            ..ImportReport::default()
        };
        let mut take = BTreeSet::new();
        for key in &finished_there {
            if finished_here.contains(key) {
                report.already += 1;
            } else if self.stage_lock_held(key) {
                report.running.push(key.to_string());
            } else {
                take.insert(*key);
            }
        }
        // A stage's whole history (its starts, resumes, checkpoints, snapshots and end), in
        // the source's order.
        let entries: Vec<&JournalEntry> = read
            .entries
            .iter()
            .filter(|e| take.contains(e.event.key()))
            .collect();
        let mut named = BTreeSet::new();
        for e in &entries {
            if let Event::StageStarted { key, stage, .. } = &e.event
                && named.insert(key.as_str())
            {
                report.stages.push((key.clone(), stage.clone()));
            }
        }
        // The objects the events name and everything those name, each decoded (which
        // re-hashes it) before anything is written: a damaged source is refused with this
        // store untouched. Files are read one at a time, not held (a store of gigabytes).
        let read_source =
            |id: &ObjectId| -> std::result::Result<(Vec<u8>, String, Vec<u8>), ImportError> {
                let data = source.read_file(id).map_err(|e| match e {
                    StoreError::NotFound { .. } => {
                        damaged(format!("object {id} is named but missing"))
                    }
                    e => ImportError::Store(e),
                })?;
                let (kind, body) = source
                    .decode_file(id, &data)
                    .map_err(|e| damaged(e.to_string()))?;
                Ok((data, kind, body))
            };
        let roots: BTreeSet<ObjectId> = entries.iter().flat_map(|e| e.event.objects()).collect();
        let mut copy = Vec::new();
        walk_references(roots, |id| {
            let (data, kind, body) = read_source(id)?;
            if self.read_raw(id).is_ok() {
                report.present += 1;
            } else {
                report.copied += 1;
                report.bytes += data.len() as u64;
                copy.push(*id);
            }
            Ok::<_, ImportError>(references(&kind, &body))
        })?;
        if !dry_run {
            for id in &copy {
                // A link shares the file just verified (object files are never modified); a
                // copy writes bytes read and checked again.
                if self.link_atomic(&self.object_path(id), &source.object_path(id)) {
                    report.linked += 1;
                } else {
                    let (data, ..) = read_source(id)?;
                    self.write_atomic(&self.object_path(id), &data)?;
                }
            }
        }
        report.events = entries.len();
        if !dry_run && !entries.is_empty() {
            // Only now, with every object durable, does the journal name them.
            self.journal()
                .append_entries(entries.iter().map(|e| (e.time, e.event.clone())))?;
        }
        Ok(report)
    }
}
