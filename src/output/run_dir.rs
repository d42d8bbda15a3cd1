//! An output folder is one run. A run writes into a staging folder beside its target
//! (`runs/.mixed6.run-<pid>` for `runs/mixed6`) and moves it into place only when every
//! file is written, so that a run that fails, is interrupted or is killed leaves the
//! previous run's folder as it was, and a run into a used folder replaces all of what the
//! previous run wrote (no stale figures). The swap is one `renameat2(RENAME_EXCHANGE)`
//! where the file system offers it, two renames where it does not.
//!
//! Two runs into one folder cannot interleave: a run holds an exclusive lock on
//! `.mixed6.lock` beside the folder (an advisory `flock`, released by the kernel when
//! the process ends, however it ends), and a second run is refused while the first
//! holds it. A folder is only replaced if everything in it was written by a twin run
//! (named in its `report.json`'s `files`), so that nothing else the user keeps there is
//! lost. Staging folders left by a killed run are removed by the next run into the same
//! folder. A process that handles SIGINT calls [`abandon_all`] to remove its staging
//! folders before it exits.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde_json::Value;

/// The staging folders and partial files of this process's unfinished writes, for
/// [`abandon_all`].
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(path: &Path) {
    PENDING
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(path.to_path_buf());
}

fn unregister(path: &Path) {
    PENDING
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|p| p != path);
}

/// A file being written beside its final name (`FILE.PID.partial`), renamed into place by
/// [`Partial::commit`] and removed if dropped before it, or by [`abandon_all`].
#[derive(Debug)]
pub struct Partial {
    partial: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl Partial {
    /// The partial file for `target`: `target` with `.PID.partial` appended to its name,
    /// so that two processes writing one file each write their own, and the last rename
    /// leaves one of them whole.
    pub fn new(target: &Path) -> Self {
        let mut name = target.file_name().unwrap_or_default().to_os_string();
        name.push(format!(".{}.partial", std::process::id()));
        let partial = target.with_file_name(name);
        register(&partial);
        Self {
            partial,
            target: target.to_path_buf(),
            committed: false,
        }
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// Renames the written file to its final name.
    pub fn commit(mut self) -> std::io::Result<()> {
        std::fs::rename(&self.partial, &self.target)?;
        self.committed = true;
        unregister(&self.partial);
        Ok(())
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
            unregister(&self.partial);
        }
    }
}

/// Writes `text` to `path` through a partial file, so that a failure or an interruption
/// leaves nothing half-written.
pub fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let partial = Partial::new(path);
    std::fs::write(partial.path(), text)?;
    partial.commit()
}

/// Why an output folder could not be used or completed.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// An I/O operation failed.
    #[error("{path}: cannot {what}: {error}")]
    Io {
        /// The file or folder.
        path: String,
        /// What was being done.
        what: &'static str,
        /// The error.
        error: std::io::Error,
    },
    /// Another run holds the folder.
    #[error(
        "{dir}: another twin run is writing this folder (it holds {lock}); wait for it to finish or choose another --out"
    )]
    Busy {
        /// The output folder.
        dir: String,
        /// The lock file.
        lock: String,
    },
    /// The folder holds files no twin run wrote.
    #[error(
        "{dir}: holds {files}, which no twin run wrote; a run replaces its whole folder, so choose another --out or move them"
    )]
    Foreign {
        /// The output folder.
        dir: String,
        /// The foreign entries, listed.
        files: String,
    },
    /// The target exists and is not a folder.
    #[error("{dir}: exists and is not a folder; expected an output folder")]
    NotAFolder {
        /// The path.
        dir: String,
    },
}

fn io<'a>(path: &'a Path, what: &'static str) -> impl FnOnce(std::io::Error) -> RunDirError + 'a {
    move |error| RunDirError::Io {
        path: path.display().to_string(),
        what,
        error,
    }
}

/// One run's output folder, being written.
#[derive(Debug)]
pub struct RunDir {
    target: PathBuf,
    staging: PathBuf,
    files: Vec<String>,
    committed: bool,
    _lock: File,
}

/// `dir`'s sibling named `.NAME.suffix`.
fn sibling(dir: &Path, suffix: &str) -> PathBuf {
    let name = dir
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    dir.with_file_name(format!(".{name}.{suffix}"))
}

impl RunDir {
    /// Locks `dir` for this run, checks that it may be replaced, and creates the
    /// staging folder the run writes into.
    pub fn begin(dir: &Path) -> Result<Self, RunDirError> {
        let dir = if dir.file_name().is_none() {
            // `.` or `..`: name the folder itself.
            std::path::absolute(dir).map_err(io(dir, "resolve the folder"))?
        } else {
            dir.to_path_buf()
        };
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(io(parent, "create the folder"))?;
        }
        let lock_path = sibling(&dir, "lock");
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(io(&lock_path, "create the lock file"))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(RunDirError::Busy {
                    dir: dir.display().to_string(),
                    lock: lock_path.display().to_string(),
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(&lock_path, "lock")(e)),
        }
        check_replaceable(&dir)?;
        remove_stale_staging(&dir);
        let staging = sibling(&dir, &format!("run-{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(io(&staging, "remove"))?;
        }
        std::fs::create_dir(&staging).map_err(io(&staging, "create the folder"))?;
        register(&staging);
        Ok(Self {
            target: dir,
            staging,
            files: Vec::new(),
            committed: false,
            _lock: lock,
        })
    }

    /// The folder the run's files go to until [`RunDir::finish`].
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The folder the run ends in.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where to write `file`, a path the user gave: inside the target folder it is
    /// written to the staging folder (and listed), elsewhere where it is.
    pub fn locate(&mut self, file: &Path) -> PathBuf {
        match file.strip_prefix(&self.target) {
            Ok(rel) if !rel.as_os_str().is_empty() => {
                self.files.push(rel.display().to_string());
                self.staging.join(rel)
            }
            _ => file.to_path_buf(),
        }
    }

    /// Writes the file `name` of the run.
    pub fn write(&mut self, name: &str, text: &str) -> Result<(), RunDirError> {
        let path = self.staging.join(name);
        std::fs::write(&path, text).map_err(io(&path, "write"))?;
        self.files.push(name.to_string());
        Ok(())
    }

    /// Lists `name`, written into [`RunDir::path`] by someone else (figures).
    pub fn add(&mut self, name: impl Into<String>) {
        self.files.push(name.into());
    }

    /// Writes `report` as `report.json` with the list of the run's files under `files`,
    /// and moves the run into place.
    pub fn finish(mut self, mut report: Value) -> Result<PathBuf, RunDirError> {
        self.files.push("report.json".into());
        self.files.sort();
        self.files.dedup();
        if let Value::Object(map) = &mut report {
            map.insert("files".into(), Value::from(self.files.clone()));
        }
        let text = serde_json::to_string_pretty(&report).unwrap_or_default();
        let path = self.staging.join("report.json");
        std::fs::write(&path, text).map_err(io(&path, "write"))?;
        swap_into_place(&self.staging, &self.target)?;
        self.committed = true;
        unregister(&self.staging);
        Ok(self.target.clone())
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
            unregister(&self.staging);
        }
    }
}

/// Removes the staging folders and partial files of this process's unfinished writes
/// (for a SIGINT handler: the previous results stay as they were).
pub fn abandon_all() {
    let pending = std::mem::take(&mut *PENDING.lock().unwrap_or_else(|e| e.into_inner()));
    for path in pending {
        if path.is_dir() {
            let _ = std::fs::remove_dir_all(path);
        } else {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// A folder may be replaced if it is absent or empty, or holds only files a twin run
/// wrote: those its `report.json` lists (or, from a twin that did not list them, files
/// with the names twin writes).
fn check_replaceable(dir: &Path) -> Result<(), RunDirError> {
    let meta = match std::fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(dir, "read")(e)),
    };
    if !meta.is_dir() {
        return Err(RunDirError::NotAFolder {
            dir: dir.display().to_string(),
        });
    }
    let listed: Option<Vec<String>> = std::fs::read_to_string(dir.join("report.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .and_then(|v| {
            v.get("files")?
                .as_array()?
                .iter()
                .map(|f| f.as_str().map(String::from))
                .collect()
        });
    let twin_wrote = |name: &str| match &listed {
        Some(files) => files.iter().any(|f| f == name),
        None => [".csv", ".json", ".png", ".rrd"]
            .iter()
            .any(|ext| name.ends_with(ext)),
    };
    let mut foreign = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(dir, "read"))? {
        let entry = entry.map_err(io(dir, "read"))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if !(is_file && twin_wrote(&name)) {
            foreign.push(format!("`{name}`"));
        }
    }
    if foreign.is_empty() {
        return Ok(());
    }
    foreign.sort();
    let more = foreign.len().saturating_sub(5);
    foreign.truncate(5);
    Err(RunDirError::Foreign {
        dir: dir.display().to_string(),
        files: foreign.join(", ")
            + &if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            },
    })
}

/// Cleans up what killed runs left beside `dir` (the caller holds the lock): their
/// staging folders, `.NAME.run-<pid>`, are removed; a previous run a killed swap had
/// moved aside, `.NAME.old-<pid>` (where the file system cannot exchange two folders in
/// one step), is put back as `dir` when `dir` is missing and removed otherwise. Only
/// names that end in a process id are the run's: `.NAME.run-1.run-<pid>`, another
/// folder's staging, or a user's `.NAME.run-notes` are left alone.
fn remove_stale_staging(dir: &Path) {
    let name = |suffix: &str| {
        sibling(dir, suffix)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
    };
    let (Some(run), Some(old)) = (name("run-"), name("old-")) else {
        return;
    };
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    let of_a_process = |entry: &str, prefix: &str| {
        entry
            .strip_prefix(prefix)
            .is_some_and(|pid| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
    };
    for entry in entries.flatten() {
        let entry_name = entry.file_name().to_string_lossy().into_owned();
        if of_a_process(&entry_name, &run) {
            let _ = std::fs::remove_dir_all(entry.path());
        } else if of_a_process(&entry_name, &old) {
            if dir.exists() {
                let _ = std::fs::remove_dir_all(entry.path());
            } else {
                let _ = std::fs::rename(entry.path(), dir);
            }
        }
    }
}

/// Moves `staging` to `target`; a previous `target` is exchanged with it atomically
/// where the file system can, then removed.
fn swap_into_place(staging: &Path, target: &Path) -> Result<(), RunDirError> {
    if !target.exists() {
        return std::fs::rename(staging, target).map_err(io(target, "move the run into place"));
    }
    if !exchange(staging, target) {
        let old = sibling(target, &format!("old-{}", std::process::id()));
        std::fs::rename(target, &old).map_err(io(target, "move the previous run aside"))?;
        std::fs::rename(staging, target).map_err(io(target, "move the run into place"))?;
        let _ = std::fs::remove_dir_all(&old);
        return Ok(());
    }
    // `staging` now holds the previous run.
    std::fs::remove_dir_all(staging).map_err(io(staging, "remove the previous run"))
}

/// Exchanges two paths in one step (Linux `renameat2(RENAME_EXCHANGE)`); false where the
/// system or file system does not offer it.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> bool {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let (Ok(a), Ok(b)) = (
        CString::new(a.as_os_str().as_bytes()),
        CString::new(b.as_os_str().as_bytes()),
    ) else {
        return false;
    };
    // SAFETY: two valid NUL-terminated paths; the call reads them and touches no memory of ours.
    unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        ) == 0
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> bool {
    false
}
