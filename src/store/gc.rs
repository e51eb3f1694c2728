//! `gc`: removes what no artefact needs: orphan objects (named by nothing the journal
//! reaches: left by a stage killed between writing an object and journaling it) and stray
//! temporary files. It loses nothing: it holds the journal lock throughout, so no stage
//! journals meanwhile; it refuses while a stage runs (a running stage's newest objects are not
//! journaled yet) and on a damaged store (a corrupt object hides what it names); and it keeps
//! anything younger than `min_age`, which covers a writer on another host whose locks are not
//! visible here.

use std::fs;
use std::path::PathBuf;
use std::time::Duration;

use super::{ObjectId, Result, Store, StoreError, io_err};

/// What a collection found, and removed unless it was a dry run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GcReport {
    /// Orphan objects: (id, bytes on disk).
    pub orphans: Vec<(String, u64)>,
    /// Temporary files of writers that no longer run: (path, bytes).
    pub temporary: Vec<(PathBuf, u64)>,
    /// Orphans and temporary files kept because they are younger than `min_age`.
    pub kept_recent: usize,
    /// Nothing was removed.
    pub dry_run: bool,
}

impl GcReport {
    /// Bytes removed (or, for a dry run, that would be).
    pub fn bytes(&self) -> u64 {
        self.orphans.iter().map(|o| o.1).sum::<u64>()
            + self.temporary.iter().map(|t| t.1).sum::<u64>()
    }
}

/// Why a collection did not run.
#[derive(Debug, thiserror::Error)]
pub enum GcError {
    /// A stage holds its lock.
    #[error("stage {key} is running (locks/{key}.lock is held): gc runs only while no stage does")]
    Running {
        /// The stage key.
        key: String,
    },
    /// The store is damaged.
    #[error("the store is damaged ({first}): gc runs only on a store that `dragnet verify` passes")]
    Damaged {
        /// The first problem found.
        first: String,
    },
    /// The store could not be read.
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl Store {
    /// Whether a running process holds the lock of stage `key` (`locks/KEY.lock`).
    pub fn stage_lock_held(&self, key: &str) -> bool {
        let path = self.root.join("locks").join(format!("{key}.lock"));
        fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .is_ok_and(|f| f.try_lock().is_err())
    }

    /// The stage key whose lock is held by a running process, if any.
    pub fn running_stage(&self) -> Result<Option<String>> {
        let dir = self.root.join("locks");
        for e in fs::read_dir(&dir).map_err(io_err("list", &dir))?.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if let Some(key) = name.strip_suffix(".lock")
                && self.stage_lock_held(key)
            {
                return Ok(Some(key.to_string()));
            }
        }
        Ok(None)
    }

    /// Finds orphan objects and temporary files older than `min_age` and, unless `dry_run`,
    /// removes them. `references` is [`Store::verify_with`]'s.
    pub fn gc(
        &self,
        references: &dyn Fn(&str, &[u8]) -> Vec<ObjectId>,
        min_age: Duration,
        dry_run: bool,
    ) -> std::result::Result<GcReport, GcError> {
        // Held to the end: no stage can journal (and so none can start, or make an orphan
        // reachable again by rewriting it) while the orphans are found and removed.
        let lock_path = self.root.join("journal.lock");
        let journal_lock = fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(io_err("open", &lock_path))?;
        journal_lock.lock().map_err(io_err("lock", &lock_path))?;
        if let Some(key) = self.running_stage()? {
            return Err(GcError::Running { key });
        }
        let verified = self.verify_with(references)?;
        if let Some(first) = verified.first_problem() {
            return Err(GcError::Damaged { first });
        }
        let mut report = GcReport {
            dry_run,
            ..GcReport::default()
        };
        for hex in &verified.orphans {
            let id: ObjectId = hex.parse().expect("verify lists ids");
            let path = self.object_path(&id);
            let Ok(meta) = fs::metadata(&path) else {
                continue;
            };
            if super::file_age(&meta) < min_age {
                report.kept_recent += 1;
                continue;
            }
            if !dry_run {
                fs::remove_file(&path).map_err(io_err("remove", &path))?;
            }
            report.orphans.push((hex.clone(), meta.len()));
        }
        let tmp = self.root.join("tmp");
        for e in fs::read_dir(&tmp).map_err(io_err("list", &tmp))?.flatten() {
            let Ok(meta) = e.metadata() else { continue };
            if !super::tmp_is_stale(&e) || super::file_age(&meta) < min_age {
                report.kept_recent += 1;
                continue;
            }
            if !dry_run {
                fs::remove_file(e.path()).map_err(io_err("remove", &e.path()))?;
            }
            report.temporary.push((e.path(), meta.len()));
        }
        drop(journal_lock);
        Ok(report)
    }
}
