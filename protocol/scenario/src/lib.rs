//! The scenario: everything that fixes a coverage run (domain, walls, target and priority
//! maps, actuator, team, strategy, time step, completion criterion), read from a TOML file
//! and validated, with the paper's Section IV setup embedded as the default.
//!
//! Every process of a swarm reads the same scenario, so this crate is part of the swarm's
//! shared contract. Its only I/O is reading the scenario file ([`Scenario::load`]); the
//! fault plans of a run are in [`faults`].

#![forbid(unsafe_code)]

use coverage::hierarchy::{self, MAX_LEVELS};
use coverage::{
    Actuator, ActuatorModel, AgentParams, ConflictExclusion, ControlGains, Domain, Grid,
    LackSource, Meeting, Rect, StrategyKind,
};
use nalgebra::Vector2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The default scenario's TOML text: the paper's Section IV setup.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// A complete scenario. See `default.toml` for every field with its meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub domain: DomainSpec,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<Box2>,
    pub coverage: CoverageSpec,
    pub actuator: ActuatorModel,
    pub team: TeamSpec,
    pub strategy: StrategySpec,
    pub time: TimeSpec,
    pub completion: CompletionSpec,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    pub size: [f64; 2],
    pub resolution: f64,
}

/// An axis-aligned box `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Box2 {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

impl Box2 {
    /// The box as plane geometry.
    pub fn rect(&self) -> Rect {
        Rect::new(self.min[0], self.min[1], self.max[0], self.max[1])
    }
}

/// A box with a value, overriding a uniform map inside it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    pub min: [f64; 2],
    pub max: [f64; 2],
    pub value: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoverageSpec {
    /// `Λ*(x)` outside every target region.
    pub target: f64,
    /// `Φ(x)` outside every priority region.
    pub priority: f64,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub target_regions: Vec<Region>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub priority_regions: Vec<Region>,
    #[serde(default)]
    pub covered_lack: f64,
    #[serde(default)]
    pub lack_source: LackSource,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeamSpec {
    pub robots: usize,
    pub radius: f64,
    pub max_speed: f64,
    pub comm_radius: f64,
    #[serde(default)]
    pub meeting: Meeting,
    #[serde(default)]
    pub seed: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub starts: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<RobotOverride>,
}

/// Per-robot differences from the team's values (`k_i` and `R` may differ per robot).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotOverride {
    pub id: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategySpec {
    pub kind: StrategyKind,
    #[serde(default)]
    pub conflict_exclusion: ConflictExclusion,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_max: Option<f64>,
    pub hierarchical: StrategyParams,
    pub nearest: StrategyParams,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategyParams {
    pub beta: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub dt: f64,
    pub substeps: u32,
    #[serde(default = "one")]
    pub coverage_samples: u32,
    pub max_time: f64,
}

fn one() -> u32 {
    1
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompletionSpec {
    pub max_error: f64,
}

/// A scenario that cannot be used, naming the field at fault.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// Dotted path of the field, e.g. `actuator.range` or `team.starts[2]`.
    pub field: String,
    pub message: String,
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}

fn err(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError {
        field: field.into(),
        message: message.into(),
    }
}

/// Limits that keep a scenario within what one machine can run.
pub const MAX_ROBOTS: usize = 1024;
pub const MAX_CELLS: usize = 4096 * 4096;
pub const MAX_TICKS: u64 = 100_000_000;

impl Default for Scenario {
    fn default() -> Scenario {
        Scenario::from_toml(DEFAULT_TOML).expect("the embedded default scenario is valid")
    }
}

impl Scenario {
    /// Parses and validates a scenario from TOML text.
    pub fn from_toml(text: &str) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| {
            let message = e.message().to_string();
            let field = match e.span() {
                Some(span) => format!("line {}", 1 + text[..span.start].matches('\n').count()),
                None => String::new(),
            };
            err(field, message)
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads and validates a scenario file, or gives the default (`None`). The error names
    /// the file and the field.
    pub fn load(path: Option<&std::path::Path>) -> Result<Scenario, String> {
        let Some(path) = path else {
            return Ok(Scenario::default());
        };
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read scenario file {}: {e}", path.display()))?;
        Scenario::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The scenario as TOML text (parses back to an equal scenario).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serialises")
    }

    /// Checks every field; the first fault found is returned.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let [lx, ly] = self.domain.size;
        positive("domain.size[0]", lx)?;
        positive("domain.size[1]", ly)?;
        positive("domain.resolution", self.domain.resolution)?;
        if self.domain.resolution > lx.min(ly) {
            return Err(err("domain.resolution", "larger than the domain"));
        }
        let cells = (lx / self.domain.resolution).ceil() * (ly / self.domain.resolution).ceil();
        if cells > MAX_CELLS as f64 {
            return Err(err(
                "domain.resolution",
                format!("{cells} cells is more than the {MAX_CELLS} supported"),
            ));
        }
        for (i, w) in self.walls.iter().enumerate() {
            check_box(&format!("walls[{i}]"), w.min, w.max)?;
        }

        let c = &self.coverage;
        positive("coverage.target", c.target)?;
        unit_interval("coverage.priority", c.priority)?;
        for (i, r) in c.target_regions.iter().enumerate() {
            check_box(&format!("coverage.target_regions[{i}]"), r.min, r.max)?;
            positive(&format!("coverage.target_regions[{i}].value"), r.value)?;
        }
        for (i, r) in c.priority_regions.iter().enumerate() {
            check_box(&format!("coverage.priority_regions[{i}]"), r.min, r.max)?;
            unit_interval(&format!("coverage.priority_regions[{i}].value"), r.value)?;
        }
        if !(c.covered_lack.is_finite() && (0.0..1.0).contains(&c.covered_lack)) {
            return Err(err("coverage.covered_lack", "must be in [0, 1)"));
        }

        let ActuatorModel::Polynomial(a) = &self.actuator;
        positive("actuator.max_action", a.max_action)?;
        if !(a.full_action_fraction.is_finite() && (0.0..1.0).contains(&a.full_action_fraction)) {
            return Err(err("actuator.full_action_fraction", "must be in [0, 1)"));
        }
        self.check_range("actuator.range", a.range)?;

        let t = &self.team;
        if t.robots == 0 || t.robots > MAX_ROBOTS {
            return Err(err(
                "team.robots",
                format!("must be between 1 and {MAX_ROBOTS}"),
            ));
        }
        positive("team.radius", t.radius)?;
        if 2.0 * t.radius >= lx.min(ly) {
            return Err(err("team.radius", "a robot does not fit in the domain"));
        }
        positive("team.max_speed", t.max_speed)?;
        if !(t.comm_radius.is_finite() && t.comm_radius >= 0.0) {
            return Err(err("team.comm_radius", "must be a finite number >= 0"));
        }
        if let Some(starts) = &t.starts {
            if starts.len() != t.robots {
                return Err(err(
                    "team.starts",
                    format!("{} positions for {} robots", starts.len(), t.robots),
                ));
            }
            for (i, s) in starts.iter().enumerate() {
                let p = Vector2::new(s[0], s[1]);
                if !self.start_is_free(p) {
                    return Err(err(
                        format!("team.starts[{i}]"),
                        "outside the domain, or the robot's disc overlaps a wall",
                    ));
                }
                for (j, q) in starts.iter().enumerate().take(i) {
                    if (p - Vector2::new(q[0], q[1])).norm() < 2.0 * t.radius {
                        return Err(err(
                            format!("team.starts[{i}]"),
                            format!("overlaps the robot of team.starts[{j}]"),
                        ));
                    }
                }
            }
        }
        for (k, o) in t.overrides.iter().enumerate() {
            if o.id >= t.robots {
                return Err(err(
                    format!("team.overrides[{k}].id"),
                    format!("robot {} does not exist in a team of {}", o.id, t.robots),
                ));
            }
            if let Some(v) = o.max_speed {
                positive(&format!("team.overrides[{k}].max_speed"), v)?;
            }
            if let Some(v) = o.range {
                self.check_range(&format!("team.overrides[{k}].range"), v)?;
            }
        }

        let s = &self.strategy;
        positive("strategy.hierarchical.beta", s.hierarchical.beta)?;
        positive("strategy.nearest.beta", s.nearest.beta)?;
        if let Some(r) = s.r_max {
            positive("strategy.r_max", r)?;
        }

        let tm = &self.time;
        positive("time.dt", tm.dt)?;
        if !(1..=64).contains(&tm.substeps) {
            return Err(err("time.substeps", "must be between 1 and 64"));
        }
        if !(1..=64).contains(&tm.coverage_samples) {
            return Err(err("time.coverage_samples", "must be between 1 and 64"));
        }
        positive("time.max_time", tm.max_time)?;
        if tm.max_time < tm.dt {
            return Err(err("time.max_time", "shorter than one tick (time.dt)"));
        }
        if tm.max_time / tm.dt > MAX_TICKS as f64 {
            return Err(err(
                "time.max_time",
                format!("more than {MAX_TICKS} ticks of time.dt"),
            ));
        }
        let e = self.completion.max_error;
        if !(e.is_finite() && (0.0..1.0).contains(&e)) {
            return Err(err("completion.max_error", "must be in [0, 1)"));
        }
        Ok(())
    }

    fn check_range(&self, field: &str, range: f64) -> Result<(), ScenarioError> {
        positive(field, range)?;
        let [lx, ly] = self.domain.size;
        if range >= lx.min(ly) {
            return Err(err(
                field,
                "the actuator range R must be smaller than the domain",
            ));
        }
        if range < self.domain.resolution {
            return Err(err(
                field,
                "the actuator range R must be at least one grid cell",
            ));
        }
        Ok(())
    }

    fn start_is_free(&self, p: Vector2<f64>) -> bool {
        let r = self.team.radius;
        let [lx, ly] = self.domain.size;
        p.x.is_finite()
            && p.y.is_finite()
            && p.x >= r
            && p.y >= r
            && p.x <= lx - r
            && p.y <= ly - r
            && self.walls.iter().all(|w| w.rect().distance(p) >= r)
    }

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
        let ActuatorModel::Polynomial(mut a) = self.actuator;
        if let Some(r) = self.override_of(id).and_then(|o| o.range) {
            a.range = r;
        }
        ActuatorModel::Polynomial(a)
    }

    fn override_of(&self, id: usize) -> Option<&RobotOverride> {
        self.team.overrides.iter().rev().find(|o| o.id == id)
    }

    /// The domain with its grid, maps and hierarchy. `J` of (20) is computed from the
    /// smallest actuator range in the team, so that every robot can cover a last-level
    /// cell from its centroid.
    pub fn build_domain(&self) -> Domain {
        let grid = Grid::new(self.size(), self.domain.resolution);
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
        Domain::new(
            grid,
            levels,
            |x| lookup(&c.target_regions, c.target, x),
            |x| lookup(&c.priority_regions, c.priority, x),
            c.covered_lack,
        )
    }

    /// `β` of the scenario's strategy.
    pub fn beta(&self) -> f64 {
        match self.strategy.kind {
            StrategyKind::Hierarchical => self.strategy.hierarchical.beta,
            StrategyKind::Nearest => self.strategy.nearest.beta,
        }
    }

    /// `r_max` of (22): given, or the domain diagonal.
    pub fn r_max(&self) -> f64 {
        self.strategy.r_max.unwrap_or_else(|| self.size().norm())
    }

    /// The parameters of robot `id`'s decision making.
    pub fn agent_params(&self, id: usize) -> AgentParams {
        let max_speed = self
            .override_of(id)
            .and_then(|o| o.max_speed)
            .unwrap_or(self.team.max_speed);
        AgentParams {
            actuator: self.actuator_of(id),
            gains: ControlGains {
                beta: self.beta(),
                max_speed,
            },
            strategy: self.strategy.kind,
            exclusion: self.strategy.conflict_exclusion,
            r_max: self.r_max(),
            lack_source: self.coverage.lack_source,
            comm_radius: self.team.comm_radius,
            meeting: self.team.meeting,
        }
    }

    /// The walls as boxes `(min, max)`.
    pub fn wall_boxes(&self) -> Vec<Rect> {
        self.walls.iter().map(Box2::rect).collect()
    }

    /// The start positions: `team.starts` if given, else drawn uniformly at random over the
    /// free part of the domain from `seed`, with no two robots' discs overlapping.
    pub fn start_positions(&self, seed: u64) -> Result<Vec<Vector2<f64>>, ScenarioError> {
        if let Some(starts) = &self.team.starts {
            return Ok(starts.iter().map(|s| Vector2::new(s[0], s[1])).collect());
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let r = self.team.radius;
        let [lx, ly] = self.domain.size;
        let mut starts: Vec<Vector2<f64>> = Vec::with_capacity(self.team.robots);
        for i in 0..self.team.robots {
            let mut placed = false;
            for _ in 0..100_000 {
                let p = Vector2::new(rng.random_range(r..=lx - r), rng.random_range(r..=ly - r));
                if self.start_is_free(p) && starts.iter().all(|q| (p - q).norm() >= 2.0 * r + 1e-6)
                {
                    starts.push(p);
                    placed = true;
                    break;
                }
            }
            if !placed {
                return Err(err(
                    "team.robots",
                    format!(
                        "no free start position found for robot {i}: the domain is too crowded"
                    ),
                ));
            }
        }
        Ok(starts)
    }
}

fn positive(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(
            field,
            format!("must be a positive finite number, got {v}"),
        ))
    }
}

fn unit_interval(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(())
    } else {
        Err(err(field, format!("must be in (0, 1], got {v}")))
    }
}

fn check_box(field: &str, min: [f64; 2], max: [f64; 2]) -> Result<(), ScenarioError> {
    if min.iter().chain(&max).any(|v| !v.is_finite()) {
        return Err(err(field, "corners must be finite numbers"));
    }
    if min[0] >= max[0] || min[1] >= max[1] {
        return Err(err(field, "min must be below max on both axes"));
    }
    Ok(())
}

pub mod faults;
pub use faults::Death;

#[cfg(test)]
mod tests;
