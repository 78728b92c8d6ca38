//! `swarm bench`: benchmarks that print their figures (the exchange benchmark itself is
//! the `exchange-bench` crate).

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use coverage::StrategyKind;
use indicatif::{ProgressBar, ProgressStyle};
use outcome::write_json;
use serde::Serialize;
use simulator::{Experiment, Simulation};

use crate::flags::{BenchExchangeArgs, BenchExperimentArgs, BenchRunArgs, Observed};
use crate::out_dir::create_dir;
use crate::{launch, say};
use referee::SwarmSummary;

mod viewer;

#[derive(Serialize)]
struct RunBench {
    agents: usize,
    /// The domain's size (scaled with `--weak`).
    domain: [f64; 2],
    ticks: u64,
    lockstep_ticks_per_second: f64,
    agent_ticks_per_second: f64,
    wall_seconds_with_startup: f64,
    /// When the states sent are met: `same_tick` (two phases a tick) or `next_tick` (one).
    exchange: coverage::Exchange,
    /// The world's mean wait per tick in each phase of the lock step, in microseconds: for
    /// the states (0 at the next tick: no such phase), the commands, and the referee's
    /// verdict after them.
    mean_wait_states_us: f64,
    mean_wait_commands_us: f64,
    mean_wait_verdicts_us: f64,
    /// CPU time (user + system) of the swarm's processes, all of them, and per agent at its
    /// last sample (null if none was sampled).
    cpu_seconds_all_processes: f64,
    cpu_seconds_per_agent: f64,
    /// The most the swarm had in /dev/shm during the run (sampled every 20 ms in its first
    /// second, every second after): reserved (file sizes) and resident (blocks).
    shm_reserved_bytes: u64,
    shm_resident_bytes: u64,
    /// How the agents' state samples got their shared memory: `reserved` or `grown`.
    state_memory: &'static str,
    /// The agents' mean resident set, at its largest sample.
    agent_rss_bytes: u64,
    /// The same scenario, seed and ticks in one process (the simulator on one thread, the
    /// error evaluated every tick as the referee does), run after the swarm: the core's own
    /// rate on this machine in the same hour, which the processes divide between them.
    in_process_ticks_per_second: f64,
    /// Whether the swarm's run gave the in-process run's result: ticks, completion, every
    /// robot's path and the final error, to the last bit.
    same_result_in_process: bool,
    /// The machinery's floor in the same run: a bare lock step of as many processes and a
    /// coordinator (a futex barrier, no work; `exchange_bench::floor`), run after the swarm.
    floor_ticks_per_second: f64,
    /// How the swarm was observed: `none`, `record` or `live`.
    observed: &'static str,
    /// Under `record`: the recording's size per tick.
    recording_bytes_per_tick: Option<f64>,
    /// Under `live`: what the viewer received (messages, bytes).
    viewer_messages: Option<u64>,
    viewer_bytes: Option<u64>,
}

/// [`RunBench::in_process_ticks_per_second`] and [`RunBench::same_result_in_process`].
fn in_one_process(
    scenario: &scenario::Scenario,
    swarm: &outcome::RunSummary,
) -> Result<(f64, bool)> {
    let mut sim = Simulation::new(scenario, scenario.team.seed)?.report_error_every_tick();
    // A long run's progress (drawn only on a terminal).
    let bar = ProgressBar::new(scenario.max_ticks()).with_style(
        ProgressStyle::with_template("{elapsed_precise} the same in one process: tick {pos}/{len}")
            .expect("a valid template"),
    );
    let started = Instant::now();
    let finished = sim.run_unless(crate::interrupt::flag(), |tick| {
        if tick.tick % 100 == 0 {
            bar.set_position(tick.tick);
        }
    });
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let Some(run) = finished else {
        bail!("interrupted");
    };
    let rate = run.ticks as f64 / elapsed;
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let same = run.ticks == swarm.ticks
        && run.t_complete.map(f64::to_bits) == swarm.t_complete.map(f64::to_bits)
        && bits(&run.path_per_robot) == bits(&swarm.path_per_robot)
        && run.final_error.to_bits() == swarm.final_error.to_bits();
    Ok((rate, same))
}

/// What a sampler saw of a swarm while it ran.
#[derive(Default)]
struct Footprint {
    shm_reserved: u64,
    shm_resident: u64,
    agent_rss: u64,
    /// Per agent process seen: its last CPU time, in clock ticks.
    agent_cpu: std::collections::BTreeMap<u32, u64>,
}

/// The agent processes of swarm `id`: their pids.
fn agent_pids(id: &protocol::SwarmId) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| {
                let args: Vec<&[u8]> = c.split(|b| *b == 0).collect();
                args.first().is_some_and(|a| a.ends_with(b"/agent"))
                    && args
                        .windows(2)
                        .any(|w| w[0] == b"--swarm" && w[1] == id.as_str().as_bytes())
            })
        })
        .collect()
}

/// A process's CPU time (user + system, in clock ticks) and resident set (in pages), from
/// one read of `/proc/<pid>/stat`: fields 14, 15 and 24, counted after the command's
/// closing parenthesis.
fn cpu_and_rss(pid: u32) -> Option<(u64, u64)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let (_, rest) = stat.rsplit_once(')')?;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let field = |i: usize| fields.get(i).and_then(|v| v.parse::<u64>().ok());
    Some((field(11)? + field(12)?, field(21)?))
}

/// Samples a running swarm's footprint, each sample as cheap as it can be: reading /proc
/// perturbs what is measured (at 64 agents, listing every process's command line and two
/// files per agent every 200 ms took 4.4 % of both cores' samples, `perf record -a`, with
/// the kernel's reads of the agents' memory for their command lines among them).
struct Sampler<'a> {
    id: &'a protocol::SwarmId,
    team: usize,
    /// The agents alive among those found, and how many were found: the processes are
    /// listed at each sample until every agent has been.
    pids: Vec<u32>,
    found: usize,
    /// When /dev/shm was last listed.
    shm_listed: Option<Instant>,
    page_bytes: u64,
}

impl<'a> Sampler<'a> {
    fn new(id: &'a protocol::SwarmId, team: usize) -> Sampler<'a> {
        // SAFETY: sysconf reads a configuration value.
        #[allow(unsafe_code)]
        let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
        Sampler {
            id,
            team,
            pids: Vec::new(),
            found: 0,
            shm_listed: None,
            page_bytes: u64::try_from(page).unwrap_or(4096),
        }
    }

    /// One sample, kept in `f` where larger; /dev/shm is listed at most every `shm_every`.
    fn sample(&mut self, f: &mut Footprint, shm_every: std::time::Duration) {
        use std::os::unix::fs::MetadataExt;
        if self.found < self.team {
            for pid in agent_pids(self.id) {
                if !f.agent_cpu.contains_key(&pid) && !self.pids.contains(&pid) {
                    self.pids.push(pid);
                    self.found += 1;
                }
            }
        }
        if self
            .shm_listed
            .is_none_or(|t: Instant| t.elapsed() >= shm_every)
        {
            let (mut reserved, mut resident) = (0, 0);
            for m in self.id.shm_files().iter().filter_map(|p| p.metadata().ok()) {
                reserved += m.size();
                resident += m.blocks() * 512;
            }
            f.shm_reserved = f.shm_reserved.max(reserved);
            f.shm_resident = f.shm_resident.max(resident);
            self.shm_listed = Some(Instant::now());
        }
        let mut rss = Vec::new();
        // An agent whose stat cannot be read has ended: its last sample stays in `f`.
        self.pids.retain(|&pid| match cpu_and_rss(pid) {
            Some((cpu, pages)) => {
                f.agent_cpu.insert(pid, cpu);
                rss.push(pages * self.page_bytes);
                true
            }
            None => false,
        });
        if !rss.is_empty() {
            f.agent_rss = f.agent_rss.max(rss.iter().sum::<u64>() / rss.len() as u64);
        }
    }
}

/// CPU time of this process's children that have ended, in seconds.
fn children_cpu_seconds() -> f64 {
    // SAFETY: getrusage writes only the struct it is given.
    #[allow(unsafe_code)]
    let usage = unsafe {
        let mut u: libc::rusage = std::mem::zeroed();
        (libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) == 0).then_some(u)
    };
    usage.map_or(0.0, |u| {
        let t = |tv: libc::timeval| tv.tv_sec as f64 + tv.tv_usec as f64 * 1e-6;
        t(u.ru_utime) + t(u.ru_stime)
    })
}

/// `swarm bench run`.
pub fn run(args: &BenchRunArgs) -> Result<()> {
    if args.ticks == 0 || args.agents.contains(&0) {
        bail!("--ticks and every --agents value must be at least 1");
    }
    let base = args.scenario.load()?;
    let mut rows = Vec::new();
    for &n in &args.agents {
        let scenario = scenario_for(&base, n, args)?;
        let mut of_n = Vec::new();
        for _ in 0..args.rounds {
            for &observed in &args.observed {
                let row = bench_swarm(&scenario, args, observed)?;
                row.say()?;
                of_n.push(row);
            }
        }
        say_costs(n, &of_n)?;
        rows.extend(of_n);
    }
    if let Some(json) = args.json.json.as_deref() {
        write_json(json, &rows)?;
    }
    Ok(())
}

/// The scenario benchmarked with `n` agents: `base` with `n` robots at random starts, a
/// time cap of `--ticks`, and with `--weak` a domain scaled to keep the area per robot.
fn scenario_for(
    base: &scenario::Scenario,
    n: usize,
    args: &BenchRunArgs,
) -> Result<scenario::Scenario> {
    let mut scenario = base.clone();
    if args.weak {
        if !base.walls.is_empty() {
            bail!("--weak scales an open domain; this scenario has walls");
        }
        let scale = (n as f64 / base.team.robots as f64).sqrt();
        scenario.domain.size = [base.domain.size[0] * scale, base.domain.size[1] * scale];
    }
    scenario.team.robots = n;
    scenario.team.starts = None;
    scenario.time.max_time = args.ticks as f64 * scenario.time.dt;
    scenario
        .validate()
        .map_err(|e| anyhow::anyhow!("--agents {n}: {e}"))?;
    crate::capacity::check(&scenario, args.state_memory.state_memory, None)
        .map_err(|e| anyhow::anyhow!("--agents {n}: {e}"))?;
    Ok(scenario)
}

/// One swarm of `scenario.team.robots` agent processes run and measured, then the same
/// scenario in one process.
fn bench_swarm(
    scenario: &scenario::Scenario,
    args: &BenchRunArgs,
    observed: Observed,
) -> Result<RunBench> {
    let n = scenario.team.robots;
    let state_memory = args.state_memory.state_memory;
    let dir = std::env::temp_dir().join(format!("swarm-bench-{}-{n}", std::process::id()));
    create_dir(&dir)?;
    let id = protocol::SwarmId::fresh();
    let started = Instant::now();
    let world_stats = dir.join("world-stats.json");
    let (startup_s, deadline_ms) = args.patience.resolve(n);
    let live = match observed {
        Observed::Live => Some(free_local_address()?),
        _ => None,
    };
    let plan = launch::Plan {
        realtime: None,
        record: (observed == Observed::Record).then(crate::flags::RecordArgs::on),
        live,
        kills: Vec::new(),
        restart: false,
        world_stats: Some(world_stats.clone()),
        state_memory,
        // The lock step of the swarm itself, one referee (`swarm run` adds a standby).
        standby: false,
        startup_s,
        deadline_ms,
        out_lock: None,
        referee_error: None,
        memory_limit: None,
        logs: None,
    };
    let cpu_before = children_cpu_seconds();
    let viewer = live.map(viewer::Viewer::attach);
    let (outcome, footprint) = launch_sampled(scenario, &id, &dir, &plan);
    let seen = viewer.map(viewer::Viewer::finish);
    let cpu_all = children_cpu_seconds() - cpu_before;
    let recording_bytes = std::fs::metadata(dir.join(recording::FILE_NAME)).map(|m| m.len());
    let wall = started.elapsed().as_secs_f64();
    let waits = outcome::LockStepStats::load(&world_stats);
    let summary = SwarmSummary::read(&dir.join("summary.json")).context("the run wrote no summary");
    let _ = std::fs::remove_dir_all(&dir);
    let outcome = outcome?;
    let summary = summary?;
    if !outcome.failures.is_empty() {
        bail!("{n} agents: {:?}", outcome.failures);
    }
    let waits = waits.map_err(anyhow::Error::msg)?;
    let rate = summary.lockstep_ticks_per_second;
    let (in_process, same) = in_one_process(scenario, &summary.run)?;
    let floor_ticks = u32::try_from(summary.run.ticks.clamp(100, 5000)).unwrap_or(5000);
    let floor = exchange_bench::floor::ticks_per_second(n, floor_ticks)?;
    Ok(RunBench {
        agents: n,
        domain: scenario.domain.size,
        ticks: summary.run.ticks,
        lockstep_ticks_per_second: rate,
        agent_ticks_per_second: rate * n as f64,
        wall_seconds_with_startup: wall,
        mean_wait_states_us: waits.mean_wait_states_us,
        mean_wait_commands_us: waits.mean_wait_commands_us,
        mean_wait_verdicts_us: waits.mean_wait_verdicts_us,
        exchange: scenario.team.exchange,
        cpu_seconds_all_processes: cpu_all,
        cpu_seconds_per_agent: footprint.cpu_seconds_per_agent(),
        shm_reserved_bytes: footprint.shm_reserved,
        shm_resident_bytes: footprint.shm_resident,
        state_memory: state_memory
            .resolve(n, scenario.build_domain().grid().tile_count())
            .name(),
        agent_rss_bytes: footprint.agent_rss,
        in_process_ticks_per_second: in_process,
        same_result_in_process: same,
        floor_ticks_per_second: floor,
        observed: observed.name(),
        recording_bytes_per_tick: recording_bytes
            .ok()
            .map(|b| b as f64 / summary.run.ticks.max(1) as f64),
        viewer_messages: seen.as_ref().map(|s| s.messages),
        viewer_bytes: seen.as_ref().map(|s| s.bytes),
    })
}

/// An address on this machine no process listens on now (the live view's, for its viewer).
fn free_local_address() -> Result<std::net::SocketAddr> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").context("a free local port")?;
    Ok(listener.local_addr()?)
}

/// What observing cost at `n` agents: each way's mean lock-step rate against `none`'s, from
/// the rounds of the same run (alternated).
fn say_costs(n: usize, rows: &[RunBench]) -> Result<()> {
    // The mean of `f` over the rows of `observed`.
    let mean = |observed: &str, f: &dyn Fn(&RunBench) -> f64| {
        let values: Vec<f64> = rows
            .iter()
            .filter(|r| r.observed == observed)
            .map(f)
            .collect();
        (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
    };
    let rate = |r: &RunBench| r.lockstep_ticks_per_second;
    // CPU time of all the swarm's processes per tick, in microseconds: steadier than a rate
    // on a shared machine.
    let cpu = |r: &RunBench| r.cpu_seconds_all_processes / r.ticks.max(1) as f64 * 1e6;
    let (Some(none_rate), Some(none_cpu)) = (mean("none", &rate), mean("none", &cpu)) else {
        return Ok(());
    };
    for observed in ["record", "live"] {
        if let (Some(r), Some(c)) = (mean(observed, &rate), mean(observed, &cpu)) {
            say!(
                "{n:>4} agents, {observed}: {r:.0} ticks/s against {none_rate:.0} unobserved \
                 ({:+.1} %); CPU of all processes {c:.0} us a tick against {none_cpu:.0} ({:+.1} %)",
                (r / none_rate - 1.0) * 100.0,
                (c / none_cpu - 1.0) * 100.0
            );
        }
    }
    Ok(())
}

/// The swarm launched, its footprint sampled while it runs: every 20 ms in the first second
/// (short runs), every 200 ms after (/dev/shm every second).
fn launch_sampled(
    scenario: &scenario::Scenario,
    id: &protocol::SwarmId,
    dir: &std::path::Path,
    plan: &launch::Plan,
) -> (Result<launch::Outcome>, Footprint) {
    let running = std::sync::atomic::AtomicBool::new(true);
    std::thread::scope(|scope| {
        let sampler = scope.spawn(|| {
            let mut f = Footprint::default();
            let mut sampler = Sampler::new(id, scenario.team.robots);
            let since = Instant::now();
            while running.load(std::sync::atomic::Ordering::Relaxed) {
                let first_second = since.elapsed().as_secs() < 1;
                let (every, shm_every) = if first_second { (20, 20) } else { (200, 1000) };
                sampler.sample(&mut f, std::time::Duration::from_millis(shm_every));
                std::thread::sleep(std::time::Duration::from_millis(every));
            }
            f
        });
        let outcome = launch::launch(scenario, id, dir, plan);
        running.store(false, std::sync::atomic::Ordering::Relaxed);
        (outcome, sampler.join().unwrap_or_default())
    })
}

impl Footprint {
    /// The agents' mean CPU time at their last samples, in seconds (NaN if none was sampled).
    fn cpu_seconds_per_agent(&self) -> f64 {
        // Clock ticks per second of /proc's CPU times.
        // SAFETY: sysconf reads a configuration value.
        #[allow(unsafe_code)]
        let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
        if self.agent_cpu.is_empty() {
            f64::NAN
        } else {
            self.agent_cpu.values().sum::<u64>() as f64 / hz / self.agent_cpu.len() as f64
        }
    }
}

impl RunBench {
    fn observed_in_words(&self) -> String {
        match (
            self.recording_bytes_per_tick,
            self.viewer_messages,
            self.viewer_bytes,
        ) {
            (Some(per_tick), _, _) => format!("record ({per_tick:.0} bytes of MCAP a tick)"),
            (_, Some(messages), Some(bytes)) => format!(
                "live (the viewer got {messages} messages, {:.1} MB)",
                bytes as f64 / 1e6
            ),
            _ => self.observed.to_owned(),
        }
    }

    /// The row in words, on stdout.
    fn say(&self) -> Result<()> {
        let rate = self.lockstep_ticks_per_second;
        say!(
            "{:>4} agent processes ({:.0} x {:.0}): {rate:>8.0} lock-step ticks/s, {:>9.0} agent-ticks/s \
             ({} ticks; {:.1} s with start-up); world's mean wait per tick {:.0} us (states) / \
             {:.0} us (commands) / {:.0} us (verdict); CPU {:.1} s in all, {:.2} s per agent; shared memory {:.0} MB \
             reserved, {:.0} MB resident (state samples {}); agent RSS {:.1} MB; in one process \
             {:.0} ticks/s (the swarm {:.2} times it), {}; the floor (a bare lock step of as many \
             processes) {:.0} ticks/s; observed: {}",
            self.agents,
            self.domain[0],
            self.domain[1],
            self.agent_ticks_per_second,
            self.ticks,
            self.wall_seconds_with_startup,
            self.mean_wait_states_us,
            self.mean_wait_commands_us,
            self.mean_wait_verdicts_us,
            self.cpu_seconds_all_processes,
            self.cpu_seconds_per_agent,
            self.shm_reserved_bytes as f64 / 1e6,
            self.shm_resident_bytes as f64 / 1e6,
            self.state_memory,
            self.agent_rss_bytes as f64 / 1e6,
            self.in_process_ticks_per_second,
            rate / self.in_process_ticks_per_second,
            if self.same_result_in_process {
                "the same result"
            } else {
                "A DIFFERENT RESULT"
            },
            self.floor_ticks_per_second,
            self.observed_in_words(),
        );
        Ok(())
    }
}

/// `swarm bench exchange`.
pub fn exchange(args: &BenchExchangeArgs) -> Result<()> {
    let (agents, resolutions, ticks) = (&args.agents, &args.resolution, args.ticks);
    let (json, plot) = (args.json.as_deref(), args.plot.as_deref());
    if agents.iter().any(|n| *n < 2) {
        bail!("--agents: the exchange needs at least 2 agents");
    }
    if ticks == 0 {
        bail!("--ticks must be at least 1");
    }
    if let Some(r) = resolutions.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        bail!("--resolution must be positive, got {r}");
    }
    let mut results = Vec::new();
    for &resolution in resolutions {
        for &n in agents {
            let w = exchange_bench::Workload {
                agents: n,
                resolution,
                ticks,
            };
            let bar = ProgressBar::new_spinner();
            bar.set_style(ProgressStyle::with_template("{spinner} {msg}").expect("a template"));
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
            let label = format!("{n} agents, resolution {resolution}");
            let r = exchange_bench::bench(&w, &|t| bar.set_message(format!("{label}: {t}")))
                .with_context(|| format!("--agents {n} --resolution {resolution}"));
            bar.finish_and_clear();
            let r = r?;
            say!(
                "{n} agents, {} cells, {ticks} ticks (whole collection {:.1} MB):",
                r.cells,
                r.full_collection_bytes as f64 / 1e6
            );
            for (name, t) in [
                ("iceoryx2", &r.iceoryx2),
                ("socket", &r.socket),
                ("memcpy", &r.memcpy),
                ("memcpy whole", &r.memcpy_full_collections),
            ] {
                say!(
                    "  {name:<13} tick median {:>9.1} us, p99 {:>9.1} us, {:>12.0} maps/s per reader, \
                     {:>9.0} updated maps/s per reader, {:>10.3} MB/tick, CPU {:.2} s/process",
                    t.tick_median_us,
                    t.tick_p99_us,
                    t.maps_per_s_per_reader,
                    t.maps_updated_per_s_per_reader,
                    t.bytes_per_tick / 1e6,
                    t.cpu_s_per_process_mean
                );
            }
            say!(
                "  iceoryx2 / socket {:.1}x, iceoryx2 / memcpy {:.2}x, iceoryx2 / memcpy of whole collections {:.1}x",
                r.ratio_vs_socket,
                r.ratio_vs_memcpy,
                r.ratio_vs_memcpy_full_collections
            );
            results.push(r);
        }
    }
    if let Some(json) = json {
        if results.len() == 1 {
            write_json(json, &results[0])?;
        } else {
            write_json(json, &results)?;
        }
    }
    if let Some(plot) = plot {
        type Pick = fn(&exchange_bench::ExchangeResult) -> &exchange_bench::TransportFigures;
        let transports: [(&str, Pick); 4] = [
            ("iceoryx2", |r| &r.iceoryx2),
            ("socket", |r| &r.socket),
            ("memcpy", |r| &r.memcpy),
            ("memcpy of whole collections", |r| {
                &r.memcpy_full_collections
            }),
        ];
        // One colour per transport, one dash per grid.
        let mut series = Vec::new();
        for (colour, (name, pick)) in transports.into_iter().enumerate() {
            for (k, &resolution) in resolutions.iter().enumerate() {
                let runs: Vec<_> = results
                    .iter()
                    .filter(|r| r.resolution == resolution)
                    .collect();
                series.push(figures::exchange::Series {
                    name: format!("{name}, {} cells", runs.first().map_or(0, |r| r.cells)),
                    points: runs
                        .iter()
                        .map(|r| (r.agents as f64, pick(r).tick_median_us.max(0.1)))
                        .collect(),
                    colour,
                    dashed: k > 0,
                });
            }
        }
        figures::exchange::tick_times(&series, plot).map_err(|e| anyhow::anyhow!("{e}"))?;
        say!("wrote {}", plot.display());
    }
    Ok(())
}

#[derive(Serialize)]
struct BenchOutput {
    runs: usize,
    jobs: usize,
    wall_seconds: f64,
    runs_per_second: f64,
    ticks_per_second: f64,
    projected_full_study_seconds: f64,
    /// With interior walls: the same scenario without them, timed in the same run.
    #[serde(skip_serializing_if = "Option::is_none")]
    open_square: Option<Timing>,
    /// `runs_per_second` over the open square's.
    #[serde(skip_serializing_if = "Option::is_none")]
    runs_per_second_vs_open: Option<f64>,
}

#[derive(Serialize)]
struct Timing {
    runs: usize,
    wall_seconds: f64,
    runs_per_second: f64,
    ticks_per_second: f64,
}

/// Times `runs` runs of each strategy of `scenario`.
fn time_experiment(scenario: &scenario::Scenario, runs: u64, jobs: usize) -> Result<Timing> {
    let experiment = Experiment {
        scenario: scenario.clone(),
        runs,
        seed: scenario.team.seed,
        strategies: vec![StrategyKind::Hierarchical, StrategyKind::Nearest],
        shard: outcome::Shard::WHOLE,
        jobs,
    };
    let bar = super::progress_bar(2 * runs);
    let started = Instant::now();
    let result = experiment.run_unless(&|_| bar.inc(1), crate::interrupt::flag())?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let ticks: u64 = result.rows.iter().map(|r| r.ticks).sum();
    Ok(Timing {
        runs: result.rows.len(),
        wall_seconds: wall,
        runs_per_second: result.rows.len() as f64 / wall,
        ticks_per_second: ticks as f64 / wall,
    })
}

/// `swarm bench experiment`. A scenario with interior walls is timed beside the same
/// scenario without them (the open square first, then the walls), in one table.
pub fn experiment(args: &BenchExperimentArgs) -> Result<()> {
    let (runs, json) = (args.runs, args.json.json.as_deref());
    let scenario = args.scenario.load()?;
    let jobs = args.jobs.count()?;
    let open = (!scenario.walls.is_empty()).then(|| {
        let mut open = scenario.clone();
        open.walls.clear();
        open.actuator.line_of_sight = None;
        open
    });
    let open_timing = open
        .as_ref()
        .map(|o| time_experiment(o, runs, jobs))
        .transpose()?;
    let t = time_experiment(&scenario, runs, jobs)?;
    let figures = BenchOutput {
        runs: t.runs,
        jobs,
        wall_seconds: t.wall_seconds,
        runs_per_second: t.runs_per_second,
        ticks_per_second: t.ticks_per_second,
        projected_full_study_seconds: 4000.0 * t.wall_seconds / t.runs as f64,
        runs_per_second_vs_open: open_timing
            .as_ref()
            .map(|o| t.runs_per_second / o.runs_per_second),
        open_square: open_timing,
    };
    let name = args.scenario.describe();
    say!("| scenario | runs (both strategies) | wall s | runs/s | ticks/s |");
    say!("|---|---:|---:|---:|---:|");
    if let Some(o) = &figures.open_square {
        say!(
            "| the same without walls | {} | {:.2} | {:.2} | {:.0} |",
            o.runs,
            o.wall_seconds,
            o.runs_per_second,
            o.ticks_per_second
        );
    }
    say!(
        "| {name} | {} | {:.2} | {:.2} | {:.0} |",
        figures.runs,
        figures.wall_seconds,
        figures.runs_per_second,
        figures.ticks_per_second
    );
    if let Some(ratio) = figures.runs_per_second_vs_open {
        say!("runs/s with walls / without: {ratio:.2} (goal: at least 0.7)");
    }
    say!(
        "experiment on {jobs} threads; projected paper study (2000 runs of each strategy): {:.0} s ({:.1} min; goal: under 10 min)",
        figures.projected_full_study_seconds,
        figures.projected_full_study_seconds / 60.0
    );
    if let Some(json) = json {
        write_json(json, &figures)?;
    }
    Ok(())
}
