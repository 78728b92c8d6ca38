//! An output folder claimed by one run: locked while the run writes into it (a second run
//! into it is refused by name), and cleared of the files an earlier run left there.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The lock file's name inside an output folder.
const LOCK: &str = ".swarm-lock";

/// An output folder held by this process until dropped.
pub struct OutDir {
    path: PathBuf,
    lock: Option<File>,
}

impl OutDir {
    /// Creates `path` if missing, locks it, and removes the `outputs` an earlier run left
    /// there, so that what is there at the end is this run's alone.
    pub fn claim(path: PathBuf, outputs: &[&str]) -> Result<OutDir> {
        crate::flags::create_dir(&path)?;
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
        for name in outputs {
            let stale = path.join(name);
            match std::fs::remove_file(&stale) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(e)
                        .with_context(|| format!("removing the earlier {}", stale.display()));
                }
            }
        }
        Ok(OutDir {
            path,
            lock: Some(file),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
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
        // The file goes first, then the lock with it: nothing is left behind.
        let _ = std::fs::remove_file(self.path.join(LOCK));
        drop(self.lock.take());
    }
}
