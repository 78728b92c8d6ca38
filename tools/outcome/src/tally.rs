//! The run's tally, kept the same way by the simulator (from its own team) and by the
//! referee monitor of a swarm (from what the processes publish): path lengths, the first
//! crossings of the error levels, completion, deaths and the ticks each agent acted.

use coverage::StrategyKind;
use nalgebra::Vector2;
use scenario::{Death, Scenario};

use crate::summary::{AgentStats, Ending, RunSummary};

/// Error levels whose first crossing is reported (`t_e1e-2`, `t_e1e-3`).
pub const ERROR_LEVELS: [f64; 2] = [1e-2, 1e-3];

/// What a run has done so far, tick by tick.
#[derive(Clone, Debug)]
pub struct Tally {
    dt: f64,
    max_ticks: u64,
    /// The completion criterion: `e_{D_x} ≤ max_error`, or every point covered when 0.
    max_error: f64,
    path: Vec<f64>,
    last: Option<Vec<Vector2<f64>>>,
    t_below: [Option<f64>; 2],
    completed_at: Option<f64>,
    ticks: u64,
    alive: Vec<bool>,
    ticks_alive: Vec<u64>,
    deaths: Vec<Death>,
}

impl Tally {
    /// Nothing done yet by the team of `scenario`, every agent alive.
    pub fn new(scenario: &Scenario) -> Tally {
        let team = scenario.team.robots;
        Tally {
            dt: scenario.time.dt,
            max_ticks: scenario.max_ticks(),
            max_error: scenario.completion.max_error,
            path: vec![0.0; team],
            last: None,
            t_below: [None; 2],
            completed_at: None,
            ticks: 0,
            alive: vec![true; team],
            ticks_alive: vec![0; team],
            deaths: Vec::new(),
        }
    }

    /// The robots are at `positions` (the first call gives where they start): each one's
    /// path grows by the distance from where it was.
    pub fn moved(&mut self, positions: &[Vector2<f64>]) {
        if let Some(last) = &self.last {
            for (path, (p, q)) in self.path.iter_mut().zip(positions.iter().zip(last)) {
                *path += (p - q).norm();
            }
        }
        self.last = Some(positions.to_vec());
    }

    /// Which agents are alive at tick `tick`: an agent alive before and not now died then.
    pub fn alive_at(&mut self, tick: u64, alive: &[bool]) {
        for (agent, (now, before)) in alive.iter().zip(&self.alive).enumerate() {
            if *before && !now {
                self.deaths.push(Death { agent, tick });
            }
        }
        self.alive.copy_from_slice(alive);
    }

    /// The agents alive now acted at one more tick.
    pub fn acted(&mut self) {
        for (n, alive) in self.ticks_alive.iter_mut().zip(&self.alive) {
            *n += u64::from(*alive);
        }
    }

    /// Whether the exact error `e_{D_x}` is needed at this tick, given a lower bound of it:
    /// it may have crossed a level not crossed yet, or met the completion criterion.
    pub fn needs_error(&self, lower_bound: f64) -> bool {
        let pending = self
            .t_below
            .iter()
            .zip(ERROR_LEVELS)
            .any(|(slot, level)| slot.is_none() && lower_bound < level);
        pending || (self.max_error > 0.0 && lower_bound <= self.max_error)
    }

    /// The end of tick `tick`: the error `e_{D_x}` (4) where evaluated, and the number of
    /// points not covered. Records the first crossings and completion; returns whether the
    /// completion criterion holds.
    pub fn covered(&mut self, tick: u64, error: Option<f64>, noncovered: usize) -> bool {
        self.ticks = tick;
        let time = self.time(tick);
        if let Some(error) = error {
            for (slot, level) in self.t_below.iter_mut().zip(ERROR_LEVELS) {
                if slot.is_none() && error < level {
                    *slot = Some(time);
                }
            }
        }
        let done = if self.max_error == 0.0 {
            noncovered == 0
        } else {
            error.is_some_and(|e| e <= self.max_error)
        };
        if done && self.completed_at.is_none() {
            self.completed_at = Some(time);
        }
        done
    }

    /// The time at the end of tick `tick`.
    pub fn time(&self, tick: u64) -> f64 {
        tick as f64 * self.dt
    }

    /// Ticks done.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// When the completion criterion first held.
    pub fn completed_at(&self) -> Option<f64> {
        self.completed_at
    }

    /// Which agents are alive.
    pub fn alive(&self) -> &[bool] {
        &self.alive
    }

    /// Whether the run is over: covered, at the time cap, or with every agent dead (the
    /// world of a swarm stops then too).
    pub fn is_over(&self) -> bool {
        self.ending().is_some()
    }

    /// How the run ended, if it is over.
    pub fn ending(&self) -> Option<Ending> {
        if self.completed_at.is_some() {
            Some(Ending::Covered)
        } else if self.ticks >= self.max_ticks {
            Some(Ending::TimeCap)
        } else if !self.alive.iter().any(|a| *a) {
            Some(Ending::AllAgentsDead)
        } else {
            None
        }
    }

    /// The run's summary so far. `seed` and `strategy` label it; `final_error` is
    /// `e_{D_x}` now and `coverage` the bound and the over-coverage of the team's coverage
    /// now; `selections` and `conflicts` are the team's totals.
    pub fn summary(
        &self,
        seed: u64,
        strategy: StrategyKind,
        final_error: f64,
        coverage: CoverageFigures,
        selections: u64,
        conflicts: u64,
    ) -> RunSummary {
        RunSummary {
            completed: self.completed_at.is_some(),
            ended: self.ending().unwrap_or(Ending::Interrupted),
            t_complete: self.completed_at,
            t_lower_bound: coverage.t_lower_bound,
            t_over_lower_bound: self.completed_at.map(|t| t / coverage.t_lower_bound),
            over_coverage: coverage.over_coverage,
            t_e1e2: self.t_below[0],
            t_e1e3: self.t_below[1],
            path_total: self.path.iter().sum(),
            path_per_robot: self.path.clone(),
            ticks: self.ticks,
            seed,
            strategy,
            final_error,
            robots: self.path.len(),
            selections,
            conflicts,
            agents: (0..self.path.len())
                .map(|i| AgentStats {
                    alive: self.alive[i],
                    ticks_alive: self.ticks_alive[i],
                    path: self.path[i],
                    restarts: 0,
                })
                .collect(),
            deaths: self.deaths.clone(),
        }
    }
}

/// What a run's summary says of the team's coverage besides the error: `T_LB` of the
/// scenario and the over-coverage factor now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoverageFigures {
    pub t_lower_bound: f64,
    pub over_coverage: f64,
}

impl CoverageFigures {
    /// The figures of `team`'s coverage in `domain`, the domain of `scenario`.
    pub fn of(
        scenario: &Scenario,
        domain: &coverage::Domain,
        team: &coverage::TeamCoverage,
    ) -> CoverageFigures {
        CoverageFigures {
            t_lower_bound: scenario.lower_bound_time(domain),
            over_coverage: team.over_coverage(domain),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIGURES: CoverageFigures = CoverageFigures {
        t_lower_bound: 100.0,
        over_coverage: 1.5,
    };

    #[test]
    fn paths_crossings_completion_and_deaths() {
        let mut s = Scenario::default();
        s.team.robots = 2;
        let mut t = Tally::new(&s);
        t.moved(&[Vector2::new(0.0, 0.0), Vector2::new(5.0, 5.0)]);
        t.moved(&[Vector2::new(3.0, 4.0), Vector2::new(5.0, 5.0)]);
        t.alive_at(1, &[true, true]);
        t.acted();
        assert!(t.needs_error(0.005));
        assert!(!t.covered(1, Some(0.005), 3));
        t.alive_at(2, &[true, false]);
        t.acted();
        assert!(t.covered(2, Some(0.0), 0));
        t.covered(3, Some(0.0), 0);
        assert_eq!(t.completed_at(), Some(t.time(2)), "the first time counts");
        let r = t.summary(7, StrategyKind::Nearest, 0.0, FIGURES, 3, 1);
        assert_eq!(r.path_per_robot, vec![5.0, 0.0]);
        assert_eq!((r.t_e1e2, r.t_e1e3), (Some(t.time(1)), Some(t.time(2))));
        assert_eq!(r.t_complete, Some(t.time(2)));
        assert_eq!(r.t_over_lower_bound, Some(t.time(2) / 100.0));
        assert_eq!((r.t_lower_bound, r.over_coverage), (100.0, 1.5));
        assert_eq!(r.deaths, vec![Death { agent: 1, tick: 2 }]);
        assert_eq!((r.agents[0].ticks_alive, r.agents[1].ticks_alive), (2, 1));
        assert_eq!(r.ticks, 3);
        assert_eq!(r.ended, Ending::Covered);
    }

    #[test]
    fn a_run_ends_covered_at_the_time_cap_with_every_agent_dead_or_interrupted() {
        let mut s = Scenario::default();
        s.team.robots = 2;
        s.time.max_time = 3.0 * s.time.dt;
        let mut t = Tally::new(&s);
        assert_eq!(t.ending(), None);
        assert_eq!(
            t.summary(0, StrategyKind::Nearest, 1.0, FIGURES, 0, 0)
                .ended,
            Ending::Interrupted
        );
        t.covered(1, Some(0.5), 9);
        t.alive_at(2, &[false, true]);
        assert_eq!(t.ending(), None, "one agent still alive");
        t.alive_at(2, &[false, false]);
        assert_eq!(t.ending(), Some(Ending::AllAgentsDead));
        let mut t = Tally::new(&s);
        t.covered(3, Some(0.5), 9);
        assert_eq!(t.ending(), Some(Ending::TimeCap));
        assert!(t.is_over());
    }
}
