//! SIGINT and SIGTERM, caught once for the whole process: long commands (a swarm, an
//! experiment, a study) stop at the next tick, write nothing half-done, and release what
//! they hold (the output folder's lock, shared memory) instead of dying mid-write.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

static FLAG: OnceLock<&'static AtomicBool> = OnceLock::new();

/// The process's interrupt flag, set by SIGINT or SIGTERM from the first call on.
pub fn flag() -> &'static AtomicBool {
    FLAG.get_or_init(|| {
        let flag: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
        // Only this function installs a handler, once; should that fail, the signals keep
        // their default action (the process ends), which is no worse than without it.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
        flag
    })
}
