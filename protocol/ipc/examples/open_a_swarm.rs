//! Open a swarm's services with `protocol`: the world's clock and an agent's report, over
//! iceoryx2 shared memory, in one process for the sake of the example (the `world` and
//! `agent` binaries do the same from separate processes).
//!
//! A fresh swarm id gets its own namespace (prefix and root folder); the world publishes
//! the poses of tick 0 and wakes everybody; the agent waits for the wake-up, checks what it
//! reads (nothing from shared memory is trusted unchecked), and answers with a report;
//! `LastOneOut` removes the swarm's files when the last node is gone.
//!
//! Run: `cargo run --release -p protocol --example open_a_swarm`

use std::time::Duration;

use protocol::messages::{RobotPose, check_clock, check_report};
use protocol::{Report, Swarm, SwarmId, phase, report};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (team, tiles) = (2, 169);
    let id = SwarmId::fresh();
    let _cleanup = protocol::LastOneOut(id.clone());
    println!("swarm {}: files under {}", id.as_str(), id.root().display());

    // The world's side.
    let world = Swarm::join(&id, "world", team, tiles)?;
    let clock = world.clock_publisher()?;
    let wake_all = world.from_world_notifier()?;
    let reports = world.report_subscriber()?;
    let world_listener = world.to_world_listener()?;

    // An agent's side (another process in a real swarm).
    let agent = Swarm::join(&id, "agent-0", team, tiles)?;
    let poses_in = agent.clock_subscriber()?;
    let from_world = agent.from_world_listener()?;
    let report_out = agent.report_publisher()?;
    let wake_world = agent.to_world_notifier()?;

    // The world publishes the poses of tick 0 ...
    let sample = clock.loan_slice_uninit(team)?;
    let mut sample = sample.write_from_fn(|i| RobotPose {
        x: 10.0 + 30.0 * i as f64,
        y: 20.0,
        alive: 1,
        pid: 0,
    });
    let h = sample.user_header_mut();
    h.tick = 0;
    h.phase = phase::POSES;
    h.robots = team as u32;
    sample.send()?;
    wake_all.notify()?;

    // ... the agent wakes, reads and checks them, and answers.
    agent.wait(&from_world, Duration::from_secs(1))?;
    let sample = poses_in.receive()?.ok_or("no clock sample")?;
    check_clock(sample.user_header(), sample.payload(), team)?;
    println!(
        "agent 0 read tick {}: it is at ({}, {})",
        sample.user_header().tick,
        sample.payload()[0].x,
        sample.payload()[0].y
    );
    report_out.send_copy(Report::command(0, 0, [0.5, 0.0]))?;
    wake_world.notify()?;

    // The world reads the command.
    world.wait(&world_listener, Duration::from_secs(1))?;
    let r = *reports.receive()?.ok_or("no report")?;
    check_report(&r, team)?;
    assert_eq!(r.kind, report::COMMAND);
    println!(
        "the world read agent {}'s command {:?}",
        r.robot, r.velocity
    );
    Ok(())
}
