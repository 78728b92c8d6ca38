//! What a [`Report`] says, decoded once it has passed its checks: who sent it and, for that
//! sender, one of the kinds it may send with that kind's own data. The world handles
//! reports as exhaustive matches over these types; a report whose sender may not send its
//! kind (an agent's verdict, a referee's kill) is refused here, not by a catch-all there.

use crate::messages::{Invalid, LAUNCHER, MONITOR, Report, STANDBY, check_report, report};

/// Which of the two referees' seats a referee report comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefereeSeat {
    /// The referee monitor ([`MONITOR`]).
    Referee,
    /// Its standby ([`STANDBY`]), which takes over if the referee dies.
    Standby,
}

impl RefereeSeat {
    /// 0 for the referee, 1 for its standby (as in `ClockHeader::referee_pids`).
    pub fn index(self) -> usize {
        match self {
            RefereeSeat::Referee => 0,
            RefereeSeat::Standby => 1,
        }
    }
}

/// What an agent reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AgentSaid {
    /// Connected and ready, for a scenario of this digest.
    Hello { digest: u64 },
    /// Its state of `tick` is published.
    StatePublished { tick: u64 },
    /// Its velocity command `u_i` (11) for `tick`.
    Command { tick: u64, velocity: [f64; 2] },
}

/// What a referee (or its standby) reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RefereeSaid {
    /// Connected and ready, for a scenario of this digest.
    Hello { digest: u64 },
    /// Its verdict on `tick`: `e_Dx` (4) after it, and whether coverage is complete.
    Verdict {
        tick: u64,
        error: f64,
        complete: bool,
    },
    /// It asks for every agent's whole collection in their states of `tick`.
    Sync { tick: u64 },
}

/// What the launcher reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LauncherSaid {
    /// Connected, for a scenario of this digest.
    Hello { digest: u64 },
    /// It killed `agent` as the `KILL` phase of `tick` asked.
    Killed { tick: u64, agent: usize },
    /// It saw `agent`'s process end (at any time, even before it connected).
    Gone { tick: u64, agent: usize },
}

/// A checked report: who sent it and what it says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Said {
    Agent(usize, AgentSaid),
    Referee(RefereeSeat, RefereeSaid),
    Launcher(LauncherSaid),
}

impl Said {
    /// The digest of the sender's scenario, if this is a hello.
    pub fn hello_digest(&self) -> Option<u64> {
        match *self {
            Said::Agent(_, AgentSaid::Hello { digest })
            | Said::Referee(_, RefereeSaid::Hello { digest })
            | Said::Launcher(LauncherSaid::Hello { digest }) => Some(digest),
            _ => None,
        }
    }
}

impl Report {
    /// What this report says, for a team of `team` robots: [`check_report`] passed, and its
    /// kind one its sender may send; an error naming what is wrong otherwise.
    pub fn said(&self, team: usize) -> Result<Said, Invalid> {
        check_report(self, team)?;
        let (tick, digest) = (self.tick, self.digest);
        let refused = Err(Invalid::NotFromSender {
            kind: self.kind,
            sender: self.robot,
        });
        Ok(match self.robot {
            MONITOR | STANDBY => {
                let seat = if self.robot == MONITOR {
                    RefereeSeat::Referee
                } else {
                    RefereeSeat::Standby
                };
                Said::Referee(
                    seat,
                    match self.kind {
                        report::HELLO => RefereeSaid::Hello { digest },
                        report::COMMAND => RefereeSaid::Verdict {
                            tick,
                            error: self.error,
                            complete: self.complete != 0,
                        },
                        report::SYNC => RefereeSaid::Sync { tick },
                        _ => return refused,
                    },
                )
            }
            LAUNCHER => {
                // `check_report` keeps `agent` within the team for these kinds.
                let agent = self.agent as usize;
                Said::Launcher(match self.kind {
                    report::HELLO => LauncherSaid::Hello { digest },
                    report::KILLED => LauncherSaid::Killed { tick, agent },
                    report::GONE => LauncherSaid::Gone { tick, agent },
                    _ => return refused,
                })
            }
            robot => Said::Agent(
                robot as usize,
                match self.kind {
                    report::HELLO => AgentSaid::Hello { digest },
                    report::STATE => AgentSaid::StatePublished { tick },
                    report::COMMAND => AgentSaid::Command {
                        tick,
                        velocity: self.velocity,
                    },
                    _ => return refused,
                },
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_sender_says_only_its_own_kinds() {
        let team = 4;
        let said = |robot, kind| Report::new(robot, kind, 7).said(team);
        assert_eq!(
            said(2, report::STATE),
            Ok(Said::Agent(2, AgentSaid::StatePublished { tick: 7 }))
        );
        assert_eq!(
            Report::command(1, 7, [0.5, -0.25]).said(team),
            Ok(Said::Agent(
                1,
                AgentSaid::Command {
                    tick: 7,
                    velocity: [0.5, -0.25]
                }
            ))
        );
        assert_eq!(
            Report::verdict(STANDBY, 7, 0.5, true).said(team),
            Ok(Said::Referee(
                RefereeSeat::Standby,
                RefereeSaid::Verdict {
                    tick: 7,
                    error: 0.5,
                    complete: true
                }
            ))
        );
        assert_eq!(
            Report::fault(report::GONE, 7, 3).said(team),
            Ok(Said::Launcher(LauncherSaid::Gone { tick: 7, agent: 3 }))
        );
        assert_eq!(
            Report::hello(MONITOR, 99)
                .said(team)
                .unwrap()
                .hello_digest(),
            Some(99)
        );
        // Once caught by a catch-all: an agent's KILLED or SYNC was taken for a command.
        for (robot, kind) in [
            (0, report::KILLED),
            (0, report::GONE),
            (0, report::SYNC),
            (MONITOR, report::STATE),
            (MONITOR, report::KILLED),
            (LAUNCHER, report::COMMAND),
            (LAUNCHER, report::SYNC),
        ] {
            assert_eq!(
                said(robot, kind),
                Err(Invalid::NotFromSender {
                    kind,
                    sender: robot
                }),
                "{robot} {kind}"
            );
        }
        assert_eq!(said(4, report::STATE), Err(Invalid::RobotOutOfRange(4)));
    }
}
