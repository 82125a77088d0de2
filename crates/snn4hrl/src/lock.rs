//! One writer per directory: every command that writes a run directory (or an experiment root)
//! holds an exclusive lock on `DIR/.lock` for as long as it writes.
//!
//! The lock is the kernel's advisory file lock (`flock`), taken without waiting. The kernel
//! releases it when its process ends, however it ends, so a lock left by a killed process is
//! simply taken by the next writer: there is no stale state to judge. The file holds the
//! holder's pid, for the message a second writer gets, and is emptied when the lock is released
//! (so a finished run directory is the same bytes whoever wrote it). It is never removed: a
//! writer that deleted it on exit would let the next two writers lock two different files.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::Path;

use crate::error::InputError;

/// The name of the lock file inside a locked directory.
pub const LOCK_FILE: &str = ".lock";

/// An exclusive lock on a directory, held until dropped.
#[derive(Debug)]
pub struct DirLock {
    file: File,
}

impl DirLock {
    /// Takes the lock of the existing directory `dir`, or says which process holds it. `what`
    /// names the directory in the message ("run directory", "experiment root").
    pub fn take(dir: &Path, what: &str) -> Result<Self, InputError> {
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| InputError::new(format!("cannot lock {what} {}: {e}", dir.display())))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = match holder.trim().parse::<u32>() {
                    Ok(pid) => format!("pid {pid}"),
                    Err(_) => "a process that is starting".to_string(),
                };
                return Err(InputError::new(format!(
                    "{what} {} is in use by another snn4hrl process ({holder}); wait for it to finish, or use another directory",
                    dir.display()
                )));
            }
            Err(TryLockError::Error(e)) => {
                return Err(InputError::new(format!("cannot lock {what} {}: {e}", dir.display())));
            }
        }
        // Ours now: record our pid for the next writer's message.
        let _ = file.set_len(0);
        let _ = file.seek(SeekFrom::Start(0));
        let _ = write!(file, "{}", std::process::id());
        let _ = file.sync_data();
        Ok(DirLock { file })
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Still ours here: the kernel releases the lock when the file closes, after this.
        let _ = self.file.set_len(0);
    }
}

/// Whether some process holds the lock of `dir` now (false when it has no lock file).
pub fn held(dir: &Path) -> bool {
    match OpenOptions::new().read(true).write(true).open(dir.join(LOCK_FILE)) {
        Ok(f) => matches!(f.try_lock(), Err(TryLockError::WouldBlock)),
        Err(_) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("snn4hrl-lock-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_second_lock_is_refused_with_the_holders_pid_and_free_again_after_drop() {
        let d = scratch("second");
        let first = DirLock::take(&d, "run directory").unwrap();
        // flock locks belong to the open file, so a second open in the same process conflicts too.
        assert!(held(&d));
        let err = DirLock::take(&d, "run directory").unwrap_err().to_string();
        assert!(err.contains(&format!("pid {}", std::process::id())), "{err}");
        assert!(err.contains("in use"), "{err}");
        drop(first);
        assert!(!held(&d));
        assert_eq!(std::fs::read_to_string(d.join(LOCK_FILE)).unwrap(), "", "released: no pid left");
        let again = DirLock::take(&d, "run directory").unwrap();
        assert_eq!(std::fs::read_to_string(d.join(LOCK_FILE)).unwrap(), std::process::id().to_string());
        drop(again);
    }

    #[test]
    fn a_lock_file_left_by_a_dead_process_is_taken_over() {
        let d = scratch("stale");
        // What a killed writer leaves: the file with its pid, and no lock held on it.
        std::fs::write(d.join(LOCK_FILE), "999999999").unwrap();
        let lock = DirLock::take(&d, "run directory").unwrap();
        assert_eq!(std::fs::read_to_string(d.join(LOCK_FILE)).unwrap(), std::process::id().to_string());
        drop(lock);
    }
}
