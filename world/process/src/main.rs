//! `world`: the swarm's physics process ([`world_process`] does the work).

use std::process::ExitCode;

use clap::Parser;
use world_process::WorldArgs;

fn main() -> ExitCode {
    let args = WorldArgs::parse();
    let _log = match logs::init(&logs::Who::new("world").swarm(&args.swarm), &args.log) {
        Ok(log) => log,
        Err(e) => {
            eprintln!("world: error: {e}");
            return ExitCode::FAILURE;
        }
    };
    match world_process::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e}");
            ExitCode::FAILURE
        }
    }
}
