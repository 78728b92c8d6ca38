//! Real agent processes in lock step, started and reaped by the coordinator.

use std::os::unix::net::UnixListener;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Instant;

use crate::{
    ExchangeAgent, IceoryxCoordinator, IceoryxLockStep, SocketLockStep, Timings, WARM_UP, Workload,
};
use anyhow::{Context, Result, bail};
use protocol::{Swarm, SwarmId};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    Iceoryx2,
    Socket,
}

impl Transport {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Transport::Iceoryx2 => "iceoryx2",
            Transport::Socket => "socket",
        }
    }

    pub fn parse(s: &str) -> Result<Transport> {
        match s {
            "iceoryx2" => Ok(Transport::Iceoryx2),
            "socket" => Ok(Transport::Socket),
            _ => bail!("unknown transport {s:?}"),
        }
    }
}

/// Child processes that are killed (and reaped) if the benchmark fails half-way.
pub(crate) struct Workers(pub(crate) Vec<Child>);

impl Drop for Workers {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

pub(crate) fn spawn_workers(
    w: &Workload,
    transport: Transport,
    rendezvous: &str,
) -> Result<Workers> {
    let exe = worker_binary()?;
    let mut workers = Workers(Vec::new());
    for i in 0..w.agents {
        let child = Command::new(&exe)
            .args([
                "--transport",
                transport.name(),
                "--rendezvous",
                rendezvous,
                "--id",
                &i.to_string(),
                "--agents",
                &w.agents.to_string(),
                "--resolution",
                &w.resolution.to_string(),
                "--ticks",
                &(WARM_UP + w.ticks).to_string(),
            ])
            .stdin(Stdio::null())
            .spawn()
            .context("starting a benchmark agent")?;
        workers.0.push(child);
    }
    Ok(workers)
}

/// The `exchange-worker` binary, next to the running executable (`swarm`, or a test's in
/// `target/<profile>/deps`, whose parent holds the binaries).
pub(crate) fn worker_binary() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the running executable")?;
    let dir = exe
        .parent()
        .context("the running executable has no folder")?;
    [dir, dir.parent().unwrap_or(dir)]
        .iter()
        .map(|d| d.join("exchange-worker"))
        .find(|p| p.is_file())
        .with_context(|| {
            format!(
                "no exchange-worker binary next to {} (build the workspace: cargo build --release)",
                exe.display()
            )
        })
}

/// Real agent processes in lock step over `transport`; the tick's wall time is measured
/// here, by the coordinator that plays the world.
pub(crate) fn bench_processes(w: &Workload, transport: Transport) -> Result<Timings> {
    match transport {
        Transport::Iceoryx2 => {
            let id = SwarmId::fresh();
            let _cleanup = protocol::LastOneOut(id.clone());
            let tiles = ExchangeAgent::new(w, 0)?.tiles();
            let swarm = Swarm::join(&id, "world", w.agents, tiles)?;
            let coordinator = IceoryxCoordinator {
                clock: swarm.clock_publisher()?,
                reports: swarm.report_subscriber()?,
                wake: swarm.from_world_notifier()?,
                listener: swarm.to_world_listener()?,
                swarm,
                team: w.agents,
            };
            let mut workers = spawn_workers(w, transport, id.as_str())?;
            let timings = coordinate(w, &mut IceoryxLockStep(coordinator));
            finish(&mut workers, timings)
        }
        Transport::Socket => {
            let dir = std::env::temp_dir().join(format!("swarm-xb-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir)?;
            let _cleanup = RemoveDir(dir.clone());
            let control = UnixListener::bind(dir.join("ctl"))?;
            let mut workers = spawn_workers(w, transport, dir.to_str().unwrap_or_default())?;
            let timings = SocketLockStep::accept(&control, w.agents, &mut workers)
                .and_then(|mut l| coordinate(w, &mut l));
            finish(&mut workers, timings)
        }
    }
}

pub(crate) fn finish(workers: &mut Workers, timings: Result<Timings>) -> Result<Timings> {
    let timings = timings?;
    for (i, c) in workers.0.iter_mut().enumerate() {
        let status = c.wait()?;
        if !status.success() {
            bail!("benchmark agent {i} failed: {status}");
        }
    }
    workers.0.clear();
    Ok(timings)
}

pub(crate) struct RemoveDir(PathBuf);

impl Drop for RemoveDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// What the coordinator does with the agents of one transport.
pub(crate) trait LockStep {
    /// Starts a phase of a tick and waits until every agent has done it; returns what
    /// each agent reported (maps updated in the read phase).
    fn phase(&mut self, tick: u64, read: bool) -> Result<Vec<f64>>;
    /// Ends the run; returns each agent's CPU seconds.
    fn end(&mut self, tick: u64) -> Result<Vec<f64>>;
}

pub(crate) fn coordinate(w: &Workload, lock: &mut dyn LockStep) -> Result<Timings> {
    let mut t = Timings::default();
    for tick in 1..=WARM_UP + w.ticks {
        let started = Instant::now();
        let written = lock.phase(tick, false)?;
        let updated = lock.phase(tick, true)?;
        if tick > WARM_UP {
            t.ticks_us.push(started.elapsed().as_secs_f64() * 1e6);
            // Every sample reaches every other agent.
            t.bytes += written.iter().sum::<f64>() * (w.agents - 1) as f64;
            t.updated += updated.iter().sum::<f64>();
        }
    }
    t.cpu = lock.end(WARM_UP + w.ticks + 1)?;
    Ok(t)
}
