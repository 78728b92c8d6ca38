//! `swarm scenario`: print the default scenario, or check a file and print it in full, or
//! write a scenario to edit from a benchmark grid map.

use std::io::Write;

use anyhow::{Result, bail};

use crate::flags::{ScenarioArg, ScenarioArgs};

/// `swarm scenario`.
pub fn run(args: &ScenarioArgs) -> Result<()> {
    if let (Some(map), Some(cell)) = (&args.from_map, args.cell) {
        let text = from_map(map, cell, args.robots.unwrap_or(4))?;
        write!(std::io::stdout(), "{text}")?;
        return Ok(());
    }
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
            match &s.domain.source {
                Some(source) => eprintln!("{}: valid; walls from {source}", file.display()),
                None => eprintln!("{}: valid", file.display()),
            }
        }
    }
    Ok(())
}

/// The paper's setup with its domain from `map` (cells of `cell`) and a team of `robots`,
/// as text to edit; checked by reading it as the file it would be, in the current folder.
fn from_map(map: &std::path::Path, cell: f64, robots: usize) -> Result<String> {
    let Some(name) = map.to_str() else {
        bail!(
            "--from-map {}: a map's path in a scenario file must be UTF-8",
            map.display()
        );
    };
    // A JSON string is a TOML basic string.
    let quoted = serde_json::to_string(name)?;
    // Grid cells that tile the map's cells: the default 1 where the cell is a whole number
    // of them; else the cell split into the fewest, an odd number, that make them at most
    // 1: walls then lie on grid lines, and a passage one map cell wide has a row of grid
    // centres on its middle line, where a robot's centre can be.
    let whole = (cell - cell.round()).abs() < 1e-9;
    let per_cell = if whole {
        cell.round()
    } else {
        let n = cell.ceil();
        if n % 2.0 == 0.0 { n + 1.0 } else { n }
    };
    let resolution = if whole { 1.0 } else { cell / per_cell };
    let mut text = String::new();
    for line in scenario::DEFAULT_TOML.lines() {
        let edited = if line.starts_with("resolution = ") && resolution != 1.0 {
            format!("resolution = {resolution:?}   # grid cell edge: {per_cell} to a map cell")
        } else if line.starts_with("size = ") {
            format!(
                "map = {{ file = {quoted}, cell = {cell:?} }}  # a MovingAI / MAPF benchmark \
                 grid map (relative to this file), its cells {cell} a side; size follows"
            )
        } else if line.starts_with("robots = ") {
            format!("robots = {robots}")
        } else {
            line.to_string()
        };
        text.push_str(&edited);
        text.push('\n');
    }
    let checked = scenario::Scenario::from_toml_in(&text, Some(std::path::Path::new(".")))
        .map_err(|e| anyhow::anyhow!("{}: {e}", map.display()))?;
    if let Some(source) = &checked.domain.source {
        eprintln!("swarm: walls from {source}");
    }
    Ok(text)
}
