//! What the world hears: every report taken in, checked and decoded ([`Said`]), then acted
//! on by who sent it, in one exhaustive match per sender. Only the process the world took
//! for a robot, a referee's seat or the launcher speaks for it; the others are refused by
//! name once (another scenario, a second process for one part) or dropped.

use nalgebra::Vector2;
use protocol::messages::{LAUNCHER, MONITOR, STANDBY, agent_node};
use protocol::services::ReportSubscriber;
use protocol::{AgentSaid, LauncherSaid, NodeWatch, RefereeSaid, RefereeSeat, Report, Said};

use crate::roll::Roll;

/// The most processes the world remembers refusing (beyond, they are still ignored, since
/// only the processes it took are listened to, but no longer named).
const MAX_REFUSED: usize = 64;

/// Takes in every report waiting.
pub(crate) fn drain(reports: &ReportSubscriber, roll: &mut Roll) {
    let team = roll.team();
    while let Ok(Some(sample)) = reports.receive() {
        let r: Report = *sample.payload();
        let Ok(said) = r.said(team) else {
            roll.dropped += 1;
            continue;
        };
        if let Some(digest) = said.hello_digest()
            && digest != roll.digest
        {
            let why = format!(
                "{} (pid {}): it runs another scenario than the world's (digest {digest:016x}, \
                 the world's {:016x}; every process of a swarm must load the same scenario)",
                who(r.robot),
                r.pid,
                roll.digest
            );
            roll.refuse(r.pid, why);
            continue;
        }
        match said {
            Said::Referee(seat, said) => roll.hear_referee(seat, r.pid, said),
            Said::Launcher(said) => roll.hear_launcher(r.pid, said),
            Said::Agent(robot, said) => roll.hear_agent(robot, r.pid, said),
        }
    }
}

/// The sender of reports under robot id `robot`, in words.
pub(crate) fn who(robot: u32) -> String {
    match robot {
        MONITOR => "the monitor".into(),
        STANDBY => "the standby monitor".into(),
        LAUNCHER => "the launcher".into(),
        i => format!("agent {i}"),
    }
}

impl Roll {
    /// Refuses process `pid` for `why`: said once, by name, and ignored from then on.
    fn refuse(&mut self, pid: u32, why: String) {
        if !self.refused.contains(&pid) && self.refused.len() < MAX_REFUSED {
            self.refused.push(pid);
            tracing::warn!("refused {why}; the run goes on without it");
        }
    }

    /// A referee's report: its seat goes to the first process to say hello in it.
    fn hear_referee(&mut self, seat: RefereeSeat, pid: u32, said: RefereeSaid) {
        let k = seat.index();
        match (self.referee_pid[k], said) {
            (None, RefereeSaid::Hello { .. }) => self.referee_pid[k] = Some(pid),
            (Some(p), said) if p == pid => match said {
                RefereeSaid::Hello { .. } => {}
                RefereeSaid::Verdict { tick, complete, .. } => {
                    self.verdict[k] = Some((tick, complete));
                }
                // Bounded: a flood of requests cannot grow the world's memory.
                RefereeSaid::Sync { tick } if self.sync.len() < 1024 => {
                    self.sync.insert(tick);
                }
                RefereeSaid::Sync { .. } => self.dropped += 1,
            },
            (Some(p), RefereeSaid::Hello { .. }) => {
                let name = who([MONITOR, STANDBY][k]);
                let why = format!(
                    "a second {} (pid {pid}): {name} is pid {p}",
                    name.trim_start_matches("the ")
                );
                self.refuse(pid, why);
            }
            // Not the referee's process (a refused one, or one never heard).
            _ => self.dropped += 1,
        }
    }

    /// The launcher's report: the first process to say hello as the launcher is it.
    fn hear_launcher(&mut self, pid: u32, said: LauncherSaid) {
        match (self.launcher_pid, said) {
            (None, LauncherSaid::Hello { .. }) => self.launcher_pid = Some(pid),
            (Some(p), said) if p == pid => match said {
                LauncherSaid::Hello { .. } => {}
                LauncherSaid::Killed { tick, agent } => self.killed.push((tick, agent)),
                LauncherSaid::Gone { agent: i, .. } => {
                    // A process that ended before connecting: nobody waits for it.
                    self.hello[i] = true;
                    self.gone[i] = true;
                    if self.alive[i] {
                        self.alive[i] = false;
                        tracing::warn!(agent = i, "agent {i}'s process ended: its robot stops");
                    }
                    self.rejoining[i] = false;
                }
            },
            (Some(p), LauncherSaid::Hello { .. }) => {
                let why = format!("a second launcher (pid {pid}): the launcher is pid {p}");
                self.refuse(pid, why);
            }
            // Not the launcher's process.
            _ => self.dropped += 1,
        }
    }

    /// Robot `i`'s agent's report: only the process the world took for the robot speaks
    /// for it.
    fn hear_agent(&mut self, i: usize, pid: u32, said: AgentSaid) {
        match said {
            AgentSaid::Hello { .. } => self.hear_agent_hello(i, pid),
            _ if self.pid[i] != Some(pid) => self.dropped += 1,
            AgentSaid::StatePublished { tick } => self.state_tick[i] = Some(tick),
            AgentSaid::Command {
                tick,
                velocity: [x, y],
            } => self.command[i] = Some((tick, Vector2::new(x, y))),
        }
    }

    /// A hello for robot `i` from process `pid`.
    fn hear_agent_hello(&mut self, i: usize, pid: u32) {
        // A second process for a robot whose process is alive is refused; a process that
        // takes over a dead one's robot is not.
        let dead = self.gone[i]
            || (self.started && (!self.alive[i] || self.killed.iter().any(|(_, k)| *k == i)));
        match self.pid[i] {
            Some(p) if p != pid && !dead => {
                let why = format!(
                    "a second agent process for robot {i} (pid {pid}): robot {i}'s is pid {p} \
                     (each --id may run once)"
                );
                self.refuse(pid, why);
                return;
            }
            Some(p) if p == pid => {}
            _ => {
                // Another process takes the robot: it is the one to watch.
                self.pid[i] = Some(pid);
                self.watch[i] = NodeWatch::new(&agent_node(i));
            }
        }
        self.hello[i] = true;
        if self.started && !self.alive[i] {
            self.rejoining[i] = true;
        }
    }
}
