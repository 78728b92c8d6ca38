//! One robot's decision making: its memory of maps, its objective selector and its control
//! law, and the meeting rule by which it shares maps with peers. The same code runs in the
//! in-process simulator and in an agent process.

use nalgebra::Vector2;

use crate::actuator::{Actuator, ActuatorModel, PolynomialActuator};
use crate::controller::{Action, ControlGains, control, local_terms};
use crate::domain::Domain;
use crate::grid::CellSet;
use crate::jam::JamWatch;
use crate::map_memory::{LackSource, LackSources, MapMemory};
use crate::meeting::{Exchange, Meeting, MeetingReport, PeerMaps, PeerState, within_range};
use crate::navigation::Navigator;
use crate::objective::{
    ConflictExclusion, ConflictMemory, NearestTarget, Objective, ObjectiveSelector, Reselect,
    StrategyKind, yields_to,
};
use crate::sweep::{LanePlan, SweepParams, Sweeper};
use std::sync::Arc;

/// Everything that fixes how one robot behaves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentParams {
    pub actuator: ActuatorModel,
    pub gains: ControlGains,
    pub strategy: StrategyKind,
    pub exclusion: ConflictExclusion,
    /// `r_max` of (22).
    pub r_max: f64,
    /// Where each term reads `Υ_i` from.
    pub lack_source: LackSources,
    /// When the nearest baseline chooses its cell.
    pub nearest_reselect: Reselect,
    /// What the nearest baseline heads for.
    pub nearest_target: NearestTarget,
    /// `r_c`, the communication radius.
    pub comm_radius: f64,
    pub meeting: Meeting,
    /// When the states sent reach the peers that meet them.
    pub exchange: Exchange,
    /// How long a cell yielded in a conflict stays barred.
    pub conflict_memory: ConflictMemory,
    /// The sweep strategy's plan parameters (read only by it).
    pub sweep: SweepParams,
}

impl AgentParams {
    /// The paper's robot (Section IV) in a domain of `size`, under this implementation's
    /// default reading of it: a polynomial actuator (1) of range `R = 10`, the most action
    /// 5 and full action within half the range; `β = 0.5` and speed `k_i = 1` in (10)(11)
    /// with the `tanh` global gain (23); the hierarchical strategy with its conflict rule
    /// over cells; `r_max` of (22) half the domain's diagonal; the gradient (8) of the
    /// robot's own map, the rest of its memory; the nearest baseline heading for the
    /// nearest point; `r_c = 20`; maps met while in range at the same tick; ticks of 0.2
    /// (the sweep's) for robots of radius 0.5. The default scenario's robots are these
    /// (tested in `scenario`).
    pub fn paper(size: Vector2<f64>) -> AgentParams {
        let actuator = ActuatorModel::Polynomial(PolynomialActuator {
            max_action: 5.0,
            full_action_fraction: 0.5,
            range: 10.0,
        });
        AgentParams {
            actuator,
            gains: ControlGains {
                beta: 0.5,
                max_speed: 1.0,
                global_gain: crate::controller::GlobalGain::Tanh,
            },
            strategy: StrategyKind::Hierarchical,
            exclusion: ConflictExclusion::Cell,
            r_max: size.norm() / 2.0,
            lack_source: LackSources {
                gradient: LackSource::Own,
                local_error: LackSource::Memory,
                objective: LackSource::Memory,
            },
            nearest_reselect: Reselect::WhenCovered,
            nearest_target: NearestTarget::Point,
            comm_radius: 20.0,
            meeting: Meeting::WhileInRange,
            exchange: Exchange::SameTick,
            conflict_memory: ConflictMemory::OneSelection,
            sweep: SweepParams::new(actuator, 1.0, 0.5, 0.2),
        }
    }
}

/// One robot: memory, objective selector, control law and position.
#[derive(Clone, Debug)]
pub struct Agent {
    id: usize,
    params: AgentParams,
    memory: MapMemory,
    selector: ObjectiveSelector,
    position: Vector2<f64>,
    /// The position at the start of the last tick (none at the first).
    last_position: Option<Vector2<f64>>,
    objective: Option<Objective>,
    in_range: Vec<bool>,
    navigator: Navigator,
    /// The sweep strategy's lane follower (that strategy only; its selector then stays
    /// idle and names no cell to the peers' conflict rule).
    sweeper: Option<Sweeper>,
    /// Whether the robot is held in place by another (`crate::jam`).
    jam: JamWatch,
}

impl Agent {
    /// Robot `id` of a team of `team`, at `start`, knowing nothing yet.
    pub fn new(
        domain: &Domain,
        team: usize,
        id: usize,
        start: Vector2<f64>,
        params: AgentParams,
    ) -> Agent {
        let sweeper = (params.strategy == StrategyKind::Sweep).then(|| {
            let plan = LanePlan::new(domain, team, &params.sweep);
            Sweeper::new(Arc::new(plan), params.sweep, id)
        });
        Agent {
            id,
            sweeper,
            memory: MapMemory::new(domain, team, id, params.lack_source),
            selector: ObjectiveSelector::new(params.strategy, params.exclusion, params.r_max)
                .remembering(params.conflict_memory)
                .reselecting(params.nearest_reselect)
                .aiming_at(params.nearest_target),
            params,
            position: start,
            last_position: None,
            objective: None,
            in_range: vec![false; team],
            navigator: Navigator::new(),
            jam: JamWatch::default(),
        }
    }

    pub fn id(&self) -> usize {
        self.id
    }
    pub fn position(&self) -> Vector2<f64> {
        self.position
    }
    pub fn params(&self) -> &AgentParams {
        &self.params
    }
    pub fn memory(&self) -> &MapMemory {
        &self.memory
    }
    pub fn memory_mut(&mut self) -> &mut MapMemory {
        &mut self.memory
    }
    pub fn selector(&self) -> &ObjectiveSelector {
        &self.selector
    }
    /// The objective chosen at the last [`Agent::act`].
    pub fn objective(&self) -> Option<Objective> {
        self.objective
    }

    /// What this robot tells the peers it meets.
    pub fn peer_state(&self) -> PeerState {
        PeerState {
            id: self.id,
            position: self.position,
            objective_cell: self.selector.current_cell(),
        }
    }

    /// The meeting of Sections II and IV, the only place it is composed. `peers` are the
    /// other robots' states as sent (the robot itself is skipped) and `maps` their
    /// collections as they sent them: at the start of this tick, or of the last under
    /// [`Exchange::NextTick`], where this robot is then taken to be where it was at the
    /// last tick (and meets nobody at its first). Those within `r_c` are met, according
    /// to [`Meeting`]. Of each robot's map the newest copy among the peers met is kept
    /// (Section II, [`MapMemory::take_newest`]), and if a met peer heads for the same
    /// last-level cell and is nearer to it, this robot yields the cell and selects again
    /// from level 1 (Section IV).
    ///
    /// Only what is passed in is read, so the outcome depends on the states sent alone,
    /// not on the order in which robots meet.
    pub fn meet(
        &mut self,
        domain: &Domain,
        peers: &[PeerState],
        maps: &dyn PeerMaps,
    ) -> MeetingReport {
        let Some(at) = self.meeting_position() else {
            return MeetingReport::default();
        };
        let met = self.contacts(at, peers);
        let ids: Vec<usize> = met.iter().map(|&k| peers[k].id).collect();
        let taken = self.memory.take_newest(maps, &ids);
        let yielded = self.resolve_conflicts(domain, at, peers, &met);
        MeetingReport {
            met: met.len(),
            taken,
            yielded,
        }
    }

    /// Where this robot was when the states it meets were sent (see [`Exchange`]): here,
    /// or at the start of the last tick (nowhere before its first tick).
    pub fn meeting_position(&self) -> Option<Vector2<f64>> {
        match self.params.exchange {
            Exchange::SameTick => Some(self.position),
            Exchange::NextTick => self.last_position,
        }
    }

    /// Which of `peers` this robot, at `at`, meets (as indices into `peers`). It
    /// remembers who was in range, for [`Meeting::OnEntry`].
    fn contacts(&mut self, at: Vector2<f64>, peers: &[PeerState]) -> Vec<usize> {
        let team = self.in_range.len();
        let mut met = Vec::new();
        for (k, peer) in peers.iter().enumerate() {
            if peer.id == self.id || peer.id >= team {
                continue;
            }
            let within = within_range(at, peer.position, self.params.comm_radius);
            let entered = within && !self.in_range[peer.id];
            self.in_range[peer.id] = within;
            let meets = match self.params.meeting {
                Meeting::WhileInRange => within,
                Meeting::OnEntry => entered,
            };
            if meets {
                met.push(k);
            }
        }
        met
    }

    /// The conflict rule of Section IV: if a met peer (`met` indexes `peers`) heads for
    /// this robot's last-level cell and is nearer to it than this robot, at `at`, this
    /// robot yields the cell. Returns whether it yielded.
    fn resolve_conflicts(
        &mut self,
        domain: &Domain,
        at: Vector2<f64>,
        peers: &[PeerState],
        met: &[usize],
    ) -> bool {
        let Some(cell) = self.selector.current_cell() else {
            return false;
        };
        let centre = domain.hierarchy().centre(cell);
        let nav = &mut self.navigator;
        let mine = nav.distance(domain, at, centre);
        let yielded = met.iter().map(|&k| &peers[k]).any(|peer| {
            peer.objective_cell == Some(cell)
                && yields_to(
                    (self.id, mine),
                    (peer.id, nav.distance(domain, peer.position, centre)),
                )
        });
        if yielded {
            self.selector.yield_cell(domain);
        }
        yielded
    }

    /// Chooses the objective and computes the action of this tick, eqs. (5)-(11), (22).
    /// What it reads of the memory is first brought up to date with the maps written
    /// since ([`crate::MapMemory::settle`]).
    pub fn act(&mut self, domain: &Domain) -> Action {
        // The local terms read the disc of radius R around the robot; the objective
        // settles the cells it reads itself.
        let near = domain.grid().rect_around_segment(
            self.position,
            self.position,
            self.params.actuator.range(),
        );
        self.memory.settle(domain, &near);
        let action = if let Some(sweeper) = &mut self.sweeper {
            let terms = local_terms(domain, &self.memory, &self.params.actuator, self.position);
            self.objective = None;
            sweeper.act(
                domain,
                &mut self.memory,
                &mut self.navigator,
                self.position,
                self.params.gains.max_speed,
                self.params.actuator.action(0.0),
                &terms,
            )
        } else {
            self.objective = self.selector.objective(
                domain,
                &mut self.memory,
                &mut self.navigator,
                self.position,
            );
            let terms = local_terms(domain, &self.memory, &self.params.actuator, self.position);
            let heading =
                self.navigator
                    .heading(domain, self.position, self.objective.map(|o| o.point));
            control(
                &self.params.gains,
                &terms,
                heading,
                self.params.actuator.range(),
            )
        };
        self.jam.steer(action, self.params.gains.max_speed)
    }

    /// The robot moved to `to` without its coverage being recorded: a restarted robot that
    /// has not recovered its own map yet must not publish a fresh one, or its peers would
    /// replace the old map with it and coverage done before the restart would be lost.
    pub fn move_without_covering(&mut self, to: Vector2<f64>, dt: f64) {
        self.last_position = Some(self.position);
        self.position = to;
        self.jam.moved(to, dt);
    }

    /// The robot moved to `to` during the tick: integrate its own coverage (1) along the
    /// way and label its map `label`. Returns the cells that may have changed.
    pub fn advance(
        &mut self,
        domain: &Domain,
        to: Vector2<f64>,
        dt: f64,
        samples: u32,
        label: u64,
    ) -> CellSet {
        let from = self.position;
        self.last_position = Some(from);
        self.position = to;
        self.jam.moved(to, dt);
        self.memory
            .integrate_own(domain, &self.params.actuator, from, to, dt, samples, label)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::meeting::HeldMaps;
    use crate::test_support::domain;

    fn params(meeting: Meeting) -> AgentParams {
        AgentParams {
            meeting,
            ..AgentParams::paper(Vector2::new(100.0, 100.0))
        }
    }

    /// Both robots act once (so each has an objective), then they meet.
    fn pair(d: &Domain, a: Vector2<f64>, b: Vector2<f64>, meeting: Meeting) -> (Agent, Agent) {
        let mut x = Agent::new(d, 2, 0, a, params(meeting));
        let mut y = Agent::new(d, 2, 1, b, params(meeting));
        x.act(d);
        y.act(d);
        (x, y)
    }

    fn meet_both(d: &Domain, x: &mut Agent, y: &mut Agent) -> (MeetingReport, MeetingReport) {
        let (sx, sy) = (x.clone(), y.clone());
        let states = [sx.peer_state(), sy.peer_state()];
        let maps = HeldMaps(vec![Some(sx.memory().maps()), Some(sy.memory().maps())]);
        let rx = x.meet(d, &states, &maps);
        let ry = y.meet(d, &states, &maps);
        (rx, ry)
    }

    #[test]
    fn of_two_robots_sharing_a_cell_the_farther_yields_and_picks_another() {
        let d = domain();
        // Both in last-level cell (0, 0) (12.5 wide); robot 1 is nearer to its centre.
        let (mut x, mut y) = pair(
            &d,
            Vector2::new(2.0, 2.0),
            Vector2::new(6.0, 6.0),
            Meeting::WhileInRange,
        );
        let shared = x.selector().current_cell().unwrap();
        assert_eq!(Some(shared), y.selector().current_cell());
        let (rx, ry) = meet_both(&d, &mut x, &mut y);
        assert!(rx.yielded && !ry.yielded);
        x.act(&d);
        y.act(&d);
        assert_ne!(x.selector().current_cell(), Some(shared));
        assert_eq!(y.selector().current_cell(), Some(shared));
        assert_eq!(x.selector().yields(), 1);
    }

    #[test]
    fn robots_out_of_range_neither_share_nor_conflict() {
        let d = domain();
        let (mut x, mut y) = pair(
            &d,
            Vector2::new(2.0, 2.0),
            Vector2::new(2.0, 30.0),
            Meeting::WhileInRange,
        );
        // Not the same cell here, but also not in range: nothing is read.
        x.advance(&d, Vector2::new(2.5, 2.0), 1.0, 1, 1);
        let (rx, ry) = meet_both(&d, &mut x, &mut y);
        assert_eq!((rx.met, ry.met), (0, 0));
        assert_eq!(y.memory().maps()[0].label(), 0);
    }

    #[test]
    fn at_the_next_tick_robots_meet_what_was_sent_a_tick_before_where_it_was_sent() {
        let d = domain();
        let team = |exchange| {
            let p = AgentParams {
                exchange,
                ..params(Meeting::WhileInRange)
            };
            vec![
                Agent::new(&d, 2, 0, Vector2::new(10.0, 10.0), p),
                Agent::new(&d, 2, 1, Vector2::new(25.0, 10.0), p),
            ]
        };
        let alive = [true, true];
        let (mut same, mut next) = (team(Exchange::SameTick), team(Exchange::NextTick));
        let mut same_meeting = crate::TeamMeeting::new(Exchange::SameTick);
        let mut next_meeting = crate::TeamMeeting::new(Exchange::NextTick);
        // Tick 1: in range (15 apart). Robot 0 covers and labels its map 1.
        for agents in [&mut same, &mut next] {
            agents[0].advance(&d, Vector2::new(10.0, 10.0), 1.0, 1, 1);
            agents[1].move_without_covering(Vector2::new(25.0, 10.0), 0.2);
        }
        let s = same_meeting.meet(&d, &mut same, &alive);
        let n = next_meeting.meet(&d, &mut next, &alive);
        assert_eq!(
            (s[1].met, n[1].met),
            (1, 0),
            "nobody meets at the first tick"
        );
        assert_eq!(same[1].memory().maps()[0].label(), 1);
        assert_eq!(next[1].memory().maps()[0].label(), 0);
        // Tick 2: robot 1 has gone out of range (35 apart), robot 0 labels its map 2.
        for agents in [&mut same, &mut next] {
            agents[0].advance(&d, Vector2::new(10.0, 10.0), 1.0, 1, 2);
            agents[1].move_without_covering(Vector2::new(45.0, 10.0), 0.2);
        }
        let s = same_meeting.meet(&d, &mut same, &alive);
        let n = next_meeting.meet(&d, &mut next, &alive);
        assert_eq!(s[1].met, 0, "out of range now");
        assert_eq!(same[1].memory().maps()[0].label(), 1);
        assert_eq!(n[1].met, 1, "in range where the states were sent");
        assert_eq!(
            next[1].memory().maps()[0].label(),
            1,
            "the copy sent at tick 1, not robot 0's map of now"
        );
        assert_eq!(next[1].memory().maps()[0], same[1].memory().maps()[0]);
        // A robot that has died since it sent is not read.
        let mut next_meeting = crate::TeamMeeting::new(Exchange::NextTick);
        let mut next = team(Exchange::NextTick);
        next[0].advance(&d, Vector2::new(10.0, 10.0), 1.0, 1, 1);
        next_meeting.meet(&d, &mut next, &alive);
        let n = next_meeting.meet(&d, &mut next, &[false, true]);
        assert_eq!((n[1].met, next[1].memory().maps()[0].label()), (0, 0));
    }

    #[test]
    fn on_entry_robots_share_only_when_they_come_into_range() {
        let d = domain();
        let (mut x, mut y) = pair(
            &d,
            Vector2::new(10.0, 10.0),
            Vector2::new(20.0, 10.0),
            Meeting::OnEntry,
        );
        x.advance(&d, Vector2::new(10.0, 10.0), 1.0, 1, 1);
        let (rx, _) = meet_both(&d, &mut x, &mut y);
        assert_eq!(rx.met, 1);
        assert_eq!(y.memory().maps()[0].label(), 1);
        x.advance(&d, Vector2::new(10.0, 10.0), 1.0, 1, 2);
        let (rx, _) = meet_both(&d, &mut x, &mut y);
        assert_eq!(rx.met, 0, "still in range: no new meeting");
        assert_eq!(y.memory().maps()[0].label(), 1);

        let (mut x, mut y) = pair(
            &d,
            Vector2::new(10.0, 10.0),
            Vector2::new(20.0, 10.0),
            Meeting::WhileInRange,
        );
        for k in 1..=2 {
            x.advance(&d, Vector2::new(10.0, 10.0), 1.0, 1, k);
            meet_both(&d, &mut x, &mut y);
            assert_eq!(
                y.memory().maps()[0].label(),
                k,
                "shared at every tick in range"
            );
        }
    }
}
