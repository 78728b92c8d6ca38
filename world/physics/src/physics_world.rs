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
///
/// A tick in which no robot can come near a wall or another robot (see
/// `World::is_clear`) is stepped without rapier's pipeline: each robot moves by the same
/// `f32` operations rapier's solver applies to a body without contacts (its position
/// integration, `translation += linvel * dt_substep`, once per solver substep), so the
/// positions are rapier's to the bit (tested against rapier) at a fraction of the cost.
pub struct World {
    physics: PhysicsWorld,
    robots: Vec<RigidBodyHandle>,
    substeps: u32,
    /// Every box a robot can touch: the four boundary walls and the interior walls.
    obstacles: Vec<Rect>,
    robot_radius: f64,
    dt: f64,
    /// Ticks stepped by rapier and ticks moved in the clear, since the start.
    ticks_in_contact: u64,
    ticks_clear: u64,
}

/// How much farther than its travel in a tick a robot must be from every wall and other
/// robot for the tick to be stepped without rapier: 25 times rapier's prediction distance
/// (0.02, within which it makes contact points), so that no contact can arise in the tick,
/// nor be about to when the pipeline takes over again.
const CLEARANCE: f64 = 0.5;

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
        // A contact's points are computed from the poses of each step, never carried over
        // from an earlier step (rapier's "contact recycling" keeps them while a pair moves
        // less than 0.05): a tick's physics is then a function of the state at its start,
        // which is what lets a clear tick skip the pipeline and still give rapier's bits.
        physics.integration_parameters.contact_recycling = false;

        let (lx, ly, t) = (config.size.x, config.size.y, BOUNDARY_THICKNESS);
        let boundary = [
            Rect::new(-t, -t, 0.0, ly + t),    // left
            Rect::new(lx, -t, lx + t, ly + t), // right
            Rect::new(0.0, -t, lx, 0.0),       // bottom
            Rect::new(0.0, ly, lx, ly + t),    // top
        ];
        let obstacles: Vec<Rect> = boundary.iter().chain(&config.walls).copied().collect();
        for wall in &obstacles {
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
            obstacles,
            robot_radius: config.robot_radius,
            dt: config.dt,
            ticks_in_contact: 0,
            ticks_clear: 0,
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
        self.step_with(commands, true);
    }

    /// [`World::step`], moving a clear tick without the pipeline only if `skip_clear`.
    fn step_with(&mut self, commands: &[Vector2<f64>], skip_clear: bool) {
        assert_eq!(commands.len(), self.robots.len(), "one command per robot");
        let commands: Vec<Vector2<f64>> = commands
            .iter()
            .map(|c| {
                if c.x.is_finite() && c.y.is_finite() {
                    *c
                } else {
                    Vector2::zeros()
                }
            })
            .collect();
        if skip_clear && self.is_clear(&commands) {
            self.ticks_clear += 1;
            self.move_in_the_clear(&commands);
            return;
        }
        self.ticks_in_contact += 1;
        self.step_in_contact(&commands);
    }

    /// The tick stepped by rapier's pipeline, `substeps` times.
    fn step_in_contact(&mut self, commands: &[Vector2<f64>]) {
        for _ in 0..self.substeps {
            for (handle, command) in self.robots.iter().zip(commands) {
                self.physics.bodies[*handle].set_linvel(vec2(*command), true);
            }
            self.physics.step();
        }
    }

    /// Whether, moving at `commands` through the tick, every robot stays more than
    /// [`CLEARANCE`] from every wall and every other robot: no contact can arise, and
    /// rapier would move each robot exactly as commanded.
    fn is_clear(&self, commands: &[Vector2<f64>]) -> bool {
        let r = self.robot_radius;
        let travel: Vec<f64> = commands.iter().map(|c| c.norm() * self.dt).collect();
        let positions = self.positions();
        positions.iter().enumerate().all(|(i, p)| {
            let reach = r + travel[i] + CLEARANCE;
            self.obstacles.iter().all(|w| w.distance(*p) > reach)
                && positions[..i]
                    .iter()
                    .enumerate()
                    .all(|(j, q)| (p - q).norm() > 2.0 * r + travel[i] + travel[j] + CLEARANCE)
        })
    }

    /// Moves every robot as rapier's solver moves a body with no contact: per physics step
    /// `num_solver_iterations` substeps of `translation += linvel * (dt / iterations)`, in
    /// rapier's `f32`.
    fn move_in_the_clear(&mut self, commands: &[Vector2<f64>]) {
        let params = &self.physics.integration_parameters;
        let iterations = params.num_solver_iterations;
        let substep_dt = params.dt / iterations as Real;
        let steps = self.substeps as usize * iterations;
        for (handle, command) in self.robots.iter().zip(commands) {
            let body = &mut self.physics.bodies[*handle];
            let linvel = vec2(*command);
            let mut translation = body.translation();
            for _ in 0..steps {
                translation += linvel * substep_dt;
            }
            body.set_linvel(linvel, false);
            body.set_translation(translation, false);
        }
    }

    /// Ticks stepped so far by rapier's pipeline, and ticks moved in the clear.
    pub fn tick_counts(&self) -> (u64, u64) {
        (self.ticks_in_contact, self.ticks_clear)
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

    /// Robots that run into walls, a corner and each other, and apart again, many times:
    /// a world that moves clear ticks without the pipeline stays equal, to the bit, to one
    /// stepped by rapier at every tick.
    #[test]
    fn clear_ticks_move_robots_exactly_as_rapier_does() {
        let starts: Vec<_> = (0..6)
            .map(|i| Vector2::new(6.0 + 13.0 * i as f64, 20.0 + 9.0 * i as f64))
            .collect();
        let mut config = config(starts);
        config.dt = 0.2;
        let mut fast = World::new(&config).unwrap();
        let mut pipeline = World::new(&config).unwrap();
        for k in 0..6000 {
            let commands: Vec<_> = (0..6)
                .map(|i| {
                    // Headings that turn slowly; every third 150 ticks the robots aim at
                    // one point, so they meet there. Speeds from 0.05 to 1.15: slow robots
                    // pressed on or sliding along a wall are where rapier's contact
                    // recycling would carry points across ticks (with it on, this fails).
                    let a = (k as f64 * 0.004 + i as f64 * 1.1).sin() * 3.0;
                    let towards =
                        (Vector2::new(30.0, 40.0) - pipeline.robot(i).position).normalize();
                    if (k / 150) % 3 == 2 {
                        towards
                    } else {
                        Vector2::new(a.cos(), a.sin())
                            * (0.05 + 1.1 * (k as f64 * 0.01 + i as f64).sin().abs())
                    }
                })
                .collect();
            fast.step(&commands);
            pipeline.step_with(&commands, false);
            for i in 0..6 {
                assert_eq!(fast.robot(i), pipeline.robot(i), "robot {i} at tick {k}");
            }
        }
        let (in_contact, clear) = fast.tick_counts();
        assert!(
            clear > 1000 && in_contact > 1000,
            "both kinds of tick, many times: {clear} clear, {in_contact} in contact"
        );
        assert_eq!(pipeline.tick_counts(), (6000, 0));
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
