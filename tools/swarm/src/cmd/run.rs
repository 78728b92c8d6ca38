//! `swarm run`: the swarm as processes (the launcher is `crate::launch`).

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use outcome::Ending;

use crate::flags::RunArgs;
use crate::{launch, say};
use referee::SwarmSummary;

/// `swarm run`.
pub fn run(args: &RunArgs, log: &logs::Logging) -> Result<()> {
    let (scenario, kills) = scenario_of(args)?;
    let state_memory = args.state_memory.state_memory;
    crate::capacity::check(&scenario, state_memory, args.memory_limit)
        .map_err(|e| anyhow::anyhow!("--agents {}: {e}", scenario.team.robots))?;
    // The swarm's id first: every line the launcher logs from here on carries it.
    let id = protocol::SwarmId::fresh();
    log.name_swarm(id.as_str());
    let claimed = args.out.claim(
        "run",
        &[
            "summary.json",
            "error.csv",
            recording::FILE_NAME,
            "scenario.toml",
        ],
    )?;
    let out = claimed.path();
    let logs = claimed.fresh_folder("logs")?;
    // The launcher's own lines too, unless `--log-file` sent them elsewhere.
    log.also_to(&logs.join("swarm.log"))?;
    crate::cmd::clean::warn_of_dead_swarms();
    let referee_error_file =
        RemovedAtEnd(std::env::temp_dir().join(format!("swarm-{}-referee-error", id.as_str())));
    let started = Instant::now();
    let (startup_s, deadline_ms) = args.patience.resolve(scenario.team.robots);
    let plan = launch::Plan {
        realtime: args.realtime,
        record: Some(args.record.clone()),
        live: args.live.live,
        kills,
        restart: args.restart,
        world_stats: None,
        state_memory,
        standby: true,
        startup_s,
        deadline_ms,
        out_lock: claimed.lock_fd(),
        referee_error: Some(referee_error_file.0.clone()),
        memory_limit: args.memory_limit,
        logs: Some(launch::ChildLogs {
            format: log.format(),
            dir: logs,
        }),
    };
    let outcome = launch::launch(&scenario, &id, out, &plan)?;
    let wall = started.elapsed().as_secs_f64();
    for (role, status) in &outcome.failures {
        tracing::warn!("{role} ended with {status}");
    }
    // What ended the referee, if an error did (a full disk, say): said last, which is where
    // a user looks.
    let referee_error = std::fs::read_to_string(&referee_error_file.0).ok();
    let written = summary_of(out, &outcome, referee_error.as_deref())?;
    for d in &outcome.deaths {
        tracing::info!(
            tick = d.tick,
            agent = d.agent,
            "killed agent {} at tick {}",
            d.agent,
            d.tick
        );
    }
    let completed = written.run.completed;
    say!(
        "{} agent processes, {}: {} at t = {}, total path {:.1}, {wall:.2} s (swarm {})",
        scenario.team.robots,
        scenario.strategy.kind,
        if completed { "covered" } else { "NOT covered" },
        written
            .run
            .t_complete
            .map_or("-".into(), |t| format!("{t:.1}")),
        written.run.path_total,
        id.as_str()
    );
    say!("wrote {}/summary.json and error.csv", out.display());
    judge(
        &outcome,
        &written,
        referee_error.as_deref(),
        out,
        args.record.record,
    )
}

/// A file of this process's, removed when dropped, whatever returns early.
struct RemovedAtEnd(std::path::PathBuf);

impl Drop for RemovedAtEnd {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The scenario `swarm run` launches, with its flags applied (team, strategy, seed), and
/// the kills planned.
fn scenario_of(args: &RunArgs) -> Result<(scenario::Scenario, Vec<scenario::Death>)> {
    let mut scenario = args.scenario.load()?;
    args.strategy.apply(&mut scenario);
    if let Some(n) = args.agents {
        if scenario.team.starts.is_some() && n != scenario.team.robots {
            bail!(
                "--agents {n}: the scenario fixes {} start positions",
                scenario.team.robots
            );
        }
        scenario.team.robots = n;
        scenario
            .validate()
            .map_err(|e| anyhow::anyhow!("--agents {n}: {e}"))?;
    }
    args.record.options(&scenario)?;
    let seed = args.seed.or_scenario(&scenario);
    // OUT/scenario.toml, the summary's scenario and every child's file say which seed ran.
    scenario.team.seed = seed;
    scenario
        .start_positions(seed)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let kills = args.faults.plan(&scenario, seed)?;
    Ok((scenario, kills))
}

/// The summary the referee wrote to `out`, with the launcher's restarts added.
fn summary_of(
    out: &Path,
    outcome: &launch::Outcome,
    referee_error: Option<&str>,
) -> Result<SwarmSummary> {
    let summary = out.join("summary.json");
    if !summary.exists() {
        bail!(
            "the swarm ended without a summary{}",
            referee_error.map_or(" (see the messages above)".to_string(), |why| format!(
                ": the referee monitor failed: {why}"
            ))
        );
    }
    let mut written = SwarmSummary::read(&summary)?;
    // Restarts are the launcher's doing: the monitor cannot know them.
    if outcome.restarts.iter().any(|r| *r > 0) {
        for (agent, r) in written.run.agents.iter_mut().zip(&outcome.restarts) {
            agent.restarts = *r;
        }
        outcome::write_json(&summary, &written)?;
    }
    Ok(written)
}

/// Whether the run as processes did what was asked, from what its processes did and the
/// summary written: an error naming the first thing that went wrong, in the order a user
/// needs them (memory, an interruption, the world, the referee, the trace, the others,
/// coverage).
fn judge(
    outcome: &launch::Outcome,
    written: &SwarmSummary,
    referee_error: Option<&str>,
    out: &Path,
    recorded: bool,
) -> Result<()> {
    if let Some(why) = &outcome.memory_stop {
        bail!(
            "stopped at tick {}: {why} (summary.json holds the run until then; a smaller \
             team, domain or --memory-limit of more fits)",
            written.run.ticks
        );
    }
    if outcome.interrupted {
        bail!("interrupted");
    }
    // Agents may die (that is what the swarm is built to survive), and one of the two
    // referees when the other judged the run to its end; the world may not.
    let judged = !matches!(
        written.run.ended,
        Ending::RefereeLost | Ending::WorldDied | Ending::Interrupted
    );
    let fatal: Vec<&(String, String)> = outcome
        .failures
        .iter()
        .filter(|(role, _)| !role.starts_with("agent"))
        .filter(|(role, _)| !(judged && role.ends_with("monitor")))
        .collect();
    if written.run.ended == Ending::WorldDied {
        bail!(
            "the world process died at tick {} ({}): summary.json holds the run until then \
             (\"ended\": \"world_died\")",
            written.run.ticks,
            fatal
                .iter()
                .find(|(r, _)| r == "world")
                .map_or("gone", |(_, status)| status.as_str())
        );
    }
    // How the referee monitor ended, if it failed (`otherwise` if not).
    let referee_end = |otherwise: &str| {
        outcome
            .failures
            .iter()
            .find(|(r, _)| r == "monitor")
            .map_or(otherwise.to_string(), |(_, status)| {
                format!("ended with {status}")
            })
    };
    if let Some(why) = referee_error {
        bail!(
            "the referee monitor failed: {why}; {}/summary.json holds the run as last written \
             whole, tick {} (\"ended\": \"{}\")",
            out.display(),
            written.run.ticks,
            written.run.ended
        );
    }
    if written.run.ended == Ending::RefereeLost {
        bail!(
            "the referee monitor {}: summary.json holds the run until its last checkpoint, \
             tick {} (\"ended\": \"referee_lost\")",
            referee_end("stopped answering"),
            written.run.ticks,
        );
    }
    // Only the referee records: a standby that took over judged the run, but the trace is
    // lost with the referee, and what was asked for was not written.
    let trace = out.join(recording::FILE_NAME);
    if recorded && !trace.is_file() {
        bail!(
            "the recording asked for (--record) was not written to {}: the referee monitor that \
             records it {} (summary.json and error.csv hold the run)",
            trace.display(),
            referee_end("ended without it"),
        );
    }
    if !fatal.is_empty() {
        bail!(
            "the swarm's {} failed",
            fatal
                .iter()
                .map(|(r, _)| r.as_str())
                .collect::<Vec<_>>()
                .join(" and ")
        );
    }
    if !written.run.completed {
        bail!("coverage did not complete");
    }
    Ok(())
}
