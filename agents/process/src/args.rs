//! The agent's command line: one struct, parsed by the `agent` binary and turned back into
//! argv by whoever starts an agent (`swarm run`), so that the flags are spelt once.

use std::ffi::OsString;
use std::path::PathBuf;

use clap::Parser;
use protocol::StateMemory;
use protocol::argv::Argv;

/// The flags of `agent`.
#[derive(Parser, Clone, Debug, PartialEq)]
#[command(
    name = "agent",
    version,
    about = "One robot of a coverage swarm (iceoryx2, lock step with `world`)"
)]
pub struct AgentArgs {
    /// Scenario file (TOML); default: the paper's Section IV setup. Every process of a
    /// swarm must use the same: its `strategy.kind` is the strategy, its `team.seed` the
    /// start positions (the agent follows the peers near its start before tick 0).
    pub scenario: Option<PathBuf>,
    /// Swarm id (1-12 letters or digits), the same as the world's.
    #[arg(long)]
    pub swarm: String,
    /// Which robot this agent drives (0-based).
    #[arg(long)]
    pub id: usize,
    /// This robot's agent died and this process takes over: it records no coverage until
    /// it has recovered its own map from a peer (the paper's sharing rule).
    #[arg(long)]
    pub rejoin: bool,
    /// Seconds without a word from the world before checking whether it is gone (at most
    /// 3600); a world not seen yet (still starting) is given 20 such checks.
    #[arg(long, default_value_t = 1.0, value_parser = protocol::bounds::seconds)]
    pub world_timeout_s: f64,
    /// Shared memory of this agent's state samples: `reserved` (sized for the longest
    /// delta up front), `grown` (growing with what is sent) or `auto` (reserved while the
    /// swarm's reservation stays within 2 GiB).
    #[arg(long, default_value_t = StateMemory::Auto, value_parser = str::parse::<StateMemory>)]
    pub state_memory: StateMemory,
    #[command(flatten)]
    pub log: logs::LogArgs,
}

impl AgentArgs {
    /// The flags of robot `id`'s agent in swarm `swarm`, every other one at its default.
    pub fn new(swarm: &str, id: usize, scenario: Option<PathBuf>) -> AgentArgs {
        let mut args = AgentArgs::parse_from(["agent", "--swarm", swarm, "--id", &id.to_string()]);
        args.scenario = scenario;
        args
    }

    /// The argv (program name left out) that parses back into these flags.
    pub fn to_argv(&self) -> Vec<OsString> {
        let mut argv = Argv::new();
        argv.value("--swarm", &self.swarm)
            .value("--id", self.id.to_string())
            .value("--world-timeout-s", self.world_timeout_s.to_string())
            .value("--state-memory", self.state_memory.name())
            .switch("--rejoin", self.rejoin)
            .words(self.log.to_argv());
        argv.with_scenario(self.scenario.as_deref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(args: &AgentArgs) -> AgentArgs {
        let argv = std::iter::once(OsString::from("agent")).chain(args.to_argv());
        AgentArgs::try_parse_from(argv).unwrap()
    }

    #[test]
    fn every_flag_parses_back_as_it_was() {
        let plain = AgentArgs::new("s1", 3, None);
        assert_eq!(round_trip(&plain), plain);
        let full = AgentArgs {
            scenario: Some(PathBuf::from("-a dir/my scenario.toml")),
            swarm: "abc".into(),
            id: 17,
            rejoin: true,
            world_timeout_s: 0.1 + 0.2,
            state_memory: StateMemory::Grown,
            log: logs::LogArgs {
                log_format: logs::LogFormat::Json,
                log_file: Some(PathBuf::from("-logs/agent 17.log")),
            },
        };
        assert_eq!(round_trip(&full), full);
    }
}
