//! `swarm simulate`: one run in one process.

use std::io::Write;
use std::time::Instant;

use anyhow::{Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use outcome::{RunSummary, write_error_csv, write_json};
use scenario::Scenario;
use serde::Serialize;
use simulator::Simulation;

use crate::flags::SimulateArgs;
use crate::say;

#[derive(Serialize)]
struct SimulateOutput<'a> {
    #[serde(flatten)]
    run: &'a RunSummary,
    wall_seconds: f64,
    scenario: &'a Scenario,
}

/// `swarm simulate`.
pub fn run(args: &SimulateArgs, log: &logs::Logging) -> Result<()> {
    let mut scenario = args.scenario.load()?;
    args.strategy.apply(&mut scenario);
    let seed = args.seed.or_scenario(&scenario);
    // The summary's scenario says which seed ran.
    scenario.team.seed = seed;
    let options = args.record.options(&scenario)?;
    let kills = args.faults.plan(&scenario, seed)?;
    let claimed = args.out.claim(
        "simulate",
        &["summary.json", "error.csv", recording::FILE_NAME],
    )?;
    let out = claimed.path();
    let mut sim = Simulation::new(&scenario, seed)?
        .report_error_every_tick()
        .with_kills(&kills)?;
    if options.is_some() {
        log.keep_lines();
    }
    if let Some(recorder) = recording::recorder(&scenario, seed, options, args.live.live)? {
        sim = sim.record_with(recorder);
    }
    let pace = protocol::bounds::Pace::new(args.realtime);
    let bar = ProgressBar::new(scenario.max_ticks()).with_style(
        ProgressStyle::with_template("{elapsed_precise} tick {pos}/{len} {msg}")
            .expect("a valid template"),
    );
    let started = Instant::now();
    let mut rows = Vec::new();
    // SIGINT or SIGTERM stops the run at the next tick; its summary until then is written
    // (`ended`: `interrupted`), as `swarm run` does.
    let finished = sim.run_unless(crate::interrupt::flag(), |tick| {
        let error = tick.error.unwrap_or(f64::NAN);
        rows.push((tick.time, error));
        pace.wait_for(tick.time);
        if tick.tick % 100 == 0 {
            bar.set_position(tick.tick);
            bar.set_message(format!("e_Dx {error:.5}"));
        }
    });
    let interrupted = finished.is_none();
    let summary = finished.unwrap_or_else(|| sim.summary());
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    write_json(
        &out.join("summary.json"),
        &SimulateOutput {
            run: &summary,
            wall_seconds: wall,
            scenario: &scenario,
        },
    )?;
    write_error_csv(&out.join("error.csv"), &rows)?;
    if let Some(trace) = sim.take_trace() {
        recording::write_trace(&out.join(recording::FILE_NAME), &trace, &log.kept_lines())?;
        say!(
            "recorded {}/{}: draw it with `swarm plot {}`, or open it in Foxglove",
            out.display(),
            recording::FILE_NAME,
            out.display()
        );
    }
    match summary.t_complete {
        Some(t) => say!(
            "{} robots, {}: covered at t = {t:.1} ({} ticks), total path {:.1}, {wall:.2} s",
            summary.robots,
            summary.strategy,
            summary.ticks,
            summary.path_total
        ),
        None => say!(
            "{} robots, {}: NOT covered ({}) at t = {:.1}, e_Dx = {:.2e}, total path {:.1}",
            summary.robots,
            summary.strategy,
            summary.ended,
            summary.ticks as f64 * scenario.time.dt,
            summary.final_error,
            summary.path_total
        ),
    }
    say!("wrote {}/summary.json and error.csv", out.display());
    if interrupted {
        bail!("interrupted");
    }
    // As `swarm run`: exit status 0 only when coverage completed.
    if !summary.completed {
        bail!("coverage did not complete");
    }
    Ok(())
}
