//! `world`: the swarm's physics process. It builds the rapier2d world of a scenario and runs
//! it in lock step with one agent process per robot over iceoryx2: publish the poses of
//! tick `k`, wait (woken by events) until every live agent has published its state, say so,
//! wait for every live agent's command (and the referee monitor's verdict), step, repeat.
//! Under the scenario's `team.exchange = "next_tick"` the agents do the whole tick at the
//! poses: the world waits for their commands, then tells the monitors alone that the states
//! are out and waits for the verdict.
//! An agent that misses a deadline is marked dead and its robot stops; the rest go on.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use coverage::Exchange;
use nalgebra::Vector2;
use protocol::messages::{FULL_STATES, MONITOR, REFEREE_NODES, STANDBY, agent_node};
use protocol::services::{ClockPublisher, IpcListener, IpcNotifier, ReportSubscriber};
use protocol::{IpcError, NodeWatch, RobotPose, Swarm, SwarmId, phase};
use scenario::Scenario;
use world_physics::{World, WorldConfig};

mod hearing;

#[derive(Parser)]
#[command(
    name = "world",
    version,
    about = "The physics process of a coverage swarm (rapier2d, lock step over iceoryx2)"
)]
struct Args {
    /// Scenario file (TOML); default: the paper's Section IV setup.
    scenario: Option<PathBuf>,
    /// Swarm id (1-12 letters or digits); every process of the swarm uses the same.
    #[arg(long)]
    swarm: String,
    /// Seed of the random start positions (default: the scenario's team.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Wait for a referee monitor's verdict every tick and stop at completion.
    #[arg(long)]
    referee: bool,
    /// A standby referee takes part too (`swarm monitor --referee --standby`): both are
    /// waited for while alive, and the run goes on as long as one of them is.
    #[arg(long, requires = "referee")]
    standby: bool,
    /// Pace simulated time at this many times wall-clock, 0.001 to 1e6 (default: as fast
    /// as agents allow).
    #[arg(long, value_parser = protocol::bounds::realtime)]
    realtime: Option<f64>,
    /// Milliseconds an agent may take for one phase before it is declared dead (1 to
    /// 3600000).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    deadline_ms: u64,
    /// Seconds to wait for every process to connect before tick 0 (1 to 3600).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=3600))]
    startup_s: u64,
    /// A launcher (`swarm run`) takes part: wait for it at start-up, and believe it when it
    /// reports an agent's process gone.
    #[arg(long)]
    launcher: bool,
    /// Fault injection (used by `swarm run --kill`): before the poses of TICK, pause
    /// until the launcher has killed agent AGENT. Repeatable.
    #[arg(long = "kill", value_name = "AGENT@TICK")]
    kills: Vec<scenario::Death>,
    /// At the end of a run, write the lock step's figures (ticks, mean wait per phase,
    /// longest wait) to this file as JSON (used by `swarm bench run`).
    #[arg(long, value_name = "FILE")]
    stats: Option<PathBuf>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("world: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// How long the world waits for a live referee monitor's verdict past the phase deadline.
const REFEREE_PATIENCE: Duration = Duration::from_secs(60);

/// How long a wait goes before the world asks iceoryx2 which agents' processes are alive.
const NODE_CHECK_EVERY: Duration = Duration::from_millis(200);

/// What the world knows of each robot's agent.
struct Agents {
    alive: Vec<bool>,
    hello: Vec<bool>,
    state_tick: Vec<Option<u64>>,
    command: Vec<Option<(u64, Vector2<f64>)>>,
    /// Per referee (the monitor, its standby): the process it said hello from (the first
    /// one to; any other is refused), its last verdict, and whether it still takes part (it
    /// said hello at the start and its process is alive).
    referee_pid: [Option<u32>; 2],
    verdict: [Option<(u64, bool)>; 2],
    referee_live: [bool; 2],
    /// Ticks at which a monitor asked for whole collections (`report::SYNC`).
    sync: std::collections::BTreeSet<u64>,
    /// The launcher's process (the first to say hello as the launcher).
    launcher_pid: Option<u32>,
    /// The launcher killed these agents at these ticks.
    killed: Vec<(u64, usize)>,
    /// Started (again) after the start of the run: alive from the next tick.
    rejoining: Vec<bool>,
    /// The launcher saw these agents' processes end.
    gone: Vec<bool>,
    started: bool,
    dropped: u64,
    /// The longest wait of one lock-step phase after start-up: (duration, tick).
    longest_wait: (Duration, u64),
    /// Time spent waiting in each lock-step phase after start-up: for the states, the
    /// commands, and the referees' verdicts once every command was in.
    phase_wait: [Duration; 3],
    last_tick: u64,
    /// The digest of the world's scenario, which every hello must carry.
    digest: u64,
    /// The process id each robot's agent said hello from.
    pid: Vec<Option<u32>>,
    /// Each robot's agent process and the referees', watched for their end (found in a
    /// listing once, then a pidfd each: `protocol::NodeWatch`).
    watch: Vec<NodeWatch>,
    referee_watch: [NodeWatch; 2],
    /// Processes refused (another scenario, a second process for one robot or one
    /// referee's part), said once each and then ignored: a process that does not belong to
    /// the run never ends it nor changes it. Bounded, as the reports dropped are.
    refused: Vec<u32>,
}

impl Agents {
    /// Whether every referee that takes part has given its verdict on `tick` (true without
    /// referees).
    fn verdicts_in(&self, tick: u64) -> bool {
        (0..2).all(|k| !self.referee_live[k] || self.verdict[k].is_some_and(|v| v.0 == tick))
    }
}

/// Who reports under `robot`, in words.
struct Ports {
    clock: ClockPublisher,
    reports: ReportSubscriber,
    /// Wakes the agents (and the launcher) and, apart, the monitors.
    wake: IpcNotifier,
    wake_monitors: IpcNotifier,
    /// Whether the agents read the `STATES` phase (they do not when they meet the states
    /// at the next tick: it is then the monitors' alone, and wakes only them).
    agents_read_states: bool,
    listener: IpcListener,
    /// Last: the node outlives its ports.
    swarm: Swarm,
}

fn run(args: &Args) -> Result<(), String> {
    let scenario = Scenario::load(args.scenario.as_deref())?;
    let id = SwarmId::new(&args.swarm)?;
    let seed = args.seed.unwrap_or(scenario.team.seed);
    let starts = scenario.start_positions(seed).map_err(|e| e.to_string())?;
    let mut world = World::new(&WorldConfig::of(&scenario, starts)).map_err(|e| e.to_string())?;
    let team = world.len();
    let tiles = scenario.build_domain().grid().tile_count();
    let _cleanup = protocol::LastOneOut(id.clone());
    let ports = open(&id, team, tiles, scenario.team.exchange).map_err(|e| e.to_string())?;
    let mut agents = Agents {
        alive: vec![false; team],
        hello: vec![false; team],
        state_tick: vec![None; team],
        command: vec![None; team],
        referee_pid: [None; 2],
        verdict: [None; 2],
        referee_live: [false; 2],
        sync: Default::default(),
        launcher_pid: None,
        killed: Vec::new(),
        rejoining: vec![false; team],
        gone: vec![false; team],
        started: false,
        dropped: 0,
        longest_wait: (Duration::ZERO, 0),
        phase_wait: [Duration::ZERO; 3],
        last_tick: 0,
        digest: scenario.digest(),
        pid: vec![None; team],
        watch: (0..team).map(|i| NodeWatch::new(&agent_node(i))).collect(),
        referee_watch: REFEREE_NODES.map(NodeWatch::new),
        refused: Vec::new(),
    };
    scenario::faults::check_kills(&args.kills, team)?;

    // Start-up: every agent (and the referee) says hello; those that do not are dead.
    let startup = Instant::now() + Duration::from_secs(args.startup_s);
    let launcher = args.launcher || !args.kills.is_empty();
    wait_until(&ports, &mut agents, team, startup, |a| {
        a.hello.iter().all(|h| *h)
            && (!args.referee || a.referee_pid[0].is_some())
            && (!args.standby || a.referee_pid[1].is_some())
            && (!launcher || a.launcher_pid.is_some())
    })?;
    agents.alive = (0..team)
        .map(|i| agents.hello[i] && !agents.gone[i])
        .collect();
    agents.started = true;
    let unheard = agents.hello.iter().filter(|h| !**h).count();
    if launcher && agents.launcher_pid.is_none() {
        return Err(format!(
            "the launcher (swarm run) did not connect within {} s{}",
            args.startup_s,
            if unheard > 0 {
                format!(", nor did {unheard} of {team} agents")
            } else {
                String::new()
            }
        ));
    }
    agents.referee_live = [
        args.referee && agents.referee_pid[0].is_some(),
        args.standby && agents.referee_pid[1].is_some(),
    ];
    if (args.referee && agents.referee_pid[0].is_none())
        || (args.standby && agents.referee_pid[1].is_none())
    {
        return Err(format!(
            "the referee monitor{} did not connect within {} s{}",
            if args.standby { " or its standby" } else { "" },
            args.startup_s,
            if ports.swarm.termination_requested() {
                " (terminated by signal)"
            } else {
                ""
            }
        ));
    }
    let missing: Vec<usize> = (0..team).filter(|i| !agents.alive[*i]).collect();
    if !missing.is_empty() {
        eprintln!("world: agents {missing:?} did not connect; their robots stay still");
    }

    let deadline = Duration::from_millis(args.deadline_ms);
    let exchange = scenario.team.exchange;
    let max_ticks = scenario.max_ticks();
    let started = Instant::now();
    let mut tick = 0u64;
    let mut pending_verdict: Option<u64> = None;
    let outcome = loop {
        agents.last_tick = tick;
        // Agents started again since the last tick take part from this one.
        for i in 0..team {
            if std::mem::take(&mut agents.rejoining[i]) && !agents.alive[i] {
                agents.alive[i] = true;
                eprintln!("world: agent {i} rejoined at tick {tick}");
            }
        }
        // Fault injection: the launcher kills, the world waits, then goes on without.
        for k in args.kills.iter().filter(|k| k.tick == tick) {
            if !agents.alive[k.agent] {
                continue;
            }
            publish_subject(
                &ports,
                &world,
                &agents,
                (tick, phase::KILL),
                k.agent as u32,
                0,
            )?;
            let until = Instant::now() + Duration::from_secs(10);
            let victim = k.agent;
            wait_until(&ports, &mut agents, team, until, |a| {
                a.killed.contains(&(tick, victim))
            })?;
            if agents.killed.contains(&(tick, victim)) {
                agents.alive[victim] = false;
                agents.rejoining[victim] = false;
                eprintln!("world: agent {victim} killed at tick {tick} (fault injection)");
            }
        }
        if args.kills.iter().any(|k| {
            k.tick == tick && !agents.killed.contains(&(tick, k.agent)) && agents.alive[k.agent]
        }) {
            break Err(format!(
                "the launcher did not carry out the kills of tick {tick}"
            ));
        }
        // Whole collections in this tick's states if a monitor asked for them by now.
        let later = agents.sync.split_off(&(tick + 1));
        let asked = std::mem::replace(&mut agents.sync, later);
        let flags = if asked.is_empty() { 0 } else { FULL_STATES };
        publish_subject(&ports, &world, &agents, (tick, phase::POSES), 0, flags)?;
        // At the same tick, every state is out before anybody meets them: a phase of its
        // own. At the next tick an agent meets the states of the last at the poses, and
        // its state of this tick is out once it has commanded.
        if exchange == Exchange::SameTick {
            let entered = Instant::now();
            wait_until(&ports, &mut agents, team, entered + deadline, |a| {
                (0..team).all(|i| !a.alive[i] || a.state_tick[i] == Some(tick))
            })?;
            agents.phase_wait[0] += entered.elapsed();
            if !close_phase(
                &ports,
                &mut agents,
                tick,
                |a, i| a.state_tick[i] != Some(tick),
                "state",
            ) {
                break Ok("terminated by signal");
            }
            publish(&ports, &world, &agents, tick, phase::STATES)?;
        }
        let entered = Instant::now();
        wait_until(&ports, &mut agents, team, entered + deadline, |a| {
            (0..team).all(|i| !a.alive[i] || a.command[i].is_some_and(|c| c.0 == tick))
                && match exchange {
                    Exchange::SameTick => a.verdicts_in(tick),
                    Exchange::NextTick => pending_verdict.is_none_or(|v| a.verdicts_in(v)),
                }
        })?;
        agents.phase_wait[1] += entered.elapsed();
        if !close_phase(
            &ports,
            &mut agents,
            tick,
            |a, i| a.command[i].is_none_or(|c| c.0 != tick),
            "command",
        ) {
            break Ok("terminated by signal");
        }
        // The verdict of the last tick, when it was left to come during this one.
        if let Some(v) = pending_verdict.take() {
            match referee_verdict(&ports, &mut agents, team, v, args) {
                Err(e) => break Err(e),
                Ok(true) => {
                    tick = v; // this tick's work is dropped: the run ended at the last
                    break Ok("coverage complete");
                }
                Ok(false) => {}
            }
        }
        // At the next tick the referees read the states of this tick once every agent has
        // commanded (and so published); the agents ignore this phase. Their verdict may
        // then come during the next tick (the monitor's work beside the agents'), except at
        // the first tick (a monitor recording maps asks for whole states of the next), at
        // the time cap, before kills and when no agent is left.
        if exchange == Exchange::NextTick && agents.referee_live.iter().any(|l| *l) {
            publish(&ports, &world, &agents, tick, phase::STATES)?;
        }
        let pipelined = exchange == Exchange::NextTick
            && tick >= 1
            && tick < max_ticks
            && agents.alive.iter().any(|a| *a)
            && !args.kills.iter().any(|k| k.tick == tick + 1);
        if pipelined && agents.referee_live.iter().any(|l| *l) {
            pending_verdict = Some(tick);
        } else {
            match referee_verdict(&ports, &mut agents, team, tick, args) {
                Err(e) => break Err(e),
                Ok(true) => break Ok("coverage complete"),
                Ok(false) => {}
            }
        }
        if tick >= max_ticks {
            break Ok("time cap reached");
        }
        if !agents.alive.iter().any(|a| *a) {
            break Err("every agent is dead".to_string());
        }
        let commands: Vec<Vector2<f64>> = (0..team)
            .map(|i| match agents.command[i] {
                Some((k, v)) if k == tick && agents.alive[i] => v,
                _ => Vector2::zeros(),
            })
            .collect();
        world.step(&commands);
        tick += 1;
        if let Some(x) = args.realtime {
            // Bounded flags keep this finite; a time beyond what an Instant holds is never due.
            let due = Duration::try_from_secs_f64(tick as f64 * scenario.time.dt / x)
                .ok()
                .and_then(|d| started.checked_add(d));
            if let Some(wait) = due.and_then(|due| due.checked_duration_since(Instant::now())) {
                std::thread::sleep(wait.min(Duration::from_secs(3600)));
            }
        }
    };
    // Whatever ended the run, tell everybody.
    let _ = publish(&ports, &world, &agents, tick, phase::OVER);
    if agents.dropped > 0 {
        eprintln!("world: dropped {} invalid reports", agents.dropped);
    }
    match outcome {
        Ok(why) => {
            let per_tick = |d: Duration| d.as_secs_f64() * 1e6 / (tick + 1) as f64;
            eprintln!(
                "world: run over at tick {tick}: {why} (mean wait per tick: {:.0} us for states, \
                 {:.0} us for commands, {:.0} us for verdicts after them; longest wait of a \
                 phase: {:.0} ms, at tick {})",
                per_tick(agents.phase_wait[0]),
                per_tick(agents.phase_wait[1]),
                per_tick(agents.phase_wait[2]),
                agents.longest_wait.0.as_secs_f64() * 1e3,
                agents.longest_wait.1
            );
            if let Some(path) = &args.stats {
                let stats = outcome::LockStepStats {
                    ticks: tick,
                    mean_wait_states_us: per_tick(agents.phase_wait[0]),
                    mean_wait_commands_us: per_tick(agents.phase_wait[1]),
                    mean_wait_verdicts_us: per_tick(agents.phase_wait[2]),
                    longest_wait_ms: agents.longest_wait.0.as_secs_f64() * 1e3,
                    longest_wait_tick: agents.longest_wait.1,
                };
                stats.save(path).map_err(|e| e.to_string())?;
            }
            Ok(())
        }
        Err(e) => Err(e),
    }
}

fn open(id: &SwarmId, team: usize, tiles: usize, exchange: Exchange) -> Result<Ports, IpcError> {
    let swarm = Swarm::join(id, "world", team, tiles)?;
    Ok(Ports {
        clock: swarm.clock_publisher()?,
        reports: swarm.report_subscriber()?,
        wake: swarm.from_world_notifier()?,
        wake_monitors: swarm.to_monitors_notifier()?,
        agents_read_states: exchange == Exchange::SameTick,
        listener: swarm.to_world_listener()?,
        swarm,
    })
}

fn publish(
    ports: &Ports,
    world: &World,
    agents: &Agents,
    tick: u64,
    phase: u32,
) -> Result<(), String> {
    publish_subject(ports, world, agents, (tick, phase), 0, 0)
}

fn publish_subject(
    ports: &Ports,
    world: &World,
    agents: &Agents,
    (tick, phase): (u64, u32),
    subject: u32,
    flags: u32,
) -> Result<(), String> {
    let mut sample = ports
        .clock
        .loan_slice_uninit(world.len())
        .map_err(|e| format!("loaning a clock sample: {e:?}"))?;
    let h = sample.user_header_mut();
    h.tick = tick;
    h.phase = phase;
    h.robots = world.len() as u32;
    h.subject = subject;
    h.flags = flags;
    h.referee_pids = agents.referee_pid.map(|p| p.unwrap_or(0));
    h.digest = agents.digest;
    let sample = sample.write_from_fn(|i| {
        let p = world.robot(i).position;
        RobotPose {
            x: p.x,
            y: p.y,
            alive: u32::from(agents.alive[i]),
            pid: agents.pid[i].unwrap_or(0),
        }
    });
    sample
        .send()
        .map_err(|e| format!("sending the clock: {e:?}"))?;
    if phase != phase::STATES || ports.agents_read_states {
        ports
            .wake
            .notify()
            .map_err(|e| format!("waking the swarm: {e:?}"))?;
    }
    ports
        .wake_monitors
        .notify()
        .map_err(|e| format!("waking the monitors: {e:?}"))?;
    Ok(())
}

/// Processes reports until `done` holds or `until` passes (or a termination request).
fn wait_until(
    ports: &Ports,
    agents: &mut Agents,
    team: usize,
    until: Instant,
    done: impl Fn(&Agents) -> bool,
) -> Result<(), String> {
    let entered = Instant::now();
    let mut checked = entered;
    let result = wait_loop(ports, agents, team, until, &done, &mut checked);
    if agents.started && entered.elapsed() > agents.longest_wait.0 {
        agents.longest_wait = (entered.elapsed(), agents.last_tick);
    }
    result
}

fn wait_loop(
    ports: &Ports,
    agents: &mut Agents,
    team: usize,
    until: Instant,
    done: &impl Fn(&Agents) -> bool,
    checked: &mut Instant,
) -> Result<(), String> {
    loop {
        hearing::drain(&ports.reports, agents, team);
        if done(agents) {
            return Ok(());
        }
        let now = Instant::now();
        if now >= until || ports.swarm.termination_requested() {
            return Ok(());
        }
        // A wait this long may be a dead agent: its ended process says so before the
        // deadline does.
        if now - *checked > NODE_CHECK_EVERY {
            *checked = now;
            // At most one listing for all (and none once every live agent is watched); a
            // listing that failed says nothing.
            let mut listing = None;
            let mut any_gone = false;
            for i in 0..team {
                if agents.alive[i] && agents.watch[i].gone_in(&ports.swarm, &mut listing) {
                    agents.alive[i] = false;
                    any_gone = true;
                    eprintln!("world: agent {i}'s process is gone: its robot stops");
                }
            }
            if any_gone {
                // Its ports are reclaimed here (the swarm's iceoryx2 does not look for dead
                // nodes at every open: `SwarmId::config`).
                ports.swarm.node().try_cleanup_dead_nodes();
            }
            if done(agents) {
                return Ok(());
            }
        }
        let wait = (until - now).min(Duration::from_millis(100));
        ports
            .swarm
            .wait(&ports.listener, wait)
            .map_err(|e| e.to_string())?;
    }
}

/// The end of a lock-step phase: `false` when a termination was requested; otherwise the
/// agents that `missed` their `what` are marked dead and `true`.
fn close_phase(
    ports: &Ports,
    agents: &mut Agents,
    tick: u64,
    missed: impl Fn(&Agents, usize) -> bool,
    what: &str,
) -> bool {
    if ports.swarm.termination_requested() {
        return false;
    }
    mark_dead(agents, tick, missed, what);
    true
}

fn mark_dead(agents: &mut Agents, tick: u64, missed: impl Fn(&Agents, usize) -> bool, what: &str) {
    for i in 0..agents.alive.len() {
        if agents.alive[i] && missed(agents, i) {
            agents.alive[i] = false;
            eprintln!(
                "world: agent {i} missed its {what} deadline at tick {tick}: its robot stops"
            );
        }
    }
}

/// The referees' verdict on `tick`: whether coverage is complete. A referee that is alive
/// but late (stopped, swapped out, descheduled) is waited for, up to REFEREE_PATIENCE; a
/// dead one is left out, and the run goes on with the other. Only the loss of both, one
/// later than that, or a disagreement ends the run (the error).
fn referee_verdict(
    ports: &Ports,
    agents: &mut Agents,
    team: usize,
    tick: u64,
    args: &Args,
) -> Result<bool, String> {
    // Only a referee still silent after a wait is looked for.
    let late_since = Instant::now();
    let mut waited = false;
    let verdicts_wait = Instant::now();
    loop {
        for k in 0..REFEREE_NODES.len() {
            if waited
                && agents.referee_live[k]
                && agents.verdict[k].is_none_or(|v| v.0 != tick)
                && agents.referee_watch[k].gone(&ports.swarm)
            {
                agents.referee_live[k] = false;
                // The ports it held (its subscriptions to every robot) are reclaimed.
                ports.swarm.node().try_cleanup_dead_nodes();
                if agents.referee_live.iter().any(|l| *l) {
                    eprintln!(
                        "world: {} died at tick {tick}; the run goes on with the other referee",
                        hearing::who([MONITOR, STANDBY][k])
                    );
                }
            }
        }
        if agents.verdicts_in(tick)
            || late_since.elapsed() >= REFEREE_PATIENCE
            || !agents.referee_live.iter().any(|l| *l)
            || ports.swarm.termination_requested()
        {
            break;
        }
        wait_until(
            ports,
            agents,
            team,
            Instant::now() + NODE_CHECK_EVERY,
            |a| a.verdicts_in(tick),
        )?;
        waited = true;
    }
    agents.phase_wait[2] += verdicts_wait.elapsed();
    if args.referee && !agents.referee_live.iter().any(|l| *l) {
        return Err(format!(
            "the referee monitor{} died before {} verdict on tick {tick}",
            if args.standby { " and its standby" } else { "" },
            if args.standby { "their" } else { "its" }
        ));
    }
    if !agents.verdicts_in(tick) {
        return Err(format!(
            "the referee monitor gave no verdict on tick {tick} within {} s",
            REFEREE_PATIENCE.as_secs()
        ));
    }
    let verdicts: Vec<bool> = (0..2)
        .filter(|&k| agents.referee_live[k])
        .filter_map(|k| agents.verdict[k].map(|v| v.1))
        .collect();
    if verdicts.windows(2).any(|w| w[0] != w[1]) {
        return Err(format!(
            "the referee monitor and its standby disagree on tick {tick}"
        ));
    }
    Ok(verdicts.first().copied().unwrap_or(false))
}
