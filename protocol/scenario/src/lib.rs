//! The scenario: everything that fixes a coverage run (domain, walls, target and priority
//! maps, actuator, team, strategy, time step, completion criterion), read from a TOML file
//! and validated, with the paper's Section IV setup embedded as the default.
//!
//! Every process of a swarm reads the same scenario, so this crate is part of the swarm's
//! shared contract. Its only I/O is reading the scenario file ([`Scenario::load`]); the
//! fault plans of a run are in [`faults`].

#![forbid(unsafe_code)]

mod build;
pub mod faults;
mod spec;
mod starts;
mod validate;

pub use faults::Death;
pub use spec::*;

/// The default scenario's TOML text: the paper's Section IV setup.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// A scenario that cannot be used, naming the field at fault.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// Dotted path of the field, e.g. `actuator.range` or `team.starts[2]`.
    pub field: String,
    pub message: String,
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}

fn err(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError {
        field: field.into(),
        message: message.into(),
    }
}

/// Limits that keep a scenario within what one machine can run.
pub const MAX_ROBOTS: usize = 1024;
pub const MAX_CELLS: usize = 4096 * 4096;
pub const MAX_TICKS: u64 = 100_000_000;
/// The largest scenario file read (a scenario is a few kilobytes; this bounds a mistake
/// such as `/dev/zero`).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

impl Default for Scenario {
    fn default() -> Scenario {
        Scenario::from_toml(DEFAULT_TOML).expect("the embedded default scenario is valid")
    }
}

impl Scenario {
    /// Parses and validates a scenario from TOML text.
    pub fn from_toml(text: &str) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| {
            let message = e.message().to_string();
            let field = match e.span() {
                Some(span) => format!("line {}", 1 + text[..span.start].matches('\n').count()),
                None => String::new(),
            };
            err(field, message)
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads and validates a scenario file, or gives the default (`None`). The error names
    /// the file and the field.
    pub fn load(path: Option<&std::path::Path>) -> Result<Scenario, String> {
        let Some(path) = path else {
            return Ok(Scenario::default());
        };
        use std::io::Read;
        let cannot =
            |e: std::io::Error| format!("cannot read scenario file {}: {e}", path.display());
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_string(&mut text))
            .map_err(cannot)?;
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(format!(
                "{}: larger than {} MiB, which no scenario file is",
                path.display(),
                MAX_FILE_BYTES >> 20
            ));
        }
        Scenario::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// A digest of the scenario (64-bit FNV-1a of its canonical TOML): every process of a
    /// swarm says it in its hello, and the world refuses one whose digest differs from its
    /// own. Equal scenarios have equal digests whatever their files' layout.
    pub fn digest(&self) -> u64 {
        self.to_toml().bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    }

    /// The scenario as TOML text (parses back to an equal scenario).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serialises")
    }
}

#[cfg(test)]
mod tests;
