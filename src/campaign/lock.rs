//! The locks of a campaign folder: the folder lock of a whole-campaign run
//! (`.dembreak.lock`, [`FolderLock`]) and the lock of each simulation
//! (`.locks/<name>.lock`, [`SimLock`]).
//!
//! Invariants:
//! - a simulation is run, resumed or consolidated only by the holder of its [`SimLock`], an
//!   exclusive advisory `flock` on its lock file, which works across the machines of a shared
//!   file system with locks (e.g. NFSv4) and is released by the kernel when the holder dies
//!   (also SIGKILL); the lock file is never removed (removing it could let two processes lock
//!   two different files of one name), and its text names the holder (`host pid`) for
//!   messages only;
//! - a reader that asks who holds a simulation ([`sim_lock_holder`]) takes a shared lock for
//!   an instant and never writes; a taker tries a busy lock a few times over 0.2 s, so that
//!   such a reader is not taken for a running simulation;
//! - the folder lock holds the process id of the one whole-campaign run (one machine) and is
//!   removed when dropped; a lock whose process is gone, or is not dembreak, is stale and
//!   taken over. A run of one simulation (`--sim`) takes only that simulation's lock.

use crate::error::Error;
use std::fs;
use std::path::{Path, PathBuf};

/// Name of the lock file of a running campaign.
pub const LOCK: &str = ".dembreak.lock";
/// Folder of the per-simulation locks in a campaign folder.
pub const LOCKS_DIR: &str = ".locks";

/// The lock of a campaign folder: holds `<dir>/.dembreak.lock` (our process id) and removes it
/// when dropped.
pub struct FolderLock {
    path: PathBuf,
}

/// Whether process `pid` is alive and a dembreak process (Linux `/proc`; elsewhere: alive
/// unknown, taken as not running).
pub fn dembreak_process_alive(pid: u32) -> bool {
    match fs::read(format!("/proc/{pid}/cmdline")) {
        Ok(cmd) => String::from_utf8_lossy(&cmd).contains("dembreak"),
        Err(_) => false,
    }
}

/// The process id in the lock file of `dir`, if a live dembreak process other than this one
/// holds it.
pub fn lock_holder(dir: &Path) -> Option<u32> {
    let text = fs::read_to_string(dir.join(LOCK)).ok()?;
    let pid: u32 = text.trim().parse().ok()?;
    (pid != std::process::id() && dembreak_process_alive(pid)).then_some(pid)
}

impl FolderLock {
    /// Takes the lock of `dir` (which must exist); refused while another live dembreak
    /// process holds it. A stale lock (its process is gone, e.g. killed) is taken over.
    pub fn acquire(dir: &Path) -> Result<Self, Error> {
        if let Some(pid) = lock_holder(dir) {
            return Err(Error::input(format!(
                "{}: another dembreak process (pid {pid}) is running this campaign; wait for \
                 it or stop it (if it is not dembreak, delete {})",
                dir.display(),
                dir.join(LOCK).display()
            )));
        }
        let path = dir.join(LOCK);
        crate::io_util::write_atomic(&path, format!("{}\n", std::process::id()).as_bytes())?;
        Ok(Self { path })
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

/// The lock of one simulation of a campaign folder: an exclusive advisory lock (`flock`) on
/// `<dir>/.locks/<name>.lock`, whose text names the holder (`host pid`). Released when
/// dropped or when the process dies (also SIGKILL, also a failed node, once the file server
/// notices). The lock file is never removed: removing it could let two processes lock two
/// different files of one name.
pub struct SimLock {
    _file: fs::File,
}

/// Who holds a simulation's lock: its `host pid`, or `?` when the lock file does not say.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LockHolder(pub String);

impl std::fmt::Display for LockHolder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// This machine's host name (`/proc/sys/kernel/hostname`, else `$HOSTNAME`, else `?`).
pub fn host_name() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "?".into())
}

/// Path of the lock file of simulation `name` in `dir`.
pub fn sim_lock_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(LOCKS_DIR).join(format!("{name}.lock"))
}

impl SimLock {
    /// Takes the lock of simulation `name` in `dir`: Ok(Ok(lock)), or Ok(Err(holder)) when
    /// another process holds it (`holder`: its `host pid`, or `?`). A busy lock is tried a
    /// few times over 0.2 s, so that a reader's brief shared lock ([`sim_lock_holder`]) is
    /// not taken for a running simulation.
    pub fn try_acquire(dir: &Path, name: &str) -> Result<Result<Self, LockHolder>, Error> {
        use std::io::{Seek, Write};
        let path = sim_lock_path(dir, name);
        let locks = dir.join(LOCKS_DIR);
        fs::create_dir_all(&locks)
            .map_err(|e| Error::input(format!("{}: cannot create: {e}", locks.display())))?;
        let mut file = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| Error::input(format!("{}: cannot open: {e}", path.display())))?;
        for attempt in 0..5 {
            match file.try_lock() {
                Ok(()) => {
                    let text = format!("{} {}\n", host_name(), std::process::id());
                    let w = file
                        .set_len(0)
                        .and_then(|()| file.rewind())
                        .and_then(|()| file.write_all(text.as_bytes()))
                        .and_then(|()| file.flush());
                    w.map_err(|e| Error::input(format!("{}: cannot write: {e}", path.display())))?;
                    return Ok(Ok(Self { _file: file }));
                }
                Err(fs::TryLockError::WouldBlock) if attempt < 4 => {
                    std::thread::sleep(std::time::Duration::from_millis(50))
                }
                Err(fs::TryLockError::WouldBlock) => break,
                Err(fs::TryLockError::Error(e)) => {
                    return Err(Error::input(format!(
                        "{}: cannot lock: {e} (the folder must be on a file system with \
                         locks, e.g. local, NFSv4, or Lustre mounted with flock)",
                        path.display()
                    )))
                }
            }
        }
        let holder = fs::read_to_string(&path).unwrap_or_default();
        let holder = holder.trim();
        Ok(Err(LockHolder(if holder.is_empty() {
            "?".into()
        } else {
            holder.into()
        })))
    }
}

/// The holder (`host pid`) of simulation `name`'s lock in `dir`, if a process holds it
/// (None also where the file system has no locks). Reads only: takes a shared lock for an
/// instant when the lock file exists.
pub fn sim_lock_holder(dir: &Path, name: &str) -> Option<String> {
    let path = sim_lock_path(dir, name);
    let file = fs::File::open(&path).ok()?;
    match file.try_lock_shared() {
        Ok(()) | Err(fs::TryLockError::Error(_)) => None,
        Err(fs::TryLockError::WouldBlock) => Some(
            fs::read_to_string(&path)
                .map(|s| s.trim().to_string())
                .ok()
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| "?".into()),
        ),
    }
}
