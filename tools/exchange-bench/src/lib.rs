//! `swarm bench exchange`: the map exchange of a swarm, measured side by side over three
//! transports on one workload, every robot within `r_c` of every other (the worst case):
//!
//! 1. iceoryx2: the project's delta exchange (`protocol::delta`), real processes in lock
//!    step, readers merging straight from the writers' shared-memory samples;
//! 2. socket: the conventional design, the same deltas as postcard-serialised messages
//!    over Unix domain stream sockets (a full mesh), deserialised, then merged the same way;
//! 3. memcpy: the ceiling, the same bytes copied in one process (no merging), and, for
//!    the naive exchange, every peer's whole collection copied.
//!
//! Every agent process runs [`ExchangeAgent`]: each tick it covers along its own path
//! (eq. (1)), writes its delta for all its peers, then reads every peer's and merges it.
//!
//! The benchmark's agent processes are this crate's `exchange-worker` binary, found next to
//! the running executable (`swarm bench exchange` starts them).

mod figures;
pub mod floor;
mod iceoryx;
mod memcpy;
mod processes;
mod socket;
mod worker;
mod workload;

use anyhow::Result;
use protocol::delta;

pub use figures::{ExchangeResult, TransportFigures};
pub use processes::Transport;
pub use worker::{WorkerArgs, worker};
pub use workload::{ExchangeAgent, Workload};

use figures::Timings;
use iceoryx::{IceoryxCoordinator, IceoryxLockStep, PHASE_DEADLINE, iceoryx_worker};
use memcpy::bench_memcpy;
use processes::{LockStep, Workers, bench_processes};
use socket::{SocketLockStep, socket_worker};

/// Ticks before timing starts (first meetings move whole maps).
pub(crate) const WARM_UP: u64 = 5;

/// Runs the benchmark for one workload: the three transports one after the other.
pub fn bench(w: &Workload, progress: &dyn Fn(&str)) -> Result<ExchangeResult> {
    let probe = ExchangeAgent::new(w, 0)?;
    let tiles = probe.tiles();
    let cells = probe.domain.grid().cell_count();
    let full_collection_bytes = 4 * delta::max_words(w.agents, tiles);
    drop(probe);
    progress("memcpy");
    let (memcpy, memcpy_full) = bench_memcpy(w)?;
    progress("iceoryx2");
    let iceoryx2 = bench_processes(w, Transport::Iceoryx2)?;
    progress("socket");
    let socket = bench_processes(w, Transport::Socket)?;
    let (memcpy, memcpy_full, iceoryx2, socket) = (
        memcpy.figures(w),
        memcpy_full.figures(w),
        iceoryx2.figures(w),
        socket.figures(w),
    );
    Ok(ExchangeResult {
        agents: w.agents,
        resolution: w.resolution,
        cells,
        ticks: w.ticks,
        full_collection_bytes,
        ratio_vs_socket: iceoryx2.maps_per_s_per_reader / socket.maps_per_s_per_reader,
        ratio_vs_memcpy: iceoryx2.maps_per_s_per_reader / memcpy.maps_per_s_per_reader,
        ratio_vs_memcpy_full_collections: iceoryx2.maps_per_s_per_reader
            / memcpy_full.maps_per_s_per_reader,
        iceoryx2,
        socket,
        memcpy,
        memcpy_full_collections: memcpy_full,
    })
}

#[allow(unsafe_code)]
pub(crate) fn cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}
