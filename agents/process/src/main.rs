//! `agent`: one robot of a coverage swarm as a process ([`agent_process`] does the work).

use std::process::ExitCode;

use agent_process::AgentArgs;
use clap::Parser;

fn main() -> ExitCode {
    let args = AgentArgs::parse();
    match agent_process::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("agent {}: error: {e}", args.id);
            ExitCode::FAILURE
        }
    }
}
