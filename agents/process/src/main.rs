//! `agent`: one robot of a coverage swarm as a process ([`agent_process`] does the work).

use std::process::ExitCode;

use agent_process::AgentArgs;
use clap::Parser;

fn main() -> ExitCode {
    let args = AgentArgs::parse();
    let who = logs::Who::new("agent").robot(args.id).swarm(&args.swarm);
    let _log = match logs::init(&who, &args.log) {
        Ok(log) => log,
        Err(e) => {
            eprintln!("agent {}: error: {e}", args.id);
            return ExitCode::FAILURE;
        }
    };
    match agent_process::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e}");
            ExitCode::FAILURE
        }
    }
}
