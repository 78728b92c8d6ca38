//! Drive a team with the coverage core alone: no physics, no processes.
//!
//! Four robots with the paper's actuator (25) and control law (5)-(11) cover a 60 x 60
//! square with the hierarchical strategy (22); they move exactly as commanded (`ṗ = u`,
//! eq. (18)), meet within `r_c` and share maps (Section II). Each tick is the four stages
//! of the simulator's tick: meet, act, move, cover.
//!
//! Run: `cargo run --release -p coverage --example drive_a_team`

use coverage::hierarchy::levels_for;
use coverage::{Agent, AgentParams, Domain, Grid, TeamCoverage, meet_team};
use nalgebra::Vector2;

fn main() {
    let size = Vector2::new(60.0, 60.0);
    // Λ* = 100 and Φ = 1 everywhere; the number of levels J from (20).
    let domain = Domain::new(
        Grid::new(size, 1.0),
        levels_for(size, 10.0),
        |_| 100.0,
        |_| 1.0,
        0.0,
    );
    // The paper's robot under the default reading: its actuator (25) of range 10, the
    // control law's gains, the hierarchical strategy and its conflict rule, r_c = 20.
    let params = AgentParams::paper(size);
    let starts = [(5.0, 5.0), (8.0, 5.0), (55.0, 30.0), (30.0, 55.0)];
    let team = starts.len();
    let mut agents: Vec<Agent> = starts
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| Agent::new(&domain, team, i, Vector2::new(x, y), params))
        .collect();
    let alive = vec![true; team];
    let mut coverage = TeamCoverage::new(&domain);
    let (dt, samples) = (0.5, 2);
    for tick in 1..=20_000u64 {
        // 1. Meet: maps and the conflict rule, from the states of the start of the tick.
        meet_team(&domain, &mut agents, &alive);
        // 2. Act: objective (22) and action (11).
        let velocities: Vec<Vector2<f64>> =
            agents.iter_mut().map(|a| a.act(&domain).velocity).collect();
        // 3. Move (no walls here but the domain's edges) and 4. cover, eq. (1).
        let changed: Vec<_> = agents
            .iter_mut()
            .zip(&velocities)
            .map(|(agent, v)| {
                let to = (agent.position() + v * dt).map(|c| c.clamp(0.5, 59.5));
                agent.advance(&domain, to, dt, samples, tick)
            })
            .collect();
        // The team's true coverage, eq. (4), from every robot's own map.
        for (i, written) in changed.iter().enumerate() {
            coverage.update(&domain, i, |j| agents[j].memory().own(), written);
        }
        if tick % 200 == 0 || coverage.noncovered() == 0 {
            let e = coverage.error(&domain);
            println!("t = {:6.1}  e_Dx = {e:.4}", tick as f64 * dt);
        }
        if coverage.noncovered() == 0 {
            println!("covered at t = {:.1}", tick as f64 * dt);
            return;
        }
    }
    println!("not covered within the time cap");
}
