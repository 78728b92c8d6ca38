//! Reading a recording back into an [`outcome::Trace`], for the figures.

use std::collections::BTreeMap;
use std::path::Path;

use foxglove::Decode;
use foxglove::messages::Grid;
use mcap::records::Record;
use mcap::sans_io::LinearReaderOptions;
use outcome::Trace;
use outcome::trace::{Frame, Snapshot, TickRecord};
use scenario::Scenario;

use crate::RecordingError;
use crate::messages::{GridShape, PlacesMessage, TeamMessage};
use crate::topics::{self, METADATA, SCENARIO_ATTACHMENT, Topic};

/// The largest recording read (a figure's input; a run of the default scenario records
/// about a megabyte per hundred time units).
pub const MAX_BYTES: u64 = 8 << 30;

/// The longest record read: a chunk holding the largest grid a scenario can make (a map of
/// [`scenario::MAX_CELLS`] float32 cells) and a chunk's worth of other messages.
const MAX_RECORD: usize = 4 * scenario::MAX_CELLS + (16 << 20);

/// Reads the recording at `path` into the trace it records, checked as a trace is
/// ([`Trace::check`]): whatever the file holds, a trace or an error naming what is wrong.
pub fn read(path: &Path) -> Result<Trace, RecordingError> {
    let named = |e: String| RecordingError(format!("{}: {e}", path.display()));
    let size = std::fs::metadata(path)
        .map_err(|e| named(e.to_string()))?
        .len();
    if size > MAX_BYTES {
        return Err(named(format!(
            "{size} bytes, more than a recording of a run ({MAX_BYTES})"
        )));
    }
    let bytes = std::fs::read(path).map_err(|e| named(e.to_string()))?;
    from_bytes(&bytes).map_err(named)
}

/// The trace a recording's bytes hold.
pub fn from_bytes(bytes: &[u8]) -> Result<Trace, String> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err("not an MCAP file (it does not begin as one)".into());
    }
    let (scenario, metadata) = scenario_and_metadata(bytes)?;
    let seed = metadata
        .get("seed")
        .and_then(|s| s.parse().ok())
        .ok_or("its metadata record `run` has no seed")?;
    let t_complete = match metadata.get("t_complete").map(String::as_str) {
        Some("none") => None,
        Some(t) => Some(t.parse().map_err(|_| format!("a completion time {t:?}"))?),
        None => return Err("its metadata record `run` has no completion time".into()),
    };
    let version = metadata.get("trace_version").map(String::as_str);
    if version != Some(&outcome::trace::TRACE_VERSION.to_string()) {
        return Err(format!(
            "a recording of format {} (this build reads {})",
            version.unwrap_or("unknown"),
            outcome::trace::TRACE_VERSION
        ));
    }
    let mut trace = Trace::empty(&scenario, seed);
    trace.t_complete = t_complete;
    let shape = GridShape {
        nx: trace.nx,
        ny: trace.ny,
        size: trace.size,
    };
    let robots = scenario.team.robots;

    let mut coverage = Vec::new();
    let mut coverage_robots = Vec::new();
    let mut snapshot_team = Vec::new();
    let mut snapshot_robots = Vec::new();
    let mut merged: Vec<Vec<Vec<f32>>> = vec![Vec::new(); robots];
    // Every record bounded by what a recording can hold (a damaged length would otherwise be
    // allocated as it says), every chunk checked against its CRC.
    let options = LinearReaderOptions::default()
        .with_record_length_limit(MAX_RECORD)
        .with_validate_chunk_crcs(true);
    let messages = mcap::io::MessageReader::new_with_options(std::io::Cursor::new(bytes), options);
    for message in messages {
        let message = message.map_err(|e| format!("a damaged MCAP file ({e})"))?;
        let topic = message.channel.topic.as_str();
        let data = &message.data[..];
        let grid = || Grid::decode(data).map_err(|e| format!("a {topic} grid: {e}"));
        let json_error = |e: serde_json::Error| format!("a {topic} message: {e}");
        match topic {
            t if t == Topic::Team.name() => {
                let m: TeamMessage = serde_json::from_slice(data).map_err(json_error)?;
                trace.ticks.push(TickRecord {
                    tick: m.tick,
                    time: m.time,
                    error: m.e_dx,
                    robots: m.robots,
                });
            }
            t if t == Topic::Coverage.name() => coverage.push(shape.coverage_of(&grid()?)?),
            t if t == Topic::CoverageRobots.name() => coverage_robots
                .push(serde_json::from_slice::<PlacesMessage>(data).map_err(json_error)?),
            t if t == Topic::SnapshotTeam.name() => snapshot_team.push(shape.map_of(&grid()?)?),
            t if t == Topic::SnapshotRobots.name() => snapshot_robots
                .push(serde_json::from_slice::<PlacesMessage>(data).map_err(json_error)?),
            t => {
                if let Some(i) = topics::snapshot_robot_of(t) {
                    merged
                        .get_mut(i)
                        .ok_or(format!("{t} in a recording of {robots} robots"))?
                        .push(shape.map_of(&grid()?)?);
                }
            }
        }
    }

    if coverage.len() != coverage_robots.len() {
        return Err(format!(
            "{} {} grids and {} {} messages",
            coverage.len(),
            Topic::Coverage.name(),
            coverage_robots.len(),
            Topic::CoverageRobots.name()
        ));
    }
    for (coverage, places) in coverage.into_iter().zip(coverage_robots) {
        trace.frames.push(Frame {
            tick: places.tick,
            time: places.time,
            coverage,
            positions: places.positions,
            objectives: places.objectives.ok_or(format!(
                "a {} message without objectives",
                Topic::CoverageRobots.name()
            ))?,
        });
    }
    if snapshot_team.len() != snapshot_robots.len()
        || merged.iter().any(|m| m.len() != snapshot_team.len())
    {
        return Err(format!(
            "{} snapshots of the team's map, {} of the robots' places and not as many of every robot's map",
            snapshot_team.len(),
            snapshot_robots.len()
        ));
    }
    let mut merged: Vec<_> = merged.into_iter().map(Vec::into_iter).collect();
    for (global, places) in snapshot_team.into_iter().zip(snapshot_robots) {
        trace.snapshots.push(Snapshot {
            tick: places.tick,
            time: places.time,
            global,
            merged: merged
                .iter_mut()
                .map(|m| m.next().expect("counted above"))
                .collect(),
            positions: places.positions,
        });
    }
    trace
        .check()
        .map_err(|e| format!("inconsistent recording: {e}"))?;
    Ok(trace)
}

/// The scenario attached to a recording and its metadata record `run`.
fn scenario_and_metadata(bytes: &[u8]) -> Result<(Scenario, BTreeMap<String, String>), String> {
    let mut scenario = None;
    let mut metadata = None;
    let records =
        mcap::read::LinearReader::new(bytes).map_err(|e| format!("not an MCAP file ({e})"))?;
    for record in records {
        match record.map_err(|e| format!("a damaged MCAP file ({e})"))? {
            Record::Attachment { header, data, .. } if header.name == SCENARIO_ATTACHMENT => {
                let text = std::str::from_utf8(&data)
                    .map_err(|_| "its scenario is not UTF-8".to_owned())?;
                scenario =
                    Some(Scenario::from_toml(text).map_err(|e| format!("its scenario: {e}"))?);
            }
            Record::Metadata(m) if m.name == METADATA => metadata = Some(m.metadata),
            _ => {}
        }
    }
    Ok((
        scenario.ok_or(format!(
            "no attachment {SCENARIO_ATTACHMENT}: not a recording of a run"
        ))?,
        metadata.ok_or(format!(
            "no metadata record `{METADATA}`: a recording that did not finish"
        ))?,
    ))
}
