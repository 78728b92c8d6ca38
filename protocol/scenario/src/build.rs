//! What a scenario builds: the coverage domain, each robot's parameters, the walls.

use coverage::hierarchy::{self, MAX_LEVELS};
use coverage::{
    Actuator, ActuatorModel, AgentParams, ConflictMemory, ControlGains, Domain, FreeSpace, Grid,
    Rect, StrategyKind, SweepParams,
};
use nalgebra::Vector2;

use crate::{Box2, RMax, Region, RobotOverride, Scenario};

impl Scenario {
    /// Domain size as a vector.
    pub fn size(&self) -> Vector2<f64> {
        Vector2::new(self.domain.size[0], self.domain.size[1])
    }

    /// Number of ticks in the time cap.
    pub fn max_ticks(&self) -> u64 {
        (self.time.max_time / self.time.dt).round() as u64
    }

    /// The actuator of robot `id` (the team's, with its override applied).
    pub fn actuator_of(&self, id: usize) -> ActuatorModel {
        let ActuatorModel::Polynomial(mut a) = self.actuator.model;
        if let Some(r) = self.override_of(id).and_then(|o| o.range) {
            a.range = r;
        }
        ActuatorModel::Polynomial(a)
    }

    fn override_of(&self, id: usize) -> Option<&RobotOverride> {
        self.team.overrides.iter().rev().find(|o| o.id == id)
    }

    /// The grid of the domain (cheap: no map or hierarchy is built).
    pub fn grid(&self) -> Grid {
        Grid::new(self.size(), self.domain.resolution)
    }

    /// The domain with its grid, maps and hierarchy. `J` of (20) is computed from the
    /// smallest actuator range in the team, so that every robot can cover a last-level
    /// cell from its centroid.
    pub fn build_domain(&self) -> Domain {
        let grid = self.grid();
        let min_range = (0..self.team.robots)
            .map(|i| self.actuator_of(i).range())
            .fold(f64::INFINITY, f64::min);
        let levels = hierarchy::levels_for(self.size(), min_range).min(MAX_LEVELS);
        let c = &self.coverage;
        let lookup = |regions: &[Region], base: f64, x: Vector2<f64>| {
            regions
                .iter()
                .rev()
                .find(|r| x.x >= r.min[0] && x.x < r.max[0] && x.y >= r.min[1] && x.y < r.max[1])
                .map_or(base, |r| r.value)
        };
        let domain = Domain::new(
            grid.clone(),
            levels,
            |x| lookup(&c.target_regions, c.target, x),
            |x| lookup(&c.priority_regions, c.priority, x),
            c.covered_lack,
        );
        if self.walls.is_empty() {
            return domain;
        }
        domain.among(self.free_space(&grid))
    }

    /// The free space among the walls, for robots of the team's radius and its shortest
    /// actuator range.
    pub fn free_space(&self, grid: &Grid) -> FreeSpace {
        let min_range = (0..self.team.robots)
            .map(|i| self.actuator_of(i).range())
            .fold(f64::INFINITY, f64::min);
        FreeSpace::new(
            grid,
            self.wall_boxes(),
            self.team.radius,
            self.line_of_sight(),
        )
        .reaching(min_range)
    }

    /// Whether walls block the actuator: `actuator.line_of_sight`, by default on when there
    /// are interior walls.
    pub fn line_of_sight(&self) -> bool {
        self.actuator
            .line_of_sight
            .unwrap_or(!self.walls.is_empty())
    }

    /// How long a cell yielded in a conflict stays barred: `strategy.conflict_memory`, by
    /// default for one selection in the open square and until covered among walls.
    pub fn conflict_memory(&self) -> ConflictMemory {
        self.strategy
            .conflict_memory
            .unwrap_or(if self.walls.is_empty() {
                ConflictMemory::OneSelection
            } else {
                ConflictMemory::UntilCovered
            })
    }

    /// `β` of the scenario's strategy.
    pub fn beta(&self) -> f64 {
        match self.strategy.kind {
            StrategyKind::Hierarchical | StrategyKind::Sweep => self.strategy.hierarchical.beta,
            StrategyKind::Nearest => self.strategy.nearest.beta,
        }
    }

    /// `r_max` of (22): a length given, or the domain's diameter (the largest distance in
    /// it: its diagonal in the open, the largest geodesic distance among walls) or half of
    /// it; unset: the diameter (`domain` is this scenario's).
    pub fn r_max(&self, domain: &Domain) -> f64 {
        let diameter = || {
            domain
                .free_space()
                .diameter()
                .unwrap_or_else(|| self.size().norm())
        };
        match self.strategy.r_max.unwrap_or(RMax::Diameter) {
            RMax::Length(l) => l,
            RMax::Diameter => diameter(),
            RMax::HalfDiameter => diameter() / 2.0,
        }
    }

    /// The parameters of robot `id`'s decision making in this scenario's `domain`.
    pub fn agent_params(&self, id: usize, domain: &Domain) -> AgentParams {
        let max_speed = self
            .override_of(id)
            .and_then(|o| o.max_speed)
            .unwrap_or(self.team.max_speed);
        AgentParams {
            actuator: self.actuator_of(id),
            gains: ControlGains {
                beta: self.beta(),
                max_speed,
                global_gain: self.strategy.global_gain,
            },
            strategy: self.strategy.kind,
            exclusion: self.strategy.conflict_exclusion,
            r_max: self.r_max(domain),
            lack_source: self.coverage.lack_source,
            nearest_reselect: self.strategy.nearest.reselect,
            nearest_target: self.strategy.nearest.target,
            comm_radius: self.team.comm_radius,
            meeting: self.team.meeting,
            exchange: self.team.exchange,
            conflict_memory: self.conflict_memory(),
            sweep: SweepParams {
                speed_margin: self.strategy.sweep.speed_margin,
                robot_radius: self.team.radius,
                dt: self.time.dt,
                team_actuator: self.actuator.model,
                team_max_speed: self.team.max_speed,
            },
        }
    }

    /// `T_LB`, a lower bound of the time to complete coverage: the coverage required over
    /// the free cells of `domain` (this scenario's) divided by the team's rate when every
    /// actuator disc lies wholly in the domain ([`Actuator::disc_rate`]), eq. (1).
    pub fn lower_bound_time(&self, domain: &Domain) -> f64 {
        let rate: f64 = (0..self.team.robots)
            .map(|i| self.actuator_of(i).disc_rate())
            .sum();
        domain.required_coverage() / rate
    }

    /// The fastest robot's speed `k_i` (11).
    pub fn fastest_speed(&self) -> f64 {
        self.team
            .overrides
            .iter()
            .filter_map(|o| o.max_speed)
            .fold(self.team.max_speed, f64::max)
    }

    /// How near a peer must be for an agent process to follow its states: whatever the
    /// next ticks' meetings and plans can read. A sample is read by the peers within `r_c`,
    /// and its plan uses the labels of those readers and, at the same tick, of the readers'
    /// own peers (which maps a reader surely takes elsewhere): `2 r_c` round the writer
    /// (`r_c` at the next tick, whose plan assumes nothing of where a reader takes a map),
    /// plus what robots travel in the ticks between subscribing and reading (a subscriber
    /// made at the poses of tick `k` receives from the samples of `k + 1` on) and their
    /// discs.
    pub fn follow_radius(&self) -> f64 {
        /// Ticks of travel, of the fastest robot, allowed beyond `2 r_c` (two are needed:
        /// the peer's and this robot's between subscribing and reading).
        const FOLLOW_TICKS: f64 = 8.0;
        let hops = match self.team.exchange {
            coverage::Exchange::SameTick => 2.0,
            coverage::Exchange::NextTick => 1.0,
        };
        hops * self.team.comm_radius
            + FOLLOW_TICKS * self.fastest_speed() * self.time.dt
            + 4.0 * self.team.radius
    }

    /// The walls as boxes `(min, max)`.
    pub fn wall_boxes(&self) -> Vec<Rect> {
        self.walls.iter().map(Box2::rect).collect()
    }
}
