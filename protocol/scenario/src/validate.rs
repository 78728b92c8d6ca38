//! The checks a scenario passes before anything runs: each fault names its field.

use coverage::{Actuator, ActuatorModel, Grid};
use nalgebra::Vector2;

use crate::{MAX_CELLS, MAX_ROBOTS, MAX_TICKS, Scenario, ScenarioError, err};

impl Scenario {
    /// Checks every field; the first fault found is returned.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.check_domain()?;
        self.check_coverage()?;
        self.check_actuator()?;
        self.check_team()?;
        self.check_strategy()?;
        self.check_time()?;
        self.check_meaningful()
    }

    /// The domain: its size, its grid (at most `MAX_CELLS` cells) and its walls, inside it.
    fn check_domain(&self) -> Result<(), ScenarioError> {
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
            if w.min[0] < 0.0 || w.min[1] < 0.0 || w.max[0] > lx || w.max[1] > ly {
                return Err(err(
                    format!("walls[{i}]"),
                    format!(
                        "reaches outside the domain [0, {lx}] x [0, {ly}] (min = {:?}, max = {:?}); \
                         the domain is walled around already",
                        w.min, w.max
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The coverage asked for: target, priority, their regions, the covered rule.
    fn check_coverage(&self) -> Result<(), ScenarioError> {
        let [lx, ly] = self.domain.size;
        let c = &self.coverage;
        positive("coverage.target", c.target)?;
        unit_interval("coverage.priority", c.priority)?;
        // A region is clipped to the domain; one with no part inside is a mistake.
        let inside = |field: &str, min: [f64; 2], max: [f64; 2]| {
            if max[0] <= 0.0 || max[1] <= 0.0 || min[0] >= lx || min[1] >= ly {
                return Err(err(
                    field,
                    format!(
                        "lies entirely outside the domain [0, {lx}] x [0, {ly}] (min = {min:?}, \
                         max = {max:?})"
                    ),
                ));
            }
            Ok(())
        };
        for (i, r) in c.target_regions.iter().enumerate() {
            let field = format!("coverage.target_regions[{i}]");
            check_box(&field, r.min, r.max)?;
            inside(&field, r.min, r.max)?;
            positive(&format!("{field}.value"), r.value)?;
        }
        for (i, r) in c.priority_regions.iter().enumerate() {
            let field = format!("coverage.priority_regions[{i}]");
            check_box(&field, r.min, r.max)?;
            inside(&field, r.min, r.max)?;
            unit_interval(&format!("{field}.value"), r.value)?;
        }
        if !(c.covered_lack.is_finite() && (0.0..1.0).contains(&c.covered_lack)) {
            return Err(err("coverage.covered_lack", "must be in [0, 1)"));
        }
        Ok(())
    }

    /// The actuator (25).
    fn check_actuator(&self) -> Result<(), ScenarioError> {
        let ActuatorModel::Polynomial(a) = &self.actuator.model;
        positive("actuator.max_action", a.max_action)?;
        if !(a.full_action_fraction.is_finite() && (0.0..1.0).contains(&a.full_action_fraction)) {
            return Err(err("actuator.full_action_fraction", "must be in [0, 1)"));
        }
        self.check_range("actuator.range", a.range)?;
        Ok(())
    }

    /// The team: its size, robots that fit, speeds, communication, starts, overrides.
    fn check_team(&self) -> Result<(), ScenarioError> {
        let [lx, ly] = self.domain.size;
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
        Ok(())
    }

    /// The strategies' parameters.
    fn check_strategy(&self) -> Result<(), ScenarioError> {
        let s = &self.strategy;
        positive("strategy.hierarchical.beta", s.hierarchical.beta)?;
        positive("strategy.nearest.beta", s.nearest.beta)?;
        let m = s.sweep.speed_margin;
        if !(m.is_finite() && m > 0.0 && m <= 1.0) {
            return Err(err(
                "strategy.sweep.speed_margin",
                format!("must be in (0, 1], got {m}"),
            ));
        }
        if let Some(crate::RMax::Length(r)) = s.r_max {
            positive("strategy.r_max", r)?;
        }
        Ok(())
    }

    /// The time step, the sub-steps, the time cap and the completion threshold.
    fn check_time(&self) -> Result<(), ScenarioError> {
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

    /// Values each valid alone that make the run meaningless together: a robot that
    /// crosses the domain in one tick, a target that coverage accumulated in `f32` can
    /// never reach, two overrides of one robot, walls that leave no room for a robot.
    fn check_meaningful(&self) -> Result<(), ScenarioError> {
        let [lx, ly] = self.domain.size;
        let dt = self.time.dt;
        let side = lx.max(ly);
        let speeds = std::iter::once(("team.max_speed".to_string(), self.team.max_speed)).chain(
            self.team.overrides.iter().enumerate().filter_map(|(k, o)| {
                o.max_speed
                    .map(|v| (format!("team.overrides[{k}].max_speed"), v))
            }),
        );
        for (field, v) in speeds {
            if v * dt > side {
                return Err(err(
                    field,
                    format!(
                        "{v} moves a robot {} in one tick (time.dt = {dt}), farther than the \
                         domain's side {side}",
                        v * dt
                    ),
                ));
            }
        }
        // A cell gains at most `α_M dt` a tick; in `f32` an increment below half an ulp of
        // the value is lost, so values beyond `α_M dt 2^22` stop growing (with a margin
        // of 2).
        let ActuatorModel::Polynomial(a) = &self.actuator.model;
        let reachable = a.max_action * dt * f64::from(1u32 << 22);
        let targets = std::iter::once(("coverage.target".to_string(), self.coverage.target)).chain(
            self.coverage
                .target_regions
                .iter()
                .enumerate()
                .map(|(i, r)| (format!("coverage.target_regions[{i}].value"), r.value)),
        );
        for (field, v) in targets {
            if v > reachable {
                return Err(err(
                    field,
                    format!(
                        "{v:e} cannot be reached: coverage is accumulated in f32, and the \
                         largest gain of a tick (actuator.max_action x time.dt = {}) is lost \
                         above {reachable:e}",
                        a.max_action * dt
                    ),
                ));
            }
        }
        let overrides = &self.team.overrides;
        for (k, o) in overrides.iter().enumerate() {
            if let Some(j) = overrides[..k].iter().position(|p| p.id == o.id) {
                return Err(err(
                    format!("team.overrides[{k}].id"),
                    format!("robot {} is overridden twice (team.overrides[{j}])", o.id),
                ));
            }
        }
        if self.team.starts.is_none() && !self.has_room_for_a_robot() {
            return Err(err(
                "walls",
                format!(
                    "no free place for a robot of radius {} is left: the walls cover the domain",
                    self.team.radius
                ),
            ));
        }
        self.check_reachable()
    }

    /// Every free cell can be covered: the places a robot can stand form one region, and
    /// every free cell is seen, within the smallest actuator range, from that region.
    /// Refuses an enclosed room (or one whose doors no robot passes) naming its box.
    fn check_reachable(&self) -> Result<(), ScenarioError> {
        if self.walls.is_empty() {
            return Ok(());
        }
        let grid = Grid::new(self.size(), self.domain.resolution);
        let range = (0..self.team.robots)
            .map(|i| self.actuator_of(i).range())
            .fold(f64::INFINITY, f64::min);
        let lost = self.free_space(&grid).unreachable(&grid, range);
        let Some(first) = lost.first() else {
            return Ok(());
        };
        Err(err(
            "walls",
            format!(
                "the free region of {} cells in [{}, {}] x [{}, {}] cannot be reached or \
                 covered from the rest of the domain (no door there that a robot of radius {} \
                 passes, and no place within the actuator range R = {range} that sees it){}; \
                 open a door or fill the region with a wall",
                first.cells,
                first.min.x,
                first.max.x,
                first.min.y,
                first.max.y,
                self.team.radius,
                match lost.len() {
                    1 => String::new(),
                    n => format!(", and {} more such regions", n - 1),
                }
            ),
        ))
    }

    /// Whether a robot's disc fits somewhere clear of the walls (sought as the starts are).
    fn has_room_for_a_robot(&self) -> bool {
        use rand::SeedableRng;
        self.walls.is_empty()
            || self
                .draw_free_place(&mut rand_chacha::ChaCha8Rng::seed_from_u64(0), |_| true)
                .is_some()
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

    pub(crate) fn start_is_free(&self, p: Vector2<f64>) -> bool {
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
