use nalgebra::Vector2;
use rapier2d::prelude::*;

pub use coverage::Rect;
use scenario::Scenario;

/// What the world is made of. All lengths in the domain's units, times in its time units.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldConfig {
    /// Domain size `(L_x, L_y)`; the domain is `[0, L_x] × [0, L_y]`, walled on all sides.
    pub size: Vector2<f64>,
    /// Interior walls (solid rectangles) in addition to the four boundary walls.
    pub walls: Vec<Rect>,
    /// Radius of every robot's disc body.
    pub robot_radius: f64,
    /// Start positions of the robots; their number is the team size.
    pub starts: Vec<Vector2<f64>>,
    /// Length of one tick.
    pub dt: f64,
    /// Physics sub-steps per tick (the commanded velocity is held through all of them).
    pub substeps: u32,
}

impl WorldConfig {
    /// The world of `scenario` with its robots at `starts`.
    pub fn of(scenario: &Scenario, starts: Vec<Vector2<f64>>) -> WorldConfig {
        WorldConfig {
            size: scenario.size(),
            walls: scenario.wall_boxes(),
            robot_radius: scenario.team.radius,
            starts,
            dt: scenario.time.dt,
            substeps: scenario.time.substeps,
        }
    }
}

/// Why a world could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum WorldError {
    /// A start position puts the robot's disc outside the domain or into a wall.
    StartBlocked { robot: usize },
    /// Two robots' discs overlap at the start.
    StartsOverlap { a: usize, b: usize },
    /// A size, radius or time value is not a positive finite number.
    BadParameter(&'static str),
}

impl std::fmt::Display for WorldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WorldError::StartBlocked { robot } => write!(
                f,
                "robot {robot}: start position puts its disc outside the domain or inside a wall"
            ),
            WorldError::StartsOverlap { a, b } => {
                write!(f, "robots {a} and {b}: start discs overlap")
            }
            WorldError::BadParameter(what) => write!(f, "{what} must be positive and finite"),
        }
    }
}

impl std::error::Error for WorldError {}

/// One robot as the world sees it at the end of a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    pub position: Vector2<f64>,
    pub velocity: Vector2<f64>,
}

/// A rapier2d world of velocity-commanded disc robots.
pub struct World {
    physics: PhysicsWorld,
    robots: Vec<RigidBodyHandle>,
    substeps: u32,
}

/// Thickness of the boundary walls: thick enough that no robot tunnels through.
const BOUNDARY_THICKNESS: f64 = 10.0;

impl World {
    /// Builds the world: boundary walls, interior walls and one dynamic disc per start.
    pub fn new(config: &WorldConfig) -> Result<World, WorldError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !(positive(config.size.x) && positive(config.size.y)) {
            return Err(WorldError::BadParameter("domain size"));
        }
        if !positive(config.robot_radius) {
            return Err(WorldError::BadParameter("robot radius"));
        }
        if !positive(config.dt) || config.substeps == 0 {
            return Err(WorldError::BadParameter("dt and substeps"));
        }
        for (i, p) in config.starts.iter().enumerate() {
            if !start_is_free(config, *p) {
                return Err(WorldError::StartBlocked { robot: i });
            }
            for (j, q) in config.starts.iter().enumerate().take(i) {
                if (p - q).norm() < 2.0 * config.robot_radius {
                    return Err(WorldError::StartsOverlap { a: j, b: i });
                }
            }
        }

        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        physics.integration_parameters.dt = (config.dt / config.substeps as f64) as Real;

        let (lx, ly, t) = (config.size.x, config.size.y, BOUNDARY_THICKNESS);
        let boundary = [
            Rect::new(-t, -t, 0.0, ly + t),    // left
            Rect::new(lx, -t, lx + t, ly + t), // right
            Rect::new(0.0, -t, lx, 0.0),       // bottom
            Rect::new(0.0, ly, lx, ly + t),    // top
        ];
        for wall in boundary.iter().chain(&config.walls) {
            let half = (wall.max - wall.min) / 2.0;
            let centre = (wall.min + wall.max) / 2.0;
            physics.insert(
                RigidBodyBuilder::fixed().translation(vec2(centre)),
                ColliderBuilder::cuboid(half.x as Real, half.y as Real)
                    .friction(0.0)
                    .restitution(0.0),
            );
        }

        let robots = config
            .starts
            .iter()
            .map(|start| {
                physics
                    .insert(
                        RigidBodyBuilder::dynamic()
                            .translation(vec2(*start))
                            .lock_rotations()
                            .can_sleep(false),
                        ColliderBuilder::ball(config.robot_radius as Real)
                            .friction(0.0)
                            .restitution(0.0)
                            .friction_combine_rule(CoefficientCombineRule::Min)
                            .restitution_combine_rule(CoefficientCombineRule::Min),
                    )
                    .0
            })
            .collect();

        Ok(World {
            physics,
            robots,
            substeps: config.substeps,
        })
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.robots.len()
    }

    /// Whether the world has no robots.
    pub fn is_empty(&self) -> bool {
        self.robots.is_empty()
    }

    /// Advances one tick: every robot is commanded `commands[i]` through all sub-steps.
    ///
    /// # Panics
    /// If `commands.len()` differs from the number of robots (a programming error).
    pub fn step(&mut self, commands: &[Vector2<f64>]) {
        assert_eq!(commands.len(), self.robots.len(), "one command per robot");
        for _ in 0..self.substeps {
            for (handle, command) in self.robots.iter().zip(commands) {
                let command = if command.x.is_finite() && command.y.is_finite() {
                    *command
                } else {
                    Vector2::zeros()
                };
                self.physics.bodies[*handle].set_linvel(vec2(command), true);
            }
            self.physics.step();
        }
    }

    /// Robot `i` as it stands after the last tick.
    pub fn robot(&self, i: usize) -> Robot {
        let body = &self.physics.bodies[self.robots[i]];
        Robot {
            position: from_vec(body.translation()),
            velocity: from_vec(body.linvel()),
        }
    }

    /// Every robot's position, in robot order.
    pub fn positions(&self) -> Vec<Vector2<f64>> {
        (0..self.len()).map(|i| self.robot(i).position).collect()
    }
}

/// Whether a robot disc centred at `p` lies in the domain and clear of every wall.
fn start_is_free(config: &WorldConfig, p: Vector2<f64>) -> bool {
    let r = config.robot_radius;
    p.x.is_finite()
        && p.y.is_finite()
        && p.x >= r
        && p.y >= r
        && p.x <= config.size.x - r
        && p.y <= config.size.y - r
        && config.walls.iter().all(|w| w.distance(p) >= r)
}

fn vec2(v: Vector2<f64>) -> Vector {
    Vector::new(v.x as Real, v.y as Real)
}

fn from_vec(v: Vector) -> Vector2<f64> {
    Vector2::new(v.x as f64, v.y as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(starts: Vec<Vector2<f64>>) -> WorldConfig {
        WorldConfig {
            size: Vector2::new(100.0, 100.0),
            walls: vec![Rect::new(50.0, 0.0, 52.0, 60.0)],
            robot_radius: 0.5,
            starts,
            dt: 0.1,
            substeps: 4,
        }
    }

    #[test]
    fn a_free_robot_moves_exactly_as_commanded() {
        let mut world = World::new(&config(vec![Vector2::new(10.0, 10.0)])).unwrap();
        for _ in 0..100 {
            world.step(&[Vector2::new(1.0, 0.5)]);
        }
        let p = world.robot(0).position;
        assert!((p - Vector2::new(20.0, 15.0)).norm() < 1e-3, "{p}");
    }

    #[test]
    fn boundary_walls_stop_robots() {
        let mut world = World::new(&config(vec![Vector2::new(3.0, 80.0)])).unwrap();
        for _ in 0..200 {
            world.step(&[Vector2::new(-1.0, 1.0)]);
        }
        let p = world.robot(0).position;
        // A disc of radius 0.5 pressed into the corner: centre within rapier's contact
        // tolerance of (0.5, 99.5), never through a wall.
        assert!(
            (p.x - 0.5).abs() < 0.02,
            "stopped at the left wall: {}",
            p.transpose()
        );
        assert!(
            (p.y - 99.5).abs() < 0.02,
            "and at the top: {}",
            p.transpose()
        );
    }

    #[test]
    fn interior_walls_stop_robots() {
        let mut world = World::new(&config(vec![Vector2::new(40.0, 30.0)])).unwrap();
        for _ in 0..300 {
            world.step(&[Vector2::new(1.0, 0.0)]);
        }
        let p = world.robot(0).position;
        assert!(
            p.x <= 49.5 + 1e-3 && p.x > 49.3,
            "stopped at the wall's face: {p}"
        );
        assert!((p.y - 30.0).abs() < 1e-3, "{p}");
    }

    #[test]
    fn robots_collide_with_each_other() {
        let starts = vec![Vector2::new(10.0, 20.0), Vector2::new(20.0, 20.0)];
        let mut world = World::new(&config(starts)).unwrap();
        for _ in 0..200 {
            world.step(&[Vector2::new(1.0, 0.0), Vector2::new(-1.0, 0.0)]);
        }
        let (a, b) = (world.robot(0).position, world.robot(1).position);
        assert!(
            (a - b).norm() >= 1.0 - 0.02,
            "discs may not overlap: {a} {b}"
        );
    }

    #[test]
    fn bad_starts_are_rejected() {
        assert_eq!(
            World::new(&config(vec![Vector2::new(51.0, 10.0)])).err(),
            Some(WorldError::StartBlocked { robot: 0 })
        );
        assert_eq!(
            World::new(&config(vec![Vector2::new(0.2, 10.0)])).err(),
            Some(WorldError::StartBlocked { robot: 0 })
        );
        let overlapping = vec![Vector2::new(10.0, 10.0), Vector2::new(10.5, 10.0)];
        assert_eq!(
            World::new(&config(overlapping)).err(),
            Some(WorldError::StartsOverlap { a: 0, b: 1 })
        );
    }

    #[test]
    fn stepping_is_deterministic() {
        let run = || {
            let starts = (0..8)
                .map(|i| Vector2::new(10.0 + 5.0 * i as f64, 40.0))
                .collect();
            let mut world = World::new(&config(starts)).unwrap();
            for k in 0..300 {
                let cmds: Vec<_> = (0..8)
                    .map(|i| {
                        let a = (k * (i + 1)) as f64 * 0.01;
                        Vector2::new(a.cos(), a.sin())
                    })
                    .collect();
                world.step(&cmds);
            }
            world.positions()
        };
        assert_eq!(run(), run());
    }
}
