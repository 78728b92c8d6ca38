//! `swarm bench`: benchmarks that print their figures (the exchange benchmark itself is
//! the `exchange-bench` crate).

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use coverage::StrategyKind;
use indicatif::{ProgressBar, ProgressStyle};
use outcome::write_json;
use serde::Serialize;
use simulator::Experiment;

use crate::flags::{BenchExchangeArgs, BenchExperimentArgs, BenchRunArgs, create_dir};
use crate::monitor::SwarmSummary;
use crate::{launch, say};

#[derive(Serialize)]
struct RunBench {
    agents: usize,
    ticks: u64,
    lockstep_ticks_per_second: f64,
    wall_seconds_with_startup: f64,
}

/// `swarm bench run`.
pub fn run(args: &BenchRunArgs) -> Result<()> {
    let (agents, ticks, json) = (&args.agents, args.ticks, args.json.json.as_deref());
    if ticks == 0 || agents.contains(&0) {
        bail!("--ticks and every --agents value must be at least 1");
    }
    let base = args.scenario.load()?;
    let mut rows = Vec::new();
    for &n in agents {
        let mut scenario = base.clone();
        scenario.team.robots = n;
        scenario.team.starts = None;
        scenario.time.max_time = ticks as f64 * scenario.time.dt;
        scenario
            .validate()
            .map_err(|e| anyhow::anyhow!("--agents {n}: {e}"))?;
        launch::check_capacity(n, scenario.build_domain().grid().tile_count())
            .map_err(|e| anyhow::anyhow!("--agents {n}: {e}"))?;
        let dir = std::env::temp_dir().join(format!("swarm-bench-{}-{n}", std::process::id()));
        create_dir(&dir)?;
        let id = protocol::SwarmId::fresh();
        let started = Instant::now();
        let plan = launch::Plan {
            seed: scenario.team.seed,
            realtime: None,
            monitor_args: Vec::new(),
            kills: Vec::new(),
            restart: false,
        };
        let outcome = launch::launch(&scenario, &id, &dir, &plan)?;
        let wall = started.elapsed().as_secs_f64();
        let summary =
            SwarmSummary::read(&dir.join("summary.json")).context("the run wrote no summary");
        let _ = std::fs::remove_dir_all(&dir);
        let summary = summary?;
        if !outcome.failures.is_empty() {
            bail!("{n} agents: {:?}", outcome.failures);
        }
        let rate = summary.lockstep_ticks_per_second;
        say!(
            "{n:>4} agent processes: {rate:>8.0} lock-step ticks/s ({} ticks; {wall:.1} s with start-up)",
            summary.run.ticks
        );
        rows.push(RunBench {
            agents: n,
            ticks: summary.run.ticks,
            lockstep_ticks_per_second: rate,
            wall_seconds_with_startup: wall,
        });
    }
    if let Some(json) = json {
        write_json(json, &rows)?;
    }
    Ok(())
}

/// `swarm bench exchange`.
pub fn exchange(args: &BenchExchangeArgs) -> Result<()> {
    let (agents, resolutions, ticks) = (&args.agents, &args.resolution, args.ticks);
    let (json, plot) = (args.json.as_deref(), args.plot.as_deref());
    if agents.iter().any(|n| *n < 2) {
        bail!("--agents: the exchange needs at least 2 agents");
    }
    if ticks == 0 {
        bail!("--ticks must be at least 1");
    }
    if let Some(r) = resolutions.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        bail!("--resolution must be positive, got {r}");
    }
    let mut results = Vec::new();
    for &resolution in resolutions {
        for &n in agents {
            let w = exchange_bench::Workload {
                agents: n,
                resolution,
                ticks,
            };
            let bar = ProgressBar::new_spinner();
            bar.set_style(ProgressStyle::with_template("{spinner} {msg}").expect("a template"));
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
            let label = format!("{n} agents, resolution {resolution}");
            let r = exchange_bench::bench(&w, &|t| bar.set_message(format!("{label}: {t}")))
                .with_context(|| format!("--agents {n} --resolution {resolution}"));
            bar.finish_and_clear();
            let r = r?;
            say!(
                "{n} agents, {} cells, {ticks} ticks (whole collection {:.1} MB):",
                r.cells,
                r.full_collection_bytes as f64 / 1e6
            );
            for (name, t) in [
                ("iceoryx2", &r.iceoryx2),
                ("socket", &r.socket),
                ("memcpy", &r.memcpy),
                ("memcpy whole", &r.memcpy_full_collections),
            ] {
                say!(
                    "  {name:<13} tick median {:>9.1} us, p99 {:>9.1} us, {:>12.0} maps/s per reader, \
                     {:>9.0} updated maps/s per reader, {:>10.3} MB/tick, CPU {:.2} s/process",
                    t.tick_median_us,
                    t.tick_p99_us,
                    t.maps_per_s_per_reader,
                    t.maps_updated_per_s_per_reader,
                    t.bytes_per_tick / 1e6,
                    t.cpu_s_per_process_mean
                );
            }
            say!(
                "  iceoryx2 / socket {:.1}x, iceoryx2 / memcpy {:.2}x, iceoryx2 / memcpy of whole collections {:.1}x",
                r.ratio_vs_socket,
                r.ratio_vs_memcpy,
                r.ratio_vs_memcpy_full_collections
            );
            results.push(r);
        }
    }
    if let Some(json) = json {
        if results.len() == 1 {
            write_json(json, &results[0])?;
        } else {
            write_json(json, &results)?;
        }
    }
    if let Some(plot) = plot {
        type Pick = fn(&exchange_bench::ExchangeResult) -> &exchange_bench::TransportFigures;
        let transports: [(&str, Pick); 4] = [
            ("iceoryx2", |r| &r.iceoryx2),
            ("socket", |r| &r.socket),
            ("memcpy", |r| &r.memcpy),
            ("memcpy of whole collections", |r| {
                &r.memcpy_full_collections
            }),
        ];
        // One colour per transport, one dash per grid.
        let mut series = Vec::new();
        for (colour, (name, pick)) in transports.into_iter().enumerate() {
            for (k, &resolution) in resolutions.iter().enumerate() {
                let runs: Vec<_> = results
                    .iter()
                    .filter(|r| r.resolution == resolution)
                    .collect();
                series.push(figures::exchange::Series {
                    name: format!("{name}, {} cells", runs.first().map_or(0, |r| r.cells)),
                    points: runs
                        .iter()
                        .map(|r| (r.agents as f64, pick(r).tick_median_us.max(0.1)))
                        .collect(),
                    colour,
                    dashed: k > 0,
                });
            }
        }
        figures::exchange::tick_times(&series, plot).map_err(|e| anyhow::anyhow!("{e}"))?;
        say!("wrote {}", plot.display());
    }
    Ok(())
}

#[derive(Serialize)]
struct BenchOutput {
    runs: usize,
    jobs: usize,
    wall_seconds: f64,
    runs_per_second: f64,
    ticks_per_second: f64,
    projected_full_study_seconds: f64,
    /// With interior walls: the same scenario without them, timed in the same run.
    #[serde(skip_serializing_if = "Option::is_none")]
    open_square: Option<Timing>,
    /// `runs_per_second` over the open square's.
    #[serde(skip_serializing_if = "Option::is_none")]
    runs_per_second_vs_open: Option<f64>,
}

#[derive(Serialize)]
struct Timing {
    runs: usize,
    wall_seconds: f64,
    runs_per_second: f64,
    ticks_per_second: f64,
}

/// Times `runs` runs of each strategy of `scenario`.
fn time_experiment(scenario: &scenario::Scenario, runs: u64, jobs: usize) -> Result<Timing> {
    let experiment = Experiment {
        scenario: scenario.clone(),
        runs,
        seed: scenario.team.seed,
        strategies: vec![StrategyKind::Hierarchical, StrategyKind::Nearest],
        shard: outcome::Shard::WHOLE,
        jobs,
    };
    let bar = super::progress_bar(2 * runs);
    let started = Instant::now();
    let result = experiment.run_unless(&|_| bar.inc(1), crate::interrupt::flag())?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let ticks: u64 = result.rows.iter().map(|r| r.ticks).sum();
    Ok(Timing {
        runs: result.rows.len(),
        wall_seconds: wall,
        runs_per_second: result.rows.len() as f64 / wall,
        ticks_per_second: ticks as f64 / wall,
    })
}

/// `swarm bench experiment`. A scenario with interior walls is timed beside the same
/// scenario without them (the open square first, then the walls), in one table.
pub fn experiment(args: &BenchExperimentArgs) -> Result<()> {
    let (runs, json) = (args.runs, args.json.json.as_deref());
    let scenario = args.scenario.load()?;
    let jobs = args.jobs.count()?;
    let open = (!scenario.walls.is_empty()).then(|| {
        let mut open = scenario.clone();
        open.walls.clear();
        open.actuator.line_of_sight = None;
        open
    });
    let open_timing = open
        .as_ref()
        .map(|o| time_experiment(o, runs, jobs))
        .transpose()?;
    let t = time_experiment(&scenario, runs, jobs)?;
    let figures = BenchOutput {
        runs: t.runs,
        jobs,
        wall_seconds: t.wall_seconds,
        runs_per_second: t.runs_per_second,
        ticks_per_second: t.ticks_per_second,
        projected_full_study_seconds: 4000.0 * t.wall_seconds / t.runs as f64,
        runs_per_second_vs_open: open_timing
            .as_ref()
            .map(|o| t.runs_per_second / o.runs_per_second),
        open_square: open_timing,
    };
    let name = args.scenario.describe();
    say!("| scenario | runs (both strategies) | wall s | runs/s | ticks/s |");
    say!("|---|---:|---:|---:|---:|");
    if let Some(o) = &figures.open_square {
        say!(
            "| the same without walls | {} | {:.2} | {:.2} | {:.0} |",
            o.runs,
            o.wall_seconds,
            o.runs_per_second,
            o.ticks_per_second
        );
    }
    say!(
        "| {name} | {} | {:.2} | {:.2} | {:.0} |",
        figures.runs,
        figures.wall_seconds,
        figures.runs_per_second,
        figures.ticks_per_second
    );
    if let Some(ratio) = figures.runs_per_second_vs_open {
        say!("runs/s with walls / without: {ratio:.2} (goal: at least 0.7)");
    }
    say!(
        "experiment on {jobs} threads; projected paper study (2000 runs of each strategy): {:.0} s ({:.1} min; goal: under 10 min)",
        figures.projected_full_study_seconds,
        figures.projected_full_study_seconds / 60.0
    );
    if let Some(json) = json {
        write_json(json, &figures)?;
    }
    Ok(())
}
