//! Plan the sweep strategy's lanes and shares, and check them against eq. (1).
//!
//! The paper's 100 x 100 square with its actuator (25) and `Λ* = 100`, a team of 4: the
//! lanes the sweep strategy lays, the speed each is swept at, and robot by robot the pieces
//! of its share. Then the coverage the lanes leave across the square, from (1) integrated
//! along each lane at its speed: every cell centre gets at least `Λ*`.
//!
//! Run: `cargo run --release -p coverage --example plan_a_sweep`

use coverage::{Actuator, ActuatorModel, Domain, Grid, LanePlan, PolynomialActuator, SweepParams};
use nalgebra::Vector2;

fn main() {
    let size = Vector2::new(100.0, 100.0);
    let actuator = PolynomialActuator {
        max_action: 5.0,
        full_action_fraction: 0.5,
        range: 10.0,
    };
    let domain = Domain::new(Grid::new(size, 1.0), 3, |_| 100.0, |_| 1.0, 0.0);
    // The team's actuator and k = 1, robots of radius 0.5, ticks of 0.2.
    let params = SweepParams::new(ActuatorModel::Polynomial(actuator), 1.0, 0.5, 0.2);
    let team = 4;
    let plan = LanePlan::new(&domain, team, &params);
    for (k, y) in plan.lanes().iter().enumerate() {
        println!("lane {k}: y = {y:6.2}, swept at {:.3}", plan.speed(k));
    }
    for id in 0..team {
        let pieces: Vec<String> = plan.pieces()[plan.share(id)]
            .iter()
            .map(|p| format!("lane {} x {:.1}..{:.1}", p.lane, p.from, p.to))
            .collect();
        println!("robot {id}: {}", pieces.join(", "));
    }
    // Eq. (1) along a straight lane at speed v: a point at distance y from it gets
    // (1 / v) ∫ α(√(y² + s²)) ds, summed over the lanes (midpoint rule, steps of 0.01).
    let lowest = (0..100)
        .map(|j| {
            let y = j as f64 + 0.5;
            plan.lanes()
                .iter()
                .enumerate()
                .map(|(k, lane)| {
                    let d = y - lane;
                    let steps = 2000;
                    let ds = 20.0 / steps as f64;
                    (0..steps)
                        .map(|i| {
                            let s = -10.0 + (i as f64 + 0.5) * ds;
                            actuator.action((d * d + s * s).sqrt()) * ds
                        })
                        .sum::<f64>()
                        / plan.speed(k)
                })
                .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min);
    println!("lowest coverage the lanes leave across the square: {lowest:.1} (target 100)");
    assert!(lowest >= 100.0, "a cell below target");
}
