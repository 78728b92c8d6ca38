//! Robots held in place by what the paper's model has no part for. The paper's robots are
//! points; ours are discs that collide (rapier2d), and in a corridor two robots heading
//! for each other along its middle meet head-on and push, each against the other, for as
//! long as the run lasts (`maze-32-32-2`, seed 180: two such pairs from t = 2000 to the
//! time cap, their maps holding 500 cells not covered). A [`JamWatch`] sees a robot that
//! was commanded at speed for [`JAM_TIME`] and stayed within [`JAM_DISTANCE`] of where it
//! was, and turns its command a quarter turn to its right for [`SIDESTEP_TIME`]: two robots
//! face to face each step to their own right, opposite sides, and pass ("keep right", as
//! on a road). Each robot sees only its own motion; the same rule in every strategy.

use nalgebra::Vector2;

use crate::controller::Action;

/// How long a robot commanded at speed must stay within [`JAM_DISTANCE`] of a point to
/// count as held there (time units: 50 ticks of the paper's 0.2).
pub const JAM_TIME: f64 = 10.0;
/// Within this of where it was, a robot has not got anywhere (half a robot's diameter of
/// the paper's robots).
pub const JAM_DISTANCE: f64 = 0.5;
/// How long a held robot steps aside.
pub const SIDESTEP_TIME: f64 = 3.0;
/// At least this fraction of its maximum speed, a robot counts as commanded to move (one
/// that dwells to cover where it is moves slowly on purpose).
pub const MOVING_FRACTION: f64 = 0.5;

/// Watches one robot's motion against its commands (see the module's doc).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JamWatch {
    /// Where the robot was when it last got somewhere, and for how long since it has been
    /// commanded at speed without getting [`JAM_DISTANCE`] away.
    anchor: Option<Vector2<f64>>,
    held: f64,
    /// Time left of a step aside.
    sidestep: f64,
    /// The speed last commanded, as a fraction of the robot's maximum.
    commanded: f64,
}

impl JamWatch {
    /// Whether the robot is stepping aside.
    pub fn sidestepping(&self) -> bool {
        self.sidestep > 0.0
    }

    /// `action` as the robot is to carry it out: a quarter turn to the right while it
    /// steps aside. Notes the speed commanded (of the robot's `max_speed`).
    pub fn steer(&mut self, mut action: Action, max_speed: f64) -> Action {
        self.commanded = action.velocity.norm() / max_speed.max(f64::MIN_POSITIVE);
        if self.sidestepping() {
            let right = |v: Vector2<f64>| Vector2::new(v.y, -v.x);
            action.velocity = right(action.velocity);
            action.local = right(action.local);
            action.global = right(action.global);
        }
        action
    }

    /// The robot moved to `to` in `dt`.
    pub fn moved(&mut self, to: Vector2<f64>, dt: f64) {
        if self.sidestepping() {
            // (what is left of it below a rounding error is nothing)
            self.sidestep -= dt;
            if self.sidestep < 1e-9 {
                self.sidestep = 0.0;
            }
            self.anchor = Some(to);
            return;
        }
        let near = self.anchor.is_some_and(|a| (to - a).norm() < JAM_DISTANCE);
        if !near || self.commanded < MOVING_FRACTION {
            self.anchor = Some(to);
            self.held = 0.0;
            return;
        }
        self.held += dt;
        if self.held >= JAM_TIME - 1e-9 {
            self.held = 0.0;
            self.sidestep = SIDESTEP_TIME;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn forward() -> Action {
        Action {
            velocity: Vector2::new(1.0, 0.0),
            local: Vector2::zeros(),
            global: Vector2::new(1.0, 0.0),
            local_error: 0.0,
        }
    }

    #[test]
    fn a_robot_held_at_speed_steps_to_its_right_then_goes_on() {
        let mut jam = JamWatch::default();
        let p = Vector2::new(10.0, 10.0);
        let dt = 0.2;
        // Pushing against something for just under JAM_TIME (the first move sets where it
        // stands): still its own command.
        for _ in 0..50 {
            assert_eq!(jam.steer(forward(), 1.0).velocity, Vector2::new(1.0, 0.0));
            jam.moved(p + Vector2::new(0.01, 0.0), dt);
        }
        jam.steer(forward(), 1.0);
        jam.moved(p, dt);
        assert!(jam.sidestepping(), "held for 50 ticks of 0.2");
        let turned = jam.steer(forward(), 1.0);
        assert_eq!(
            turned.velocity,
            Vector2::new(0.0, -1.0),
            "a quarter turn right"
        );
        assert_eq!(turned.global, Vector2::new(0.0, -1.0));
        for _ in 0..15 {
            jam.steer(forward(), 1.0);
            jam.moved(p, dt);
        }
        assert!(!jam.sidestepping(), "for SIDESTEP_TIME only");
        assert_eq!(jam.steer(forward(), 1.0).velocity, Vector2::new(1.0, 0.0));
    }

    #[test]
    fn robots_that_move_or_dwell_are_not_held() {
        let (mut moving, mut dwelling) = (JamWatch::default(), JamWatch::default());
        let dt = 0.2;
        let slow = Action {
            velocity: Vector2::new(0.3, 0.0),
            ..forward()
        };
        for k in 0..1000 {
            moving.steer(forward(), 1.0);
            moving.moved(Vector2::new(0.2 * k as f64, 0.0), dt);
            dwelling.steer(slow, 1.0);
            dwelling.moved(Vector2::new(5.0, 5.0), dt);
            assert!(
                !moving.sidestepping() && !dwelling.sidestepping(),
                "tick {k}"
            );
        }
    }
}
