//! The floor of a lock step of processes (issue 41's third column of `swarm bench run`): one
//! coordinator playing the world and N `exchange-worker --transport floor` processes, one
//! barrier a tick over futex words in a shared-memory file, no iceoryx2, no maps, no
//! messages, no work. What a swarm of N agent processes could reach on this machine if its
//! transport, referee, world and core cost nothing (the Rust twin of
//! `docs/benchmarks/lockstep_floor.c`, without its work per agent-tick).

use std::fs::OpenOptions;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::processes::{Workers, worker_binary};

/// The barrier's words, at the start of the shared file.
#[repr(C)]
struct Barrier {
    /// The tick asked for; [`END`]: the run is over.
    generation: AtomicU32,
    /// Agents not yet done with it.
    left: AtomicU32,
    /// Agents that have mapped the file.
    ready: AtomicU32,
}

const END: u32 = u32::MAX;

/// Ticks before the timed ones.
const WARM_UP: u32 = 50;

/// How long any process waits for the others to move before it gives up.
pub const PATIENCE: Duration = Duration::from_secs(20);

/// One wait on a futex word, at most this long (then the waiter checks its patience).
const WAIT_SLICE: Duration = Duration::from_millis(100);

/// The shared file mapped: the barrier, until unmapped.
struct Mapped {
    base: *mut libc::c_void,
    len: usize,
}

impl Mapped {
    fn open(path: &Path, create: bool) -> Result<Mapped> {
        let len = 4096;
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(create)
            .open(path)
            .with_context(|| format!("the floor's shared file {}", path.display()))?;
        if create {
            file.set_len(len as u64)?;
        }
        use std::os::fd::AsRawFd;
        // SAFETY: a fresh shared mapping of a file of `len` bytes, checked below; nothing
        // else in this process maps it.
        #[allow(unsafe_code)]
        let base = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                file.as_raw_fd(),
                0,
            )
        };
        if base == libc::MAP_FAILED {
            bail!(
                "mapping {}: {}",
                path.display(),
                std::io::Error::last_os_error()
            );
        }
        Ok(Mapped { base, len })
    }

    fn barrier(&self) -> &Barrier {
        // SAFETY: the mapping is page-aligned, at least a page long, zero-filled when made
        // (a valid `Barrier` of three zero words) and lives as long as `self`; its words are
        // only ever accessed atomically, by every process that maps it.
        #[allow(unsafe_code)]
        unsafe {
            &*(self.base as *const Barrier)
        }
    }
}

impl Drop for Mapped {
    fn drop(&mut self) {
        // SAFETY: unmaps the mapping made in `open`; no reference to it outlives `self`.
        #[allow(unsafe_code)]
        unsafe {
            libc::munmap(self.base, self.len);
        }
    }
}

/// Waits while `word` holds `expected`, at most [`WAIT_SLICE`] (a wake-up, a change or the
/// time up all return).
fn wait(word: &AtomicU32, expected: u32) {
    let slice = libc::timespec {
        tv_sec: 0,
        tv_nsec: WAIT_SLICE.as_nanos() as libc::c_long,
    };
    // SAFETY: FUTEX_WAIT reads the word (a live atomic in a shared mapping) and the timeout.
    #[allow(unsafe_code)]
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAIT,
            expected,
            &slice as *const libc::timespec,
            std::ptr::null::<u32>(),
            0,
        );
    }
}

/// Wakes every process waiting on `word`.
fn wake(word: &AtomicU32) {
    // SAFETY: FUTEX_WAKE on a live atomic in a shared mapping.
    #[allow(unsafe_code)]
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAKE,
            i32::MAX,
            std::ptr::null::<libc::timespec>(),
            std::ptr::null::<u32>(),
            0,
        );
    }
}

/// The shared file, removed when dropped.
struct SharedFile(PathBuf);

impl Drop for SharedFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Lock-step ticks per second of `agents` processes and a coordinator doing nothing but the
/// barrier, over `ticks` timed ticks (after a warm-up).
pub fn ticks_per_second(agents: usize, ticks: u32) -> Result<f64> {
    if agents == 0 || ticks == 0 || ticks >= END - WARM_UP {
        bail!("the floor needs at least one agent and one tick");
    }
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let file = SharedFile(PathBuf::from(format!(
        "/dev/shm/swarm-floor-{}-{nanos}",
        std::process::id()
    )));
    let mapped = Mapped::open(&file.0, true)?;
    let b = mapped.barrier();
    let exe = worker_binary()?;
    let mut workers = Workers(Vec::new());
    for i in 0..agents {
        let child = std::process::Command::new(&exe)
            .args(["--transport", "floor", "--rendezvous"])
            .arg(&file.0)
            .args(["--id", &i.to_string(), "--agents", &agents.to_string()])
            .args([
                "--resolution",
                "1",
                "--ticks",
                &(WARM_UP + ticks).to_string(),
            ])
            .stdin(std::process::Stdio::null())
            .spawn()
            .context("starting a floor process")?;
        workers.0.push(child);
    }
    let team = agents as u32;
    let until = Instant::now() + PATIENCE;
    while b.ready.load(Ordering::Acquire) < team {
        if Instant::now() > until {
            bail!("the floor's {agents} processes did not all start within {PATIENCE:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut started = Instant::now();
    for tick in 1..=WARM_UP + ticks {
        if tick == WARM_UP + 1 {
            started = Instant::now();
        }
        b.left.store(team, Ordering::Release);
        b.generation.store(tick, Ordering::Release);
        wake(&b.generation);
        let until = Instant::now() + PATIENCE;
        loop {
            let left = b.left.load(Ordering::Acquire);
            if left == 0 {
                break;
            }
            if Instant::now() > until {
                bail!("the floor's tick {tick}: {left} of {agents} processes did not answer");
            }
            wait(&b.left, left);
        }
    }
    let rate = f64::from(ticks) / started.elapsed().as_secs_f64();
    b.generation.store(END, Ordering::Release);
    wake(&b.generation);
    for mut child in std::mem::take(&mut workers.0) {
        let status = child.wait()?;
        if !status.success() {
            bail!("a floor process ended with {status}");
        }
    }
    Ok(rate)
}

/// One floor process: maps the file at `path`, says it is ready, then takes part in every
/// tick until the end or until the coordinator has been silent for [`PATIENCE`].
pub fn agent(path: &Path) -> Result<()> {
    // Ends with the coordinator if it dies.
    // SAFETY: prctl with PR_SET_PDEATHSIG only sets a signal for this process.
    #[allow(unsafe_code)]
    unsafe {
        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
    }
    let mapped = Mapped::open(path, false)?;
    let b = mapped.barrier();
    b.ready.fetch_add(1, Ordering::AcqRel);
    let mut seen = 0;
    let mut heard = Instant::now();
    loop {
        let generation = b.generation.load(Ordering::Acquire);
        if generation == END {
            return Ok(());
        }
        if generation == seen {
            if heard.elapsed() > PATIENCE {
                bail!("the floor's coordinator was silent for {PATIENCE:?}");
            }
            wait(&b.generation, generation);
            continue;
        }
        seen = generation;
        heard = Instant::now();
        if b.left.fetch_sub(1, Ordering::AcqRel) == 1 {
            wake(&b.left);
        }
    }
}
