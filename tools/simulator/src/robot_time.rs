//! Where a team's robot-time goes: at each tick, each robot is covering (the team has not
//! covered some free point its actuator reaches), misled (only its memory holds such a
//! point: it has not heard of a peer's coverage there), travelling to an objective the team
//! has not covered yet, or heading for one that it has (or for none).
//!
//! The classes read the team's true coverage ([`TeamCoverage`]), which no robot knows, so
//! they measure a run from outside without changing it. Used by the `robot_time` example
//! (docs/rooms-and-maps.md, "Rooms and walls").

use coverage::{Agent, Domain, TeamCoverage};
use nalgebra::Vector2;

use crate::Simulation;

/// What one robot spends one tick on ([`activity`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activity {
    /// A free grid cell within the actuator's range (and in its line of sight, when the
    /// domain has it) is not covered by the team.
    Covering,
    /// Not covering, but the robot's memory (the sum of the maps it holds) has such a cell
    /// not covered: it acts on coverage it has not heard of.
    Misled,
    /// Neither: moving to an objective cell of which some free grid cell is not covered.
    Travelling,
    /// Neither, with an objective cell the team has covered, or none (the sweep chooses no
    /// objective cells: all its travel is counted here).
    ToCovered,
}

impl Activity {
    /// Every activity, in the order of [`RobotTime::fractions`].
    pub const ALL: [Activity; 4] = [
        Activity::Covering,
        Activity::Misled,
        Activity::Travelling,
        Activity::ToCovered,
    ];

    /// The name printed in tables.
    pub fn name(self) -> &'static str {
        match self {
            Activity::Covering => "covering",
            Activity::Misled => "misled",
            Activity::Travelling => "travelling",
            Activity::ToCovered => "to_covered",
        }
    }
}

/// Whether some free grid cell within `range` of `p`, and in its line of sight when the
/// domain has it, is not covered under `coverage`.
fn lack_within(
    domain: &Domain,
    p: Vector2<f64>,
    range: f64,
    coverage: impl Fn(usize) -> f32,
) -> bool {
    let grid = domain.grid();
    let free = domain.free_space();
    let lo = p - Vector2::new(range, range);
    let hi = p + Vector2::new(range, range);
    grid.rect_between(lo, hi).cells().any(|(ix, iy)| {
        let i = grid.index(ix, iy);
        let x = grid.centre(ix, iy);
        free.is_free(i)
            && (x - p).norm_squared() < range * range
            && !domain.is_covered(i, coverage(i))
            && (!free.line_of_sight() || free.clear_path(p, x))
    })
}

/// What `agent` spends this tick on, given the team's true coverage `team`.
pub fn activity(domain: &Domain, team: &TeamCoverage, agent: &Agent) -> Activity {
    let p = agent.position();
    let range = coverage::Actuator::range(&agent.params().actuator);
    if lack_within(domain, p, range, |i| team.coverage(i)) {
        return Activity::Covering;
    }
    if lack_within(domain, p, range, |i| agent.memory().sum_of_maps(i)) {
        return Activity::Misled;
    }
    let open = agent.objective().is_some_and(|o| {
        domain
            .hierarchy()
            .cells_in(domain.grid(), o.cell)
            .any(|(_, _, i)| {
                domain.free_space().is_free(i) && !domain.is_covered(i, team.coverage(i))
            })
    });
    if open {
        Activity::Travelling
    } else {
        Activity::ToCovered
    }
}

/// Robot-ticks per [`Activity`], summed over the robots alive and the ticks observed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RobotTime {
    ticks: [u64; 4],
}

impl RobotTime {
    /// Counts what every live robot of `sim` spends its coming tick on.
    pub fn observe(&mut self, sim: &Simulation) {
        for (agent, alive) in sim.agents().iter().zip(sim.alive()) {
            if *alive {
                let a = activity(sim.domain(), sim.team_coverage(), agent);
                self.ticks[a as usize] += 1;
            }
        }
    }

    /// Runs `sim` to its end, observing every tick.
    pub fn of_run(sim: &mut Simulation) -> RobotTime {
        let mut time = RobotTime::default();
        while !sim.is_over() {
            time.observe(sim);
            sim.step();
        }
        time
    }

    /// Robot-ticks spent on `activity`.
    pub fn ticks(&self, activity: Activity) -> u64 {
        self.ticks[activity as usize]
    }

    /// Every robot-tick observed.
    pub fn total(&self) -> u64 {
        self.ticks.iter().sum()
    }

    /// The share of the robot-ticks of each activity, in [`Activity::ALL`]'s order
    /// (zeros when nothing was observed).
    pub fn fractions(&self) -> [f64; 4] {
        let total = self.total().max(1) as f64;
        self.ticks.map(|t| t as f64 / total)
    }

    /// The sum of two tallies.
    pub fn plus(mut self, other: RobotTime) -> RobotTime {
        for (a, b) in self.ticks.iter_mut().zip(other.ticks) {
            *a += b;
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scenario::Scenario;

    fn maze() -> Scenario {
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/maze.toml");
        Scenario::load(Some(std::path::Path::new(file))).expect("the shipped maze")
    }

    #[test]
    fn every_robot_covers_at_the_start_and_every_live_robot_tick_is_counted() {
        let mut sim = Simulation::new(&Scenario::default(), 3).expect("the default");
        let mut time = RobotTime::default();
        time.observe(&sim);
        assert_eq!(time.ticks(Activity::Covering), 4, "nothing is covered yet");
        let ticks = 200;
        for _ in 1..ticks {
            sim.step();
            time.observe(&sim);
        }
        assert_eq!(time.total(), 4 * ticks);
        assert!((time.fractions().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_finished_run_ends_with_nothing_to_cover_and_a_maze_run_travels() {
        let mut sim = Simulation::new(&maze(), 1).expect("the maze");
        let time = RobotTime::of_run(&mut sim);
        assert!(sim.is_complete());
        // Once the team has covered everything, no robot is covering or travelling to an
        // open cell: whatever it does is counted misled or heading for covered cells.
        let d = sim.domain();
        for agent in sim.agents() {
            let a = activity(d, sim.team_coverage(), agent);
            assert!(matches!(a, Activity::Misled | Activity::ToCovered), "{a:?}");
        }
        // The maze's robots must go through corridors they or others have covered.
        assert!(time.ticks(Activity::Travelling) > 0, "{time:?}");
        assert!(
            time.ticks(Activity::Covering) > time.total() / 2,
            "{time:?}"
        );
    }
}
