//! `swarm scenario`: print the default scenario, or check a file and print it in full.

use std::io::Write;

use anyhow::Result;

use crate::flags::{ScenarioArg, ScenarioArgs};

/// `swarm scenario`.
pub fn run(args: &ScenarioArgs) -> Result<()> {
    match &args.file {
        None => write!(std::io::stdout(), "{}", scenario::DEFAULT_TOML)?,
        Some(file) => {
            let s = ScenarioArg {
                scenario: Some(file.clone()),
            }
            .load()?;
            // What `swarm run` and `simulate` check before they start: a scenario that
            // cannot start is not called valid.
            s.start_positions(s.team.seed).map_err(|e| {
                anyhow::anyhow!(
                    "{}: cannot start (seed {}): {e}",
                    file.display(),
                    s.team.seed
                )
            })?;
            write!(std::io::stdout(), "{}", s.to_toml())?;
            eprintln!("{}: valid", file.display());
        }
    }
    Ok(())
}
