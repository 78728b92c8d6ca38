//! `swarm monitor`: follow a running swarm (the follower itself is the `referee` crate).

use std::io::Write;
use std::time::Instant;

use anyhow::{Result, bail};

use crate::flags::MonitorArgs;
use crate::out_dir::create_dir;
use crate::say;
use referee as monitor;

/// `swarm monitor`.
pub fn run(args: &MonitorArgs, log: &logs::Logging) -> Result<()> {
    let result = follow(args, log);
    if let (Err(e), Some(file)) = (&result, &args.error_file) {
        // Best effort: the message is on the terminal already.
        let _ = outcome::write_whole(file, format!("{e:#}").as_bytes());
    }
    result
}

fn follow(args: &MonitorArgs, log: &logs::Logging) -> Result<()> {
    let MonitorArgs {
        swarm,
        referee,
        standby,
        record,
        ..
    } = args;
    let out = args.out.as_deref();
    let role = match (*referee, *standby) {
        (false, _) => monitor::Role::Follower,
        (true, false) => monitor::Role::Referee,
        (true, true) => monitor::Role::Standby,
    };
    if role == monitor::Role::Standby && record.record {
        bail!("a standby referee records no trace (--record is the referee's)");
    }
    let scenario = args.scenario.load()?;
    let options = record.options(&scenario)?;
    if options.is_some() && out.is_none() {
        bail!("--record needs --out (the recording is written there)");
    }
    if options.is_some() {
        log.keep_lines();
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
    let checkpoint: Option<monitor::Checkpoint> =
        (role != monitor::Role::Follower && out.is_some()).then_some(&save);
    let mut observed = monitor::monitor(
        &id,
        &scenario,
        monitor::Following {
            role,
            progress: role != monitor::Role::Standby,
            record: options,
            live: args.live.live,
            checkpoint,
            world_wait: std::time::Duration::from_secs_f64(args.world_wait_s),
        },
    )?;
    let wall = started.elapsed().as_secs_f64();
    // A standby writes only what the referee did not: the run's end when the referee died
    // before it (its last checkpoint says `referee_lost`, or it wrote nothing).
    let writes = match role {
        monitor::Role::Standby => {
            observed.promoted
                && out.is_some_and(|o| {
                    monitor::SwarmSummary::read(&o.join("summary.json"))
                        .map_or(true, |s| s.run.ended == outcome::Ending::RefereeLost)
                })
        }
        _ => true,
    };
    if !writes {
        return Ok(());
    }
    if let Some(out) = out {
        observed.log = log.kept_lines();
        monitor::write_outputs(out, &observed, &scenario, wall, &id)?;
    }
    if role == monitor::Role::Standby {
        tracing::warn!("the referee monitor was gone; its standby wrote the run's outputs");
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
    if observed.first_tick > 0 {
        tracing::info!(
            tick = observed.first_tick,
            "attached at tick {}: the figures below cover the run from there on only \
             (\"partial\": true in summary.json)",
            observed.first_tick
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
