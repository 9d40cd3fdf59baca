//! A run's output directory as one unit: it appears whole or not at all.
//!
//! A run writes into a private staging directory, created exclusively with an
//! unpredictable name beside the target (`.NAME.flexlink-stage-XXXXXX`), and
//! [`OutputDir::commit`] swaps it in once every file is complete:
//!
//! - a target that holds only what an earlier flexlink run wrote (its manifest,
//!   `.flexlink-manifest`, lists every entry) is exchanged with the staging directory in
//!   one atomic `renameat2(RENAME_EXCHANGE)` (two renames where the kernel lacks it), and
//!   the old contents are deleted: files of the old run that the new one does not write
//!   disappear with it;
//! - a target that also holds files flexlink did not write is never touched beyond its
//!   own files: each new file is renamed in atomically, the old run's files that the new
//!   one does not write are removed, and the manifest is renamed in last.
//!
//! A lock file beside the target (`.NAME.flexlink-lock`, held with `flock`, so that a
//! killed run releases it) refuses a second concurrent run into the same directory. A
//! run that is killed leaves at most its staging directory, which the next run into the
//! same target removes: debris never accumulates. No path is followed through a
//! symbolic link that flexlink did not make: the lock is opened with `O_NOFOLLOW`, and
//! every other file is created inside the private staging directory.

use std::collections::BTreeSet;
use std::fs;
use std::io::Write;
#[cfg(unix)]
use std::os::unix::fs::{MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use thiserror::Error;

/// The manifest of a committed output directory: one file name per line.
pub const MANIFEST: &str = ".flexlink-manifest";
const MANIFEST_HEADER: &str = "# files written by one flexlink run";

fn io_error(path: &Path, source: std::io::Error) -> ReportError {
    ReportError::Io {
        path: shown_path(path),
        source,
    }
}

fn busy(target: &Path) -> ReportError {
    ReportError::Busy {
        path: shown_path(target),
    }
}

/// A path as a message shows it: one longer than 160 characters loses its middle (its
/// start and its file name stay), so that the reason written after it is never cut off.
pub fn shown_path(path: &Path) -> String {
    const HEAD: usize = 60;
    const TAIL: usize = 80;
    let text = path.display().to_string();
    let n = text.chars().count();
    if n <= HEAD + TAIL + 20 {
        return text;
    }
    let head: String = text.chars().take(HEAD).collect();
    let tail: String = text.chars().skip(n - TAIL).collect();
    format!("{head}…({} characters)…{tail}", n - HEAD - TAIL)
}

/// An exclusive lock on one target directory, released when dropped.
#[derive(Debug)]
struct TargetLock {
    path: PathBuf,
    _file: fs::File,
}

impl TargetLock {
    fn acquire(path: PathBuf, target: &Path) -> Result<TargetLock, ReportError> {
        // A lock file removed and recreated between our open and our lock would leave
        // two holders: retry until the locked file is the one at the path.
        for _ in 0..16 {
            let mut options = fs::OpenOptions::new();
            options.read(true).write(true).create(true).truncate(false);
            #[cfg(unix)]
            options
                .mode(0o600)
                .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC);
            let file = options.open(&path).map_err(|e| io_error(&path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => return Err(busy(target)),
                Err(fs::TryLockError::Error(e)) => return Err(io_error(&path, e)),
            }
            if Self::still_at_path(&file, &path)? {
                return Ok(TargetLock { path, _file: file });
            }
        }
        Err(busy(target))
    }
}

impl TargetLock {
    /// Whether the locked `file` is still the one at `path` (not replaced meanwhile).
    #[cfg(unix)]
    fn still_at_path(file: &fs::File, path: &Path) -> Result<bool, ReportError> {
        let held = file.metadata().map_err(|e| io_error(path, e))?;
        Ok(matches!(fs::symlink_metadata(path),
            Ok(now) if now.ino() == held.ino() && now.dev() == held.dev()))
    }

    /// Elsewhere (Windows) an open file cannot be removed or replaced: it is.
    #[cfg(not(unix))]
    fn still_at_path(_file: &fs::File, _path: &Path) -> Result<bool, ReportError> {
        Ok(true)
    }
}

impl Drop for TargetLock {
    fn drop(&mut self) {
        // Unlink while still holding the lock: a waiting opener then sees another inode.
        let _ = fs::remove_file(&self.path);
    }
}

/// A directory of outputs being written; nothing is visible at the target until
/// [`OutputDir::commit`]. Dropped without a commit, it leaves the target untouched.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    parent: PathBuf,
    base: String,
    /// Whether an existing target is the caller's own (or there is none): only then is
    /// it replaced whole; another's is written into, keeping its owner.
    owned: bool,
    staging: tempfile::TempDir,
    written: Mutex<BTreeSet<String>>,
    _lock: TargetLock,
}

/// `name` must be a plain file name: outputs never escape their directory.
fn check_name(name: &str) -> Result<(), ReportError> {
    let plain = |part: &str| {
        !part.is_empty()
            && part != "."
            && part != ".."
            && part != MANIFEST
            && !part.contains('/')
            && !part.contains('\\')
            && !part.contains('\0')
    };
    // A file, or a file in one folder of the run's own (`case1/trajectory.csv`).
    let ok = match name.split_once('/') {
        None => plain(name),
        Some((dir, file)) => plain(dir) && plain(file),
    };
    if ok {
        Ok(())
    } else {
        Err(ReportError::Encode {
            path: name.to_string(),
            reason: "not a plain output file name (a file, or folder/file)".to_string(),
        })
    }
}

/// The top-level entry an output name lives in (`case1` for `case1/trajectory.csv`).
fn top_entry(name: &str) -> &str {
    name.split_once('/').map_or(name, |(dir, _)| dir)
}

/// The names a committed directory's manifest lists (empty without a manifest).
fn read_manifest(dir: &Path) -> BTreeSet<String> {
    let path = dir.join(MANIFEST);
    // Only a regular file of ours counts; a symlink planted there is ignored.
    match fs::symlink_metadata(&path) {
        Ok(m) if m.is_file() => {}
        _ => return BTreeSet::new(),
    }
    fs::read_to_string(&path)
        .map(|text| {
            text.lines()
                .filter(|l| !l.starts_with('#') && check_name(l).is_ok())
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

impl OutputDir {
    /// Take the target directory for one run: create its parent if needed, lock it,
    /// clear what killed runs left beside it, and create the private staging
    /// directory. Fails (before any long computation) when the target cannot be
    /// written or another run holds it.
    pub fn create(target: &Path) -> Result<OutputDir, ReportError> {
        let target = if fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink()) {
            // The user's own link to the directory they want: write where it points.
            fs::canonicalize(target).map_err(|e| io_error(target, e))?
        } else {
            target.to_path_buf()
        };
        let base = match target.file_name().and_then(|n| n.to_str()) {
            Some(b) if !b.is_empty() => b.to_string(),
            _ => {
                let absolute = std::path::absolute(&target).map_err(|e| io_error(&target, e))?;
                return OutputDir::create_normalized(&absolute, &target);
            }
        };
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        OutputDir::open(target, parent, base)
    }

    /// `--out .` or `--out dir/..`: resolve to a directory with a name.
    fn create_normalized(absolute: &Path, given: &Path) -> Result<OutputDir, ReportError> {
        let resolved = fs::canonicalize(absolute).map_err(|e| io_error(given, e))?;
        match (
            resolved.parent(),
            resolved.file_name().and_then(|n| n.to_str()),
        ) {
            (Some(parent), Some(base)) => {
                OutputDir::open(resolved.clone(), parent.to_path_buf(), base.to_string())
            }
            _ => Err(io_error(
                given,
                std::io::Error::other("the output directory cannot be the root directory"),
            )),
        }
    }

    fn open(target: PathBuf, parent: PathBuf, base: String) -> Result<OutputDir, ReportError> {
        fs::create_dir_all(&parent).map_err(|e| io_error(&target, e))?;
        let owned = match fs::symlink_metadata(&target) {
            Ok(m) if !m.is_dir() => {
                return Err(io_error(
                    &target,
                    std::io::Error::other("exists and is not a directory"),
                ));
            }
            // The swap that replaces a directory needs only the parent's permission: the
            // target's own is checked here, or a directory the caller may not write
            // would be replaced (and change owner).
            Ok(m) => writable_by_caller(&target, &m)?,
            Err(_) => true,
        };
        let lock = TargetLock::acquire(parent.join(format!(".{base}.flexlink-lock")), &target)?;
        remove_debris(&parent, &base);
        let staging = tempfile::Builder::new()
            .prefix(&format!(".{base}.flexlink-stage-"))
            .tempdir_in(&parent)
            .map_err(|e| io_error(&target, e))?;
        Ok(OutputDir {
            target,
            parent,
            base,
            owned,
            staging,
            written: Mutex::new(BTreeSet::new()),
            _lock: lock,
        })
    }

    /// The target directory.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where an encoder that writes files itself should write output `name` (inside the
    /// private staging directory); the name is recorded as one of this run's outputs.
    pub fn file(&self, name: &str) -> Result<PathBuf, ReportError> {
        check_name(name)?;
        if let Some((dir, _)) = name.split_once('/') {
            match fs::create_dir(self.staging.path().join(dir)) {
                Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => {
                    return Err(io_error(&self.target.join(name), e));
                }
                _ => {}
            }
        }
        self.written
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(name.to_string());
        Ok(self.staging.path().join(name))
    }

    /// Write output `name`.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), ReportError> {
        let path = self.file(name)?;
        let _ = fs::remove_file(&path); // a rewrite within the same run
        fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(|e| io_error(&self.target.join(name), e))
    }

    /// Serialize `value` as pretty JSON into `name`.
    pub fn write_json(&self, name: &str, value: &impl serde::Serialize) -> Result<(), ReportError> {
        let text = serde_json::to_string_pretty(value).map_err(|e| ReportError::Encode {
            path: name.to_string(),
            reason: e.to_string(),
        })?;
        self.write(name, format!("{text}\n").as_bytes())
    }

    /// The bytes of output `name`, already written by this run.
    pub fn read(&self, name: &str) -> Result<Vec<u8>, ReportError> {
        if !self.written().iter().any(|n| n == name) {
            return Err(io_error(
                &self.target.join(name),
                std::io::Error::new(std::io::ErrorKind::NotFound, "not written by this run"),
            ));
        }
        fs::read(self.staging.path().join(name)).map_err(|e| io_error(&self.target.join(name), e))
    }

    /// The names written so far.
    pub fn written(&self) -> Vec<String> {
        let names = self.written.lock().unwrap_or_else(|e| e.into_inner());
        names.iter().cloned().collect()
    }

    /// Make this run's outputs the target's contents, all at once.
    pub fn commit(self) -> Result<PathBuf, ReportError> {
        let names = self.written();
        let staging = self.staging.path().to_path_buf();
        for name in &names {
            let path = staging.join(name);
            // Windows flushes only a handle opened for writing (FlushFileBuffers).
            fs::OpenOptions::new()
                .read(true)
                .write(cfg!(windows))
                .open(&path)
                .and_then(|f| f.sync_all())
                .map_err(|e| io_error(&self.target.join(name), e))?;
        }
        let mut manifest = format!("{MANIFEST_HEADER}\n");
        for name in &names {
            manifest.push_str(name);
            manifest.push('\n');
        }
        let manifest_path = staging.join(MANIFEST);
        fs::write(&manifest_path, manifest).map_err(|e| io_error(&manifest_path, e))?;
        let swapped = match fs::symlink_metadata(&self.target) {
            Err(_) => self.swap_into_absent(&staging),
            Ok(_) if self.owned && self.only_flexlink_files()? => self.swap_whole(&staging),
            Ok(_) => self.merge_beside_foreign_files(&staging, &names),
        };
        if swapped.is_err() {
            // The staging directory may carry the target's mode by now: make it the
            // caller's again, so that dropping it removes it.
            let _ = set_public_mode(&staging, 0o700);
        }
        swapped?;
        sync_dir(&self.parent);
        Ok(self.target.clone())
    }

    /// Every entry of the existing target is listed in its manifest (or it is empty).
    fn only_flexlink_files(&self) -> Result<bool, ReportError> {
        let listed: BTreeSet<String> = read_manifest(&self.target)
            .iter()
            .map(|n| top_entry(n).to_string())
            .collect();
        let entries = fs::read_dir(&self.target).map_err(|e| io_error(&self.target, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| io_error(&self.target, e))?;
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name != MANIFEST && !listed.contains(name.as_ref()) {
                return Ok(false);
            }
        }
        Ok(true)
    }

    fn swap_into_absent(&self, staging: &Path) -> Result<(), ReportError> {
        set_public_mode(staging, 0o755)?;
        fs::rename(staging, &self.target).map_err(|e| io_error(&self.target, e))
    }

    fn swap_whole(&self, staging: &Path) -> Result<(), ReportError> {
        let mode = target_mode(&self.target);
        set_public_mode(staging, mode)?;
        if exchange(staging, &self.target).is_ok() {
            // `staging` now holds the old run; the TempDir's drop deletes it.
            return Ok(());
        }
        // No atomic exchange on this filesystem: move the old run aside, then rename.
        let aside = tempfile::Builder::new()
            .prefix(&format!(".{}.flexlink-old-", self.base))
            .tempdir_in(&self.parent)
            .map_err(|e| io_error(&self.target, e))?
            .keep();
        // A private, unguessable name, free again: Windows renames a directory only
        // onto nothing (Unix onto an empty one too).
        let _ = fs::remove_dir(&aside);
        let result = fs::rename(&self.target, &aside)
            .and_then(|()| {
                fs::rename(staging, &self.target).inspect_err(|_| {
                    let _ = fs::rename(&aside, &self.target);
                })
            })
            .map_err(|e| io_error(&self.target, e));
        // The set-aside directory is this run's to remove, whatever happened.
        remove_tree(&aside);
        result
    }

    fn merge_beside_foreign_files(
        &self,
        staging: &Path,
        names: &[String],
    ) -> Result<(), ReportError> {
        let previous = read_manifest(&self.target);
        for name in names {
            let to = self.target.join(name);
            if let Some((dir, _)) = name.split_once('/') {
                // The run's own folder: made here, never followed through a link.
                let dir = self.target.join(dir);
                match fs::symlink_metadata(&dir) {
                    Ok(m) if m.is_dir() => {}
                    Ok(_) => {
                        return Err(io_error(
                            &dir,
                            std::io::Error::other(
                                "a file or link stands where an output folder goes",
                            ),
                        ));
                    }
                    Err(_) => fs::create_dir(&dir).map_err(|e| io_error(&dir, e))?,
                }
            }
            if fs::symlink_metadata(&to).is_ok_and(|m| m.is_dir()) {
                return Err(io_error(
                    &to,
                    std::io::Error::other("a directory stands where an output file goes"),
                ));
            }
            fs::rename(staging.join(name), &to).map_err(|e| io_error(&to, e))?;
        }
        for stale in previous.iter().filter(|n| !names.contains(n)) {
            let path = self.target.join(stale);
            // remove_file never follows a link; a directory is not ours to remove.
            if fs::symlink_metadata(&path).is_ok_and(|m| !m.is_dir()) {
                let _ = fs::remove_file(&path);
            }
            // An emptied folder of the old run goes too (remove_dir refuses a full one).
            if let Some((dir, _)) = stale.split_once('/') {
                let _ = fs::remove_dir(self.target.join(dir));
            }
        }
        let to = self.target.join(MANIFEST);
        fs::rename(staging.join(MANIFEST), &to).map_err(|e| io_error(&to, e))
    }
}

/// The permission bits of an existing target (0o755 if unknown).
#[cfg(unix)]
fn target_mode(target: &Path) -> u32 {
    fs::metadata(target)
        .map(|m| m.permissions().mode() & 0o7777)
        .unwrap_or(0o755)
}

#[cfg(not(unix))]
fn target_mode(_target: &Path) -> u32 {
    0o755
}

/// A private staging directory made readable like an ordinary one (Unix modes only).
#[cfg(unix)]
fn set_public_mode(dir: &Path, mode: u32) -> Result<(), ReportError> {
    fs::set_permissions(dir, fs::Permissions::from_mode(mode)).map_err(|e| io_error(dir, e))
}

#[cfg(not(unix))]
fn set_public_mode(_dir: &Path, _mode: u32) -> Result<(), ReportError> {
    Ok(())
}

/// Best effort: make the renames durable.
fn sync_dir(dir: &Path) {
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Swap two directory entries atomically (Linux `renameat2(RENAME_EXCHANGE)`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes())?;
    let cb = CString::new(b.as_os_str().as_bytes())?;
    // The system call itself, not glibc's wrapper (glibc >= 2.28): the release binary
    // runs on glibc 2.17. A kernel without it (< 3.15) says ENOSYS, and the caller
    // falls back to moving the old run aside.
    // SAFETY: both are valid NUL-terminated paths; the call only reads them.
    let rc = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<()> {
    Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
}

/// Remove a directory this process made, even one a failed swap left with a
/// read-only mode (its owner may always make it writable again).
fn remove_tree(dir: &Path) {
    let _ = set_public_mode(dir, 0o700);
    let _ = fs::remove_dir_all(dir);
}

/// Whether the caller may write into the existing directory `target`
/// (`access(W_OK | X_OK)`, as the kernel would judge a write) and owns it; refused,
/// naming its mode and owner, when it may not write it.
#[cfg(unix)]
fn writable_by_caller(target: &Path, meta: &fs::Metadata) -> Result<bool, ReportError> {
    use std::os::unix::ffi::OsStrExt;
    let path = std::ffi::CString::new(target.as_os_str().as_bytes())
        .map_err(|e| io_error(target, e.into()))?;
    // SAFETY: a valid NUL-terminated path; access only reads it.
    let writable = unsafe { libc::access(path.as_ptr(), libc::W_OK | libc::X_OK) } == 0;
    if !writable {
        return Err(io_error(
            target,
            std::io::Error::new(
                std::io::ErrorKind::PermissionDenied,
                format!(
                    "the output directory exists and you may not write it (mode {:o}, owner \
                     uid {}): it is left as it is; choose another output directory",
                    meta.permissions().mode() & 0o7777,
                    meta.uid()
                ),
            ),
        ));
    }
    // SAFETY: geteuid has no preconditions.
    Ok(meta.uid() == unsafe { libc::geteuid() })
}

#[cfg(not(unix))]
fn writable_by_caller(target: &Path, meta: &fs::Metadata) -> Result<bool, ReportError> {
    if meta.permissions().readonly() {
        return Err(io_error(
            target,
            std::io::Error::new(
                std::io::ErrorKind::PermissionDenied,
                "the output directory is read-only: it is left as it is; choose another \
                 output directory",
            ),
        ));
    }
    Ok(true)
}

/// Staging and set-aside directories of killed runs into the same target (we hold the
/// target's lock, so no live run owns them).
fn remove_debris(parent: &Path, base: &str) {
    let prefixes = [
        format!(".{base}.flexlink-stage-"),
        format!(".{base}.flexlink-old-"),
    ];
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        let ours = prefixes
            .iter()
            .any(|p| name.strip_prefix(p.as_str()).is_some_and(|r| r.len() == 6));
        if ours && entry.file_type().is_ok_and(|t| t.is_dir()) {
            remove_tree(&entry.path());
        }
    }
}

/// Why an output could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    #[error("cannot write `{path}`: {source}")]
    /// A file or directory could not be written.
    Io {
        /// Which.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    #[error("cannot draw figure `{path}`: {reason}")]
    /// A figure could not be drawn.
    Plot {
        /// Which file.
        path: String,
        /// Why.
        reason: String,
    },
    #[error("cannot encode `{path}`: {reason}")]
    /// A table or image could not be encoded.
    Encode {
        /// Which file.
        path: String,
        /// Why.
        reason: String,
    },
    #[error(
        "another flexlink run is writing `{path}`; wait for it or choose another output directory"
    )]
    /// Another run holds the target's lock.
    Busy {
        /// The target directory.
        path: String,
    },
}

/// `text` safe to print on a terminal: control characters (escape sequences, bells,
/// carriage returns) are shown escaped instead of acting, and a very long text loses its
/// middle — not its end, where a message says why.
pub fn printable(text: &str) -> String {
    const HEAD: usize = 1200;
    const TAIL: usize = 800;
    let n = text.chars().count();
    let mut out = String::with_capacity(text.len().min(4 * (HEAD + TAIL)));
    for (i, c) in text.chars().enumerate() {
        if n > HEAD + TAIL && (HEAD..n - TAIL).contains(&i) {
            if i == HEAD {
                out.push_str(&format!(" …({} characters cut)… ", n - HEAD - TAIL));
            }
            continue;
        }
        if c.is_control() && c != '\n' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Write one file (`flexlink animate --out flexlink.gif`) so that it appears whole or not
/// at all: the bytes go to a private file beside the target, renamed over it once
/// complete, with the permissions of an ordinary file.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| io_error(&p, source)
    };
    let staged = tempfile::NamedTempFile::new_in(&parent).map_err(io(&parent))?;
    fs::write(staged.path(), bytes).map_err(io(path))?;
    #[cfg(unix)]
    staged
        .as_file()
        .set_permissions(fs::Permissions::from_mode(0o644))
        .map_err(io(path))?;
    staged.persist(path).map_err(|e| io_error(path, e.error))?;
    Ok(())
}
