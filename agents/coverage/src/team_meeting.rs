//! A team held in one process meets (the simulator's stage 1): every live robot runs
//! [`Agent::meet`] against the others' maps as they were at the start of the tick
//! ([`meet_team`], [`TeamMeeting`]). The rules of a meeting are [`crate::meeting`]'s; a
//! process swarm meets the same way through `protocol::delta::PeerDeltas`.

use crate::agent::Agent;
use crate::coverage_map::CoverageMap;
use crate::domain::Domain;
use crate::meeting::{Exchange, MeetingReport, PeerMaps, PeerState, raise_to, within_range};

/// Every live robot of a team held in one process meets the live peers in range, by
/// [`Agent::meet`], each reading the others' maps as they were at the start of the tick
/// (so the outcome does not depend on the order robots are visited). Dead robots neither
/// read nor are read. Returns each robot's report (the default for dead ones).
pub fn meet_team(domain: &Domain, agents: &mut [Agent], alive: &[bool]) -> Vec<MeetingReport> {
    let peers: Vec<PeerState> = agents
        .iter()
        .filter(|a| alive[a.id()])
        .map(Agent::peer_state)
        .collect();
    let start = StartOfTick::new(agents, alive, true);
    (0..agents.len())
        .map(|i| {
            if !alive[i] {
                return MeetingReport::default();
            }
            let (before, rest) = agents.split_at_mut(i);
            let (me, after) = rest.split_first_mut().expect("i < agents.len()");
            let view = TeamView {
                start: &start,
                before,
                after,
            };
            me.meet(domain, &peers, &view)
        })
        .collect()
}

/// The meeting stage of a team held in one process, under either [`Exchange`]: at the
/// same tick it is [`meet_team`]; at the next tick each robot meets the states the team
/// sent at the last tick (`SentStates`, taken at the start of each tick, before the
/// meeting).
#[derive(Clone, Debug)]
pub struct TeamMeeting {
    exchange: Exchange,
    sent: Option<SentStates>,
}

impl TeamMeeting {
    pub fn new(exchange: Exchange) -> TeamMeeting {
        TeamMeeting {
            exchange,
            sent: None,
        }
    }

    /// Every live robot meets its live peers in range (see [`Exchange`]). Dead robots
    /// neither read nor are read, whenever their states were sent. Returns each robot's
    /// report (the default for dead ones).
    pub fn meet(
        &mut self,
        domain: &Domain,
        agents: &mut [Agent],
        alive: &[bool],
    ) -> Vec<MeetingReport> {
        match self.exchange {
            Exchange::SameTick => meet_team(domain, agents, alive),
            Exchange::NextTick => {
                let now = SentStates::of(agents, alive);
                match self.sent.replace(now) {
                    None => vec![MeetingReport::default(); agents.len()],
                    Some(sent) => {
                        let peers: Vec<PeerState> =
                            sent.peers.iter().filter(|p| alive[p.id]).copied().collect();
                        // Every copy is set aside: no robot's map is read where it is held.
                        let maps = TeamView {
                            start: &sent.start,
                            before: &[],
                            after: &[],
                        };
                        agents
                            .iter_mut()
                            .zip(alive)
                            .map(|(a, &live)| {
                                if live {
                                    a.meet(domain, &peers, &maps)
                                } else {
                                    MeetingReport::default()
                                }
                            })
                            .collect()
                    }
                }
            }
        }
    }
}

/// What a team's live robots sent at one tick: their states, and of their collections as
/// they were at the start of it every copy a live robot in range may take (robots that
/// die before the next tick neither read nor are read, so these are all it can need).
#[derive(Clone, Debug)]
struct SentStates {
    peers: Vec<PeerState>,
    start: StartOfTick,
}

impl SentStates {
    fn of(agents: &[Agent], alive: &[bool]) -> SentStates {
        SentStates {
            peers: agents
                .iter()
                .filter(|a| alive[a.id()])
                .map(Agent::peer_state)
                .collect(),
            start: StartOfTick::new(agents, alive, false),
        }
    }
}

/// The labels of every live robot's copies at the start of a tick, and the copies that the
/// meeting may replace before a peer reads them, set aside. A copy is read where it is held
/// when it cannot change during the meeting: the owner's own map, unless a live peer holds
/// a newer copy of it (a robot that lost its map). Copies of one map with one label are
/// equal (they are snapshots of one history), so one is set aside per label, and only a
/// label that some live robot within range of a holder lacks (no other can be taken).
#[derive(Clone, Debug)]
struct StartOfTick {
    team: usize,
    /// `[holder * team + m]`; 0 for dead holders (they are not read).
    labels: Vec<u64>,
    /// Per map: the owner's copy stays as it is during the meeting; its label.
    owner_copy: Vec<Option<u64>>,
    /// `(m, label, copy)`, sorted.
    set_aside: Vec<(usize, u64, CoverageMap)>,
}

impl StartOfTick {
    /// `owners_in_place`: the owners' copies are read where they are held (the meeting
    /// of this tick); otherwise they are set aside too (states read a tick later, when
    /// the owners have written their maps since).
    fn new(agents: &[Agent], alive: &[bool], owners_in_place: bool) -> StartOfTick {
        let team = agents.len();
        let mut labels = vec![0; team * team];
        for (h, a) in agents.iter().enumerate().filter(|(h, _)| alive[*h]) {
            for (m, map) in a.memory().maps().iter().enumerate() {
                labels[h * team + m] = map.label();
            }
        }
        let owner_copy: Vec<Option<u64>> = (0..team)
            .map(|m| {
                let own = agents[m].memory().maps()[m].label();
                let stays = (0..team).all(|h| labels[h * team + m] <= own);
                (owners_in_place && stays).then_some(own)
            })
            .collect();
        // `(m, label, holder)` of every copy a live robot in range of its holder may take.
        let mut wanted = Vec::new();
        for (i, reader) in agents.iter().enumerate().filter(|(i, _)| alive[*i]) {
            let r_c = reader.params().comm_radius;
            for (h, holder) in agents.iter().enumerate() {
                if h == i || !alive[h] || !within_range(reader.position(), holder.position(), r_c) {
                    continue;
                }
                for m in 0..team {
                    let l = labels[h * team + m];
                    if l > labels[i * team + m] && owner_copy[m] != Some(l) {
                        wanted.push((m, l, h));
                    }
                }
            }
        }
        wanted.sort_unstable();
        wanted.dedup_by_key(|(m, l, _)| (*m, *l));
        let set_aside = wanted
            .into_iter()
            .map(|(m, l, h)| (m, l, agents[h].memory().maps()[m].clone()))
            .collect();
        StartOfTick {
            team,
            labels,
            owner_copy,
            set_aside,
        }
    }
}

/// One robot's view of [`StartOfTick`]: the other robots (`before` it and `after` it).
struct TeamView<'a> {
    start: &'a StartOfTick,
    before: &'a [Agent],
    after: &'a [Agent],
}

impl PeerMaps for TeamView<'_> {
    fn label(&self, peer: usize, m: usize) -> u64 {
        self.start.labels[peer * self.start.team + m]
    }

    fn raise_to_labels(&self, peer: usize, newest: &mut [u64]) {
        let team = self.start.team;
        raise_to(
            newest,
            self.start.labels[peer * team..(peer + 1) * team]
                .iter()
                .copied(),
        );
    }

    fn copy_into(
        &self,
        peer: usize,
        m: usize,
        into: &mut CoverageMap,
        changed: &mut dyn FnMut(usize),
    ) {
        let label = self.label(peer, m);
        let me = self.before.len();
        let source = match self.start.owner_copy[m] {
            Some(own) if own == label => {
                let owner = if m < me {
                    &self.before[m]
                } else {
                    &self.after[m - me - 1]
                };
                &owner.memory().maps()[m]
            }
            _ => {
                let set_aside = &self.start.set_aside;
                let k = set_aside
                    .binary_search_by(|(sm, sl, _)| (*sm, *sl).cmp(&(m, label)))
                    .expect("every copy a robot may take was set aside");
                &set_aside[k].2
            }
        };
        into.update_from(source).into_iter().for_each(changed);
    }
}
