//! The team's coverage and the run's tally as the referee keeps them from the agents' own
//! maps, tick by tick, exactly as the simulator keeps them.

use std::time::Instant;

use coverage::{CellSet, CoverageMap, Domain, TeamCoverage};
use nalgebra::Vector2;
use outcome::Tally;
use protocol::delta::{self, Delta};
use scenario::Scenario;

use crate::observed::Observed;

/// The team's coverage and the run's tally, tick by tick, as the simulator keeps them.
pub(crate) struct Aggregate {
    own: Vec<CoverageMap>,
    pub(crate) team: TeamCoverage,
    pub(crate) tally: Tally,
    /// Whether a tick was seen: the agents acted at it, since another followed.
    seen: bool,
    selections: Vec<u64>,
    yields: Vec<u64>,
    errors: Vec<(f64, f64)>,
    pub(crate) dropped: u64,
    /// A delta did not reach back to a copy of an own map: whole collections are needed.
    pub(crate) behind: bool,
    pub(crate) first_tick: Option<(u64, Instant)>,
}

impl Aggregate {
    pub(crate) fn new(domain: &Domain, scenario: &Scenario) -> Aggregate {
        let team = scenario.team.robots;
        Aggregate {
            own: vec![CoverageMap::new(domain.grid()); team],
            team: TeamCoverage::new(domain),
            tally: Tally::new(scenario),
            seen: false,
            selections: vec![0; team],
            yields: vec![0; team],
            errors: Vec::new(),
            dropped: 0,
            behind: false,
            first_tick: None,
        }
    }

    /// The world's alive flags at `tick`. The agents alive at the tick before acted then
    /// (a tick followed it; at the last tick of a run nobody acts).
    pub(crate) fn observe_alive(&mut self, tick: u64, alive: &[bool]) {
        if std::mem::replace(&mut self.seen, true) {
            self.tally.acted();
        }
        self.tally.alive_at(tick, alive);
    }

    pub(crate) fn take_state(
        &mut self,
        domain: &Domain,
        robot: usize,
        delta: &Delta<'_>,
        sel: u64,
        yields: u64,
    ) {
        match delta::own_map_into(&mut self.own[robot], delta, robot) {
            Ok(changed) => {
                let changed = CellSet::whole_tiles(domain.grid(), changed);
                let own = &self.own;
                self.team.update(domain, robot, |j| &own[j], &changed);
                self.selections[robot] = sel;
                self.yields[robot] = yields;
            }
            Err(protocol::Invalid::Gap { .. }) => self.behind = true,
            Err(_) => self.dropped += 1,
        }
    }

    /// The end of tick `tick`: path lengths, error, crossings, completion.
    pub(crate) fn tick(
        &mut self,
        domain: &Domain,
        tick: u64,
        poses: &[Vector2<f64>],
    ) -> (f64, bool) {
        self.tally.moved(poses);
        let error = self.team.error(domain);
        if tick == 0 {
            return (error, false);
        }
        self.errors.push((self.tally.time(tick), error));
        let done = self
            .tally
            .covered(tick, Some(error), self.team.noncovered());
        (error, done)
    }

    /// What was seen until now.
    pub(crate) fn finish(mut self, domain: &Domain, scenario: &Scenario, seed: u64) -> Observed {
        let mut observed = self.summary_now(domain, scenario, seed);
        observed.errors = std::mem::take(&mut self.errors);
        observed
    }

    /// What was seen until now, the error rows left out (the caller sets them).
    pub(crate) fn summary_now(
        &mut self,
        domain: &Domain,
        scenario: &Scenario,
        seed: u64,
    ) -> Observed {
        let summary = self.tally.summary(
            seed,
            scenario.strategy.kind,
            self.team.error(domain),
            outcome::CoverageFigures::of(scenario, domain, &self.team),
            self.selections.iter().sum(),
            self.yields.iter().sum(),
        );
        let ticks = self.tally.ticks();
        let ticks_per_second = match self.first_tick {
            Some((first, at)) if ticks > first => {
                (ticks - first) as f64 / at.elapsed().as_secs_f64()
            }
            _ => 0.0,
        };
        Observed {
            summary,
            trace: None,
            log: Vec::new(),
            ticks_per_second,
            errors: Vec::new(),
            alive: self.tally.alive().to_vec(),
            dropped: self.dropped,
            first_tick: self.first_tick.map_or(0, |(first, _)| first),
            promoted: false,
            attachment: None,
        }
    }

    /// What was seen until now, the error rows included.
    pub(crate) fn snapshot(&mut self, domain: &Domain, scenario: &Scenario, seed: u64) -> Observed {
        let mut observed = self.summary_now(domain, scenario, seed);
        observed.errors = self.errors.clone();
        observed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use simulator::Simulation;

    /// The referee's work of a tick, driven without processes: fed each robot's own map as
    /// a delta (what an agent's state sample carries of it), tick by tick, it keeps the
    /// error (4) the simulator keeps, to the bit, and sees completion at the same tick.
    #[test]
    fn fed_the_agents_own_maps_it_keeps_the_simulators_error_to_the_bit() {
        let mut scenario = Scenario::default();
        scenario.team.robots = 3;
        scenario.team.seed = 5;
        let mut sim = Simulation::new(&scenario, 5)
            .unwrap()
            .report_error_every_tick();
        let domain = sim.domain().clone();
        let team = scenario.team.robots;
        let tiles = domain.grid().tile_count();
        let mut referee = Aggregate::new(&domain, &scenario);
        // The label each robot's own map was last taken at.
        let mut taken = vec![0u64; team];
        let mut completed = None;
        while !sim.is_over() {
            let report = sim.step();
            let tick = report.tick;
            referee.observe_alive(tick, sim.alive());
            for (i, agent) in sim.agents().iter().enumerate() {
                let mut maps = vec![CoverageMap::new(domain.grid()); team];
                maps[i] = agent.memory().own().clone();
                let mut from = vec![0; team];
                from[i] = taken[i];
                let payload = delta::payload(&maps, &from);
                let d = Delta::parse(&payload, team, tiles, tick).unwrap();
                referee.take_state(&domain, i, &d, 0, 0);
                taken[i] = maps[i].label();
            }
            let poses: Vec<Vector2<f64>> = sim.agents().iter().map(|a| a.position()).collect();
            let (error, done) = referee.tick(&domain, tick, &poses);
            assert_eq!(
                error.to_bits(),
                report.error.unwrap().to_bits(),
                "tick {tick}"
            );
            if done && completed.is_none() {
                completed = Some(tick);
            }
        }
        assert!(sim.is_complete());
        assert_eq!(referee.dropped, 0);
        assert!(!referee.behind);
        let summary = sim.summary();
        assert_eq!(
            completed.map(|t| referee.tally.time(t)),
            summary.t_complete,
            "completion"
        );
    }
}
