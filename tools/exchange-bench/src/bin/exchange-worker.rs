//! `exchange-worker`: one agent process of `swarm bench exchange`, started by the benchmark
//! (not by hand): it covers along its path, writes its delta for its peers and merges
//! theirs, tick by tick, over the transport it is given.

use std::process::ExitCode;

use clap::Parser;
use exchange_bench::{Transport, WorkerArgs, Workload, worker};

#[derive(Parser)]
#[command(
    name = "exchange-worker",
    version,
    about = "One agent process of `swarm bench exchange` (started by it)"
)]
struct Args {
    /// `iceoryx2`, `socket` or `floor` (a bare lock step: `--rendezvous` is its shared file).
    #[arg(long)]
    transport: String,
    /// The swarm id (iceoryx2) or the socket directory (socket) the benchmark set up.
    #[arg(long)]
    rendezvous: String,
    /// This agent's id, 0-based.
    #[arg(long)]
    id: usize,
    /// Team size.
    #[arg(long)]
    agents: usize,
    /// Grid cell edge.
    #[arg(long)]
    resolution: f64,
    /// Ticks to run, warm-up included.
    #[arg(long)]
    ticks: u64,
}

fn main() -> ExitCode {
    let a = Args::parse();
    let run = || -> anyhow::Result<()> {
        if a.transport == "floor" {
            return exchange_bench::floor::agent(std::path::Path::new(&a.rendezvous));
        }
        if a.id >= a.agents {
            anyhow::bail!("--id {} does not exist in a team of {}", a.id, a.agents);
        }
        worker(&WorkerArgs {
            transport: Transport::parse(&a.transport)?,
            rendezvous: a.rendezvous.clone(),
            id: a.id,
            workload: Workload {
                agents: a.agents,
                resolution: a.resolution,
                ticks: a.ticks,
            },
        })
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("exchange-worker {}: error: {e:#}", a.id);
            ExitCode::FAILURE
        }
    }
}
