//! One benchmark agent process (the `exchange-worker` binary).

use crate::{ExchangeAgent, Transport, Workload, iceoryx_worker, socket_worker};
use anyhow::Result;

/// The arguments of a benchmark agent process (`exchange-worker`, started by the
/// benchmark).
pub struct WorkerArgs {
    pub transport: Transport,
    pub rendezvous: String,
    pub id: usize,
    pub workload: Workload,
}

/// A benchmark agent process.
pub fn worker(args: &WorkerArgs) -> Result<()> {
    let mut agent = ExchangeAgent::new(&args.workload, args.id)?;
    match args.transport {
        Transport::Iceoryx2 => iceoryx_worker(args, &mut agent),
        Transport::Socket => socket_worker(args, &mut agent),
    }
}
