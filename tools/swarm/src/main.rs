//! `swarm`: the command line of the dynamic-coverage swarm.
//!
//! `swarm run` launches the swarm as processes (a `world`, one `agent` per robot and a
//! referee monitor, `launch.rs`), `swarm monitor` attaches to a running one
//! (`monitor.rs`), `swarm simulate` runs the same team in one process, `swarm experiment`
//! the Monte-Carlo study of the paper's Section IV, `swarm bench` measures (`exchange.rs`:
//! the map exchange over iceoryx2, Unix sockets and memcpy), `swarm plot` draws the paper's
//! figures, and `swarm scenario` prints or checks scenario files.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use coverage::StrategyKind;
use indicatif::{ProgressBar, ProgressStyle};
use scenario::Scenario;
use serde::Serialize;
mod exchange;
mod launch;
mod monitor;

use outcome::{RunSummary, write_error_csv, write_json, write_runs_csv};
use simulator::{Experiment, Simulation};

#[derive(Parser)]
#[command(
    name = "swarm",
    version,
    about = "Multi-robot dynamic coverage with the hierarchical grid strategy of Franco et al.",
    long_about = "Multi-robot dynamic coverage with the hierarchical grid strategy of Franco et al., \
                  \"Hierarchical strategy for dynamic coverage\".\n\n\
                  Every command takes an optional SCENARIO file (TOML); without one it uses the \
                  paper's Section IV setup (print it with `swarm scenario`)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one team in one process and write summary.json and error.csv.
    Simulate {
        /// Scenario file (TOML); default: the paper's Section IV setup.
        scenario: Option<PathBuf>,
        /// Seed of the random start positions (default: the scenario's team.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Global-objective strategy (default: the scenario's strategy.kind).
        #[arg(long, value_enum)]
        strategy: Option<Strategy>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "swarm-out/simulate")]
        out: PathBuf,
        #[command(flatten)]
        faults: FaultArgs,
        #[command(flatten)]
        record: RecordArgs,
    },
    /// Run the swarm as processes: one world, N agents and a monitor, over iceoryx2; writes
    /// the same summary.json and error.csv as `simulate`. Exit status 0 when coverage
    /// completed.
    Run(RunArgs),
    /// Attach to a running swarm and aggregate the global coverage error e_Dx live from the
    /// agents' own maps.
    Monitor {
        /// The swarm's scenario file (the one its processes run).
        scenario: Option<PathBuf>,
        /// Swarm id.
        #[arg(long)]
        swarm: String,
        /// Take part in the lock step: the world waits for this monitor's verdict every tick
        /// and stops at completion (one per swarm; `swarm run` starts it).
        #[arg(long)]
        referee: bool,
        /// Seed the swarm's world was started with (recorded in the summary).
        #[arg(long)]
        seed: Option<u64>,
        /// Write summary.json and error.csv here at the end of the run.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        record: RecordArgs,
    },
    /// Monte-Carlo study: M random starts per strategy, in parallel (the paper's Fig. 7).
    Experiment {
        /// Scenario file (TOML); default: the paper's Section IV setup.
        scenario: Option<PathBuf>,
        /// Random starts per strategy.
        #[arg(long)]
        runs: u64,
        /// Base seed: run r starts from seed + r (replay it with `simulate --seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Which strategies to run.
        #[arg(long, value_enum, default_value = "both")]
        strategy: StrategyChoice,
        /// Output directory (created if missing).
        #[arg(long, default_value = "swarm-out/experiment")]
        out: PathBuf,
        /// Worker threads (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Benchmarks that print their figures.
    Bench {
        #[command(subcommand)]
        bench: Bench,
    },
    /// One agent process of `swarm bench exchange` (started by it, not by hand).
    #[command(hide = true)]
    BenchWorker {
        #[arg(long)]
        transport: String,
        #[arg(long)]
        rendezvous: String,
        #[arg(long)]
        id: usize,
        #[arg(long)]
        agents: usize,
        #[arg(long)]
        resolution: f64,
        #[arg(long)]
        ticks: u64,
    },
    /// Draw the paper's figures: Figs. 3-6 and an animated GIF from a trace (`--record`),
    /// or Fig. 7 from an experiment directory.
    Plot {
        /// A trace file (trace.postcard), a directory holding one, or an experiment
        /// directory (runs.csv).
        input: PathBuf,
        /// Output directory (default: the input's directory).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Frames per second of the animation.
        #[arg(long, default_value_t = 10)]
        fps: u32,
        /// At most this many frames in the animation.
        #[arg(long, default_value_t = 120)]
        frames: usize,
        /// Width of the animation in pixels.
        #[arg(long, default_value_t = 480)]
        gif_size: u32,
        /// Do not draw the animation.
        #[arg(long)]
        no_gif: bool,
    },
    /// Print the default scenario, or check a scenario file and print it in full.
    Scenario {
        /// A scenario file to check.
        file: Option<PathBuf>,
    },
}

/// The options of `swarm run`.
#[derive(clap::Args, Clone)]
struct RunArgs {
    /// Scenario file (TOML); default: the paper's Section IV setup.
    scenario: Option<PathBuf>,
    /// Number of agent processes (default: the scenario's team.robots).
    #[arg(long)]
    agents: Option<usize>,
    /// Seed of the random start positions (default: the scenario's team.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Global-objective strategy (default: the scenario's strategy.kind).
    #[arg(long, value_enum)]
    strategy: Option<Strategy>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "swarm-out/run")]
    out: PathBuf,
    /// Pace simulated time at this many times wall-clock.
    #[arg(long)]
    realtime: Option<f64>,
    #[command(flatten)]
    faults: FaultArgs,
    /// Restart every killed agent at once (a new process takes over the robot and
    /// recovers its maps from the peers it meets).
    #[arg(long)]
    restart: bool,
    #[command(flatten)]
    record: RecordArgs,
}

/// Fault injection: agents killed at given ticks.
#[derive(clap::Args, Clone)]
struct FaultArgs {
    /// Kill agent AGENT at tick TICK (SIGKILL of its process in `swarm run`; repeatable).
    #[arg(long = "kill", value_name = "AGENT@TICK", value_parser = parse_death)]
    kills: Vec<scenario::Death>,
    /// Kill K distinct agents at random ticks in 1..=--kill-before, drawn from the seed.
    #[arg(long, value_name = "K", default_value_t = 0)]
    kill_random: usize,
    /// Latest tick of a random kill.
    #[arg(long, value_name = "TICK", default_value_t = 2000)]
    kill_before: u64,
}

fn parse_death(s: &str) -> std::result::Result<scenario::Death, String> {
    s.parse()
}

impl FaultArgs {
    /// The kills of a run of `team` agents with seed `seed`, in tick order.
    fn plan(&self, team: usize, seed: u64) -> Result<Vec<scenario::Death>> {
        scenario::faults::plan(&self.kills, self.kill_random, self.kill_before, team, seed)
            .map_err(anyhow::Error::msg)
    }
}

/// Recording a trace of a run, for `swarm plot`.
#[derive(clap::Args, Clone)]
struct RecordArgs {
    /// Record a trace of the run into OUT/trace.postcard (for `swarm plot`).
    #[arg(long)]
    record: bool,
    /// Record the robots every K ticks.
    #[arg(long, default_value_t = 1, value_name = "K")]
    record_every: u64,
    /// Times at which full maps are recorded (Figs. 5 and 6).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1,200,600",
        value_name = "T,..."
    )]
    snapshots: Vec<f64>,
    /// Time between frames of the animation.
    #[arg(long, default_value_t = 10.0, value_name = "T")]
    frame_every: f64,
}

impl RecordArgs {
    /// The same options as `swarm monitor` flags.
    fn monitor_args(&self) -> Vec<String> {
        if !self.record {
            return Vec::new();
        }
        let times: Vec<String> = self.snapshots.iter().map(|t| t.to_string()).collect();
        vec![
            "--record".into(),
            "--record-every".into(),
            self.record_every.to_string(),
            "--snapshots".into(),
            times.join(","),
            "--frame-every".into(),
            self.frame_every.to_string(),
        ]
    }

    fn options(&self) -> Result<Option<outcome::RecordOptions>> {
        if !self.record {
            return Ok(None);
        }
        if self.record_every == 0 {
            bail!("--record-every must be at least 1");
        }
        if !(self.frame_every.is_finite() && self.frame_every > 0.0) {
            bail!("--frame-every must be a positive number");
        }
        if self.snapshots.iter().any(|t| !(t.is_finite() && *t >= 0.0)) {
            bail!("--snapshots must be times >= 0");
        }
        Ok(Some(outcome::RecordOptions {
            every: self.record_every,
            snapshot_times: self.snapshots.clone(),
            frame_every: self.frame_every,
        }))
    }
}

#[derive(Subcommand)]
enum Bench {
    /// Lock-step ticks per second of a swarm of agent processes (`swarm run` for a fixed
    /// number of ticks), for each team size given.
    Run {
        /// Scenario file (TOML); default: the paper's Section IV setup.
        scenario: Option<PathBuf>,
        /// Team sizes to measure, e.g. `--agents 4,16,64`.
        #[arg(long, value_delimiter = ',', default_value = "4")]
        agents: Vec<usize>,
        /// Ticks to run each swarm for.
        #[arg(long, default_value_t = 2000)]
        ticks: u64,
        /// Also write the figures as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Map exchange throughput, every agent within r_c of every other: this project's
    /// iceoryx2 delta exchange between agent processes, the same deltas as postcard
    /// messages over Unix domain sockets, and memcpy in one process (the ceiling), side by
    /// side. Several --agents and --resolution values give a sweep (every combination).
    Exchange {
        /// Team sizes, e.g. `--agents 4,16,64`.
        #[arg(long, value_delimiter = ',', default_value = "4")]
        agents: Vec<usize>,
        /// Grid cell edges, e.g. `--resolution 1,0.25` (100x100 and 400x400 cells).
        #[arg(long, value_delimiter = ',', default_value = "1")]
        resolution: Vec<f64>,
        /// Timed ticks per transport (after 5 ticks of warm-up).
        #[arg(long, default_value_t = 200)]
        ticks: u64,
        /// Also write the figures as JSON to this file (one object; an array for a sweep).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Also draw tick time against team size, per transport and grid, to this PNG.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Runs per second of `experiment` on this machine, and the projected time of the
    /// paper's full study (2000 runs of each strategy).
    Experiment {
        /// Scenario file (TOML); default: the paper's Section IV setup.
        scenario: Option<PathBuf>,
        /// Runs per strategy to time.
        #[arg(long, default_value_t = 20)]
        runs: u64,
        /// Worker threads (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Also write the figures as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Strategy {
    Hierarchical,
    Nearest,
}

#[derive(Clone, Copy, ValueEnum)]
enum StrategyChoice {
    Hierarchical,
    Nearest,
    Both,
}

impl From<Strategy> for StrategyKind {
    fn from(s: Strategy) -> StrategyKind {
        match s {
            Strategy::Hierarchical => StrategyKind::Hierarchical,
            Strategy::Nearest => StrategyKind::Nearest,
        }
    }
}

impl StrategyChoice {
    fn kinds(self) -> Vec<StrategyKind> {
        match self {
            StrategyChoice::Hierarchical => vec![StrategyKind::Hierarchical],
            StrategyChoice::Nearest => vec![StrategyKind::Nearest],
            StrategyChoice::Both => vec![StrategyKind::Hierarchical, StrategyKind::Nearest],
        }
    }
}

/// `println!` that reports a closed stdout as an error instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {
        writeln!(std::io::stdout(), $($arg)*)?
    };
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        // A reader that went away (`swarm ... | head`) is no failure of ours.
        let broken_pipe = e
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe);
        if broken_pipe {
            std::process::exit(0);
        }
        eprintln!("swarm: error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate {
            scenario,
            seed,
            strategy,
            out,
            record,
            faults,
        } => simulate(scenario.as_deref(), seed, strategy, &out, &record, &faults),
        Command::Plot {
            input,
            out,
            fps,
            frames,
            gif_size,
            no_gif,
        } => plot(&input, out.as_deref(), fps, frames, gif_size, no_gif),
        Command::Experiment {
            scenario,
            runs,
            seed,
            strategy,
            out,
            jobs,
        } => experiment(scenario.as_deref(), runs, seed, strategy, &out, jobs),
        Command::Run(args) => run_swarm(&args),
        Command::Monitor {
            scenario,
            swarm,
            referee,
            seed,
            out,
            record,
        } => monitor_swarm(
            scenario.as_deref(),
            &swarm,
            referee,
            seed,
            out.as_deref(),
            &record,
        ),
        Command::Bench {
            bench:
                Bench::Run {
                    scenario,
                    agents,
                    ticks,
                    json,
                },
        } => bench_run(scenario.as_deref(), &agents, ticks, json.as_deref()),
        Command::Bench {
            bench:
                Bench::Exchange {
                    agents,
                    resolution,
                    ticks,
                    json,
                    plot,
                },
        } => bench_exchange(
            &agents,
            &resolution,
            ticks,
            json.as_deref(),
            plot.as_deref(),
        ),
        Command::BenchWorker {
            transport,
            rendezvous,
            id,
            agents,
            resolution,
            ticks,
        } => exchange::worker(&exchange::WorkerArgs {
            transport: exchange::Transport::parse(&transport)?,
            rendezvous,
            id,
            workload: exchange::Workload {
                agents,
                resolution,
                ticks,
            },
        }),
        Command::Bench {
            bench:
                Bench::Experiment {
                    scenario,
                    runs,
                    jobs,
                    json,
                },
        } => bench_experiment(scenario.as_deref(), runs, jobs, json.as_deref()),
        Command::Scenario { file: None } => {
            write!(std::io::stdout(), "{}", scenario::DEFAULT_TOML)?;
            Ok(())
        }
        Command::Scenario { file: Some(file) } => {
            let s = load_scenario(Some(&file))?;
            write!(std::io::stdout(), "{}", s.to_toml())?;
            eprintln!("{}: valid", file.display());
            Ok(())
        }
    }
}

/// Reads and validates a scenario file, or gives the default.
fn load_scenario(path: Option<&Path>) -> Result<Scenario> {
    Scenario::load(path).map_err(anyhow::Error::msg)
}

fn create_out(out: &Path) -> Result<()> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))
}

fn jobs_or_cores(jobs: Option<usize>) -> Result<usize> {
    match jobs {
        Some(0) => bail!("--jobs must be at least 1"),
        Some(j) => Ok(j),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

#[derive(Serialize)]
struct SimulateOutput<'a> {
    #[serde(flatten)]
    run: &'a RunSummary,
    wall_seconds: f64,
    scenario: &'a Scenario,
}

fn simulate(
    path: Option<&Path>,
    seed: Option<u64>,
    strategy: Option<Strategy>,
    out: &Path,
    record: &RecordArgs,
    faults: &FaultArgs,
) -> Result<()> {
    let mut scenario = load_scenario(path)?;
    if let Some(s) = strategy {
        scenario.strategy.kind = s.into();
    }
    let seed = seed.unwrap_or(scenario.team.seed);
    let options = record.options()?;
    let kills = faults.plan(scenario.team.robots, seed)?;
    create_out(out)?;
    let mut sim = Simulation::new(&scenario, seed)?
        .report_error_every_tick()
        .with_kills(&kills)?;
    if let Some(options) = options {
        sim = sim.record(options);
    }
    let bar = ProgressBar::new(scenario.max_ticks()).with_style(
        ProgressStyle::with_template("{elapsed_precise} tick {pos}/{len} {msg}")
            .expect("a valid template"),
    );
    let started = Instant::now();
    let mut rows = Vec::new();
    let summary = sim.run(|tick| {
        let error = tick.error.unwrap_or(f64::NAN);
        rows.push((tick.time, error));
        if tick.tick % 100 == 0 {
            bar.set_position(tick.tick);
            bar.set_message(format!("e_Dx {error:.5}"));
        }
    });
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
        trace.save(&out.join("trace.postcard"))?;
        say!(
            "recorded {}/trace.postcard: draw it with `swarm plot {}`",
            out.display(),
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
            "{} robots, {}: NOT covered by the time cap t = {:.1}, e_Dx = {:.2e}, total path {:.1}",
            summary.robots,
            summary.strategy,
            summary.ticks as f64 * scenario.time.dt,
            summary.final_error,
            summary.path_total
        ),
    }
    say!("wrote {}/summary.json and error.csv", out.display());
    Ok(())
}

fn run_swarm(args: &RunArgs) -> Result<()> {
    let RunArgs {
        scenario: path,
        agents,
        seed,
        strategy,
        out,
        realtime,
        faults,
        restart,
        record,
    } = args;
    let (path, agents, seed, strategy, out, realtime, restart) = (
        path.as_deref(),
        *agents,
        *seed,
        *strategy,
        out.as_path(),
        *realtime,
        *restart,
    );
    record.options()?;
    let mut scenario = load_scenario(path)?;
    if let Some(s) = strategy {
        scenario.strategy.kind = s.into();
    }
    if let Some(n) = agents {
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
    if let Some(x) = realtime
        && !(x.is_finite() && x > 0.0)
    {
        bail!("--realtime must be a positive number, got {x}");
    }
    let seed = seed.unwrap_or(scenario.team.seed);
    scenario
        .start_positions(seed)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let kills = faults.plan(scenario.team.robots, seed)?;
    create_out(out)?;
    let _ = std::fs::remove_file(out.join("summary.json"));
    let id = protocol::SwarmId::fresh();
    let started = Instant::now();
    let plan = launch::Plan {
        seed,
        realtime,
        monitor_args: record.monitor_args(),
        kills,
        restart,
    };
    let outcome = launch::launch(&scenario, &id, out, &plan)?;
    let wall = started.elapsed().as_secs_f64();
    for (role, status) in &outcome.failures {
        eprintln!("swarm: {role} ended with {status}");
    }
    let summary = out.join("summary.json");
    if !summary.exists() {
        bail!("the swarm ended without a summary (see the messages above)");
    }
    let text = std::fs::read_to_string(&summary)?;
    let mut value: serde_json::Value = serde_json::from_str(&text)?;
    // Restarts are the launcher's doing: the monitor cannot know them.
    if outcome.restarts.iter().any(|r| *r > 0) {
        for (i, r) in outcome.restarts.iter().enumerate() {
            value["agents"][i]["restarts"] = (*r).into();
        }
        outcome::write_json(&summary, &value)?;
    }
    for d in &outcome.deaths {
        eprintln!("swarm: killed agent {} at tick {}", d.agent, d.tick);
    }
    let completed = value["completed"].as_bool().unwrap_or(false);
    say!(
        "{} agent processes, {}: {} at t = {}, total path {:.1}, {wall:.2} s (swarm {})",
        scenario.team.robots,
        scenario.strategy.kind,
        if completed { "covered" } else { "NOT covered" },
        value["t_complete"]
            .as_f64()
            .map_or("-".into(), |t| format!("{t:.1}")),
        value["path_total"].as_f64().unwrap_or(f64::NAN),
        id.as_str()
    );
    say!("wrote {}/summary.json and error.csv", out.display());
    if outcome.interrupted {
        bail!("interrupted");
    }
    // Agents may die (that is what the swarm is built to survive); the world and the
    // monitor may not.
    let fatal: Vec<&(String, String)> = outcome
        .failures
        .iter()
        .filter(|(role, _)| !role.starts_with("agent"))
        .collect();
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
    if !completed {
        bail!("coverage did not complete");
    }
    Ok(())
}

#[derive(Serialize)]
struct RunBench {
    agents: usize,
    ticks: u64,
    lockstep_ticks_per_second: f64,
    wall_seconds_with_startup: f64,
}

fn bench_run(path: Option<&Path>, agents: &[usize], ticks: u64, json: Option<&Path>) -> Result<()> {
    if ticks == 0 || agents.contains(&0) {
        bail!("--ticks and every --agents value must be at least 1");
    }
    let base = load_scenario(path)?;
    let mut rows = Vec::new();
    for &n in agents {
        let mut scenario = base.clone();
        scenario.team.robots = n;
        scenario.team.starts = None;
        scenario.time.max_time = ticks as f64 * scenario.time.dt;
        scenario
            .validate()
            .map_err(|e| anyhow::anyhow!("--agents {n}: {e}"))?;
        let dir = std::env::temp_dir().join(format!("swarm-bench-{}-{n}", std::process::id()));
        create_out(&dir)?;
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
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("summary.json"))
                .context("the run wrote no summary")?,
        )?;
        let _ = std::fs::remove_dir_all(&dir);
        if !outcome.failures.is_empty() {
            bail!("{n} agents: {:?}", outcome.failures);
        }
        let rate = summary["lockstep_ticks_per_second"]
            .as_f64()
            .unwrap_or(f64::NAN);
        say!(
            "{n:>4} agent processes: {rate:>8.0} lock-step ticks/s ({} ticks; {wall:.1} s with start-up)",
            summary["ticks"]
        );
        rows.push(RunBench {
            agents: n,
            ticks: summary["ticks"].as_u64().unwrap_or(0),
            lockstep_ticks_per_second: rate,
            wall_seconds_with_startup: wall,
        });
    }
    if let Some(json) = json {
        write_json(json, &rows)?;
    }
    Ok(())
}

fn bench_exchange(
    agents: &[usize],
    resolutions: &[f64],
    ticks: u64,
    json: Option<&Path>,
    plot: Option<&Path>,
) -> Result<()> {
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
            let w = exchange::Workload {
                agents: n,
                resolution,
                ticks,
            };
            let bar = ProgressBar::new_spinner();
            bar.set_style(ProgressStyle::with_template("{spinner} {msg}").expect("a template"));
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
            let label = format!("{n} agents, resolution {resolution}");
            let r = exchange::bench(&w, &|t| bar.set_message(format!("{label}: {t}")))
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
        type Pick = fn(&exchange::ExchangeResult) -> &exchange::TransportFigures;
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

fn monitor_swarm(
    path: Option<&Path>,
    swarm: &str,
    referee: bool,
    seed: Option<u64>,
    out: Option<&Path>,
    record: &RecordArgs,
) -> Result<()> {
    let scenario = load_scenario(path)?;
    let options = record.options()?;
    if options.is_some() && out.is_none() {
        bail!("--record needs --out (the trace is written there)");
    }
    let id = protocol::SwarmId::new(swarm).map_err(anyhow::Error::msg)?;
    if let Some(out) = out {
        create_out(out)?;
    }
    let started = Instant::now();
    let observed = monitor::monitor(
        &id,
        &scenario,
        seed.unwrap_or(scenario.team.seed),
        referee,
        true,
        options,
    )?;
    let wall = started.elapsed().as_secs_f64();
    if let Some(out) = out {
        monitor::write_outputs(out, &observed, &scenario, wall, &id)?;
    }
    let s = &observed.summary;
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

fn plot(
    input: &Path,
    out: Option<&Path>,
    fps: u32,
    frames: usize,
    gif_size: u32,
    no_gif: bool,
) -> Result<()> {
    figures::init_fonts()?;
    let dir = if input.is_dir() {
        input.to_path_buf()
    } else {
        input.parent().map_or(PathBuf::from("."), Path::to_path_buf)
    };
    let out = out.map_or(dir.clone(), Path::to_path_buf);
    create_out(&out)?;
    let runs = dir.join("runs.csv");
    let trace_path = if input.is_dir() {
        dir.join("trace.postcard")
    } else {
        input.to_path_buf()
    };
    let mut written = Vec::new();
    if input.is_dir() && runs.exists() {
        written.extend(figures::experiment::path_and_time(&runs, &out)?);
    } else {
        if !trace_path.exists() {
            bail!(
                "{}: no trace.postcard or runs.csv here (record a run with `swarm simulate --record`, or run `swarm experiment`)",
                input.display()
            );
        }
        let trace = outcome::Trace::load(&trace_path)?;
        let target = |name: &str| out.join(name);
        figures::timeseries::error_curve(&trace, &target("fig3_error.png"))?;
        figures::timeseries::actions(&trace, &target("fig4_actions.png"))?;
        written.extend([target("fig3_error.png"), target("fig4_actions.png")]);
        if !trace.snapshots.is_empty() {
            figures::maps::penalty_maps(&trace, &target("fig5_penalty.png"))?;
            figures::maps::global_maps(&trace, &target("fig6_global.png"))?;
            written.extend([target("fig5_penalty.png"), target("fig6_global.png")]);
        } else {
            eprintln!(
                "swarm: the trace has no snapshots (its times lie beyond the run): no Figs. 5 and 6"
            );
        }
        if !no_gif {
            let options = figures::maps::AnimationOptions {
                fps,
                max_frames: frames,
                size: gif_size,
            };
            let n = figures::maps::animation(&trace, &target("animation.gif"), options)?;
            say!("animation: {n} frames at {fps} fps");
            written.push(target("animation.gif"));
        }
    }
    for w in written {
        say!("wrote {}", w.display());
    }
    Ok(())
}

fn progress_bar(len: u64) -> ProgressBar {
    ProgressBar::new(len).with_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} runs, eta {eta}")
            .expect("a valid template")
            .progress_chars("=> "),
    )
}

#[derive(Serialize)]
struct ExperimentOutput<'a> {
    strategies: &'a std::collections::BTreeMap<StrategyKind, outcome::StrategyStats>,
    runs_per_strategy: u64,
    seed: u64,
    wall_seconds: f64,
    jobs: usize,
    scenario: &'a Scenario,
}

fn experiment(
    path: Option<&Path>,
    runs: u64,
    seed: Option<u64>,
    strategy: StrategyChoice,
    out: &Path,
    jobs: Option<usize>,
) -> Result<()> {
    if runs == 0 {
        bail!("--runs must be at least 1");
    }
    let scenario = load_scenario(path)?;
    let seed = seed.unwrap_or(scenario.team.seed);
    let jobs = jobs_or_cores(jobs)?;
    create_out(out)?;
    let experiment = Experiment {
        scenario: scenario.clone(),
        runs,
        seed,
        strategies: strategy.kinds(),
        jobs,
    };
    let bar = progress_bar(runs * experiment.strategies.len() as u64);
    let started = Instant::now();
    let result = experiment.run(&|_| bar.inc(1))?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    write_runs_csv(&out.join("runs.csv"), &result.runs)?;
    write_json(
        &out.join("summary.json"),
        &ExperimentOutput {
            strategies: &result.strategies,
            runs_per_strategy: runs,
            seed,
            wall_seconds: wall,
            jobs,
            scenario: &scenario,
        },
    )?;
    say!(
        "{:<13} {:>5} {:>10} {:>9} {:>9} {:>9} {:>9}",
        "strategy",
        "runs",
        "incomplete",
        "path mean",
        "path med",
        "time mean",
        "time med"
    );
    for (kind, s) in &result.strategies {
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.0}"));
        say!(
            "{:<13} {:>5} {:>10} {:>9} {:>9} {:>9} {:>9}",
            kind.name(),
            s.runs,
            s.incomplete,
            f(s.path.map(|p| p.mean)),
            f(s.path.map(|p| p.median)),
            f(s.time.map(|p| p.mean)),
            f(s.time.map(|p| p.median)),
        );
    }
    say!(
        "{} runs in {wall:.1} s on {jobs} threads; wrote {}/summary.json and runs.csv",
        result.runs.len(),
        out.display()
    );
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
}

fn bench_experiment(
    path: Option<&Path>,
    runs: u64,
    jobs: Option<usize>,
    json: Option<&Path>,
) -> Result<()> {
    if runs == 0 {
        bail!("--runs must be at least 1");
    }
    let scenario = load_scenario(path)?;
    let jobs = jobs_or_cores(jobs)?;
    let experiment = Experiment {
        scenario: scenario.clone(),
        runs,
        seed: scenario.team.seed,
        strategies: vec![StrategyKind::Hierarchical, StrategyKind::Nearest],
        jobs,
    };
    let bar = progress_bar(2 * runs);
    let started = Instant::now();
    let result = experiment.run(&|_| bar.inc(1))?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let ticks: u64 = result.runs.iter().map(|r| r.ticks).sum();
    let figures = BenchOutput {
        runs: result.runs.len(),
        jobs,
        wall_seconds: wall,
        runs_per_second: result.runs.len() as f64 / wall,
        ticks_per_second: ticks as f64 / wall,
        projected_full_study_seconds: 4000.0 * wall / result.runs.len() as f64,
    };
    say!(
        "experiment: {} runs (both strategies) in {wall:.2} s on {jobs} threads: {:.2} runs/s, {:.0} ticks/s",
        figures.runs,
        figures.runs_per_second,
        figures.ticks_per_second
    );
    say!(
        "projected paper study (2000 runs of each strategy): {:.0} s ({:.1} min; goal: under 10 min)",
        figures.projected_full_study_seconds,
        figures.projected_full_study_seconds / 60.0
    );
    if let Some(json) = json {
        write_json(json, &figures)?;
    }
    Ok(())
}
