//! Load a scenario, edit it in code, and see what validation says.
//!
//! Starts from the paper's Section IV setup (`swarm scenario` prints it), makes a room of it
//! with a wall and a door, checks it, shows a refusal naming its field, and prints the
//! TOML that `swarm simulate FILE` would take.
//!
//! Run: `cargo run --release -p scenario --example edit_a_scenario [FILE]`

use scenario::{Box2, Scenario};

fn main() {
    let path = std::env::args().nth(1);
    let mut s = match Scenario::load(path.as_deref().map(std::path::Path::new)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    println!(
        "{} robots in a {} x {} domain, J = {} levels, r_c = {}",
        s.team.robots,
        s.domain.size[0],
        s.domain.size[1],
        s.build_domain().hierarchy().levels(),
        s.team.comm_radius
    );

    // A wall across the middle with a door at the top.
    s.walls.push(Box2 {
        min: [49.0, 0.0],
        max: [51.0, 80.0],
    });
    s.team.robots = 6;
    match s.validate() {
        Ok(()) => println!("with a wall and 6 robots: valid"),
        Err(e) => println!("with a wall and 6 robots: {e}"),
    }

    // Bad values are refused with the field at fault.
    let mut bad = s.clone();
    bad.team.comm_radius = -1.0;
    println!("r_c = -1: {}", bad.validate().unwrap_err());

    println!("--- the edited scenario as TOML ---\n{}", s.to_toml());
}
