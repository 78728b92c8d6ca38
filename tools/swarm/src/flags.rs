//! Every flag of the `swarm` command line, defined once: the commands' argument structs,
//! built from the shared pieces below (`#[command(flatten)]`), and the checks a flag's
//! value needs before a command runs.

use std::ffi::OsString;
use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use coverage::StrategyKind;
use protocol::argv::Argv;
use scenario::Scenario;

use crate::out_dir::OutDir;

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
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    #[command(flatten)]
    pub log: logs::LogArgs,
}

#[derive(Subcommand)]
pub enum Command {
    /// Run one team in one process and write summary.json and error.csv.
    Simulate(SimulateArgs),
    /// Run the swarm as processes: one world, N agents and a monitor, over iceoryx2; writes
    /// the same summary.json and error.csv as `simulate`. Exit status 0 when coverage
    /// completed.
    Run(RunArgs),
    /// Attach to a running swarm and aggregate the global coverage error e_Dx live from the
    /// agents' own maps.
    Monitor(MonitorArgs),
    /// Monte-Carlo study: M random starts per strategy, in parallel (the paper's Fig. 7).
    /// Writes runs.csv and summary.json; `--shard K/N` runs a share of the runs, and
    /// `swarm experiment merge` joins the shards' folders into the whole experiment's files.
    Experiment(ExperimentArgs),
    /// The Fig. 7 experiment (both strategies, the same seeds) under each named reading of
    /// the paper in a readings file (`studies/readings.toml`): writes study.md, study.json
    /// and one experiment folder per reading; `--shard K/N` and `swarm study merge` as for
    /// `experiment`.
    Study(StudyArgs),
    /// Benchmarks that print their figures.
    Bench {
        #[command(subcommand)]
        bench: BenchCommand,
    },
    /// Draw the paper's figures: Figs. 3-6 and an animated GIF from a trace (`--record`),
    /// or Fig. 7 from an experiment directory.
    Plot(PlotArgs),
    /// Print the default scenario, or check a scenario file and print it in full.
    Scenario(ScenarioArgs),
    /// Remove the files that swarms whose processes have all ended left on this machine (in
    /// /dev/shm and /tmp/swarm/ID): a swarm killed whole leaves them. A live swarm's files
    /// are never touched.
    Clean(CleanArgs),
}

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Lock-step ticks per second of a swarm of agent processes (`swarm run` for a fixed
    /// number of ticks, with one referee: without `swarm run`'s standby), for each team
    /// size given, beside the same run in one process (the core's own rate, and whether the
    /// result is the same).
    Run(BenchRunArgs),
    /// Map exchange throughput, every agent within r_c of every other: this project's
    /// iceoryx2 delta exchange between agent processes, the same deltas as postcard
    /// messages over Unix domain sockets, and memcpy in one process (the ceiling), side by
    /// side. Several --agents and --resolution values give a sweep (every combination).
    Exchange(BenchExchangeArgs),
    /// Runs per second of `experiment` on this machine, and the projected time of the
    /// paper's full study (2000 runs of each strategy).
    Experiment(BenchExperimentArgs),
}

// ---- the commands ----

#[derive(clap::Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    #[command(flatten)]
    pub seed: SeedArg,
    #[command(flatten)]
    pub strategy: StrategyArg,
    #[command(flatten)]
    pub out: OutArg,
    #[command(flatten)]
    pub faults: FaultArgs,
    #[command(flatten)]
    pub record: RecordArgs,
    #[command(flatten)]
    pub live: LiveArg,
    /// Pace simulated time at this many times wall-clock, 0.001 to 1e6 (to watch it live).
    #[arg(long, value_parser = protocol::bounds::realtime)]
    pub realtime: Option<f64>,
}

#[derive(clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// Number of agent processes, 1 to 1024 (default: the scenario's team.robots).
    #[arg(long, value_parser = parse_team)]
    pub agents: Option<usize>,
    #[command(flatten)]
    pub seed: SeedArg,
    #[command(flatten)]
    pub strategy: StrategyArg,
    #[command(flatten)]
    pub out: OutArg,
    /// Pace simulated time at this many times wall-clock, 0.001 to 1e6.
    #[arg(long, value_parser = protocol::bounds::realtime)]
    pub realtime: Option<f64>,
    /// The most memory the swarm's processes may use together, in GB (0.01 to 1e6; default:
    /// 90 % of what the machine has available at the start). A run whose model needs more
    /// than the machine has is refused up front (docs/processes.md, "Capacity"); one that grows past
    /// the limit, or that leaves the machine under 3 % of its memory, is stopped with what
    /// it did until then.
    #[arg(long, value_name = "GB", value_parser = parse_gigabytes)]
    pub memory_limit: Option<f64>,
    #[command(flatten)]
    pub faults: FaultArgs,
    /// Restart every killed agent at once (a new process takes over the robot and
    /// recovers its maps from the peers it meets).
    #[arg(long)]
    pub restart: bool,
    #[command(flatten)]
    pub record: RecordArgs,
    #[command(flatten)]
    pub live: LiveArg,
    #[command(flatten)]
    pub state_memory: StateMemoryArg,
    #[command(flatten)]
    pub patience: PatienceArgs,
}

/// How long the world waits for the swarm's processes (`world --startup-s`,
/// `--deadline-ms`). A team of hundreds of processes on a few cores starts and steps more
/// slowly: the defaults grow with the team.
#[derive(clap::Args)]
pub struct PatienceArgs {
    /// Seconds the world waits for every process to connect before tick 0, 1 to 3600
    /// (default: 30, or a quarter of a second per agent when that is more).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub startup_s: Option<u64>,
    /// Milliseconds an agent may take for one phase of a tick before it is declared dead,
    /// 1 to 3600000 (default: 2000, or 20 per agent when that is more).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    pub deadline_ms: Option<u64>,
}

impl PatienceArgs {
    /// The world's start-up wait (s) and phase deadline (ms) for a team of `team`.
    pub fn resolve(&self, team: usize) -> (u64, u64) {
        let team = team as u64;
        (
            self.startup_s.unwrap_or((team / 4).max(30)),
            self.deadline_ms.unwrap_or((team * 20).max(2000)),
        )
    }
}

/// Shared memory of the agents' state samples.
#[derive(clap::Args)]
pub struct StateMemoryArg {
    /// Shared memory of the agents' state samples: `reserved` (each sized for the longest
    /// delta, every tile of every map, up front: the reservation grows as the team squared
    /// times the map), `grown` (room for a few hundred tiles, growing with what is sent)
    /// or `auto` (reserved while the swarm's reservation stays within 2 GiB).
    #[arg(long, default_value_t = protocol::StateMemory::Auto, value_parser = str::parse::<protocol::StateMemory>)]
    pub state_memory: protocol::StateMemory,
}

#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct MonitorArgs {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// Swarm id.
    #[arg(long)]
    pub swarm: String,
    /// Take part in the lock step: the world waits for this monitor's verdict every tick
    /// and stops at completion (one per swarm; `swarm run` starts it).
    #[arg(long)]
    pub referee: bool,
    /// A second referee that follows the run beside the first and gives the same verdicts:
    /// if the first dies the run goes on with this one, which then writes the outputs
    /// (`swarm run` starts one).
    #[arg(long, requires = "referee")]
    pub standby: bool,
    /// Write summary.json and error.csv here at the end of the run.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub record: RecordArgs,
    #[command(flatten)]
    pub live: LiveArg,
    /// How long to wait for the swarm's world process to appear before giving up, in
    /// seconds (`swarm run` passes its start-up wait: hundreds of processes starting on a
    /// few cores start the world slowly).
    #[arg(long, value_name = "S", default_value_t = 1.0, value_parser = protocol::bounds::seconds)]
    pub world_wait_s: f64,
    /// Also write the error that ends this monitor, if one does, to this file (`swarm run`
    /// gives its referee one, so that it can say the cause last).
    #[arg(long, value_name = "FILE", hide = true)]
    pub error_file: Option<PathBuf>,
}

impl MonitorArgs {
    /// The argv after `swarm monitor` that parses back into these flags.
    pub fn to_argv(&self) -> Vec<OsString> {
        let mut argv = Argv::new();
        argv.value("--swarm", &self.swarm)
            .switch("--referee", self.referee)
            .switch("--standby", self.standby)
            .path("--out", self.out.as_deref());
        self.record.write_argv(&mut argv);
        argv.maybe("--live", self.live.live.map(|a| a.to_string()));
        argv.value("--world-wait-s", self.world_wait_s.to_string())
            .path("--error-file", self.error_file.as_deref());
        argv.with_scenario(self.scenario.scenario.as_deref())
    }
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    pub merge: Option<MergeCommand>,
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// Which strategies to run.
    #[arg(long, value_enum, default_value = "both")]
    pub strategy: StrategyChoice,
    #[command(flatten)]
    pub runs: RunsArgs,
    #[command(flatten)]
    pub out: OutArg,
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub merge: Option<MergeCommand>,
    /// The readings file (TOML): `[[reading]]` tables, each a `name`, an `about` and a
    /// `set` table of dotted scenario keys (`studies/readings.toml` has the paper's).
    #[arg(value_name = "READINGS", required = true)]
    pub readings: Option<PathBuf>,
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// Which strategies: the paper's two (`both`), or `all` to run the sweep strategy
    /// beside them from the same seeds
    #[arg(long, value_enum, default_value = "both")]
    pub strategy: StudyStrategies,
    #[command(flatten)]
    pub runs: RunsArgs,
    #[command(flatten)]
    pub out: OutArg,
}

/// The strategies of a study: always the paper's two, which it compares.
#[derive(Clone, Copy, ValueEnum)]
pub enum StudyStrategies {
    /// Hierarchical and nearest.
    Both,
    /// Hierarchical, nearest and sweep.
    All,
}

impl StudyStrategies {
    pub fn kinds(self) -> Vec<StrategyKind> {
        match self {
            StudyStrategies::Both => StrategyChoice::Both.kinds(),
            StudyStrategies::All => StrategyChoice::All.kinds(),
        }
    }
}

/// The runs of an experiment or study: how many, from which seed, which share, on how many
/// threads.
#[derive(clap::Args)]
pub struct RunsArgs {
    /// Random starts per strategy (and reading, in a study), 1 to 1000000; the paper made
    /// 2000.
    #[arg(long, required = true, value_parser = clap::value_parser!(u64).range(1..=MAX_RUNS))]
    pub runs: Option<u64>,
    #[command(flatten)]
    pub seed: SeedArg,
    #[command(flatten)]
    pub shard: ShardArg,
    #[command(flatten)]
    pub jobs: JobsArg,
}

#[derive(Subcommand)]
pub enum MergeCommand {
    /// Join the output folders of every shard (`--shard 1/N` to `N/N`, any order) into
    /// the files the whole run would have written, byte for byte.
    Merge(MergeArgs),
}

#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shards' output folders.
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged files.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: PathBuf,
}

impl MergeArgs {
    /// Refuses an `--out` that is one of the folders merged: the merge would replace a
    /// shard's own files.
    pub fn check_out(&self) -> Result<()> {
        let same =
            |a: &std::path::Path, b: &std::path::Path| match (a.canonicalize(), b.canonicalize()) {
                (Ok(a), Ok(b)) => a == b,
                _ => a == b,
            };
        if let Some(dir) = self.dirs.iter().find(|d| same(d, &self.out)) {
            anyhow::bail!(
                "--out {} is one of the folders merged ({}): give the merge a folder of its own",
                self.out.display(),
                dir.display()
            );
        }
        Ok(())
    }
}

/// A share of the runs, for running one study on many machines.
#[derive(clap::Args)]
pub struct ShardArg {
    /// Run only share K of N of the runs (1 <= K <= N): runs floor((K-1) M / N) to
    /// floor(K M / N) - 1 of every strategy. Merge the N folders with `merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<outcome::Shard>,
}

impl ShardArg {
    pub fn get(&self) -> outcome::Shard {
        self.shard.unwrap_or(outcome::Shard::WHOLE)
    }
}

#[derive(clap::Args)]
pub struct BenchRunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// Team sizes to measure, each 1 to 1024, e.g. `--agents 4,16,64`.
    #[arg(long, value_delimiter = ',', default_value = "4", value_parser = parse_team)]
    pub agents: Vec<usize>,
    /// Ticks to run each swarm for, 1 to 10000000.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub ticks: u64,
    /// Weak scaling: scale the domain with the team so that its density stays the
    /// scenario's (each side times sqrt(N / team.robots)), the actuator, r_c and grid
    /// resolution unchanged.
    #[arg(long)]
    pub weak: bool,
    /// How each swarm is observed, each way measured in turn at every team size: `none`,
    /// `record` (`--record`, its default options) or `live` (`--live` with a viewer
    /// attached that takes every channel), e.g. `--observed none,record,live`.
    #[arg(long, value_delimiter = ',', default_value = "none", value_enum)]
    pub observed: Vec<Observed>,
    /// Rounds of the ways observed, alternated (none, record, live, none, ...), 1 to 100.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub rounds: u32,
    #[command(flatten)]
    pub state_memory: StateMemoryArg,
    #[command(flatten)]
    pub patience: PatienceArgs,
    #[command(flatten)]
    pub json: JsonArg,
}

/// How a benchmarked swarm is observed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Observed {
    /// Not at all (the referee's verdicts only).
    None,
    /// Recorded (`--record`).
    Record,
    /// Served live (`--live`) to a viewer taking every channel.
    Live,
}

impl Observed {
    pub fn name(self) -> &'static str {
        match self {
            Observed::None => "none",
            Observed::Record => "record",
            Observed::Live => "live",
        }
    }
}

#[derive(clap::Args)]
pub struct BenchExchangeArgs {
    /// Team sizes, each 1 to 1024, e.g. `--agents 4,16,64`.
    #[arg(long, value_delimiter = ',', default_value = "4", value_parser = parse_team)]
    pub agents: Vec<usize>,
    /// Grid cell edges, e.g. `--resolution 1,0.25` (100x100 and 400x400 cells).
    #[arg(long, value_delimiter = ',', default_value = "1")]
    pub resolution: Vec<f64>,
    /// Timed ticks per transport (after 5 ticks of warm-up), 1 to 10000000.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub ticks: u64,
    /// Also write the figures as JSON to this file (one object; an array for a sweep).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also draw tick time against team size, per transport and grid, to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct BenchExperimentArgs {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// Runs per strategy to time (1 to 1000000).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u64).range(1..=MAX_RUNS))]
    pub runs: u64,
    #[command(flatten)]
    pub jobs: JobsArg,
    #[command(flatten)]
    pub json: JsonArg,
}

#[derive(clap::Args)]
pub struct PlotArgs {
    /// A recording (run.mcap), a directory holding one, or an experiment
    /// directory (runs.csv).
    pub input: PathBuf,
    /// Output directory (default: the input's directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Frames per second of the animation (1 to 100).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub fps: u32,
    /// At most this many frames in the animation (1 to 10000).
    #[arg(long, default_value_t = 120, value_parser = parse_frames)]
    pub frames: usize,
    /// Width of the animation in pixels (100 to 4096).
    #[arg(long, default_value_t = 480, value_parser = clap::value_parser!(u32).range(figures::maps::MIN_ANIMATION_SIZE as i64..=4096))]
    pub gif_size: u32,
    /// Do not draw the animation.
    #[arg(long)]
    pub no_gif: bool,
}

#[derive(clap::Args)]
pub struct CleanArgs {
    /// Only these swarms (their ids, as `swarm run` prints them); without, every dead
    /// swarm (one whose files have not changed for 10 s: a swarm writes its folder before
    /// its first process is up).
    #[arg(value_name = "ID")]
    pub ids: Vec<String>,
    /// Only list the swarms whose files are here, live or dead, and remove nothing.
    #[arg(long)]
    pub list: bool,
}

#[derive(clap::Args)]
pub struct ScenarioArgs {
    /// A scenario file to check.
    #[arg(conflicts_with = "from_map")]
    pub file: Option<PathBuf>,
    /// Print a scenario whose walls come from this grid map of the MovingAI / MAPF
    /// benchmark (a `.map` file), to edit: the paper's setup otherwise. Its `domain.map`
    /// names the file as given here, which a scenario reads relative to its own folder.
    #[arg(long, value_name = "MAP", requires = "cell")]
    pub from_map: Option<PathBuf>,
    /// The edge of one map cell, in metres (0.01 to 1000), with --from-map.
    #[arg(long, value_name = "C", requires = "from_map", value_parser = parse_cell)]
    pub cell: Option<f64>,
    /// The team's size (1 to 1024), with --from-map (default: the paper's 4).
    #[arg(long, value_name = "N", requires = "from_map", value_parser = parse_team)]
    pub robots: Option<usize>,
}

/// The most runs per strategy an experiment takes (each run's summary is kept in memory).
const MAX_RUNS: u64 = 1_000_000;

// ---- the shared pieces ----

/// The scenario a command runs.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct ScenarioArg {
    /// Scenario file (TOML); default: the paper's Section IV setup. Every process of a
    /// swarm must use the same.
    #[arg(value_name = "SCENARIO")]
    pub scenario: Option<PathBuf>,
}

impl ScenarioArg {
    /// Reads and validates the scenario file, or gives the default.
    pub fn load(&self) -> Result<Scenario> {
        Scenario::load(self.scenario.as_deref()).map_err(anyhow::Error::msg)
    }

    /// The scenario's file name, or "the default scenario".
    pub fn describe(&self) -> String {
        self.scenario
            .as_deref()
            .and_then(|p| p.file_name())
            .map_or("the default scenario".into(), |f| {
                f.to_string_lossy().into_owned()
            })
    }
}

#[derive(clap::Args)]
pub struct SeedArg {
    /// Seed of the random start positions (default: the scenario's team.seed). Run r of an
    /// experiment starts from seed + r, so `simulate --seed <seed + r>` replays it.
    #[arg(long)]
    pub seed: Option<u64>,
}

impl SeedArg {
    /// The seed given, or the scenario's.
    pub fn or_scenario(&self, scenario: &Scenario) -> u64 {
        self.seed.unwrap_or(scenario.team.seed)
    }
}

#[derive(clap::Args)]
pub struct StrategyArg {
    /// Coverage strategy: the paper's two, or the sweep (default: the scenario's strategy.kind).
    #[arg(long, value_enum)]
    pub strategy: Option<Strategy>,
}

impl StrategyArg {
    /// Sets the scenario's strategy, if one was given.
    pub fn apply(&self, scenario: &mut Scenario) {
        if let Some(s) = self.strategy {
            scenario.strategy.kind = s.into();
        }
    }
}

/// Where a command writes its files.
#[derive(clap::Args)]
pub struct OutArg {
    /// Output directory, created if missing (default: `swarm-out/<command>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

impl OutArg {
    /// The directory given, or `swarm-out/<command>`: created, locked for this run, and
    /// cleared of the `outputs` an earlier run left ([`OutDir::claim`]).
    pub fn claim(&self, command: &str, outputs: &[&str]) -> Result<OutDir> {
        let out = self
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("swarm-out").join(command));
        OutDir::claim(out, outputs)
    }
}

#[derive(clap::Args)]
pub struct JsonArg {
    /// Also write the figures as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct JobsArg {
    /// Worker threads, at most 1024 (default: one per core; never more than the runs).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub jobs: Option<u16>,
}

impl JobsArg {
    /// The threads to use.
    pub fn count(&self) -> Result<usize> {
        Ok(match self.jobs {
            Some(j) => usize::from(j),
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        })
    }
}

/// Fault injection: agents killed at given ticks.
#[derive(clap::Args, Clone)]
pub struct FaultArgs {
    /// Kill agent AGENT at tick TICK (SIGKILL of its process in `swarm run`; repeatable).
    #[arg(long = "kill", value_name = "AGENT@TICK", value_parser = parse_death)]
    pub kills: Vec<scenario::Death>,
    /// Kill K distinct agents at random ticks in 1..=--kill-before, drawn from the seed
    /// (K at most the team's size).
    #[arg(long, value_name = "K", default_value_t = 0, value_parser = parse_kill_count)]
    pub kill_random: usize,
    /// Latest tick of a random kill, at least 1 (and at most the run's last tick).
    #[arg(long, value_name = "TICK", default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..))]
    pub kill_before: u64,
}

/// The most robots a scenario may have (`team.robots`).
const MAX_TEAM: usize = scenario::MAX_ROBOTS;

fn parse_team(s: &str) -> std::result::Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_TEAM).contains(&n) => Ok(n),
        _ => Err(format!(
            "must be a whole number from 1 to {MAX_TEAM}, got {s}"
        )),
    }
}

fn parse_kill_count(s: &str) -> std::result::Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n <= MAX_TEAM => Ok(n),
        _ => Err(format!(
            "must be a whole number from 0 to {MAX_TEAM}, got {s}"
        )),
    }
}

/// The latest time a flag may name: far beyond any run (`scenario::MAX_TICKS` ticks).
const MAX_TIME: f64 = 1e9;

fn parse_cell(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(c) if c.is_finite() && (0.01..=1000.0).contains(&c) => Ok(c),
        _ => Err(format!("must be a length from 0.01 to 1000, got {s}")),
    }
}

fn parse_gigabytes(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(gb) if gb.is_finite() && (0.01..=1e6).contains(&gb) => Ok(gb),
        _ => Err(format!("must be a number of GB from 0.01 to 1e6, got {s}")),
    }
}

fn parse_time(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && (0.0..=MAX_TIME).contains(&t) => Ok(t),
        _ => Err(format!("must be a time from 0 to {MAX_TIME:e}, got {s}")),
    }
}

fn parse_interval(s: &str) -> std::result::Result<f64, String> {
    match parse_time(s) {
        Ok(t) if t > 0.0 => Ok(t),
        _ => Err(format!(
            "must be a time more than 0 and at most {MAX_TIME:e}, got {s}"
        )),
    }
}

fn parse_frames(s: &str) -> std::result::Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (1..=10_000).contains(&n) => Ok(n),
        _ => Err(format!("must be a whole number from 1 to 10000, got {s}")),
    }
}

fn parse_death(s: &str) -> std::result::Result<scenario::Death, String> {
    s.parse()
}

impl FaultArgs {
    /// The kills of a run of `scenario` with seed `seed`, in tick order. A kill after the
    /// run's last tick, which could never happen, is refused.
    pub fn plan(&self, scenario: &Scenario, seed: u64) -> Result<Vec<scenario::Death>> {
        let last = scenario.max_ticks();
        if let Some(k) = self.kills.iter().find(|k| k.tick > last) {
            bail!(
                "--kill {}@{}: the run's last tick is {last} (time.max_time / time.dt)",
                k.agent,
                k.tick
            );
        }
        let team = scenario.team.robots;
        scenario::faults::plan(&self.kills, self.kill_random, self.kill_before, team, seed)
            .map_err(anyhow::Error::msg)
    }
}

/// A live view of a run.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct LiveArg {
    /// Serve the run live over the Foxglove WebSocket protocol on ADDR (default
    /// 127.0.0.1:8765, this machine only; port 0: any free port, logged) for Foxglove or
    /// Lichtblick to connect to: the channels of a recording (docs/output-files-and-figures.md).
    /// A viewer changes no result and never slows the run (a slow one loses messages).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = false, default_missing_value = recording::DEFAULT_ADDRESS)]
    pub live: Option<std::net::SocketAddr>,
}

/// Recording a trace of a run, for `swarm plot`.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct RecordArgs {
    /// Record the run into OUT/run.mcap (MCAP, Foxglove's schemas: for `swarm plot`, Foxglove, Lichtblick).
    #[arg(long)]
    pub record: bool,
    /// Record the robots every K ticks, 1 to 1000000.
    #[arg(long, default_value_t = 1, value_name = "K", value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub record_every: u64,
    /// Times at which full maps are recorded (Figs. 5 and 6), each 0 to 1e9.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1,200,600",
        value_name = "T,...",
        value_parser = parse_time
    )]
    pub snapshots: Vec<f64>,
    /// Time between frames of the animation, more than 0 and at most 1e9 (and at least one
    /// tick of the scenario).
    #[arg(long, default_value_t = 10.0, value_name = "T", value_parser = parse_interval)]
    pub frame_every: f64,
}

impl RecordArgs {
    /// `--record` with every other option at its default.
    pub fn on() -> RecordArgs {
        #[derive(clap::Parser)]
        struct Only {
            #[command(flatten)]
            record: RecordArgs,
        }
        <Only as clap::Parser>::parse_from(["record", "--record"]).record
    }

    /// Writes the flags (`swarm monitor`'s, `swarm run`'s) that parse back into these
    /// options: none without `--record`.
    pub fn write_argv(&self, argv: &mut Argv) {
        if !self.record {
            return;
        }
        let times: Vec<String> = self.snapshots.iter().map(|t| t.to_string()).collect();
        argv.switch("--record", true)
            .value("--record-every", self.record_every.to_string())
            .value("--frame-every", self.frame_every.to_string())
            .maybe("--snapshots", (!times.is_empty()).then(|| times.join(",")));
    }

    /// What to record of a run of `scenario`, checked; `None` without `--record`.
    pub fn options(&self, scenario: &Scenario) -> Result<Option<outcome::RecordOptions>> {
        if !self.record {
            return Ok(None);
        }
        let dt = scenario.time.dt;
        if !(self.frame_every.is_finite() && self.frame_every >= dt) {
            bail!(
                "--frame-every must be at least one tick of the scenario (time.dt = {dt}), got {}",
                self.frame_every
            );
        }
        Ok(Some(outcome::RecordOptions {
            every: self.record_every,
            snapshot_times: self.snapshots.clone(),
            frame_every: self.frame_every,
        }))
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Strategy {
    /// The paper's hierarchical grid strategy (Section III).
    Hierarchical,
    /// The paper's baseline: the nearest non-covered cell (Section IV).
    Nearest,
    /// This implementation's lane sweep (docs/beyond-the-paper.md).
    Sweep,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum StrategyChoice {
    /// The paper's hierarchical grid strategy (Section III).
    Hierarchical,
    /// The paper's baseline: the nearest non-covered cell (Section IV).
    Nearest,
    /// This implementation's lane sweep (docs/beyond-the-paper.md).
    Sweep,
    /// The paper's two: hierarchical and nearest.
    Both,
    /// Every strategy: hierarchical, nearest and sweep.
    All,
}

impl From<Strategy> for StrategyKind {
    fn from(s: Strategy) -> StrategyKind {
        match s {
            Strategy::Hierarchical => StrategyKind::Hierarchical,
            Strategy::Nearest => StrategyKind::Nearest,
            Strategy::Sweep => StrategyKind::Sweep,
        }
    }
}

impl StrategyChoice {
    pub fn kinds(self) -> Vec<StrategyKind> {
        match self {
            StrategyChoice::Hierarchical => vec![StrategyKind::Hierarchical],
            StrategyChoice::Nearest => vec![StrategyKind::Nearest],
            StrategyChoice::Sweep => vec![StrategyKind::Sweep],
            StrategyChoice::Both => vec![StrategyKind::Hierarchical, StrategyKind::Nearest],
            StrategyChoice::All => vec![
                StrategyKind::Hierarchical,
                StrategyKind::Nearest,
                StrategyKind::Sweep,
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn monitor_round_trip(args: &MonitorArgs) -> MonitorArgs {
        let argv = ["swarm", "monitor"].map(OsString::from);
        let argv = argv.into_iter().chain(args.to_argv());
        match Cli::try_parse_from(argv).unwrap().command {
            Command::Monitor(parsed) => parsed,
            _ => unreachable!("swarm monitor parses as the monitor command"),
        }
    }

    /// `swarm run` starts its referees from these structs: every flag parses back as it was.
    #[test]
    fn monitor_flags_parse_back_as_they_were() {
        let Command::Monitor(plain) =
            Cli::parse_from(["swarm", "monitor", "--swarm", "a1"]).command
        else {
            unreachable!()
        };
        assert_eq!(monitor_round_trip(&plain), plain);
        let mut full = plain.clone();
        full.scenario.scenario = Some(PathBuf::from("-dir/a scenario.toml"));
        full.referee = true;
        full.standby = true;
        full.out = Some(PathBuf::from("-out dir"));
        full.record = RecordArgs {
            record: true,
            record_every: 7,
            snapshots: vec![0.1 + 0.2, 40.0],
            frame_every: 2.5,
        };
        full.world_wait_s = 12.25;
        full.error_file = Some(PathBuf::from("-e rr"));
        assert_eq!(monitor_round_trip(&full), full);
    }
}
