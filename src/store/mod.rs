//! The content-addressed, event-sourced store (ARCHITECTURE.md, "The store").
//!
//! ```text
//! STORE/
//!   objects/ab/cdef…   immutable objects: header (magic, format, kind, filter tag) + zstd frame
//!   journal.jsonl      append-only events, each line carrying the sha256 of the previous one
//!   journal.lock       lock file guarding appends
//!   locks/KEY.lock     held by the process that runs stage KEY
//!   tmp/               half-written objects, renamed into objects/ when durable
//! ```
//!
//! An object's id is the sha256 of its *uncompressed canonical encoding*: a line naming the
//! kind and the format version, then the bincode-format bytes of the value ([`codec`]). A zstd
//! version or level never changes an id. Every read decompresses, re-hashes and refuses a
//! mismatch with an error naming the object.

pub mod codec;
pub mod filter;
pub mod gc;
pub mod import;
pub mod journal;

use std::fmt;
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::Serialize;
use serde::de::DeserializeOwned;
use sha2::{Digest, Sha256};

pub use gc::{GcError, GcReport};
pub use import::{ImportError, ImportReport};
pub use journal::{Event, Journal, JournalEntry};

/// Version of the object and journal formats, part of every object's hashed bytes and of
/// every stage key. Bump it on purpose when an encoding changes.
pub const FORMAT_VERSION: u32 = 2;

/// zstd level: levels above 3 buy ≤ 2 % for 30–60× the time (measured on this project's objects when the store was built).
const ZSTD_LEVEL: i32 = 3;

const MAGIC: &[u8; 4] = b"DRGN";

/// Marks a file whose zstd frame holds filtered bytes ([`filter`]); an unfiltered file's
/// frame follows the kind directly (zstd's own magic, `28 b5 2f fd`, starts it).
const FILTERED: &[u8; 4] = b"FLT1";

/// A type stored as objects of one kind: the kind is part of the object's header and of its
/// hashed bytes, so two types never share an id and a read of the wrong kind is refused.
pub trait Stored: Serialize + DeserializeOwned {
    /// The object kind (a short, stable name: changing it changes every id of the kind).
    const KIND: &'static str;
}

/// A sha256 content address.
#[derive(
    Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct ObjectId(pub [u8; 32]);

impl ObjectId {
    /// The sha256 of `bytes`.
    pub fn of(bytes: &[u8]) -> Self {
        ObjectId(Sha256::digest(bytes).into())
    }

    /// Lower-case hex.
    pub fn hex(&self) -> String {
        hex(&self.0)
    }
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(2 * bytes.len());
    for b in bytes {
        s.push(DIGITS[(b >> 4) as usize] as char);
        s.push(DIGITS[(b & 15) as usize] as char);
    }
    s
}

impl fmt::Display for ObjectId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.hex())
    }
}

impl fmt::Debug for ObjectId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ObjectId({})", &self.hex()[..12])
    }
}

/// Text that is not an object id.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{text}` is not a 64-digit hex sha256")]
pub struct ParseIdError {
    /// The text.
    pub text: String,
}

impl FromStr for ObjectId {
    type Err = ParseIdError;
    fn from_str(s: &str) -> std::result::Result<Self, ParseIdError> {
        let bad = || ParseIdError {
            text: s.to_string(),
        };
        if s.len() != 64 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad());
        }
        let mut out = [0u8; 32];
        for (k, o) in out.iter_mut().enumerate() {
            *o = u8::from_str_radix(&s[2 * k..2 * k + 2], 16).map_err(|_| bad())?;
        }
        Ok(ObjectId(out))
    }
}

/// What can go wrong in the store. Every variant names the object, file or key.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A file-system operation failed.
    #[error("store: {action} {path}: {source}")]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An object failed its integrity check.
    #[error("store object {id} is corrupt: {reason}")]
    Corrupt {
        /// Object id (hex).
        id: String,
        /// What is wrong.
        reason: String,
    },
    /// An object written by another format version (DECISIONS.md D20): intact, but not
    /// readable by this build.
    #[error(
        "store object {id} has format version {found}; this build reads version {expected}: \
         use a store made by this version (or the dragnet build that wrote it)"
    )]
    OtherFormat {
        /// Object id (hex).
        id: String,
        /// Version in the object's header.
        found: u32,
        /// [`FORMAT_VERSION`].
        expected: u32,
    },
    /// No such object.
    #[error("store object {id} not found in {root}")]
    NotFound {
        /// Object id or prefix.
        id: String,
        /// Store root.
        root: PathBuf,
    },
    /// An object of another kind than expected.
    #[error("store object {id} is a `{found}`, not a `{expected}`")]
    WrongKind {
        /// Object id.
        id: String,
        /// Kind wanted.
        expected: String,
        /// Kind found.
        found: String,
    },
    /// The journal is damaged before its last line.
    #[error("store journal {path} line {line}: {reason}")]
    Journal {
        /// Journal file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The store directory does not exist.
    #[error("no store at {0} (run a stage first, or pass --store DIR / DRAGNET_STORE)")]
    Missing(PathBuf),
    /// An ambiguous id prefix.
    #[error("id prefix `{0}` matches several objects; give more digits")]
    Ambiguous(String),
}

/// Result alias for the store.
pub type Result<T> = std::result::Result<T, StoreError>;

pub(crate) fn io_err(
    action: &'static str,
    path: &Path,
) -> impl FnOnce(std::io::Error) -> StoreError {
    let path = path.to_path_buf();
    move |source| StoreError::Io {
        action,
        path,
        source,
    }
}

/// A store rooted at a directory.
#[derive(Debug, Clone)]
pub struct Store {
    root: PathBuf,
}

/// What [`Store::verify`] found.
#[derive(Debug, Default)]
pub struct VerifyReport {
    /// Objects checked.
    pub objects: usize,
    /// Objects that failed, with the reason.
    pub corrupt: Vec<(String, String)>,
    /// Journal lines read.
    pub journal_lines: usize,
    /// Journal problems (a torn last line is reported here but is not an error).
    pub journal_notes: Vec<String>,
    /// Journal damage before the last line.
    pub journal_errors: Vec<String>,
    /// Objects that nothing names: neither a journal event nor an object the journal reaches
    /// (a run lists its snapshots and states, a checkpoint its series chunks …). Left by a
    /// stage killed between writing an object and journaling the checkpoint that lists it;
    /// harmless, and never read.
    pub orphans: Vec<String>,
    /// Objects reached only through another object (snapshots, series chunks, states), by
    /// kind: the normal parts of runs and checkpoints.
    pub parts: std::collections::BTreeMap<String, usize>,
    /// Objects named by the journal but missing.
    pub missing: Vec<String>,
}

impl VerifyReport {
    /// Whether the store is sound.
    pub fn ok(&self) -> bool {
        self.corrupt.is_empty() && self.journal_errors.is_empty() && self.missing.is_empty()
    }

    /// The first problem that makes the store unsound, in words (`None` if [`Self::ok`]).
    pub fn first_problem(&self) -> Option<String> {
        self.corrupt
            .first()
            .map(|(id, why)| format!("object {id} is corrupt: {why}"))
            .or_else(|| self.journal_errors.first().cloned())
            .or_else(|| {
                self.missing
                    .first()
                    .map(|m| format!("object {m} is missing"))
            })
    }
}

impl Store {
    /// Opens a store, creating its directories if needed.
    pub fn create(root: &Path) -> Result<Store> {
        for sub in ["objects", "tmp", "locks"] {
            let p = root.join(sub);
            fs::create_dir_all(&p).map_err(io_err("create directory", &p))?;
        }
        let store = Store {
            root: root.to_path_buf(),
        };
        store.sweep_tmp();
        Ok(store)
    }

    /// Removes the temporary files of writers that no longer run (a SIGKILL or a failed write
    /// between create and rename leaves one behind). A file's name carries its writer's pid
    /// (`name.PID.suffix`). A file goes once it is a minute old and no process of that pid
    /// runs here, or once it is an hour old whoever wrote it: a writer on another host or in
    /// another pid namespace sharing the store is invisible here, and renames its file
    /// within seconds of creating it. Returns how many were removed; best effort.
    pub fn sweep_tmp(&self) -> usize {
        let Ok(entries) = fs::read_dir(self.root.join("tmp")) else {
            return 0;
        };
        let mut removed = 0;
        for e in entries.flatten() {
            if tmp_is_stale(&e) && fs::remove_file(e.path()).is_ok() {
                removed += 1;
            }
        }
        removed
    }

    /// Opens an existing store (for reading commands); an error if there is none.
    pub fn open(root: &Path) -> Result<Store> {
        Store::open_unswept(root)?;
        Store::create(root)
    }

    /// Opens an existing store without sweeping its temporary files (for `gc --dry-run`,
    /// which must remove nothing).
    pub fn open_unswept(root: &Path) -> Result<Store> {
        if !root.join("objects").is_dir() {
            return Err(StoreError::Missing(root.to_path_buf()));
        }
        Ok(Store {
            root: root.to_path_buf(),
        })
    }

    /// The root directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The journal.
    pub fn journal(&self) -> Journal {
        Journal::new(&self.root)
    }

    fn object_path(&self, id: &ObjectId) -> PathBuf {
        let h = id.hex();
        self.root.join("objects").join(&h[..2]).join(&h[2..])
    }

    /// The canonical (hashed) bytes of a value of `kind`.
    pub fn canonical_bytes<T: Serialize + ?Sized>(kind: &str, value: &T) -> Vec<u8> {
        let mut bytes = Self::prefix(kind).into_bytes();
        bytes.extend_from_slice(&codec::encode(value));
        bytes
    }

    /// The line that starts the canonical bytes of every object of `kind`.
    pub fn prefix(kind: &str) -> String {
        format!("dragnet/{kind}/v{FORMAT_VERSION}\n")
    }

    /// Stores a value; returns its id. Writing an object that exists intact is a no-op; one
    /// that exists damaged is replaced.
    pub fn put<T: Serialize + ?Sized>(&self, kind: &str, value: &T) -> Result<ObjectId> {
        let bytes = Self::canonical_bytes(kind, value);
        self.put_canonical(kind, &bytes)
    }

    fn put_canonical(&self, kind: &str, bytes: &[u8]) -> Result<ObjectId> {
        let id = ObjectId::of(bytes);
        let path = self.object_path(&id);
        if path.exists() && self.read_raw(&id).is_ok() {
            return Ok(id);
        }
        let file_bytes =
            Self::file_bytes(kind, bytes).map_err(io_err("compress object for", &path))?;
        self.write_atomic(&path, &file_bytes)?;
        Ok(id)
    }

    /// The file this version writes for an object of `kind` with canonical bytes `bytes`:
    /// header, the filter tag where the kind has a filter, the zstd frame.
    pub fn file_bytes(kind: &str, bytes: &[u8]) -> std::io::Result<Vec<u8>> {
        let value = &bytes[Self::prefix(kind).len()..];
        let filtered = filter::layout(kind).and_then(|layout| filter::pack(layout, value));
        let compressed = zstd::bulk::compress(filtered.as_deref().unwrap_or(bytes), ZSTD_LEVEL)?;
        let mut file_bytes = Vec::with_capacity(compressed.len() + 20 + kind.len());
        file_bytes.extend_from_slice(MAGIC);
        file_bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        file_bytes.extend_from_slice(&(kind.len() as u16).to_le_bytes());
        file_bytes.extend_from_slice(kind.as_bytes());
        if filtered.is_some() {
            file_bytes.extend_from_slice(FILTERED);
        }
        file_bytes.extend_from_slice(&compressed);
        Ok(file_bytes)
    }

    /// Writes `bytes` to `path` through a temporary file in `tmp/`, fsync and rename.
    pub fn write_atomic(&self, path: &Path, bytes: &[u8]) -> Result<()> {
        let dir = path.parent().expect("object paths have a parent");
        fs::create_dir_all(dir).map_err(io_err("create directory", dir))?;
        let tmp = self.tmp_path(path);
        {
            let mut f = File::create(&tmp).map_err(io_err("create", &tmp))?;
            let written = match injected_write_fault() {
                // Half the bytes land, as on a disk that fills mid-write.
                Some(e) => f.write_all(&bytes[..bytes.len() / 2]).and(Err(e)),
                None => f.write_all(bytes),
            };
            if let Err(e) = written {
                // The torn temporary file is removed here; one left by a SIGKILL is swept
                // when the store is next opened.
                drop(f);
                let _ = fs::remove_file(&tmp);
                return Err(io_err("write", &tmp)(e));
            }
            f.sync_all().map_err(io_err("fsync", &tmp))?;
        }
        fs::rename(&tmp, path).map_err(io_err("rename into place", path))?;
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    }

    /// A fresh name in `tmp/` for a file on its way to `path`: `name.PID.suffix`, the pid
    /// telling [`Store::sweep_tmp`] whether its writer still runs.
    fn tmp_path(&self, path: &Path) -> PathBuf {
        self.root.join("tmp").join(format!(
            "{}.{}.{}",
            path.file_name().and_then(|s| s.to_str()).unwrap_or("obj"),
            std::process::id(),
            unique_suffix()
        ))
    }

    /// Puts a hard link to the object file `from` (another store's) at `path`, through
    /// `tmp/` and a rename like [`Store::write_atomic`]; false (nothing done) where the file
    /// systems differ or links are refused, for the caller to copy instead.
    pub(crate) fn link_atomic(&self, path: &Path, from: &Path) -> bool {
        let Some(dir) = path.parent() else {
            return false;
        };
        let tmp = self.tmp_path(path);
        if fs::create_dir_all(dir).is_err() || fs::hard_link(from, &tmp).is_err() {
            return false;
        }
        if fs::rename(&tmp, path).is_err() {
            let _ = fs::remove_file(&tmp);
            return false;
        }
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
        true
    }

    /// Reads an object's kind and value bytes (without the canonical prefix), verifying the
    /// hash.
    pub fn read_raw(&self, id: &ObjectId) -> Result<(String, Vec<u8>)> {
        self.decode_file(id, &self.read_file(id)?)
    }

    /// The bytes of object `id`'s file as stored (not yet checked; [`Store::decode_file`]
    /// checks them).
    fn read_file(&self, id: &ObjectId) -> Result<Vec<u8>> {
        let path = self.object_path(id);
        fs::read(&path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                StoreError::NotFound {
                    id: id.hex(),
                    root: self.root.clone(),
                }
            } else {
                io_err("read", &path)(e)
            }
        })
    }

    /// Decodes the bytes of object `id`'s file (as [`Store::read_raw`] reads them), verifying
    /// the header, the frame and the hash: the kind and the value bytes.
    fn decode_file(&self, id: &ObjectId, data: &[u8]) -> Result<(String, Vec<u8>)> {
        let corrupt = |reason: String| StoreError::Corrupt {
            id: id.hex(),
            reason,
        };
        if data.len() < 10 || &data[..4] != MAGIC {
            return Err(corrupt("bad header magic".into()));
        }
        let version = u32::from_le_bytes(data[4..8].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(StoreError::OtherFormat {
                id: id.hex(),
                found: version,
                expected: FORMAT_VERSION,
            });
        }
        let klen = u16::from_le_bytes(data[8..10].try_into().expect("2 bytes")) as usize;
        if data.len() < 10 + klen {
            return Err(corrupt("truncated header".into()));
        }
        let kind = std::str::from_utf8(&data[10..10 + klen])
            .map_err(|_| corrupt("kind is not UTF-8".into()))?
            .to_string();
        let frame = &data[10 + klen..];
        let prefix = Self::prefix(&kind);
        let bytes = match frame.strip_prefix(FILTERED) {
            None => zstd::decode_all(frame)
                .map_err(|e| corrupt(format!("zstd frame does not decode: {e}")))?,
            Some(frame) => {
                let layout = filter::layout(&kind)
                    .ok_or_else(|| corrupt(format!("filtered, but kind `{kind}` has no filter")))?;
                let packed = zstd::decode_all(frame)
                    .map_err(|e| corrupt(format!("zstd frame does not decode: {e}")))?;
                let value = filter::unpack(layout, &packed).map_err(|e| corrupt(e.to_string()))?;
                let mut bytes = prefix.clone().into_bytes();
                bytes.extend_from_slice(&value);
                bytes
            }
        };
        if ObjectId::of(&bytes) != *id {
            return Err(corrupt(format!(
                "content hashes to {}, not to its id",
                ObjectId::of(&bytes)
            )));
        }
        if !bytes.starts_with(prefix.as_bytes()) {
            return Err(corrupt(format!(
                "payload does not start with `{}`",
                prefix.trim()
            )));
        }
        Ok((kind, bytes[prefix.len()..].to_vec()))
    }

    /// Reads and decodes an object of `kind`.
    pub fn get<T: DeserializeOwned>(&self, kind: &str, id: &ObjectId) -> Result<T> {
        let (found, bytes) = self.read_raw(id)?;
        if found != kind {
            return Err(StoreError::WrongKind {
                id: id.hex(),
                expected: kind.into(),
                found,
            });
        }
        codec::decode(&bytes).map_err(|reason| StoreError::Corrupt {
            id: id.hex(),
            reason: format!("does not decode as `{kind}`: {reason}"),
        })
    }

    /// Stores a value under its type's kind ([`Stored::KIND`]); returns its id.
    pub fn save<T: Stored>(&self, value: &T) -> Result<ObjectId> {
        self.put(T::KIND, value)
    }

    /// Reads an object as a `T`, refusing an object of another kind.
    pub fn load<T: Stored>(&self, id: &ObjectId) -> Result<T> {
        self.get(T::KIND, id)
    }

    /// Whether an object file exists (not verified).
    pub fn contains(&self, id: &ObjectId) -> bool {
        self.object_path(id).exists()
    }

    /// Every object id on disk, sorted.
    pub fn list_objects(&self) -> Result<Vec<ObjectId>> {
        let dir = self.root.join("objects");
        let mut ids = Vec::new();
        for shard in fs::read_dir(&dir).map_err(io_err("list", &dir))? {
            let shard = shard.map_err(io_err("list", &dir))?;
            let prefix = shard.file_name().to_string_lossy().to_string();
            if !shard.path().is_dir() {
                continue;
            }
            for f in fs::read_dir(shard.path()).map_err(io_err("list", &shard.path()))? {
                let f = f.map_err(io_err("list", &shard.path()))?;
                let name = format!("{prefix}{}", f.file_name().to_string_lossy());
                if let Ok(id) = name.parse() {
                    ids.push(id);
                }
            }
        }
        ids.sort();
        Ok(ids)
    }

    /// Resolves a full id or a unique prefix of at least 6 hex digits.
    pub fn resolve(&self, text: &str) -> Result<ObjectId> {
        match self.resolve_object(text) {
            Err(StoreError::NotFound { .. }) => match self.resolve_stage_key(text)? {
                Some(id) => Ok(id),
                None => Err(StoreError::NotFound {
                    id: format!("{text} (neither an object nor the key of a finished stage)"),
                    root: self.root.clone(),
                }),
            },
            other => other,
        }
    }

    /// The artefact of the finished stage whose key starts with `text` (the id a stage
    /// prints beside its artefact), if exactly one stage key matches.
    fn resolve_stage_key(&self, text: &str) -> Result<Option<ObjectId>> {
        let t = text.to_ascii_lowercase();
        if t.len() < 6 || !t.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Ok(None);
        }
        let mut found: std::collections::BTreeMap<String, ObjectId> = Default::default();
        for e in self.journal().read()? {
            if let Event::StageFinished { key, outputs, .. } = &e.event
                && key.starts_with(&t)
                && let Some(id) = outputs.get("artifact").and_then(|a| a.parse().ok())
            {
                found.insert(key.clone(), id);
            }
        }
        match found.len() {
            0 => Ok(None),
            1 => Ok(found.into_values().next()),
            _ => Err(StoreError::Ambiguous(text.to_string())),
        }
    }

    /// An object by its id or a unique prefix of it.
    fn resolve_object(&self, text: &str) -> Result<ObjectId> {
        let not_found = || StoreError::NotFound {
            id: text.to_string(),
            root: self.root.clone(),
        };
        if let Ok(id) = text.parse::<ObjectId>() {
            return if self.object_path(&id).exists() {
                Ok(id)
            } else {
                Err(not_found())
            };
        }
        let t = text.to_ascii_lowercase();
        if t.len() < 6 || !t.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(not_found());
        }
        let matches: Vec<ObjectId> = self
            .list_objects()?
            .into_iter()
            .filter(|id| id.hex().starts_with(&t))
            .collect();
        match matches.len() {
            0 => Err(not_found()),
            1 => Ok(matches[0]),
            _ => Err(StoreError::Ambiguous(text.to_string())),
        }
    }

    /// Re-hashes every object, checks the journal's hash chain and reports orphans: objects
    /// that neither the journal nor any object it reaches names, `references` giving the ids
    /// that an object (kind, encoded value as [`Store::read_raw`] returns it) names.
    pub fn verify_with(
        &self,
        references: &dyn Fn(&str, &[u8]) -> Vec<ObjectId>,
    ) -> Result<VerifyReport> {
        let mut report = self.verify()?;
        let journal: std::collections::BTreeSet<ObjectId> = self
            .journal()
            .read_checked()
            .entries
            .iter()
            .flat_map(|e| e.event.objects())
            .collect();
        let mut lost = std::collections::BTreeSet::new();
        let reached = walk_references(journal.clone(), |id| {
            Ok::<_, std::convert::Infallible>(match self.read_raw(id) {
                Ok((kind, bytes)) => references(&kind, &bytes),
                // A part that a reached object names and that is gone (a corrupt one is
                // already listed as corrupt).
                Err(StoreError::NotFound { .. }) => {
                    if !journal.contains(id) {
                        lost.insert(id.hex());
                    }
                    Vec::new()
                }
                Err(_) => Vec::new(),
            })
        })
        .unwrap_or_else(|never| match never {});
        let mut orphans = Vec::new();
        for hex in &report.orphans {
            let Ok(id) = hex.parse::<ObjectId>() else {
                continue;
            };
            if reached.contains(&id) {
                let kind = self.read_raw(&id).map_or("?".to_string(), |(k, _)| k);
                *report.parts.entry(kind).or_insert(0) += 1;
            } else {
                orphans.push(hex.clone());
            }
        }
        report.orphans = orphans;
        report.missing.extend(lost);
        Ok(report)
    }

    /// Re-hashes every object, checks the journal's hash chain and lists the objects that no
    /// journal event names (see [`Store::verify_with`] for the ones nothing names).
    ///
    /// The journal is read before the objects are listed: a stage running meanwhile makes
    /// its objects durable before it journals them, so every object the journal named then
    /// is on disk by the listing, and a store in use is never reported as missing objects
    /// (read the other way round, the objects a sweep journaled during the re-hashing were).
    pub fn verify(&self) -> Result<VerifyReport> {
        let mut report = VerifyReport::default();
        let read = self.journal().read_checked();
        let ids = self.list_objects()?;
        report.objects = ids.len();
        for id in &ids {
            if let Err(e) = self.read_raw(id) {
                report.corrupt.push((id.hex(), e.to_string()));
            }
        }
        report.journal_lines = read.entries.len();
        report.journal_notes = read.notes;
        report.journal_errors = read.errors;
        let mut named = std::collections::BTreeSet::new();
        for e in &read.entries {
            for id in e.event.objects() {
                named.insert(id);
            }
        }
        let on_disk: std::collections::BTreeSet<ObjectId> = ids.iter().copied().collect();
        report.orphans = on_disk.difference(&named).map(|i| i.hex()).collect();
        report.missing = named.difference(&on_disk).map(|i| i.hex()).collect();
        Ok(report)
    }
}

/// Every object reachable from `roots`, each visited once: `visit` gives the ids an object
/// names (for [`Store::verify_with`] and `import`, which read and check it on the way); the
/// first error it returns ends the walk.
pub(crate) fn walk_references<E>(
    roots: std::collections::BTreeSet<ObjectId>,
    mut visit: impl FnMut(&ObjectId) -> std::result::Result<Vec<ObjectId>, E>,
) -> std::result::Result<std::collections::BTreeSet<ObjectId>, E> {
    let mut queue: Vec<ObjectId> = roots.iter().copied().collect();
    let mut reached = roots;
    while let Some(id) = queue.pop() {
        for r in visit(&id)? {
            if reached.insert(r) {
                queue.push(r);
            }
        }
    }
    Ok(reached)
}

/// Fault injection for the tests of failed writes: with `DRAGNET_FAIL_WRITE=N` in the
/// environment the N-th file write of this process (1-based) fails as a full disk would
/// (ENOSPC after half the bytes). Read once; costs one atomic increment per write otherwise.
fn injected_write_fault() -> Option<std::io::Error> {
    use std::sync::OnceLock;
    use std::sync::atomic::{AtomicU64, Ordering};
    static AT: OnceLock<Option<u64>> = OnceLock::new();
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let at = (*AT.get_or_init(|| {
        std::env::var("DRAGNET_FAIL_WRITE")
            .ok()
            .and_then(|v| v.parse().ok())
    }))?;
    (COUNT.fetch_add(1, Ordering::Relaxed) + 1 == at).then(|| {
        std::io::Error::new(
            std::io::ErrorKind::StorageFull,
            "No space left on device (injected by DRAGNET_FAIL_WRITE)",
        )
    })
}

/// Whether a file of `tmp/` belongs to no running writer ([`Store::sweep_tmp`]'s rule).
fn tmp_is_stale(e: &fs::DirEntry) -> bool {
    let name = e.file_name().to_string_lossy().to_string();
    let pid = name.rsplit('.').nth(1).and_then(|p| p.parse::<u32>().ok());
    let alive =
        pid.is_some_and(|p| p == std::process::id() || Path::new(&format!("/proc/{p}")).exists());
    let age = e.metadata().map_or(0, |m| file_age(&m).as_secs());
    age > 3600 || (!alive && age > 60)
}

/// How long ago a file was last modified (zero if the clock or the file system cannot say).
fn file_age(meta: &fs::Metadata) -> std::time::Duration {
    meta.modified()
        .ok()
        .and_then(|t| t.elapsed().ok())
        .unwrap_or_default()
}

fn unique_suffix() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    t ^ NEXT.fetch_add(1, Ordering::Relaxed).rotate_left(48)
}
