//! Reports: files written from scorecards and traces. Reports only read results; they compute
//! no metric.
//!
//! A run's reports are written into a staging folder beside the target and moved into place
//! when complete ([`StagedDir`]), so an interrupted run never leaves a half report that looks
//! whole.

pub mod csv;
pub mod heatmap;
pub mod json;

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The marker of a finished report folder.
pub const SCORES_FILE: &str = "scores.json";

/// A folder being filled; `commit` swaps it into place, dropping it without commit removes it.
pub struct StagedDir {
    staging: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Prepares to (re)write `target`. Refuses to replace an existing non-empty folder that is
    /// not a report folder (it has no scores.json), so `--out .` cannot wipe a user's files.
    pub fn new(target: &Path) -> Result<Self> {
        Self::with_marker(target, SCORES_FILE)
    }

    /// As [`StagedDir::new`], for a folder whose finished state is marked by `marker` (e.g. a
    /// sweep's manifest) rather than by scores.json.
    pub fn with_marker(target: &Path, marker: &str) -> Result<Self> {
        if target.exists() {
            let is_report = target.join(marker).is_file();
            let empty = std::fs::read_dir(target).is_ok_and(|mut d| d.next().is_none());
            if !(is_report || empty) {
                return Err(Error::Usage(format!(
                    "`{}` exists and is not a report folder (no {marker}); choose another --out or remove it",
                    target.display()
                )));
            }
        }
        let name = target.file_name().map_or_else(|| "report".into(), |n| n.to_string_lossy().into_owned());
        let parent = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(|source| Error::Write { path: parent.to_owned(), source })?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            let _ = std::fs::remove_dir_all(&staging);
        }
        std::fs::create_dir_all(&staging).map_err(|source| Error::Write { path: staging.clone(), source })?;
        Ok(Self { staging, target: target.to_owned(), committed: false })
    }

    /// Where to write files now.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Creates a sub-folder of the staging folder.
    pub fn subdir(&self, rel: &Path) -> Result<PathBuf> {
        let p = self.staging.join(rel);
        std::fs::create_dir_all(&p).map_err(|source| Error::Write { path: p.clone(), source })?;
        Ok(p)
    }

    /// Moves the finished folder into place, replacing an earlier report.
    pub fn commit(mut self) -> Result<PathBuf> {
        let old = self.staging.with_file_name(format!(
            ".{}.old-{}",
            self.target.file_name().map_or_else(|| "report".into(), |n| n.to_string_lossy().into_owned()),
            std::process::id()
        ));
        if self.target.exists() {
            std::fs::rename(&self.target, &old).map_err(|source| Error::Write { path: self.target.clone(), source })?;
        }
        std::fs::rename(&self.staging, &self.target)
            .map_err(|source| Error::Write { path: self.target.clone(), source })?;
        self.committed = true;
        if old.exists() {
            let _ = std::fs::remove_dir_all(&old);
        }
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Writes a file atomically: a temporary sibling, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}",
        path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        std::process::id()
    ));
    std::fs::write(&tmp, bytes).map_err(|source| Error::Write { path: path.to_owned(), source })?;
    std::fs::rename(&tmp, path).map_err(|source| Error::Write { path: path.to_owned(), source })
}
