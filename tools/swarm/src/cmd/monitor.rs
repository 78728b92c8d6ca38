//! `swarm monitor`: follow a running swarm (the follower itself is `crate::monitor`).

use std::io::Write;
use std::time::Instant;

use anyhow::{Result, bail};

use crate::flags::{MonitorArgs, create_dir};
use crate::{monitor, say};

/// `swarm monitor`.
pub fn run(args: &MonitorArgs) -> Result<()> {
    let MonitorArgs {
        swarm,
        referee,
        record,
        ..
    } = args;
    let (out, referee) = (args.out.as_deref(), *referee);
    let scenario = args.scenario.load()?;
    let options = record.options(&scenario)?;
    if options.is_some() && out.is_none() {
        bail!("--record needs --out (the trace is written there)");
    }
    let id = protocol::SwarmId::new(swarm).map_err(anyhow::Error::msg)?;
    if let Some(out) = out {
        create_dir(out)?;
    }
    let started = Instant::now();
    // A referee writing outputs leaves the run as seen so far about every second, so that
    // its death loses at most that (`ended`: `referee_lost`).
    let save = |so_far: &monitor::Observed| match out {
        Some(out) => {
            monitor::write_outputs(out, so_far, &scenario, started.elapsed().as_secs_f64(), &id)
        }
        None => Ok(()),
    };
    let checkpoint: Option<monitor::Checkpoint> = (referee && out.is_some()).then_some(&save);
    let observed = monitor::monitor(
        &id,
        &scenario,
        args.seed.or_scenario(&scenario),
        referee,
        true,
        options,
        checkpoint,
    )?;
    let wall = started.elapsed().as_secs_f64();
    if let Some(out) = out {
        monitor::write_outputs(out, &observed, &scenario, wall, &id)?;
    }
    let s = &observed.summary;
    if s.ended == outcome::Ending::WorldDied {
        bail!(
            "the world process died at tick {}, before the end of the run{}",
            s.ticks,
            out.map_or(String::new(), |o| format!(
                ": wrote what was seen until then to {}/summary.json",
                o.display()
            ))
        );
    }
    say!(
        "swarm {}: {} after {} ticks, e_Dx = {:.3e}, total path {:.1}",
        id.as_str(),
        if s.completed {
            "covered"
        } else {
            "not covered"
        },
        s.ticks,
        s.final_error,
        s.path_total
    );
    Ok(())
}
