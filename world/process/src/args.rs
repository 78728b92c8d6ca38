//! The world's command line: one struct, parsed by the `world` binary and turned back into
//! argv by whoever starts a world (`swarm run`), so that the flags are spelt once.

use std::ffi::OsString;
use std::path::PathBuf;

use clap::Parser;
use protocol::argv::Argv;

/// The flags of `world`.
#[derive(Parser, Clone, Debug, PartialEq)]
#[command(
    name = "world",
    version,
    about = "The physics process of a coverage swarm (rapier2d, lock step over iceoryx2)"
)]
pub struct WorldArgs {
    /// Scenario file (TOML); default: the paper's Section IV setup. Its `team.seed` seeds
    /// the start positions.
    pub scenario: Option<PathBuf>,
    /// Swarm id (1-12 letters or digits); every process of the swarm uses the same.
    #[arg(long)]
    pub swarm: String,
    /// Wait for a referee monitor's verdict every tick and stop at completion.
    #[arg(long)]
    pub referee: bool,
    /// A standby referee takes part too (`swarm monitor --referee --standby`): both are
    /// waited for while alive, and the run goes on as long as one of them is.
    #[arg(long, requires = "referee")]
    pub standby: bool,
    /// Pace simulated time at this many times wall-clock, 0.001 to 1e6 (default: as fast
    /// as agents allow).
    #[arg(long, value_parser = protocol::bounds::realtime)]
    pub realtime: Option<f64>,
    /// Milliseconds an agent may take for one phase before it is declared dead (1 to
    /// 3600000).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    pub deadline_ms: u64,
    /// Seconds to wait for every process to connect before tick 0 (1 to 3600).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub startup_s: u64,
    /// A launcher (`swarm run`) takes part: wait for it at start-up, and believe it when it
    /// reports an agent's process gone.
    #[arg(long)]
    pub launcher: bool,
    /// Fault injection (used by `swarm run --kill`): before the poses of TICK, pause
    /// until the launcher has killed agent AGENT. Repeatable.
    #[arg(long = "kill", value_name = "AGENT@TICK")]
    pub kills: Vec<scenario::Death>,
    /// At the end of a run, write the lock step's figures (ticks, mean wait per phase,
    /// longest wait) to this file as JSON (used by `swarm bench run`).
    #[arg(long, value_name = "FILE")]
    pub stats: Option<PathBuf>,
    #[command(flatten)]
    pub log: logs::LogArgs,
}

impl WorldArgs {
    /// The flags of a world of swarm `swarm` with every default (no referee, no launcher).
    pub fn new(swarm: &str, scenario: Option<PathBuf>) -> WorldArgs {
        WorldArgs::parse_from(["world", "--swarm", swarm]).with_scenario(scenario)
    }

    fn with_scenario(mut self, scenario: Option<PathBuf>) -> WorldArgs {
        self.scenario = scenario;
        self
    }

    /// The argv (program name left out) that parses back into these flags.
    pub fn to_argv(&self) -> Vec<OsString> {
        let mut argv = Argv::new();
        argv.value("--swarm", &self.swarm)
            .switch("--referee", self.referee)
            .switch("--standby", self.standby)
            .maybe("--realtime", self.realtime.map(|x| x.to_string()))
            .value("--deadline-ms", self.deadline_ms.to_string())
            .value("--startup-s", self.startup_s.to_string())
            .switch("--launcher", self.launcher);
        for k in &self.kills {
            argv.value("--kill", k.to_string());
        }
        argv.path("--stats", self.stats.as_deref())
            .words(self.log.to_argv());
        argv.with_scenario(self.scenario.as_deref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::ffi::OsStringExt;

    fn round_trip(args: &WorldArgs) -> WorldArgs {
        let argv = std::iter::once(OsString::from("world")).chain(args.to_argv());
        WorldArgs::try_parse_from(argv).unwrap()
    }

    #[test]
    fn every_flag_parses_back_as_it_was() {
        let plain = WorldArgs::new("s1", None);
        assert_eq!(round_trip(&plain), plain);
        let full = WorldArgs {
            scenario: Some(PathBuf::from(OsString::from_vec(
                b"-odd \xff name.toml".to_vec(),
            ))),
            swarm: "abc123".into(),
            referee: true,
            standby: true,
            realtime: Some(0.1 + 0.2),
            deadline_ms: 17,
            startup_s: 3,
            launcher: true,
            kills: vec!["2@500".parse().unwrap(), "0@1".parse().unwrap()],
            stats: Some(PathBuf::from("-tmp/with space/stats.json")),
            log: logs::LogArgs {
                log_format: logs::LogFormat::Json,
                log_file: Some(PathBuf::from("/tmp/with space/world.log")),
            },
        };
        assert_eq!(round_trip(&full), full);
    }
}
