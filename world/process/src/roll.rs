//! What the world knows of every process of its run: each robot's agent, the referees, the
//! launcher; what each said last, and the lock step's own figures.

use std::collections::BTreeSet;
use std::time::Duration;

use nalgebra::Vector2;
use protocol::NodeWatch;
use protocol::messages::{REFEREE_NODES, agent_node};

/// The world's roll of its run.
pub(crate) struct Roll {
    pub(crate) alive: Vec<bool>,
    pub(crate) hello: Vec<bool>,
    pub(crate) state_tick: Vec<Option<u64>>,
    pub(crate) command: Vec<Option<(u64, Vector2<f64>)>>,
    /// Per referee (the monitor, its standby): the process it said hello from (the first
    /// one to; any other is refused), its last verdict, and whether it still takes part (it
    /// said hello at the start and its process is alive).
    pub(crate) referee_pid: [Option<u32>; 2],
    pub(crate) verdict: [Option<(u64, bool)>; 2],
    pub(crate) referee_live: [bool; 2],
    /// Ticks at which a monitor asked for whole collections (`report::SYNC`).
    pub(crate) sync: BTreeSet<u64>,
    /// The launcher's process (the first to say hello as the launcher).
    pub(crate) launcher_pid: Option<u32>,
    /// The launcher killed these agents at these ticks.
    pub(crate) killed: Vec<(u64, usize)>,
    /// Started (again) after the start of the run: alive from the next tick.
    pub(crate) rejoining: Vec<bool>,
    /// The launcher saw these agents' processes end.
    pub(crate) gone: Vec<bool>,
    pub(crate) started: bool,
    pub(crate) dropped: u64,
    /// The longest wait of one lock-step phase after start-up: (duration, tick).
    pub(crate) longest_wait: (Duration, u64),
    /// Time spent waiting in each lock-step phase after start-up: for the states, the
    /// commands, and the referees' verdicts once every command was in.
    pub(crate) phase_wait: [Duration; 3],
    pub(crate) last_tick: u64,
    /// The digest of the world's scenario, which every hello must carry.
    pub(crate) digest: u64,
    /// The process id each robot's agent said hello from.
    pub(crate) pid: Vec<Option<u32>>,
    /// Each robot's agent process and the referees', watched for their end (found in a
    /// listing once, then a pidfd each: `protocol::NodeWatch`).
    pub(crate) watch: Vec<NodeWatch>,
    pub(crate) referee_watch: [NodeWatch; 2],
    /// Processes refused (another scenario, a second process for one robot or one
    /// referee's part), said once each and then ignored: a process that does not belong to
    /// the run never ends it nor changes it. Bounded, as the reports dropped are.
    pub(crate) refused: Vec<u32>,
}

impl Roll {
    /// The roll of a team of `team` before anybody said hello, for a scenario of `digest`.
    pub(crate) fn new(team: usize, digest: u64) -> Roll {
        Roll {
            alive: vec![false; team],
            hello: vec![false; team],
            state_tick: vec![None; team],
            command: vec![None; team],
            referee_pid: [None; 2],
            verdict: [None; 2],
            referee_live: [false; 2],
            sync: BTreeSet::new(),
            launcher_pid: None,
            killed: Vec::new(),
            rejoining: vec![false; team],
            gone: vec![false; team],
            started: false,
            dropped: 0,
            longest_wait: (Duration::ZERO, 0),
            phase_wait: [Duration::ZERO; 3],
            last_tick: 0,
            digest,
            pid: vec![None; team],
            watch: (0..team).map(|i| NodeWatch::new(&agent_node(i))).collect(),
            referee_watch: REFEREE_NODES.map(NodeWatch::new),
            refused: Vec::new(),
        }
    }

    pub(crate) fn team(&self) -> usize {
        self.alive.len()
    }

    /// Whether every referee that takes part has given its verdict on `tick` (true without
    /// referees).
    pub(crate) fn verdicts_in(&self, tick: u64) -> bool {
        (0..2).all(|k| !self.referee_live[k] || self.verdict[k].is_some_and(|v| v.0 == tick))
    }

    /// Marks dead every live agent that `missed` its `what` at `tick`.
    pub(crate) fn mark_dead(
        &mut self,
        tick: u64,
        missed: impl Fn(&Roll, usize) -> bool,
        what: &str,
    ) {
        for i in 0..self.team() {
            if self.alive[i] && missed(self, i) {
                self.alive[i] = false;
                tracing::warn!(
                    tick,
                    agent = i,
                    "agent {i} missed its {what} deadline at tick {tick}: its robot stops"
                );
            }
        }
    }
}
