//! `swarm run`: launches a whole swarm as processes (one `world`, N `agent`s and the
//! referee `swarm monitor`), injects the faults asked for (SIGKILL of agents at given
//! ticks, restarts), waits for every process, and removes the swarm's namespace.

use std::os::fd::RawFd;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use agent_process::AgentArgs;
use anyhow::{Context, Result, bail};
use clap::Parser;
use protocol::messages::{LAUNCHER, MONITOR, STANDBY, check_clock};
use protocol::services::Hello;
use protocol::{Phase, Report, StateMemory, Swarm, SwarmId, report};
use scenario::{Death, Scenario};
use world_process::WorldArgs;

use crate::flags::{Cli, Command as SwarmCommand, MonitorArgs, RecordArgs};

/// A binary of this workspace, next to the running `swarm`.
pub fn sibling_binary(name: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the swarm binary")?;
    let path = exe.with_file_name(name);
    if !path.exists() {
        bail!(
            "{} not found next to {} (build the workspace: cargo build --release)",
            name,
            exe.display()
        );
    }
    Ok(path)
}

/// How to run the swarm.
pub struct Plan {
    pub realtime: Option<f64>,
    /// What the referee records, if anything.
    pub record: Option<RecordArgs>,
    /// Where the referee serves the live view, if anywhere.
    pub live: Option<std::net::SocketAddr>,
    /// Agents to SIGKILL, and when (the world pauses at that tick until it is done).
    pub kills: Vec<Death>,
    /// Start a replacement for every killed agent.
    pub restart: bool,
    /// Where the world writes the lock step's figures at the end (`world --stats`).
    pub world_stats: Option<PathBuf>,
    /// Shared memory of the agents' state samples (`agent --state-memory`).
    pub state_memory: StateMemory,
    /// Start a standby referee beside the referee, so that the run survives either's death
    /// (it does the referee's work again: about a quarter of the lock step's rate at 16 to
    /// 64 agents on two cores).
    pub standby: bool,
    /// The world's wait for every process before tick 0, in seconds (`world --startup-s`).
    pub startup_s: u64,
    /// The time an agent may take for one phase, in milliseconds (`world --deadline-ms`).
    pub deadline_ms: u64,
    /// The output folder's lock ([`crate::out_dir::OutDir::lock_fd`]), held by the
    /// referees too while they write there.
    pub out_lock: Option<RawFd>,
    /// Where the referee writes the error that ends it, if one does (`monitor
    /// --error-file`).
    pub referee_error: Option<PathBuf>,
    /// The most memory the swarm may use, in GB (`--memory-limit`; default: most of what
    /// the machine has available at the start): past it, or with the machine nearly out of
    /// memory, the run is stopped ([`crate::capacity::MemoryWatch`]).
    pub memory_limit: Option<f64>,
    /// Where the swarm's processes write their logs, if anywhere but the terminal.
    pub logs: Option<ChildLogs>,
}

/// The swarm's processes' logs: each writes `dir/<name>.log` (`world`, `referee`,
/// `standby-referee`, `agent-<i>`), in `format`, besides the terminal.
pub struct ChildLogs {
    pub format: logs::LogFormat,
    pub dir: PathBuf,
}

impl Plan {
    /// The log flags of the child named `name`.
    fn log_of(&self, name: &str) -> logs::LogArgs {
        match &self.logs {
            Some(l) => logs::LogArgs {
                log_format: l.format,
                log_file: Some(l.dir.join(format!("{name}.log"))),
            },
            None => logs::LogArgs::default(),
        }
    }
}

/// One child process of the swarm.
struct Member {
    role: String,
    agent: Option<usize>,
    child: Child,
    status: Option<ExitStatus>,
    /// Killed on purpose (fault injection): its exit is no failure.
    killed: bool,
}

/// What the swarm's processes did.
pub struct Outcome {
    /// `(role, exit status)` of every process that failed (not counting those killed on
    /// purpose).
    pub failures: Vec<(String, String)>,
    pub interrupted: bool,
    /// Kills delivered, and restarts per agent.
    pub deaths: Vec<Death>,
    pub restarts: Vec<u32>,
    /// Why the launcher stopped the run for its memory, if it did.
    pub memory_stop: Option<String>,
}

fn spawn(
    members: &mut Vec<Member>,
    role: String,
    agent: Option<usize>,
    cmd: &mut Command,
    keep_fd: Option<RawFd>,
) -> Result<()> {
    // Its own process group: a terminal's Ctrl-C reaches the launcher only, which asks the
    // world to end the run, so every process ends in order.
    cmd.process_group(0);
    bind_to_launcher(cmd, keep_fd);
    let child = cmd.spawn().with_context(|| format!("starting {role}"))?;
    members.push(Member {
        role,
        agent,
        child,
        status: None,
        killed: false,
    });
    Ok(())
}

/// The signal a child of the launcher gets when the launcher dies, however it dies
/// (SIGKILL included): SIGTERM, which every process of the swarm takes as a request to end
/// its run at once and leave its namespace tidy (iceoryx2's termination flag, looked at in
/// every wait), the last one out removing the swarm's files.
const LAUNCHER_DEATH_SIGNAL: libc::c_int = libc::SIGTERM;

/// Makes the child started by `cmd` end with its launcher: `PR_SET_PDEATHSIG` (kept across
/// `exec`), set between the fork and the exec, then a look at the parent in case the
/// launcher died before it was set. `keep_fd`, a descriptor of the launcher's, stays open
/// in the child (the output folder's lock, held by the referees that write there, so that
/// the folder stays locked while anything writes into it).
#[allow(unsafe_code)]
fn bind_to_launcher(cmd: &mut Command, keep_fd: Option<RawFd>) {
    let launcher = std::process::id() as libc::pid_t;
    // SAFETY: the closure runs in the child between fork and exec and calls only
    // async-signal-safe functions (prctl, getppid, fcntl), allocating nothing.
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, LAUNCHER_DEATH_SIGNAL, 0, 0, 0) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::getppid() != launcher {
                return Err(std::io::Error::other(
                    "the launcher ended before its child started",
                ));
            }
            if let Some(fd) = keep_fd
                && libc::fcntl(fd, libc::F_SETFD, 0) != 0
            {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        })
    };
}

/// Sends SIGINT to `child` (the world: it ends the run and writes what it has).
#[allow(unsafe_code)]
fn interrupt(child: &std::process::Child) {
    // SAFETY: kill(2) on the pid of a child we have not reaped yet.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
}

/// Launches the swarm for `scenario` and waits for every process. The children read the
/// scenario from the swarm's own folder (nothing in `out` can change it under them, and the
/// last process of the swarm removes it with the rest, whatever dies); `out/scenario.toml`
/// records it. The namespace is removed once all have exited.
pub fn launch(scenario: &Scenario, id: &SwarmId, out: &Path, plan: &Plan) -> Result<Outcome> {
    // Whatever returns early, the swarm's folder goes once no process of it is left.
    let _cleanup = protocol::LastOneOut(id.clone());
    let text = scenario.to_toml();
    // The swarm's own folder first: a swarm that cannot start writes nothing into `out`.
    let file = id
        .create_root()
        .map_err(anyhow::Error::msg)?
        .join("scenario.toml");
    outcome::write_whole(&file, text.as_bytes())?;
    outcome::write_whole(&out.join("scenario.toml"), text.as_bytes())?;
    let mut launcher = Launcher::new(scenario, id, plan, file)?;
    let started = launcher.start(out);
    if started.is_err() {
        for m in &mut launcher.members {
            let _ = m.child.kill();
        }
    }
    while !launcher.all_reaped() {
        launcher.supervise(started.is_ok());
    }
    launcher.finish(started)
}

/// The binaries a launcher starts, next to the running `swarm`.
struct Binaries {
    world: PathBuf,
    agent: PathBuf,
    swarm: PathBuf,
}

/// A launch in progress: the swarm's processes and what the launcher did to them.
struct Launcher<'a> {
    scenario: &'a Scenario,
    id: &'a SwarmId,
    plan: &'a Plan,
    /// The scenario file every child reads (in the swarm's own folder).
    file: PathBuf,
    binaries: Binaries,
    members: Vec<Member>,
    /// The launcher's ports while the run goes on (it leaves the namespace at `OVER`).
    faults: Option<FaultPorts>,
    deaths: Vec<Death>,
    restarts: Vec<u32>,
    interrupted: &'static AtomicBool,
    /// When the launcher asked the world to end the run (a signal, or its memory).
    interrupted_at: Option<Instant>,
    hello: Hello,
    clock_seen: bool,
    memory: crate::capacity::MemoryWatch,
    memory_stop: Option<String>,
}

impl<'a> Launcher<'a> {
    fn new(
        scenario: &'a Scenario,
        id: &'a SwarmId,
        plan: &'a Plan,
        file: PathBuf,
    ) -> Result<Launcher<'a>> {
        let binaries = Binaries {
            world: sibling_binary("world")?,
            agent: sibling_binary("agent")?,
            swarm: std::env::current_exe()?,
        };
        let interrupted = crate::interrupt::flag();
        let team = scenario.team.robots;
        // The launcher follows the run to inject faults and to tell the world at once when
        // an agent process ends unexpectedly (even before it could connect).
        let faults = FaultPorts::open(id, team, scenario.grid().tile_count())?;
        Ok(Launcher {
            scenario,
            id,
            plan,
            file,
            binaries,
            members: Vec::new(),
            faults: Some(faults),
            deaths: Vec::new(),
            restarts: vec![0; team],
            interrupted,
            interrupted_at: None,
            hello: Hello::default(),
            clock_seen: false,
            memory: crate::capacity::MemoryWatch::new(plan.memory_limit),
            memory_stop: None,
        })
    }

    /// Starts the world, the referees (and waits until they are ready), then the agents.
    fn start(&mut self, out: &Path) -> Result<()> {
        let mut world = Command::new(&self.binaries.world);
        world.args(self.world_args().to_argv());
        spawn(&mut self.members, "world".into(), None, &mut world, None)?;
        // Two referees (with a standby): the run survives the death of either (the standby
        // records no trace).
        for standby in [false, true] {
            if standby && !self.plan.standby {
                break;
            }
            // Its role among the members, and its log's name.
            let (role, log) = if standby {
                ("standby monitor", "standby-referee")
            } else {
                ("monitor", "referee")
            };
            let mut referee = Command::new(&self.binaries.swarm);
            referee
                .args(self.plan.log_of(log).to_argv())
                .arg("monitor")
                .args(self.referee_args(out, standby).to_argv());
            spawn(
                &mut self.members,
                role.into(),
                None,
                &mut referee,
                self.plan.out_lock,
            )?;
        }
        let faults = self.faults.as_ref().expect("open until OVER");
        referees_ready(
            faults,
            self.scenario,
            self.plan,
            &mut self.members,
            self.interrupted,
        )?;
        for i in 0..self.scenario.team.robots {
            let mut agent = self.agent_command(i, false);
            spawn(
                &mut self.members,
                format!("agent {i}"),
                Some(i),
                &mut agent,
                None,
            )?;
        }
        Ok(())
    }

    /// The world's flags: it waits for the launcher and the referees. Every child reads the
    /// seed and the strategy from the scenario file, as the launcher wrote them there.
    fn world_args(&self) -> WorldArgs {
        let plan = self.plan;
        WorldArgs {
            referee: true,
            standby: plan.standby,
            launcher: true,
            startup_s: plan.startup_s,
            deadline_ms: plan.deadline_ms,
            realtime: plan.realtime,
            kills: plan.kills.clone(),
            stats: plan.world_stats.clone(),
            log: plan.log_of("world"),
            ..WorldArgs::new(self.id.as_str(), Some(self.file.clone()))
        }
    }

    /// A referee's flags (`swarm monitor`): the referee records and says why it failed, its
    /// standby neither.
    fn referee_args(&self, out: &Path, standby: bool) -> MonitorArgs {
        let argv = ["swarm", "monitor", "--swarm", self.id.as_str()];
        let SwarmCommand::Monitor(mut referee) = Cli::parse_from(argv).command else {
            unreachable!("swarm monitor parses as the monitor command")
        };
        referee.scenario.scenario = Some(self.file.clone());
        referee.referee = true;
        referee.standby = standby;
        referee.world_wait_s = self.plan.startup_s as f64;
        // The folder as the user named it, whatever bytes its name has.
        referee.out = Some(out.to_path_buf());
        if !standby {
            if let Some(record) = &self.plan.record {
                referee.record = record.clone();
            }
            referee.error_file = self.plan.referee_error.clone();
            referee.live.live = self.plan.live;
        }
        referee
    }

    /// Robot `i`'s agent, or (`rejoin`) its replacement.
    fn agent_command(&self, i: usize, rejoin: bool) -> Command {
        let mut args = AgentArgs::new(self.id.as_str(), i, Some(self.file.clone()));
        args.state_memory = self.plan.state_memory;
        args.rejoin = rejoin;
        args.log = self.plan.log_of(&format!("agent-{i}"));
        let mut c = Command::new(&self.binaries.agent);
        c.args(args.to_argv());
        c
    }

    fn all_reaped(&self) -> bool {
        self.members.iter().all(|m| m.status.is_some())
    }

    /// One round of the launcher's watch, top to bottom: the children that ended, the
    /// memory, an interruption, the clock (`restart`: replacements may be started).
    fn supervise(&mut self, restart: bool) {
        self.reap();
        if self.all_reaped() {
            return;
        }
        self.watch_memory();
        self.stop_if_asked();
        if self.faults.is_some() {
            self.follow_clock(restart);
        } else {
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Notes every child that ended; an agent's end is reported to the world.
    fn reap(&mut self) {
        for m in self.members.iter_mut().filter(|m| m.status.is_none()) {
            if let Ok(Some(status)) = m.child.try_wait() {
                m.status = Some(status);
                if let (Some(agent), Some(f)) = (m.agent, &self.faults) {
                    f.report(report::GONE, 0, agent);
                    // A process ended by a signal left its node and ports behind: reclaimed
                    // now, so that a replacement can open them (one that ended on its own
                    // removed its node itself).
                    if std::os::unix::process::ExitStatusExt::signal(&status).is_some() {
                        f.swarm.node().try_cleanup_dead_nodes();
                    }
                }
            }
        }
    }

    /// Past its memory limit (or with the machine nearly out of memory) the run is stopped.
    fn watch_memory(&mut self) {
        if self.memory_stop.is_some() {
            return;
        }
        let pids = self
            .members
            .iter()
            .filter(|m| m.status.is_none())
            .map(|m| m.child.id());
        self.memory_stop = self.memory.over(pids);
        if let Some(why) = &self.memory_stop {
            tracing::error!("{why}: stopping the run");
        }
    }

    /// Interrupted (or stopped for its memory): the world is asked to end the run, and
    /// whatever still runs 5 s later is killed.
    fn stop_if_asked(&mut self) {
        if !self.interrupted.load(Ordering::SeqCst) && self.memory_stop.is_none() {
            return;
        }
        let members = &self.members;
        let at = *self.interrupted_at.get_or_insert_with(|| {
            if let Some(world) = members
                .iter()
                .find(|m| m.role == "world" && m.status.is_none())
            {
                interrupt(&world.child);
            }
            Instant::now()
        });
        if at.elapsed() > Duration::from_secs(5) {
            for m in self.members.iter_mut().filter(|m| m.status.is_none()) {
                let _ = m.child.kill();
            }
        }
    }

    /// The launcher's part of the lock step: hellos until the world answers, the kills it
    /// asks for (and their replacements), and the namespace left at `OVER`.
    fn follow_clock(&mut self, restart: bool) {
        let Some(ports) = &self.faults else {
            return;
        };
        if !self.clock_seen && self.hello.due() {
            // Until the world answers, what it is told may be lost: say it again, with the
            // agents that already ended (so that the world does not wait for them).
            ports.send(Report::hello(LAUNCHER, self.scenario.digest()));
            for agent in self
                .members
                .iter()
                .filter(|m| m.status.is_some())
                .filter_map(|m| m.agent)
            {
                ports.report(report::GONE, 0, agent);
            }
        }
        let wait = Hello::wait(self.clock_seen, Duration::from_millis(20));
        let _ = ports.swarm.wait(&ports.listener, wait);
        let mut over = false;
        let mut kills = Vec::new();
        while let Ok(Some(sample)) = ports.clock.receive() {
            let h = *sample.user_header();
            let Ok(phase) = check_clock(&h, sample.payload(), self.scenario.team.robots) else {
                continue;
            };
            self.clock_seen = true;
            over |= phase == Phase::Over;
            if let Phase::Kill { agent } = phase {
                kills.push((h.tick, agent));
            }
        }
        for (tick, victim) in kills {
            self.kill(tick, victim, restart);
        }
        if over {
            // The run is over: leave the swarm's namespace, so that its processes, each
            // waiting to be the last to leave and clean up (`LastOneOut`), need not wait
            // for the launcher too.
            self.faults = None;
        }
    }

    /// Kills agent `victim` before the poses of `tick` (fault injection), starts its
    /// replacement if asked, and tells the world.
    fn kill(&mut self, tick: u64, victim: usize, restart: bool) {
        if let Some(m) = self
            .members
            .iter_mut()
            .find(|m| m.agent == Some(victim) && m.status.is_none())
        {
            let _ = m.child.kill();
            m.status = m.child.wait().ok();
            m.killed = true;
            self.deaths.push(Death {
                agent: victim,
                tick,
            });
        }
        let ports = self.faults.as_ref().expect("followed until OVER");
        // iceoryx2 reclaims the dead process's ports, so a replacement can open them.
        ports.swarm.node().try_cleanup_dead_nodes();
        if self.plan.restart && restart {
            self.restarts[victim] += 1;
            let role = format!("agent {victim} (restart {})", self.restarts[victim]);
            let mut cmd = self.agent_command(victim, true);
            if let Err(e) = spawn(&mut self.members, role, Some(victim), &mut cmd, None) {
                tracing::error!(agent = victim, "{e:#}");
            }
        }
        let ports = self.faults.as_ref().expect("followed until OVER");
        ports.report(report::KILLED, tick, victim);
    }

    /// Once every process has been reaped: the swarm's files removed, what its processes
    /// did.
    fn finish(mut self, started: Result<()>) -> Result<Outcome> {
        // Every process has been reaped: the swarm's files are removed below whatever state
        // they are in. Dropping the node here would first clean up the dead nodes of the
        // swarm, which iceoryx2 does without a bound in time (seen hanging for good after a
        // team of 1000 failed to start); the files it would tidy go with the rest.
        if let Some(ports) = self.faults.take() {
            std::mem::forget(ports);
        }
        self.id.remove_leftovers();
        started?;
        let failures = self
            .members
            .iter()
            .filter(|m| !m.killed)
            .filter_map(|m| {
                let s = m.status.expect("reaped");
                (!s.success()).then(|| (m.role.clone(), s.to_string()))
            })
            .collect();
        Ok(Outcome {
            failures,
            interrupted: self.interrupted.load(Ordering::SeqCst),
            deaths: std::mem::take(&mut self.deaths),
            restarts: std::mem::take(&mut self.restarts),
            memory_stop: self.memory_stop.take(),
        })
    }
}

/// How often the launcher looks for the referees' hellos before it starts the agents.
const READY_POLL: Duration = Duration::from_millis(5);

/// Waits until the referee (and its standby, if any) have said hello, which a referee does
/// once it follows every robot's states, before the agents are started: started beside
/// hundreds of agents, whose own start-up takes both cores, the referee's share was too
/// small to subscribe to 256 robots' services within the world's start-up wait (seen at
/// 256 agents: "the referee monitor did not connect within 64 s"). Bounded by the start-up
/// wait; a referee that ends first, or a signal, stops it.
fn referees_ready(
    ports: &FaultPorts,
    scenario: &Scenario,
    plan: &Plan,
    members: &mut [Member],
    interrupted: &std::sync::atomic::AtomicBool,
) -> Result<()> {
    let reports = ports.swarm.report_subscriber()?;
    let mut ready = [false, !plan.standby];
    let until = Instant::now() + Duration::from_secs(plan.startup_s);
    while !ready.iter().all(|r| *r) {
        while let Ok(Some(sample)) = reports.receive() {
            let r = *sample.payload();
            if r.kind == report::HELLO && r.digest == scenario.digest() {
                match r.robot {
                    MONITOR => ready[0] = true,
                    STANDBY => ready[1] = true,
                    _ => {}
                }
            }
        }
        for m in members.iter_mut().filter(|m| m.role.contains("monitor")) {
            if let Ok(Some(status)) = m.child.try_wait() {
                m.status = Some(status);
                bail!("the {} ended before it was ready ({status})", m.role);
            }
        }
        if interrupted.load(Ordering::SeqCst) {
            bail!("interrupted while the referee was starting");
        }
        if Instant::now() >= until {
            bail!(
                "the referee monitor{} did not follow every robot's states within {} s",
                if plan.standby { " or its standby" } else { "" },
                plan.startup_s
            );
        }
        std::thread::sleep(READY_POLL);
    }
    Ok(())
}

/// The launcher's ports, when it injects faults: it follows the clock and reports kills.
struct FaultPorts {
    clock: protocol::services::ClockSubscriber,
    listener: protocol::services::IpcListener,
    reports: protocol::services::ReportPublisher,
    wake_world: protocol::services::IpcNotifier,
    swarm: Swarm,
}

impl FaultPorts {
    fn open(id: &SwarmId, team: usize, tiles: usize) -> Result<FaultPorts> {
        let swarm = Swarm::join(id, "launcher", team, tiles)?;
        Ok(FaultPorts {
            clock: swarm.clock_subscriber()?,
            listener: swarm.from_world_listener()?,
            reports: swarm.report_publisher()?,
            wake_world: swarm.to_world_notifier()?,
            swarm,
        })
    }

    fn report(&self, kind: u32, tick: u64, agent: usize) {
        self.send(Report::fault(kind, tick, agent));
    }

    fn send(&self, report: Report) {
        let _ = self.reports.send_copy(report);
        let _ = self.wake_world.notify();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A child started with the output folder's lock holds it as long as it lives: with the
    /// launcher's own descriptor closed (as by its death), the folder is still refused to a
    /// second run, and free once the child has ended.
    #[test]
    fn a_child_given_the_lock_holds_the_output_folder() {
        let dir = std::env::temp_dir().join(format!("swarm-lock-test-{}", std::process::id()));
        let claimed = crate::out_dir::OutDir::claim(dir.clone(), &[]).unwrap();
        let mut cmd = Command::new("sleep");
        cmd.arg("30");
        bind_to_launcher(&mut cmd, claimed.lock_fd());
        let mut child = cmd.spawn().unwrap();
        // The launcher's hold ends without its tidying (a SIGKILL): the file stays.
        std::mem::forget(claimed);
        // SAFETY: closes the descriptor forgotten above, which nothing else uses.
        #[allow(unsafe_code)]
        unsafe {
            libc::close(lock_fd_of(&dir));
        }
        let refused = crate::out_dir::OutDir::claim(dir.clone(), &[]);
        assert!(
            refused
                .as_ref()
                .is_err_and(|e| e.to_string().contains("another run that is still going")),
            "a second run was let into the folder while a child held its lock"
        );
        child.kill().unwrap();
        child.wait().unwrap();
        let free = crate::out_dir::OutDir::claim(dir.clone(), &[]);
        assert!(free.is_ok(), "{:?}", free.err());
        drop(free);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The descriptor of this process that has `dir`'s lock file open.
    fn lock_fd_of(dir: &Path) -> RawFd {
        let lock = dir.join(".swarm-lock");
        std::fs::read_dir("/proc/self/fd")
            .unwrap()
            .flatten()
            .find(|e| std::fs::read_link(e.path()).is_ok_and(|p| p == lock))
            .and_then(|e| e.file_name().to_str()?.parse().ok())
            .expect("the lock's descriptor")
    }
}
