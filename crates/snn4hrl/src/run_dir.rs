//! Run directories and atomic file writes.
//!
//! Every file is written to `NAME.tmp`, flushed, fsynced and renamed over `NAME`, so a reader
//! (or a run killed mid-write) sees the old file or the new one, never a torn one.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

use crate::error::InputError;
use crate::lock::{DirLock, LOCK_FILE};

/// Writes `bytes` to `path` atomically. If any step fails (a full disk, a file-size limit), the
/// temporary file is removed and `path` keeps its previous content.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(match path.extension() {
        Some(e) => format!("{}.tmp", e.to_string_lossy()),
        None => "tmp".into(),
    });
    let written = (|| -> Result<()> {
        let mut f = File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().with_context(|| format!("cannot sync {}", tmp.display()))?;
        drop(f);
        fs::rename(&tmp, path).with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
        return written;
    }
    if let Some(dir) = path.parent()
        && let Ok(d) = File::open(dir)
    {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Creates a fresh run directory and locks it for this process (the lock lives as long as the
/// returned guard). An existing non-empty directory is refused unless `force`; one that another
/// process is writing is refused even with `force`.
pub fn create(dir: &Path, force: bool) -> Result<DirLock> {
    let non_empty =
        || fs::read_dir(dir).map(|d| d.filter_map(|e| e.ok()).any(|e| e.file_name() != LOCK_FILE)).unwrap_or(false);
    let refuse = || -> anyhow::Error {
        InputError::new(format!(
            "run directory {} already exists and is not empty; pass --force to overwrite it or choose another --out",
            dir.display()
        ))
        .into()
    };
    // Refused before the lock file is made, so a refusal writes nothing.
    if !force && non_empty() {
        return Err(refuse());
    }
    fs::create_dir_all(dir)
        .map_err(|e| InputError::new(format!("cannot create run directory {}: {e}", dir.display())))?;
    let lock = DirLock::take(dir, "run directory")?;
    // Again under the lock, so a writer that finished a moment ago is not overwritten (the lock
    // file stays: removing it would let two later writers lock two different files).
    if !force && non_empty() {
        return Err(refuse());
    }
    // Probe writability now rather than after the first iteration.
    let probe = dir.join(".write-probe");
    File::create(&probe)
        .map_err(|e| InputError::new(format!("run directory {} is not writable: {e}", dir.display())))?;
    let _ = fs::remove_file(&probe);
    // `--force`: the old run's state must not outlive it (a resume after a crash before the
    // new run's first checkpoint would otherwise load the old checkpoint).
    for stale in RUN_FILES {
        let _ = fs::remove_file(dir.join(stale));
    }
    Ok(lock)
}

/// The files a run writes into its directory, removed when `--force` overwrites it.
const RUN_FILES: [&str; 6] =
    ["params.json", "progress.csv", "checkpoint.json", "visitation.png", "rollouts.csv", "skillset.json"];

/// Locks the existing run directory `dir` to continue writing it (`--resume`).
pub fn lock_existing(dir: &Path) -> Result<DirLock, InputError> {
    if !dir.is_dir() {
        return Err(InputError::new(format!("run directory {} does not exist", dir.display())));
    }
    DirLock::take(dir, "run directory")
}

/// An append-only CSV log: header once, then one complete row per call, flushed and fsynced.
pub struct CsvLog {
    file: File,
    columns: usize,
}

impl CsvLog {
    /// Creates `path` with the given header.
    pub fn create(path: &Path, header: &[String]) -> Result<Self> {
        let mut file = OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(true)
            .open(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        writeln!(file, "{}", header.join(",")).with_context(|| format!("cannot write {}", path.display()))?;
        file.sync_all()?;
        Ok(CsvLog { file, columns: header.len() })
    }

    /// Reopens `path` to continue a run: checks the header, keeps the first `rows` complete rows
    /// (dropping anything after them, e.g. the row of an iteration whose checkpoint was never
    /// written, or a torn last line), and returns the log with the last kept row's cells.
    pub fn resume(path: &Path, header: &[String], rows: usize) -> Result<(Self, Option<Vec<String>>)> {
        let text =
            fs::read_to_string(path).map_err(|e| InputError::new(format!("cannot read {}: {e}", path.display())))?;
        let mut lines = text.split_inclusive('\n');
        let head = lines.next().unwrap_or("");
        if head.trim_end() != header.join(",") {
            return Err(InputError::new(format!(
                "{} has an unexpected header; it was not written by this run",
                path.display()
            ))
            .into());
        }
        let complete: Vec<&str> = lines.filter(|l| l.ends_with('\n')).take(rows).collect();
        if complete.len() < rows {
            return Err(InputError::new(format!(
                "{} holds {} complete rows but the checkpoint is at iteration {rows}; the run directory is inconsistent",
                path.display(),
                complete.len()
            ))
            .into());
        }
        let mut kept = head.to_string();
        kept.extend(complete.iter().copied());
        write_atomic(path, kept.as_bytes())?;
        let file =
            OpenOptions::new().append(true).open(path).with_context(|| format!("cannot open {}", path.display()))?;
        let last = complete.last().map(|l| l.trim_end().split(',').map(|c| c.to_string()).collect());
        Ok((CsvLog { file, columns: header.len() }, last))
    }

    /// Appends one row (written with a single `write` call of the whole line).
    pub fn append(&mut self, row: &[String]) -> Result<()> {
        assert_eq!(row.len(), self.columns, "CSV row width");
        let line = format!("{}\n", row.join(","));
        self.file.write_all(line.as_bytes()).context("cannot append to progress.csv")?;
        self.file.sync_data().context("cannot sync progress.csv")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_removes_the_old_runs_state_and_nothing_else() {
        let d = std::env::temp_dir().join(format!("snn4hrl-force-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        fs::write(d.join("checkpoint.json"), "old").unwrap();
        fs::write(d.join("progress.csv"), "old").unwrap();
        fs::write(d.join("notes.txt"), "mine").unwrap();
        let refused = create(&d, false).unwrap_err().to_string();
        assert!(refused.contains("already exists and is not empty"), "{refused}");
        assert!(!d.join(LOCK_FILE).exists(), "a refusal writes nothing");
        let lock = create(&d, true).unwrap();
        assert!(!d.join("checkpoint.json").exists() && !d.join("progress.csv").exists());
        assert_eq!(fs::read_to_string(d.join("notes.txt")).unwrap(), "mine");
        drop(lock);
        let _ = fs::remove_dir_all(&d);
    }
}
