//! The scenario: everything that fixes a coverage run (domain, walls, target and priority
//! maps, actuator, team, strategy, time step, completion criterion), read from a TOML file
//! and validated, with the paper's Section IV setup embedded as the default.
//!
//! Every process of a swarm reads the same scenario, so this crate is part of the swarm's
//! shared contract. Its only I/O is reading the scenario file and the grid map it may name
//! ([`Scenario::load`], [`grid_map`]); the fault plans of a run are in [`faults`].

#![forbid(unsafe_code)]

mod build;
pub mod faults;
pub mod grid_map;
mod spec;
mod starts;
mod validate;

pub use faults::Death;
pub use spec::*;

use serde::Deserialize;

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
        message: cut(message.into()),
    }
}

/// The longest message a scenario error gives: a value quoted in it (a string of megabytes
/// in the wrong field, say) is cut out of its middle, so that both ends (what is wrong,
/// what was expected) stay, saying how much was left out.
const MAX_MESSAGE_CHARS: usize = 240;

fn cut(message: String) -> String {
    let chars = message.chars().count();
    if chars <= MAX_MESSAGE_CHARS {
        return message;
    }
    let (head, tail) = (MAX_MESSAGE_CHARS * 2 / 3, MAX_MESSAGE_CHARS / 3);
    let at = |n: usize| {
        message
            .char_indices()
            .nth(n)
            .map_or(message.len(), |(i, _)| i)
    };
    let (end_of_head, start_of_tail) = (at(head), at(chars - tail));
    format!(
        "{} [... {} bytes not shown ...] {}",
        &message[..end_of_head],
        start_of_tail - end_of_head,
        &message[start_of_tail..]
    )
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
        Scenario::from_toml_in(text, None)
    }

    /// [`Scenario::from_toml`] of a file in folder `dir`, where a `domain.map` is looked
    /// for (without a folder, a scenario with a map is refused: it cannot be read).
    pub fn from_toml_in(
        text: &str,
        dir: Option<&std::path::Path>,
    ) -> Result<Scenario, ScenarioError> {
        let mut scenario: Scenario = toml::from_str(text).map_err(|e| {
            let message = e.message().to_string();
            let field = match e.span() {
                Some(span) => format!("line {}", 1 + text[..span.start].matches('\n').count()),
                None => String::new(),
            };
            err(field, message)
        })?;
        if let Some(source) = scenario.domain.map.take() {
            let dir = dir.ok_or_else(|| {
                err(
                    "domain.map",
                    "a map is read from a scenario file (its path is relative to the file)",
                )
            })?;
            scenario.import_map(&source, dir)?;
        }
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads `source` (relative to `dir`) into the domain's size and walls: blocked cells
    /// as few boxes, unreachable free pockets filled; `domain.source` says what was done.
    fn import_map(
        &mut self,
        source: &MapSource,
        dir: &std::path::Path,
    ) -> Result<(), ScenarioError> {
        let cell = source.cell;
        if !(cell.is_finite() && cell > 0.0) {
            return Err(err("domain.map.cell", "must be a positive number"));
        }
        let path = dir.join(&source.file);
        use std::io::Read;
        let mut text = String::new();
        std::fs::File::open(&path)
            .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_string(&mut text))
            .map_err(|e| {
                err(
                    "domain.map.file",
                    format!("cannot read {}: {e}", path.display()),
                )
            })?;
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(err(
                "domain.map.file",
                format!(
                    "{}: larger than {} MiB",
                    path.display(),
                    MAX_FILE_BYTES >> 20
                ),
            ));
        }
        let mut map = grid_map::GridMap::parse(&text)
            .map_err(|e| err("domain.map.file", format!("{}: {e}", path.display())))?;
        let size = [map.width as f64 * cell, map.height as f64 * cell];
        if self.domain.size != [0.0, 0.0] && self.domain.size != size {
            return Err(err(
                "domain.size",
                format!(
                    "{:?} is not the map's: {} x {} cells of {cell} give {size:?} (leave size \
                     out to take the map's)",
                    self.domain.size, map.width, map.height
                ),
            ));
        }
        let pockets = map.fill_pockets();
        if map.free_cells() == 0 {
            return Err(err(
                "domain.map.file",
                format!("{}: no cell is passable", path.display()),
            ));
        }
        let boxes = map.wall_boxes(cell);
        let filled: usize = pockets.iter().map(|p| p.cells).sum();
        let mut said = format!(
            "{}: {} x {} cells of {cell}, {} free; {} wall boxes",
            source.file,
            map.width,
            map.height,
            map.free_cells(),
            boxes.len()
        );
        if !pockets.is_empty() {
            let shown: Vec<String> = pockets
                .iter()
                .take(4)
                .map(|p| {
                    format!(
                        "{} cells in rows {}-{}, columns {}-{}",
                        p.cells, p.rows[0], p.rows[1], p.columns[0], p.columns[1]
                    )
                })
                .collect();
            said += &format!(
                "; {} free pockets no robot can reach filled ({filled} cells: {}{})",
                pockets.len(),
                shown.join("; "),
                if pockets.len() > 4 { "; ..." } else { "" }
            );
        }
        self.domain.size = size;
        self.walls.extend(boxes);
        self.domain.source = Some(said);
        Ok(())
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
        Scenario::from_toml_in(
            &text,
            Some(path.parent().unwrap_or(std::path::Path::new("."))),
        )
        .map_err(|e| format!("{}: {e}", path.display()))
    }

    /// A digest of the scenario (64-bit FNV-1a of its canonical TOML): every process of a
    /// swarm says it in its hello, and the world refuses one whose digest differs from its
    /// own. Equal scenarios have equal digests whatever their files' layout.
    pub fn digest(&self) -> u64 {
        self.to_toml().bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    }

    /// This scenario with the values of `settings` put in, a TOML table of dotted keys
    /// (`strategy.r_max = 70.7`, `coverage.lack_source = { gradient = "own" }`; a key holding
    /// dots in quotes is split at them too). A table goes into a table of the scenario key
    /// by key and replaces any other value; the result is validated like a file, and the
    /// error names the key at fault.
    pub fn with_settings(&self, settings: &toml::Table) -> Result<Scenario, ScenarioError> {
        let mut table: toml::Table =
            toml::from_str(&self.to_toml()).expect("a scenario's TOML parses back");
        let mut scenario = self.clone();
        for (key, value) in dotted(settings) {
            let path: Vec<&str> = key.split('.').collect();
            if path.iter().any(|p| p.is_empty()) {
                return Err(err(key, "is not a dotted scenario key"));
            }
            set_path(&mut table, &path, &value);
            // Read after each key, so that the error names the key at fault.
            scenario = Scenario::deserialize(toml::Value::Table(table.clone()))
                .map_err(|e| err(key, e.message().to_string()))?;
        }
        scenario.validate()?;
        Ok(scenario)
    }

    /// The scenario as TOML text (parses back to an equal scenario).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serialises")
    }
}

/// Every leaf of `table` with its dotted key (`{ a = { b = 1 } }` gives `a.b`).
fn dotted(table: &toml::Table) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    for (k, v) in table {
        match v {
            toml::Value::Table(t) if !t.is_empty() => {
                out.extend(
                    dotted(t)
                        .into_iter()
                        .map(|(k2, v)| (format!("{k}.{k2}"), v)),
                );
            }
            _ => out.push((k.clone(), v.clone())),
        }
    }
    out
}

/// Puts `value` at the dotted `path` of `table`, making tables on the way (replacing a
/// value that is not one).
fn set_path(table: &mut toml::Table, path: &[&str], value: &toml::Value) {
    let (first, rest) = (path[0], &path[1..]);
    if !rest.is_empty() {
        let inner = table
            .entry(first)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !inner.is_table() {
            *inner = toml::Value::Table(toml::Table::new());
        }
        if let toml::Value::Table(t) = inner {
            set_path(t, rest, value);
        }
        return;
    }
    table.insert(first.to_string(), value.clone());
}

#[cfg(test)]
mod tests;
