//! The messages the swarm's processes exchange, as `#[repr(C)]` zero-copy types, and their
//! validation. Nothing read from shared memory is trusted before it passes its check
//! ([`check_clock`], [`check_report`], [`check_state`]; a state payload: `delta::Delta::parse`).

pub use crate::invalid::Invalid;
use iceoryx2::prelude::ZeroCopySend;

/// Phases of a lock-step tick, announced by the world in [`ClockHeader::phase`].
pub mod phase {
    /// Poses of tick `k` are out: every agent integrates its coverage up to them and
    /// publishes its state of tick `k` (under `team.exchange = "next_tick"` it also meets
    /// the states of `k − 1`, acts and sends its command).
    pub const POSES: u32 = 1;
    /// Every live agent's state of tick `k` is out: agents meet, act and send commands; the
    /// referee monitor aggregates and sends its verdict. (Under `"next_tick"` it comes once
    /// every command is in, for the monitors alone.)
    pub const STATES: u32 = 2;
    /// The run is over; every process ends.
    pub const OVER: u32 = 3;
    /// Fault injection, before the poses of tick `k`: the launcher kills agent
    /// [`ClockHeader::subject`](super::ClockHeader::subject) and reports it.
    pub const KILL: u32 = 4;
}

/// A clock sample's phase with its own data, decoded by [`check_clock_form`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// [`phase::POSES`]; `full_states`: every agent publishes its whole collection
    /// ([`FULL_STATES`]).
    Poses { full_states: bool },
    /// [`phase::STATES`].
    States,
    /// [`phase::OVER`].
    Over,
    /// [`phase::KILL`]: the launcher kills `agent` (within the team).
    Kill { agent: usize },
}

/// Header of a world clock sample; its payload is one [`RobotPose`] per robot.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("SwarmClockHeader")]
#[repr(C)]
pub struct ClockHeader {
    pub tick: u64,
    pub phase: u32,
    pub robots: u32,
    /// The robot a `KILL` phase is about.
    pub subject: u32,
    /// [`FULL_STATES`]: at these `POSES`, every agent publishes its whole collection.
    pub flags: u32,
    /// The referees the world took (the referee, its standby): their process ids, 0 for
    /// none yet. A referee that finds another's pid in its place was refused.
    pub referee_pids: [u32; 2],
    /// The digest of the world's scenario (`scenario::Scenario::digest`): a process that
    /// loaded another scenario sees it at the first clock and says so.
    pub digest: u64,
}

/// [`ClockHeader::flags`]: the agents' states of this tick carry every tile of every map
/// (a monitor asked for it, to record maps or to catch up).
pub const FULL_STATES: u32 = 1;

/// Where a robot is at a tick, whether its agent is alive, and which process the world
/// took for it.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend, PartialEq)]
#[type_name("SwarmRobotPose")]
#[repr(C)]
pub struct RobotPose {
    pub x: f64,
    pub y: f64,
    pub alive: u32,
    /// The pid of the agent process the world heard the hello of for this robot (0: none
    /// yet). An agent says hello until a clock names its own pid: a hello lost before the
    /// world listened must not let a second process for one robot run unnoticed.
    pub pid: u32,
}

/// What an agent (or the referee monitor, `robot == MONITOR`) reports to the world.
pub mod report {
    /// The process is connected and ready for tick 0.
    pub const HELLO: u32 = 0;
    /// Its state of `tick` is published.
    pub const STATE: u32 = 1;
    /// Its velocity command for `tick` (agents: `velocity`) or its verdict (monitor:
    /// `error`, `complete`).
    pub const COMMAND: u32 = 2;
    /// The launcher killed agent `agent` as asked by the `KILL` phase of `tick`.
    pub const KILLED: u32 = 3;
    /// The launcher saw agent `agent`'s process end (at any time, even before it connected).
    pub const GONE: u32 = 4;
    /// A monitor asks for the agents' whole collections in their states of `tick` (or the
    /// next tick, if `tick` has passed).
    pub const SYNC: u32 = 5;
}

/// The robot id the referee monitor reports under.
pub const MONITOR: u32 = u32::MAX;
/// The robot id the launcher reports under.
pub const LAUNCHER: u32 = u32::MAX - 1;
/// The robot id the standby referee monitor reports under (`swarm monitor --standby`).
pub const STANDBY: u32 = u32::MAX - 2;

/// The node names of the referee and of its standby.
pub const REFEREE_NODES: [&str; 2] = ["monitor", "monitor-standby"];

/// The node name of robot `robot`'s agent (the world watches it by this name).
pub fn agent_node(robot: usize) -> String {
    format!("agent-{robot}")
}

/// A report to the world: hello, state published, velocity command or verdict, a fault
/// seen by the launcher. Each kind fills its own fields (see [`report`]); the others are 0.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend, PartialEq)]
#[type_name("SwarmReport")]
#[repr(C)]
pub struct Report {
    pub tick: u64,
    /// Who reports: an agent's robot id, [`MONITOR`] or [`LAUNCHER`].
    pub robot: u32,
    pub kind: u32,
    /// An agent's `COMMAND`: its velocity `u_i` (11).
    pub velocity: [f64; 2],
    /// The monitor's `COMMAND`: `e_{D_x}` (4) after the tick, and 1 when coverage is
    /// complete.
    pub error: f64,
    pub complete: u32,
    /// The launcher's `KILLED` and `GONE`: the agent.
    pub agent: u32,
    /// A measurement of the exchange benchmark's workers: bytes written (`STATE`), maps
    /// updated (`COMMAND`), CPU seconds (`GONE`).
    pub amount: f64,
    /// `HELLO`: the digest of the sender's scenario (`scenario::Scenario::digest`), which
    /// must be the world's.
    pub digest: u64,
    /// The sender's process id, in every report: the world listens, for each robot and
    /// each referee, only to the process whose hello it took (two processes must not claim
    /// one robot, and a stray process must not speak for one).
    pub pid: u32,
    pub _reserved: u32,
}

impl Report {
    /// A report of kind `kind` about `tick` from `robot` (this process), with no fields of
    /// its own.
    pub fn new(robot: u32, kind: u32, tick: u64) -> Report {
        Report {
            tick,
            robot,
            kind,
            pid: own_pid(),
            ..Report::default()
        }
    }

    /// `robot`'s hello, for a swarm whose scenario has digest `digest`.
    pub fn hello(robot: u32, digest: u64) -> Report {
        Report {
            digest,
            ..Report::new(robot, report::HELLO, 0)
        }
    }

    /// Agent `robot`'s velocity command for `tick`.
    pub fn command(robot: u32, tick: u64, velocity: [f64; 2]) -> Report {
        Report {
            velocity,
            ..Report::new(robot, report::COMMAND, tick)
        }
    }

    /// A referee's verdict on `tick`; `referee` is [`MONITOR`] or [`STANDBY`].
    pub fn verdict(referee: u32, tick: u64, error: f64, complete: bool) -> Report {
        Report {
            error,
            complete: u32::from(complete),
            ..Report::new(referee, report::COMMAND, tick)
        }
    }

    /// The launcher's word on agent `agent` (`KILLED` or `GONE`).
    pub fn fault(kind: u32, tick: u64, agent: usize) -> Report {
        Report {
            agent: u32::try_from(agent).unwrap_or(u32::MAX),
            ..Report::new(LAUNCHER, kind, tick)
        }
    }
}

/// Header of an agent's state sample. Its payload (`[u32]`) is the agent's collection of
/// maps as a delta: every label, and per map the tiles its possible readers may lack; see
/// [`crate::delta`].
#[derive(Debug, Clone, Copy, Default, ZeroCopySend, PartialEq)]
#[type_name("SwarmStateHeader")]
#[repr(C)]
pub struct StateHeader {
    pub tick: u64,
    pub robot: u32,
    pub team: u32,
    pub x: f64,
    pub y: f64,
    /// The objective cell: level 0 means none.
    pub cell_level: u32,
    pub cell_ix: u32,
    pub cell_iy: u32,
    /// Its piece, where walls cut its square (0 in the open).
    pub cell_part: u32,
    pub tiles_per_map: u32,
    pub selections: u64,
    pub yields: u64,
    /// The action of the previous tick, (11), and its local and global components (for
    /// recording; zero at tick 0).
    pub action: [f64; 2],
    pub action_local: [f64; 2],
    pub action_global: [f64; 2],
    /// The objective of the previous tick: `has_objective` 1 if any, its point and cell.
    pub objective: [f64; 2],
    pub has_objective: u32,
    pub objective_cell: [u32; 3],
}

/// What one clock sample says of the process that reads it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Standing {
    /// The clock is of this process's run and names it in its part (its robot's process,
    /// or the referee): it takes part.
    Taken,
    /// Of its run, but it is not named (yet): the world has not heard its hello.
    Unnamed,
    /// It is refused: the clock is of another scenario, or names another process in its
    /// part; the words say which.
    Refused(String),
}

/// How many clock samples that refuse a process (and none that took it before) it reads
/// before it takes itself for refused: one such sample alone may be a hostile one.
pub const REFUSED_AFTER: u32 = 10;

/// Whether a process is refused by its swarm's world, from the clocks it reads: refused
/// once [`REFUSED_AFTER`] of them said so and none had taken it. The samples that refuse
/// it are not acted on.
#[derive(Debug, Default)]
pub struct Admission {
    taken: bool,
    refusals: u32,
}

impl Admission {
    /// Notes one sample's [`Standing`]: `Ok(true)` to act on it, `Ok(false)` to drop it,
    /// `Err` with the reason once the process is refused. A refusing sample of the phase
    /// `OVER` refuses at once a process never taken: the run it might have joined is over.
    pub fn note_phase(&mut self, standing: Standing, phase: Phase) -> Result<bool, String> {
        match standing {
            Standing::Refused(why) if !self.taken && phase == Phase::Over => Err(why),
            standing => self.note(standing),
        }
    }

    /// [`Admission::note_phase`] of a sample of any phase but `OVER`.
    pub fn note(&mut self, standing: Standing) -> Result<bool, String> {
        match standing {
            Standing::Taken => {
                self.taken = true;
                Ok(true)
            }
            Standing::Unnamed => Ok(true),
            Standing::Refused(_) if self.taken => Ok(false),
            Standing::Refused(why) => {
                self.refusals += 1;
                if self.refusals >= REFUSED_AFTER {
                    Err(why)
                } else {
                    Ok(false)
                }
            }
        }
    }
}

/// The [`Standing`] a clock of header `h` gives a process that loaded a scenario of
/// digest `digest` in swarm `swarm` (named in the words), before its own part is looked at.
pub fn scenario_standing(h: &ClockHeader, digest: u64, swarm: &str) -> Option<Standing> {
    (h.digest != digest).then(|| {
        Standing::Refused(format!(
            "swarm {swarm} runs another scenario than this process loaded (digest {:016x}, \
             this process's {digest:016x}): every process of a swarm must load the scenario \
             it was started with (`swarm run` writes it to OUT/scenario.toml)",
            h.digest
        ))
    })
}

/// This process's id, read once.
fn own_pid() -> u32 {
    static PID: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    *PID.get_or_init(std::process::id)
}

/// Checks a clock sample against the team size; its phase, decoded.
pub fn check_clock(
    header: &ClockHeader,
    poses: &[RobotPose],
    team: usize,
) -> Result<Phase, Invalid> {
    if header.robots as usize != team {
        return Err(Invalid::Shape("number of poses"));
    }
    check_clock_form(header, poses)
}

/// Checks what a clock sample must be whatever its scenario: as many poses as it says, a
/// known phase (a kill's subject among them), finite poses; its phase, decoded. Only a
/// well-formed clock is looked at for its scenario ([`scenario_standing`]); one that is
/// not is dropped.
pub fn check_clock_form(header: &ClockHeader, poses: &[RobotPose]) -> Result<Phase, Invalid> {
    if header.robots as usize != poses.len() {
        return Err(Invalid::Shape("number of poses"));
    }
    if poses.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
        return Err(Invalid::NonFinite("pose"));
    }
    Ok(match header.phase {
        phase::POSES => Phase::Poses {
            full_states: header.flags & FULL_STATES != 0,
        },
        phase::STATES => Phase::States,
        phase::OVER => Phase::Over,
        phase::KILL if header.subject < header.robots => Phase::Kill {
            agent: header.subject as usize,
        },
        phase::KILL => return Err(Invalid::RobotOutOfRange(header.subject)),
        other => return Err(Invalid::UnknownKind(other)),
    })
}

/// Checks a report against the team size.
pub fn check_report(r: &Report, team: usize) -> Result<(), Invalid> {
    if r.robot != MONITOR && r.robot != STANDBY && r.robot != LAUNCHER && r.robot as usize >= team {
        return Err(Invalid::RobotOutOfRange(r.robot));
    }
    if !matches!(
        r.kind,
        report::HELLO
            | report::STATE
            | report::COMMAND
            | report::KILLED
            | report::GONE
            | report::SYNC
    ) {
        return Err(Invalid::UnknownKind(r.kind));
    }
    if !(r.velocity.iter().all(|v| v.is_finite()) && r.error.is_finite() && r.amount.is_finite()) {
        return Err(Invalid::NonFinite("report"));
    }
    if r.robot == LAUNCHER
        && matches!(r.kind, report::KILLED | report::GONE)
        && r.agent as usize >= team
    {
        return Err(Invalid::RobotOutOfRange(r.agent));
    }
    Ok(())
}

/// Checks a state sample's header and payload length against the scenario's shape (the
/// payload itself is checked by [`crate::delta::Delta::parse`]).
pub fn check_state(
    h: &StateHeader,
    words: usize,
    team: usize,
    tiles: usize,
) -> Result<(), Invalid> {
    if h.robot as usize >= team {
        return Err(Invalid::RobotOutOfRange(h.robot));
    }
    if h.team as usize != team || h.tiles_per_map as usize != tiles {
        return Err(Invalid::Shape("team or map shape"));
    }
    if words < team || words > crate::delta::max_words(team, tiles) {
        return Err(Invalid::Shape("state payload length"));
    }
    let numbers = [h.x, h.y]
        .into_iter()
        .chain(h.action)
        .chain(h.action_local)
        .chain(h.action_global)
        .chain(h.objective);
    if numbers.into_iter().any(|v| !v.is_finite()) {
        return Err(Invalid::NonFinite("state position, action or objective"));
    }
    Ok(())
}
