//! `world`: the swarm's physics process ([`world_process`] does the work).

use std::process::ExitCode;

use clap::Parser;
use world_process::WorldArgs;

fn main() -> ExitCode {
    match world_process::run(&WorldArgs::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("world: error: {e}");
            ExitCode::FAILURE
        }
    }
}
