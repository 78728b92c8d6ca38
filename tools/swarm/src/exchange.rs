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

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use coverage::{ActuatorModel, Domain, MapMemory};
use nalgebra::Vector2;
use protocol::delta::{self, Delta, PeerDeltas};
use protocol::messages::{check_clock, check_report, check_state};
use protocol::{Report, StateHeader, Swarm, SwarmId, phase, report};
use scenario::Scenario;
use serde::{Deserialize, Serialize};

/// What is exchanged: a team of `agents` on the default domain at grid `resolution`.
#[derive(Clone, Copy, Debug)]
pub struct Workload {
    pub agents: usize,
    pub resolution: f64,
    pub ticks: u64,
}

impl Workload {
    fn scenario(&self) -> Result<Scenario> {
        let mut s = Scenario::default();
        s.team.robots = self.agents;
        s.team.starts = None;
        s.domain.resolution = self.resolution;
        s.validate().map_err(|e| anyhow!("{e}"))?;
        Ok(s)
    }
}

/// One robot of the benchmark: its memory, and what its peers held at the last tick.
pub struct ExchangeAgent {
    me: usize,
    team: usize,
    domain: Domain,
    actuator: ActuatorModel,
    dt: f64,
    samples: u32,
    memory: MapMemory,
    writer: delta::Writer,
    position: Vector2<f64>,
}

impl ExchangeAgent {
    pub fn new(workload: &Workload, me: usize) -> Result<ExchangeAgent> {
        let s = workload.scenario()?;
        let domain = s.build_domain();
        let params = s.agent_params(me);
        Ok(ExchangeAgent {
            me,
            team: workload.agents,
            memory: MapMemory::new(&domain, workload.agents, me, params.lack_source),
            domain,
            actuator: params.actuator,
            dt: s.time.dt,
            samples: s.time.coverage_samples,
            writer: delta::Writer::new(workload.agents, me),
            position: Self::path(me, workload.agents, 0),
        })
    }

    /// Where robot `me` is at `tick`: on a circle of its own around the domain's centre,
    /// at unit speed.
    fn path(me: usize, team: usize, tick: u64) -> Vector2<f64> {
        let phase = std::f64::consts::TAU * me as f64 / team as f64;
        let radius = 10.0 + 30.0 * (me % 4) as f64 / 3.0;
        let angle = phase + tick as f64 * 0.2 / radius;
        Vector2::new(50.0 + radius * angle.cos(), 50.0 + radius * angle.sin())
    }

    fn tiles(&self) -> usize {
        self.domain.grid().tile_count()
    }

    /// Covers the way to this tick's position, eq. (1).
    pub fn advance(&mut self, tick: u64) {
        let to = Self::path(self.me, self.team, tick);
        self.memory.integrate_own(
            &self.domain,
            &self.actuator,
            self.position,
            to,
            self.dt,
            self.samples,
            tick,
        );
        self.position = to;
    }

    /// The delta plan of this tick's sample: every peer reads it, and meets every other.
    fn plan(&self, tick: u64) -> Vec<u64> {
        let positions: Vec<_> = (0..self.team)
            .map(|j| Some(Self::path(j, self.team, tick)))
            .collect();
        let meetings = delta::Meetings {
            positions: &positions,
            comm_radius: f64::INFINITY,
            certain: true,
        };
        self.writer.plan(self.memory.maps(), tick, &meetings, false)
    }

    fn maps(&self) -> &[coverage::CoverageMap] {
        self.memory.maps()
    }

    /// The sample planned was written.
    fn published(&mut self) {
        self.writer.published(self.memory.maps());
    }

    /// This tick's sample, as words.
    pub fn sample(&mut self, tick: u64) -> Vec<u32> {
        let from = self.plan(tick);
        let words = delta::payload(self.maps(), &from);
        self.published();
        words
    }

    /// Merges the peers' samples of `tick`; returns the maps brought up to date.
    pub fn take(&mut self, tick: u64, peers: &[(usize, &[u32])]) -> Result<usize> {
        let mut deltas = PeerDeltas::new(self.team);
        for (j, words) in peers {
            let d = Delta::parse(words, self.team, self.tiles(), tick)
                .map_err(|e| anyhow!("agent {j}'s sample of tick {tick}: {e}"))?;
            self.writer.heard(*j, tick, &words[..self.team]);
            deltas.insert(*j, d);
        }
        let met: Vec<usize> = peers.iter().map(|(j, _)| *j).collect();
        let merged = self.memory.take_newest(&deltas, &met);
        self.memory.flush(&self.domain);
        if merged.unreachable > 0 || merged.refused > 0 {
            bail!("agent {}: {merged:?} at tick {tick}", self.me);
        }
        Ok(merged.maps)
    }

    pub fn memory(&self) -> &MapMemory {
        &self.memory
    }
}

/// Figures of one transport. A tick is the whole team's exchange: for the processes the
/// lock-step tick's wall time (two phases: write, then read and merge), for memcpy the
/// time to make every reader's copies in one process.
#[derive(Clone, Debug, Serialize)]
pub struct TransportFigures {
    /// Wall time of a lock-step tick of the exchange: write, deliver, read and merge.
    pub tick_median_us: f64,
    pub tick_p99_us: f64,
    /// Full-map equivalents delivered per second to one reader: each peer's collection
    /// read counts as its `N` maps, as a whole-collection exchange would deliver them.
    pub maps_per_s_per_reader: f64,
    /// Maps whose copy actually became newer, per second per reader.
    pub maps_updated_per_s_per_reader: f64,
    /// Bytes that reached readers per tick (every reader's copy counted).
    pub bytes_per_tick: f64,
    /// CPU seconds per process over the run (user + system): mean and largest.
    pub cpu_s_per_process_mean: f64,
    pub cpu_s_per_process_max: f64,
    pub processes: usize,
}

/// The benchmark's result for one workload.
#[derive(Clone, Debug, Serialize)]
pub struct ExchangeResult {
    pub agents: usize,
    pub resolution: f64,
    pub cells: usize,
    pub ticks: u64,
    pub full_collection_bytes: usize,
    pub iceoryx2: TransportFigures,
    pub socket: TransportFigures,
    pub memcpy: TransportFigures,
    /// memcpy of every peer's whole collection (what the naive exchange moves).
    pub memcpy_full_collections: TransportFigures,
    pub ratio_vs_socket: f64,
    pub ratio_vs_memcpy: f64,
    pub ratio_vs_memcpy_full_collections: f64,
}

/// Per-tick records of a transport, turned into figures.
#[derive(Default)]
struct Timings {
    ticks_us: Vec<f64>,
    bytes: f64,
    updated: f64,
    cpu: Vec<f64>,
}

impl Timings {
    fn figures(mut self, w: &Workload) -> TransportFigures {
        self.ticks_us.sort_by(f64::total_cmp);
        let n = self.ticks_us.len().max(1);
        let at = |q: f64| self.ticks_us[((n - 1) as f64 * q).round() as usize];
        let median = at(0.5);
        let mean_tick_s = self.ticks_us.iter().sum::<f64>() / n as f64 / 1e6;
        let readers = w.agents as f64;
        let peers = (w.agents - 1) as f64;
        TransportFigures {
            tick_median_us: median,
            tick_p99_us: at(0.99),
            maps_per_s_per_reader: peers * w.agents as f64 / mean_tick_s,
            maps_updated_per_s_per_reader: self.updated / readers / n as f64 / mean_tick_s,
            bytes_per_tick: self.bytes / n as f64,
            cpu_s_per_process_mean: self.cpu.iter().sum::<f64>() / self.cpu.len().max(1) as f64,
            cpu_s_per_process_max: self.cpu.iter().copied().fold(0.0, f64::max),
            processes: self.cpu.len(),
        }
    }
}

/// Ticks before timing starts (first meetings move whole maps).
const WARM_UP: u64 = 5;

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
fn cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

/// The ceiling, in one process on one core: the team steps as in the process runs; per
/// tick every reader's buffer receives a copy of every peer's delta. For the naive
/// exchange one reader copies every peer's whole collection, and the tick counts that
/// time once per reader (every reader copies as much).
fn bench_memcpy(w: &Workload) -> Result<(Timings, Timings)> {
    let mut team: Vec<ExchangeAgent> = (0..w.agents)
        .map(|i| ExchangeAgent::new(w, i))
        .collect::<Result<_>>()?;
    let full_words = delta::max_words(w.agents, team[0].tiles());
    // Whole collections to copy from: one per peer, or as many as exceed any cache within
    // 512 MB (copies from a cached source would be faster than any real exchange).
    let sources = (w.agents - 1).min((512 << 20) / (4 * full_words)).max(2);
    let whole: Vec<Vec<u32>> = (0..sources).map(|i| vec![i as u32; full_words]).collect();
    let mut inbox: Vec<Vec<u32>> = vec![Vec::new(); w.agents];
    let mut full_inbox = vec![0u32; full_words];
    let started = cpu_seconds();
    let mut same = Timings::default();
    let mut full = Timings::default();
    for tick in 1..=WARM_UP + w.ticks {
        let samples: Vec<Vec<u32>> = team
            .iter_mut()
            .map(|a| {
                a.advance(tick);
                a.sample(tick)
            })
            .collect();
        let t = Instant::now();
        let mut bytes = 0;
        for (r, buf) in inbox.iter_mut().enumerate() {
            for (j, s) in samples.iter().enumerate().filter(|(j, _)| *j != r) {
                buf.clear();
                buf.extend_from_slice(s);
                bytes += 4 * s.len();
                std::hint::black_box((j, &buf));
            }
        }
        let same_us = t.elapsed().as_secs_f64() * 1e6;
        let t = Instant::now();
        for j in 0..w.agents - 1 {
            full_inbox.copy_from_slice(&whole[j % sources]);
            std::hint::black_box(&full_inbox);
        }
        let full_us = t.elapsed().as_secs_f64() * 1e6;
        // The team still merges (untimed), so the deltas stay those of a real exchange.
        let mut updated = 0;
        for (r, agent) in team.iter_mut().enumerate() {
            let peers: Vec<(usize, &[u32])> = (0..w.agents)
                .filter(|j| *j != r)
                .map(|j| (j, &samples[j][..]))
                .collect();
            updated += agent.take(tick, &peers)?;
        }
        if tick > WARM_UP {
            same.ticks_us.push(same_us);
            same.bytes += bytes as f64;
            same.updated += updated as f64;
            // One reader was timed; every reader copies as much.
            full.ticks_us.push(full_us * w.agents as f64);
            full.bytes += (4 * full_words * (w.agents - 1) * w.agents) as f64;
            full.updated += updated as f64;
        }
    }
    let cpu = cpu_seconds() - started;
    same.cpu = vec![cpu];
    full.cpu = vec![cpu];
    Ok((same, full))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    Iceoryx2,
    Socket,
}

impl Transport {
    fn name(self) -> &'static str {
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
struct Workers(Vec<Child>);

impl Drop for Workers {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn spawn_workers(w: &Workload, transport: Transport, rendezvous: &str) -> Result<Workers> {
    let exe = std::env::current_exe().context("finding the swarm binary")?;
    let mut workers = Workers(Vec::new());
    for i in 0..w.agents {
        let child = Command::new(&exe)
            .args([
                "bench-worker",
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

/// Real agent processes in lock step over `transport`; the tick's wall time is measured
/// here, by the coordinator that plays the world.
fn bench_processes(w: &Workload, transport: Transport) -> Result<Timings> {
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

fn finish(workers: &mut Workers, timings: Result<Timings>) -> Result<Timings> {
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

struct RemoveDir(PathBuf);

impl Drop for RemoveDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// What the coordinator does with the agents of one transport.
trait LockStep {
    /// Starts a phase of a tick and waits until every agent has done it; returns what
    /// each agent reported (maps updated in the read phase).
    fn phase(&mut self, tick: u64, read: bool) -> Result<Vec<f64>>;
    /// Ends the run; returns each agent's CPU seconds.
    fn end(&mut self, tick: u64) -> Result<Vec<f64>>;
}

fn coordinate(w: &Workload, lock: &mut dyn LockStep) -> Result<Timings> {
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

struct IceoryxCoordinator {
    clock: protocol::services::ClockPublisher,
    reports: protocol::services::ReportSubscriber,
    wake: protocol::services::IpcNotifier,
    listener: protocol::services::IpcListener,
    swarm: Swarm,
    team: usize,
}

struct IceoryxLockStep(IceoryxCoordinator);

/// How long any agent may take for one phase.
const PHASE_DEADLINE: Duration = Duration::from_secs(60);

impl IceoryxLockStep {
    fn publish(&self, tick: u64, phase: u32) -> Result<()> {
        let c = &self.0;
        let mut sample = c
            .clock
            .loan_slice_uninit(c.team)
            .map_err(|e| anyhow!("{e:?}"))?;
        let h = sample.user_header_mut();
        h.tick = tick;
        h.phase = phase;
        h.robots = c.team as u32;
        sample
            .write_from_fn(|_| protocol::RobotPose {
                x: 50.0,
                y: 50.0,
                alive: 1,
                _reserved: 0,
            })
            .send()
            .map_err(|e| anyhow!("{e:?}"))?;
        c.wake.notify().map_err(|e| anyhow!("{e:?}"))?;
        Ok(())
    }

    /// Waits for a report of `kind` for `tick` from every agent.
    fn collect(&self, tick: u64, kind: u32) -> Result<Vec<f64>> {
        let c = &self.0;
        let mut got: Vec<Option<f64>> = vec![None; c.team];
        let until = Instant::now() + PHASE_DEADLINE;
        while got.iter().any(Option::is_none) {
            while let Some(s) = c.reports.receive().map_err(|e| anyhow!("{e:?}"))? {
                let r: Report = *s.payload();
                if check_report(&r, c.team).is_ok()
                    && r.kind == kind
                    && r.tick == tick
                    && (r.robot as usize) < c.team
                {
                    got[r.robot as usize] = Some(r.amount);
                }
            }
            if got.iter().all(Option::is_some) {
                break;
            }
            if Instant::now() > until || c.swarm.termination_requested() {
                bail!("iceoryx2 agents did not answer at tick {tick}");
            }
            c.swarm.wait(&c.listener, Duration::from_millis(100))?;
        }
        Ok(got.into_iter().map(|v| v.unwrap_or(0.0)).collect())
    }
}

impl LockStep for IceoryxLockStep {
    fn phase(&mut self, tick: u64, read: bool) -> Result<Vec<f64>> {
        if tick == 1 && !read {
            // Every agent says hello first (repeatedly, until the first clock sample).
            self.collect(0, report::HELLO)?;
        }
        let (p, kind) = if read {
            (phase::STATES, report::COMMAND)
        } else {
            (phase::POSES, report::STATE)
        };
        self.publish(tick, p)?;
        self.collect(tick, kind)
    }

    fn end(&mut self, tick: u64) -> Result<Vec<f64>> {
        self.publish(tick, phase::OVER)?;
        self.collect(tick, report::GONE)
    }
}

/// Control frames between the socket coordinator and its agents: `[kind, tick]` down,
/// `[kind, value]` up.
const CTL_WRITE: u64 = 1;
const CTL_READ: u64 = 2;
const CTL_END: u64 = 3;
const CTL_CONNECT: u64 = 4;

fn send_ctl(s: &mut UnixStream, kind: u64, value: u64) -> Result<()> {
    let mut frame = [0u8; 16];
    frame[..8].copy_from_slice(&kind.to_le_bytes());
    frame[8..].copy_from_slice(&value.to_le_bytes());
    s.write_all(&frame)?;
    Ok(())
}

fn recv_ctl(s: &mut UnixStream) -> Result<(u64, u64)> {
    let mut frame = [0u8; 16];
    s.read_exact(&mut frame)?;
    let word = |r: std::ops::Range<usize>| u64::from_le_bytes(frame[r].try_into().expect("8"));
    Ok((word(0..8), word(8..16)))
}

struct SocketLockStep {
    /// By agent id.
    agents: Vec<UnixStream>,
}

impl SocketLockStep {
    fn accept(
        control: &UnixListener,
        team: usize,
        workers: &mut Workers,
    ) -> Result<SocketLockStep> {
        control.set_nonblocking(true)?;
        let mut agents: Vec<Option<UnixStream>> = (0..team).map(|_| None).collect();
        let until = Instant::now() + PHASE_DEADLINE;
        while agents.iter().any(Option::is_none) {
            match control.accept() {
                Ok((mut s, _)) => {
                    s.set_nonblocking(false)?;
                    let (_, id) = recv_ctl(&mut s)?;
                    let slot = agents
                        .get_mut(id as usize)
                        .ok_or_else(|| anyhow!("agent id {id}"))?;
                    *slot = Some(s);
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    for (i, c) in workers.0.iter_mut().enumerate() {
                        if let Some(status) = c.try_wait()? {
                            bail!("socket agent {i} ended at start-up: {status}");
                        }
                    }
                    if Instant::now() > until {
                        bail!("socket agents did not connect");
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
                Err(e) => return Err(e.into()),
            }
        }
        let mut lock = SocketLockStep {
            agents: agents.into_iter().map(|s| s.expect("all")).collect(),
        };
        // Every agent listens now: connect the mesh.
        lock.round(CTL_CONNECT, 0)?;
        Ok(lock)
    }

    fn round(&mut self, kind: u64, tick: u64) -> Result<Vec<f64>> {
        for s in &mut self.agents {
            send_ctl(s, kind, tick)?;
        }
        self.agents
            .iter_mut()
            .map(|s| recv_ctl(s).map(|(_, v)| f64::from_bits(v)))
            .collect()
    }
}

impl LockStep for SocketLockStep {
    fn phase(&mut self, tick: u64, read: bool) -> Result<Vec<f64>> {
        self.round(if read { CTL_READ } else { CTL_WRITE }, tick)
    }

    fn end(&mut self, tick: u64) -> Result<Vec<f64>> {
        self.round(CTL_END, tick)
    }
}

/// A delta as the conventional design sends it: a serde message.
#[derive(Serialize, Deserialize)]
struct DeltaMessage {
    tick: u64,
    robot: u32,
    labels: Vec<u32>,
    maps: Vec<MapMessage>,
}

#[derive(Serialize, Deserialize)]
struct MapMessage {
    from: u32,
    tiles: Vec<TileMessage>,
}

#[derive(Serialize, Deserialize)]
struct TileMessage {
    index: u32,
    version: u32,
    values: Vec<f32>,
}

impl DeltaMessage {
    fn from_words(tick: u64, robot: usize, team: usize, words: &[u32]) -> DeltaMessage {
        let mut at = team;
        let maps = (0..team)
            .map(|_| {
                let (from, count) = (words[at], words[at + 1] as usize);
                at += 2;
                let tiles = (0..count)
                    .map(|_| {
                        let w = &words[at..at + delta::TILE_WORDS];
                        at += delta::TILE_WORDS;
                        TileMessage {
                            index: w[0],
                            version: w[1],
                            values: w[2..].iter().map(|v| f32::from_bits(*v)).collect(),
                        }
                    })
                    .collect();
                MapMessage { from, tiles }
            })
            .collect();
        DeltaMessage {
            tick,
            robot: robot as u32,
            labels: words[..team].to_vec(),
            maps,
        }
    }

    /// Back to the checked layout the merge reads.
    fn into_words(self) -> Vec<u32> {
        let mut w = self.labels;
        for m in self.maps {
            w.push(m.from);
            w.push(m.tiles.len() as u32);
            for t in m.tiles {
                w.push(t.index);
                w.push(t.version);
                w.extend(t.values.iter().map(|v| v.to_bits()));
            }
        }
        w
    }
}

/// The arguments of a benchmark agent process (`swarm bench-worker`, started by the
/// benchmark).
pub struct WorkerArgs {
    pub transport: Transport,
    pub rendezvous: String,
    pub id: usize,
    pub workload: Workload,
}

/// A benchmark agent process.
pub fn worker(args: &WorkerArgs) -> Result<()> {
    let mut agent = ExchangeAgent::new(&args.workload, args.id)?;
    match args.transport {
        Transport::Iceoryx2 => iceoryx_worker(args, &mut agent),
        Transport::Socket => socket_worker(args, &mut agent),
    }
}

#[allow(unsafe_code)] // the loaned sample's `assume_init`
fn iceoryx_worker(args: &WorkerArgs, agent: &mut ExchangeAgent) -> Result<()> {
    let id = SwarmId::new(&args.rendezvous).map_err(|e| anyhow!(e))?;
    let _cleanup = protocol::LastOneOut(id.clone());
    let team = args.workload.agents;
    let tiles = agent.tiles();
    let swarm = Swarm::join(&id, &format!("agent-{}", args.id), team, tiles)?;
    let clock = swarm.clock_subscriber()?;
    let states_out = swarm.state_publisher()?;
    let states_in = swarm.state_subscriber()?;
    let reports = swarm.report_publisher()?;
    let wake = swarm.to_world_notifier()?;
    let listener = swarm.from_world_listener()?;
    let report = |kind: u32, tick: u64, amount: f64| -> Result<()> {
        reports
            .send_copy(Report {
                amount,
                ..Report::new(args.id as u32, kind, tick)
            })
            .map_err(|e| anyhow!("{e:?}"))?;
        wake.notify().map_err(|e| anyhow!("{e:?}"))?;
        Ok(())
    };
    let mut started = false;
    let mut hello = Instant::now() - Duration::from_secs(1);
    let give_up = Instant::now() + PHASE_DEADLINE;
    loop {
        if !started && hello.elapsed() > Duration::from_millis(100) {
            report(report::HELLO, 0, 0.0)?;
            hello = Instant::now();
        }
        swarm.wait(&listener, Duration::from_millis(50))?;
        while let Some(sample) = clock.receive().map_err(|e| anyhow!("{e:?}"))? {
            let h = *sample.user_header();
            if check_clock(&h, sample.payload(), team).is_err() {
                continue;
            }
            started = true;
            match h.phase {
                phase::POSES => {
                    agent.advance(h.tick);
                    let from = agent.plan(h.tick);
                    let written = delta::words(agent.maps(), &from);
                    let mut sample = states_out
                        .loan_slice_uninit(written)
                        .map_err(|e| anyhow!("{e:?}"))?;
                    delta::write(agent.maps(), &from, sample.payload_mut());
                    agent.published();
                    *sample.user_header_mut() = StateHeader {
                        tick: h.tick,
                        robot: args.id as u32,
                        team: team as u32,
                        tiles_per_map: tiles as u32,
                        ..StateHeader::default()
                    };
                    // SAFETY: `delta::write` wrote every word.
                    unsafe { sample.assume_init() }
                        .send()
                        .map_err(|e| anyhow!("{e:?}"))?;
                    report(report::STATE, h.tick, (4 * written) as f64)?;
                }
                phase::STATES => {
                    let mut held = Vec::with_capacity(team);
                    while let Some(s) = states_in.receive().map_err(|e| anyhow!("{e:?}"))? {
                        let sh = *s.user_header();
                        if check_state(&sh, s.payload().len(), team, tiles).is_ok()
                            && sh.tick == h.tick
                            && sh.robot as usize != args.id
                        {
                            held.push((sh.robot as usize, s));
                        }
                    }
                    if held.len() != team - 1 {
                        bail!("tick {}: {} of {} samples", h.tick, held.len(), team - 1);
                    }
                    let peers: Vec<(usize, &[u32])> =
                        held.iter().map(|(j, s)| (*j, s.payload())).collect();
                    let updated = agent.take(h.tick, &peers)?;
                    report(report::COMMAND, h.tick, updated as f64)?;
                }
                phase::OVER => {
                    std::hint::black_box(agent.memory());
                    return report(report::GONE, h.tick, cpu_seconds());
                }
                _ => {}
            }
        }
        if !started && Instant::now() > give_up {
            bail!("the benchmark's coordinator did not start");
        }
        if swarm.termination_requested() {
            bail!("terminated by signal");
        }
    }
}

fn socket_worker(args: &WorkerArgs, agent: &mut ExchangeAgent) -> Result<()> {
    let dir = Path::new(&args.rendezvous);
    let team = args.workload.agents;
    let me = args.id;
    let data = UnixListener::bind(dir.join(format!("a{me}")))?;
    let mut ctl = UnixStream::connect(dir.join("ctl"))?;
    send_ctl(&mut ctl, 0, me as u64)?;
    let (kind, _) = recv_ctl(&mut ctl)?;
    if kind != CTL_CONNECT {
        bail!("expected the connect order");
    }
    // The mesh: a stream to every peer, and one from every peer (it says who it is).
    let mut out: Vec<UnixStream> = Vec::new();
    for j in (0..team).filter(|j| *j != me) {
        let mut s = UnixStream::connect(dir.join(format!("a{j}")))?;
        s.write_all(&(me as u32).to_le_bytes())?;
        out.push(s);
    }
    let mut inbound: Vec<Option<UnixStream>> = (0..team).map(|_| None).collect();
    for _ in 0..team - 1 {
        let (mut s, _) = data.accept()?;
        let mut id = [0u8; 4];
        s.read_exact(&mut id)?;
        let j = u32::from_le_bytes(id) as usize;
        *inbound.get_mut(j).ok_or_else(|| anyhow!("peer id {j}"))? = Some(s);
    }
    send_ctl(&mut ctl, CTL_CONNECT, 0)?;
    // Sends run on their own thread, so that reads in id order cannot deadlock.
    let (to_writer, from_main) = std::sync::mpsc::channel::<std::sync::Arc<Vec<u8>>>();
    let (written, writes_done) = std::sync::mpsc::channel::<std::io::Result<()>>();
    let writer = std::thread::spawn(move || {
        for frame in from_main {
            let r = out.iter_mut().try_for_each(|s| s.write_all(&frame));
            if written.send(r).is_err() {
                return;
            }
        }
    });
    let mut pending_write = false;
    let mut frame = Vec::new();
    loop {
        let (kind, tick) = recv_ctl(&mut ctl)?;
        match kind {
            CTL_WRITE => {
                agent.advance(tick);
                let words = agent.sample(tick);
                let message = DeltaMessage::from_words(tick, me, team, &words);
                let bytes = postcard::to_allocvec(&message)?;
                let mut framed = Vec::with_capacity(bytes.len() + 4);
                framed.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
                framed.extend_from_slice(&bytes);
                let n = framed.len();
                to_writer
                    .send(std::sync::Arc::new(framed))
                    .map_err(|_| anyhow!("the writer thread ended"))?;
                pending_write = true;
                send_ctl(&mut ctl, CTL_WRITE, (n as f64).to_bits())?;
            }
            CTL_READ => {
                let mut payloads = Vec::with_capacity(team - 1);
                for (j, s) in inbound.iter_mut().enumerate() {
                    let Some(s) = s else { continue };
                    let mut len = [0u8; 4];
                    s.read_exact(&mut len)?;
                    frame.resize(u32::from_le_bytes(len) as usize, 0);
                    s.read_exact(&mut frame)?;
                    let m: DeltaMessage = postcard::from_bytes(&frame)
                        .map_err(|e| anyhow!("peer {j}'s message: {e}"))?;
                    if m.tick != tick || m.robot as usize != j {
                        bail!("peer {j} sent tick {} as {}", m.tick, m.robot);
                    }
                    payloads.push((j, m.into_words()));
                }
                if std::mem::take(&mut pending_write) {
                    writes_done.recv()??;
                }
                let peers: Vec<(usize, &[u32])> =
                    payloads.iter().map(|(j, w)| (*j, &w[..])).collect();
                let updated = agent.take(tick, &peers)?;
                send_ctl(&mut ctl, CTL_READ, (updated as f64).to_bits())?;
            }
            CTL_END => {
                drop(to_writer);
                let _ = writer.join();
                std::hint::black_box(agent.memory());
                send_ctl(&mut ctl, CTL_END, cpu_seconds().to_bits())?;
                return Ok(());
            }
            k => bail!("unknown control frame {k}"),
        }
    }
}
