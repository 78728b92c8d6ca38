//! An output folder claimed by one run: locked while the run writes into it (a second run
//! into it is refused by name), and cleared of the files an earlier run left there once
//! this run has written its own (until then they are kept aside, and put back if it writes
//! none: an interrupted run loses nothing).

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The lock file's name inside an output folder.
const LOCK: &str = ".swarm-lock";

/// Where an earlier run's outputs wait, inside the output folder, while this run has
/// written none of its own.
const EARLIER: &str = ".earlier-run";

/// An output folder held by this process until dropped.
pub struct OutDir {
    path: PathBuf,
    lock: Option<File>,
    /// This run's outputs (paths relative to the folder), and which of them an earlier run
    /// had left (now in [`EARLIER`]).
    outputs: Vec<PathBuf>,
    set_aside: Vec<PathBuf>,
}

impl OutDir {
    /// Creates `path` if missing, locks it, and removes the `outputs` an earlier run left
    /// there, so that what is there at the end is this run's alone.
    pub fn claim(path: PathBuf, outputs: &[&str]) -> Result<OutDir> {
        create_dir(&path)?;
        let lock_path = path.join(LOCK);
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .with_context(|| format!("cannot write into {}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => bail!(
                "{} is the output folder of another run that is still going: give this run \
                 another --out",
                path.display()
            ),
            Err(TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("locking {}", lock_path.display()));
            }
        }
        // What a run killed before it could tidy left aside is older than what is here.
        let earlier = path.join(EARLIER);
        match std::fs::remove_dir_all(&earlier) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(e).with_context(|| format!("removing {}", earlier.display()));
            }
        }
        let mut set_aside = Vec::new();
        for name in outputs {
            let stale = path.join(name);
            if std::fs::symlink_metadata(&stale).is_err() {
                continue;
            }
            let aside = earlier.join(name);
            let moved = aside
                .parent()
                .map_or(Ok(()), std::fs::create_dir_all)
                .and_then(|()| std::fs::rename(&stale, &aside));
            moved.with_context(|| format!("setting the earlier {} aside", stale.display()))?;
            set_aside.push(PathBuf::from(name));
        }
        Ok(OutDir {
            path,
            lock: Some(file),
            outputs: outputs.iter().map(PathBuf::from).collect(),
            set_aside,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The folder `name` inside, emptied of what an earlier run left there: for what
    /// describes this attempt whatever it gives, its processes' logs (they replace the
    /// earlier run's even when this run writes no outputs, since they say why).
    pub fn fresh_folder(&self, name: &str) -> Result<PathBuf> {
        let folder = self.path.join(name);
        match std::fs::remove_dir_all(&folder) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e).with_context(|| format!("removing {}", folder.display())),
        }
        create_dir(&folder)?;
        Ok(folder)
    }

    /// The lock's descriptor, for a child process that writes into the folder to hold the
    /// lock as long as it lives (a lock is the open file's, shared by every holder).
    pub fn lock_fd(&self) -> Option<std::os::fd::RawFd> {
        use std::os::fd::AsRawFd;
        self.lock.as_ref().map(|f| f.as_raw_fd())
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        // An earlier run's outputs go once this run has written any of its own (never a mix
        // of two runs), and come back if it wrote none.
        let earlier = self.path.join(EARLIER);
        let wrote = self
            .outputs
            .iter()
            .any(|o| std::fs::symlink_metadata(self.path.join(o)).is_ok());
        if !wrote {
            for name in &self.set_aside {
                let back = self.path.join(name);
                if let Some(dir) = back.parent() {
                    let _ = std::fs::create_dir_all(dir);
                }
                let _ = std::fs::rename(earlier.join(name), back);
            }
        }
        let _ = std::fs::remove_dir_all(&earlier);
        // The file goes first, then the lock with it: nothing is left behind.
        let _ = std::fs::remove_file(self.path.join(LOCK));
        drop(self.lock.take());
    }
}

/// Creates an output directory, naming it in the error.
pub fn create_dir(out: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("swarm-out-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("reading")).unwrap();
        std::fs::write(dir.join("summary.json"), "old").unwrap();
        std::fs::write(dir.join("reading/runs.csv"), "old").unwrap();
        std::fs::write(dir.join("notes.txt"), "the user's").unwrap();
        dir
    }

    const OUTPUTS: [&str; 3] = ["summary.json", "reading/runs.csv", "error.csv"];

    /// A run that writes nothing (interrupted, failed) leaves the earlier run's outputs as
    /// they were; while it runs they are out of the way.
    #[test]
    fn an_earlier_runs_outputs_come_back_when_nothing_new_is_written() {
        let dir = folder("kept");
        let claimed = OutDir::claim(dir.clone(), &OUTPUTS).unwrap();
        assert!(
            !dir.join("summary.json").exists(),
            "the old summary is out of the way"
        );
        drop(claimed);
        assert_eq!(
            std::fs::read_to_string(dir.join("summary.json")).unwrap(),
            "old"
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("reading/runs.csv")).unwrap(),
            "old"
        );
        assert!(!dir.join(EARLIER).exists() && !dir.join(LOCK).exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Once the run has written any output, none of the earlier run's is left: never a
    /// folder of two runs' files. Files that are no run's outputs stay.
    #[test]
    fn an_earlier_runs_outputs_go_once_new_ones_are_written() {
        let dir = folder("replaced");
        let claimed = OutDir::claim(dir.clone(), &OUTPUTS).unwrap();
        std::fs::write(dir.join("error.csv"), "new").unwrap();
        drop(claimed);
        assert!(!dir.join("summary.json").exists());
        assert!(!dir.join("reading/runs.csv").exists());
        assert_eq!(
            std::fs::read_to_string(dir.join("error.csv")).unwrap(),
            "new"
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
            "the user's"
        );
        assert!(!dir.join(EARLIER).exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
