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
            write!(std::io::stdout(), "{}", s.to_toml())?;
            eprintln!("{}: valid", file.display());
        }
    }
    Ok(())
}
