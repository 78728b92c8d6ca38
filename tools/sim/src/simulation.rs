use coverage::{Action, Agent, Domain, PeerState, TeamCoverage};
use nalgebra::Vector2;
use scenario::{Scenario, ScenarioError};
use world_physics::{Rect, World, WorldConfig, WorldError};

use crate::report::RunSummary;

/// Why a simulation could not start.
#[derive(Debug)]
pub enum SimError {
    Scenario(ScenarioError),
    World(WorldError),
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Scenario(e) => write!(f, "scenario: {e}"),
            SimError::World(e) => write!(f, "world: {e}"),
        }
    }
}

impl std::error::Error for SimError {}

/// What one tick did.
#[derive(Clone, Debug)]
pub struct TickReport {
    /// Ticks done so far.
    pub tick: u64,
    /// Simulated time after this tick.
    pub time: f64,
    /// `e_{D_x}` (4) after this tick.
    pub error: f64,
    /// Every robot's action of this tick.
    pub actions: Vec<Action>,
}

/// A whole team in one process.
pub struct Simulation {
    scenario: Scenario,
    seed: u64,
    domain: Domain,
    world: World,
    agents: Vec<Agent>,
    team: TeamCoverage,
    tick: u64,
    max_ticks: u64,
    path: Vec<f64>,
    t_below: [Option<f64>; 2],
    completed_at: Option<f64>,
}

/// Error levels whose first crossing is reported (`t_e1e-2`, `t_e1e-3`).
pub const ERROR_LEVELS: [f64; 2] = [1e-2, 1e-3];

impl Simulation {
    /// Builds the world and the team of `scenario` with start positions from `seed` (or the
    /// scenario's fixed starts).
    pub fn new(scenario: &Scenario, seed: u64) -> Result<Simulation, SimError> {
        scenario.validate().map_err(SimError::Scenario)?;
        let starts = scenario.start_positions(seed).map_err(SimError::Scenario)?;
        let domain = scenario.build_domain();
        let world = World::new(&WorldConfig {
            size: scenario.size(),
            walls: scenario
                .wall_boxes()
                .into_iter()
                .map(|(min, max)| Rect { min, max })
                .collect(),
            robot_radius: scenario.team.radius,
            starts: starts.clone(),
            dt: scenario.time.dt,
            substeps: scenario.time.substeps,
        })
        .map_err(SimError::World)?;
        let team = starts.len();
        let agents = starts
            .iter()
            .enumerate()
            .map(|(i, p)| Agent::new(&domain, team, i, *p, scenario.agent_params(i)))
            .collect();
        Ok(Simulation {
            team: TeamCoverage::new(&domain),
            scenario: scenario.clone(),
            seed,
            domain,
            world,
            agents,
            tick: 0,
            max_ticks: scenario.max_ticks(),
            path: vec![0.0; team],
            t_below: [None; 2],
            completed_at: None,
        })
    }

    pub fn domain(&self) -> &Domain {
        &self.domain
    }
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }
    pub fn team_coverage(&self) -> &TeamCoverage {
        &self.team
    }
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Whether the completion criterion holds.
    pub fn is_complete(&self) -> bool {
        self.completed_at.is_some()
    }

    /// Whether the run is over: complete, or at the time cap.
    pub fn is_over(&self) -> bool {
        self.is_complete() || self.tick >= self.max_ticks
    }

    /// One tick (see the crate documentation for its four phases).
    pub fn step(&mut self) -> TickReport {
        let dt = self.scenario.time.dt;
        self.meet();
        let actions: Vec<Action> = self
            .agents
            .iter_mut()
            .map(|a| a.act(&self.domain))
            .collect();
        let commands: Vec<Vector2<f64>> = actions.iter().map(|a| a.velocity).collect();
        self.world.step(&commands);
        self.tick += 1;
        let label = self.tick;
        let samples = self.scenario.time.coverage_samples;
        let mut changed = Vec::with_capacity(self.agents.len());
        for (i, agent) in self.agents.iter_mut().enumerate() {
            let to = self.world.robot(i).position;
            self.path[i] += (to - agent.position()).norm();
            changed.push(agent.advance(&self.domain, to, dt, samples, label));
        }
        for rect in changed {
            let own = self.agents.iter().map(|a| a.memory().own());
            self.team.update(&self.domain, own, rect);
        }
        let time = self.tick as f64 * dt;
        let error = self.team.error();
        for (slot, level) in self.t_below.iter_mut().zip(ERROR_LEVELS) {
            if slot.is_none() && error < level {
                *slot = Some(time);
            }
        }
        let max_error = self.scenario.completion.max_error;
        let done = if max_error == 0.0 {
            self.team.noncovered() == 0
        } else {
            error <= max_error
        };
        if done && self.completed_at.is_none() {
            self.completed_at = Some(time);
        }
        TickReport {
            tick: self.tick,
            time,
            error,
            actions,
        }
    }

    /// Phase 1: every robot meets the peers in range, as [`Agent::meet`] does with a
    /// snapshot of every robot's state of this tick, without copying the snapshot: for each
    /// map, receivers take the newest copy among the peers they meet, in ascending order of
    /// the label taken, so every copy read is still the one of the start of the tick (a
    /// robot that receives a newer copy itself is served before it receives it).
    fn meet(&mut self) {
        let n = self.agents.len();
        let cells: Vec<_> = self
            .agents
            .iter()
            .map(|a| a.selector().current_cell())
            .collect();
        let peers: Vec<PeerState<'_>> = self
            .agents
            .iter()
            .map(|a| PeerState {
                id: a.id(),
                position: a.position(),
                objective_cell: cells[a.id()],
                maps: &[],
            })
            .collect();
        let met: Vec<Vec<usize>> = self.agents.iter_mut().map(|a| a.contacts(&peers)).collect();
        if met.iter().any(|m| !m.is_empty()) {
            for m in 0..n {
                let label = |j: usize| self.agents[j].memory().maps()[m].label();
                // (label taken, receiver, source)
                let mut plan: Vec<(u64, usize, usize)> = (0..n)
                    .filter_map(|i| {
                        let best = met[i]
                            .iter()
                            .copied()
                            .max_by_key(|&j| (label(j), std::cmp::Reverse(j)))?;
                        (label(best) > label(i)).then(|| (label(best), i, best))
                    })
                    .collect();
                plan.sort_unstable();
                for (_, i, j) in plan {
                    let (receiver, source) = pair_mut(&mut self.agents, i, j);
                    receiver
                        .memory_mut()
                        .merge_map(&self.domain, m, &source.memory().maps()[m]);
                }
            }
        }
        for (agent, met) in self.agents.iter_mut().zip(&met) {
            agent.resolve_conflicts(&self.domain, &peers, met);
        }
    }

    /// Runs to completion or the time cap; `observe` sees every tick.
    pub fn run(&mut self, mut observe: impl FnMut(&TickReport)) -> RunSummary {
        while !self.is_over() {
            let report = self.step();
            observe(&report);
        }
        self.summary()
    }

    /// The run's summary so far.
    pub fn summary(&self) -> RunSummary {
        RunSummary {
            completed: self.is_complete(),
            t_complete: self.completed_at,
            t_e1e2: self.t_below[0],
            t_e1e3: self.t_below[1],
            path_total: self.path.iter().sum(),
            path_per_robot: self.path.clone(),
            ticks: self.tick,
            seed: self.seed,
            strategy: self.scenario.strategy.kind,
            final_error: self.team.error(),
            robots: self.agents.len(),
            selections: self.agents.iter().map(|a| a.selector().selections()).sum(),
            conflicts: self.agents.iter().map(|a| a.selector().yields()).sum(),
        }
    }
}

/// `(&mut v[i], &v[j])` for `i != j`.
fn pair_mut<T>(v: &mut [T], i: usize, j: usize) -> (&mut T, &T) {
    assert_ne!(i, j);
    if i < j {
        let (a, b) = v.split_at_mut(j);
        (&mut a[i], &b[0])
    } else {
        let (a, b) = v.split_at_mut(i);
        (&mut b[0], &a[j])
    }
}
