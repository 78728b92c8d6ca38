//! Writing a recording: [`Recording`], record by record, and [`write_trace`], a whole trace.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use foxglove::messages::{Grid, Log, SceneUpdate, log::Level};
use foxglove::{
    Channel, Context, McapAttachment, McapWriterHandle, PartialMetadata, RawChannel, Schema,
};
use outcome::Trace;
use outcome::trace::{Frame, Snapshot, TickRecord};
use scenario::Scenario;

use crate::RecordingError;
use crate::messages::{
    GridShape, PlacesMessage, TeamMessage, nanos, places_schema, team_schema, timestamp,
};
use crate::scene::Scene;
use crate::topics::{self, METADATA, SCENARIO_ATTACHMENT, Topic};

/// A recording being written: every record goes to the recording's channels as it comes, and
/// the file appears at its path whole when [`Recording::finish`] returns (until then it is
/// written beside it, and removed if the recording is dropped unfinished).
pub struct Recording {
    mcap: Option<McapWriterHandle<BufWriter<File>>>,
    path: PathBuf,
    partial: PathBuf,
    shape: GridShape,
    walls: Vec<bool>,
    scene: Scene,
    seed: u64,
    channels: Channels,
    // Held last: the channels and the file's sink are bound to it.
    _context: Arc<Context>,
}

struct Channels {
    coverage: Channel<Grid>,
    coverage_robots: Arc<RawChannel>,
    robots: Channel<SceneUpdate>,
    team: Arc<RawChannel>,
    snapshot_team: Channel<Grid>,
    snapshot_robots: Arc<RawChannel>,
    snapshot_merged: Vec<Channel<Grid>>,
    log: Channel<Log>,
}

fn failed(what: &str, path: &Path) -> impl Fn(foxglove::FoxgloveError) -> RecordingError {
    let at = format!("{what} {}", path.display());
    move |e| RecordingError(format!("{at}: {e}"))
}

fn json_channel(
    context: &Arc<Context>,
    topic: &str,
    title: &str,
    schema: String,
) -> Result<Arc<RawChannel>, RecordingError> {
    context
        .channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(title, "jsonschema", schema.into_bytes()))
        .build_raw()
        .map_err(|e| RecordingError(format!("channel {topic}: {e}")))
}

impl Recording {
    /// Starts the recording of a run of `scenario` from `seed` at `path`.
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        seed: u64,
    ) -> Result<Recording, RecordingError> {
        let mut partial = path.as_os_str().to_owned();
        partial.push(format!(".partial-{}", std::process::id()));
        let partial = PathBuf::from(partial);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| RecordingError(format!("{}: {e}", dir.display())))?;
        }
        let file = File::create(&partial)
            .map_err(|e| RecordingError(format!("{}: {e}", partial.display())))?;
        let context = Context::new();
        let mcap = match context.mcap_writer().create(BufWriter::new(file)) {
            Ok(mcap) => mcap,
            Err(e) => {
                let _ = std::fs::remove_file(&partial);
                return Err(failed("cannot start", path)(e));
            }
        };
        let grid = coverage::Grid::new(scenario.size(), scenario.domain.resolution);
        let domain = scenario.build_domain();
        let walls = grid
            .all()
            .cells()
            .map(|(ix, iy)| !domain.free_space().is_free(grid.index(ix, iy)))
            .collect();
        let trace = Trace::empty(scenario, seed);
        let mut recording = Recording {
            mcap: Some(mcap),
            path: path.to_owned(),
            partial,
            shape: GridShape {
                nx: trace.nx,
                ny: trace.ny,
                size: trace.size,
            },
            walls,
            scene: Scene {
                body_radius: scenario.team.radius,
                ranges: trace.ranges.clone(),
            },
            seed,
            channels: Channels {
                coverage: context.channel_builder(Topic::Coverage.name()).build(),
                coverage_robots: json_channel(
                    &context,
                    Topic::CoverageRobots.name(),
                    "coverage.Places",
                    places_schema(),
                )?,
                robots: context.channel_builder(Topic::Robots.name()).build(),
                team: json_channel(&context, Topic::Team.name(), "coverage.Team", team_schema())?,
                snapshot_team: context.channel_builder(Topic::SnapshotTeam.name()).build(),
                snapshot_robots: json_channel(
                    &context,
                    Topic::SnapshotRobots.name(),
                    "coverage.Places",
                    places_schema(),
                )?,
                snapshot_merged: (0..scenario.team.robots)
                    .map(|i| context.channel_builder(topics::snapshot_robot(i)).build())
                    .collect(),
                log: context.channel_builder(Topic::Log.name()).build(),
            },
            _context: context,
        };
        recording.attach(
            SCENARIO_ATTACHMENT,
            "application/toml",
            trace.scenario.as_bytes(),
        )?;
        Ok(recording)
    }

    fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<(), RecordingError> {
        let mcap = self
            .mcap
            .as_ref()
            .expect("a recording's file is open until it finishes");
        mcap.attach(&McapAttachment {
            log_time: 0,
            create_time: 0,
            name: name.into(),
            media_type: media_type.into(),
            data: std::borrow::Cow::Borrowed(data),
        })
        .map_err(failed("cannot write to", &self.path))
    }

    fn at(time: f64) -> PartialMetadata {
        PartialMetadata::with_log_time(nanos(time))
    }

    fn json(channel: &RawChannel, time: f64, message: &impl serde::Serialize) {
        let bytes = serde_json::to_vec(message).expect("a recording's messages serialize");
        channel.log_with_meta(&bytes, Recording::at(time));
    }

    /// The robots of a recorded tick: `/team` and `/robots`.
    pub fn tick(&self, tick: &TickRecord) {
        Recording::json(
            &self.channels.team,
            tick.time,
            &TeamMessage {
                tick: tick.tick,
                time: tick.time,
                e_dx: tick.error,
                robots: tick.robots.clone(),
            },
        );
        self.channels
            .robots
            .log_with_meta(&self.scene.update(tick), Recording::at(tick.time));
    }

    /// A frame of the team's coverage: `/coverage` and `/coverage/robots`.
    pub fn frame(&self, frame: &Frame) {
        let grid = self
            .shape
            .coverage_grid(frame.time, &frame.coverage, &self.walls);
        self.channels
            .coverage
            .log_with_meta(&grid, Recording::at(frame.time));
        Recording::json(
            &self.channels.coverage_robots,
            frame.time,
            &PlacesMessage {
                tick: frame.tick,
                time: frame.time,
                positions: frame.positions.clone(),
                objectives: Some(frame.objectives.clone()),
            },
        );
    }

    /// The full maps of a snapshot: `/snapshot/team`, `/snapshot/robot/<i>`, `/snapshot/robots`.
    pub fn snapshot(&self, snapshot: &Snapshot) {
        let at = || Recording::at(snapshot.time);
        self.channels
            .snapshot_team
            .log_with_meta(&self.shape.map_grid(snapshot.time, &snapshot.global), at());
        for (channel, merged) in self.channels.snapshot_merged.iter().zip(&snapshot.merged) {
            channel.log_with_meta(&self.shape.map_grid(snapshot.time, merged), at());
        }
        Recording::json(
            &self.channels.snapshot_robots,
            snapshot.time,
            &PlacesMessage {
                tick: snapshot.tick,
                time: snapshot.time,
                positions: snapshot.positions.clone(),
                objectives: None,
            },
        );
    }

    /// A log line at time `time` of the run: `/log`.
    pub fn log(&self, time: f64, level: Level, name: &str, message: &str) {
        self.channels.log.log_with_meta(
            &Log {
                timestamp: Some(timestamp(time)),
                level: level as i32,
                message: message.into(),
                name: name.into(),
                file: String::new(),
                line: 0,
            },
            Recording::at(time),
        );
    }

    /// Ends the recording: the metadata record `run` (seed, completion time), the file
    /// closed, synced and moved to its path.
    pub fn finish(mut self, t_complete: Option<f64>) -> Result<(), RecordingError> {
        let mcap = self.mcap.take().expect("a recording finishes once");
        let metadata = BTreeMap::from([
            ("seed".to_owned(), self.seed.to_string()),
            (
                "t_complete".to_owned(),
                t_complete.map_or("none".to_owned(), |t| t.to_string()),
            ),
            (
                "trace_version".to_owned(),
                outcome::trace::TRACE_VERSION.to_string(),
            ),
        ]);
        let written = mcap
            .write_metadata(METADATA, metadata)
            .and_then(|()| mcap.close())
            .map_err(failed("cannot write", &self.path))
            .and_then(|file| {
                file.into_inner()
                    .map_err(|e| e.into_error())
                    .and_then(|f| f.sync_all())
                    .and_then(|()| std::fs::rename(&self.partial, &self.path))
                    .map_err(|e| {
                        RecordingError(format!("cannot write {}: {e}", self.path.display()))
                    })
            });
        if written.is_err() {
            let _ = std::fs::remove_file(&self.partial);
        }
        written
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        if let Some(mcap) = self.mcap.take() {
            drop(mcap);
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// Writes a whole trace as a recording at `path`, its records in the order of their ticks.
pub fn write_trace(path: &Path, trace: &Trace) -> Result<(), RecordingError> {
    let scenario = Scenario::from_toml(&trace.scenario)
        .map_err(|e| RecordingError(format!("the trace's scenario: {e}")))?;
    let recording = Recording::create(path, &scenario, trace.seed)?;
    enum Record<'a> {
        Tick(&'a TickRecord),
        Frame(&'a Frame),
        Snapshot(&'a Snapshot),
    }
    let mut records: Vec<(u64, Record)> = trace
        .ticks
        .iter()
        .map(|t| (t.tick, Record::Tick(t)))
        .chain(trace.frames.iter().map(|f| (f.tick, Record::Frame(f))))
        .chain(
            trace
                .snapshots
                .iter()
                .map(|s| (s.tick, Record::Snapshot(s))),
        )
        .collect();
    records.sort_by_key(|(tick, _)| *tick);
    for (_, record) in &records {
        match record {
            Record::Tick(t) => recording.tick(t),
            Record::Frame(f) => recording.frame(f),
            Record::Snapshot(s) => recording.snapshot(s),
        }
    }
    recording.finish(trace.t_complete)
}
