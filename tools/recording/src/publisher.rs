//! A run's records as messages on the recording's channels ([`crate::Topic`]), written
//! once for every sink of its context: the file of a [`crate::Recording`], the server of a
//! [`crate::Live`] view.

use std::sync::Arc;

use foxglove::messages::{Grid, Log, SceneUpdate, log::Level};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema};
use outcome::Trace;
use outcome::trace::{Frame, Snapshot, TickRecord};
use scenario::Scenario;

use crate::RecordingError;
use crate::messages::{
    GridShape, PlacesMessage, TeamMessage, nanos, places_schema, team_schema, timestamp,
};
use crate::scene::Scene;
use crate::topics::{self, Topic};

pub(crate) struct Publisher {
    shape: GridShape,
    walls: Vec<bool>,
    scene: Scene,
    channels: Channels,
    // Held last: the channels and the sinks are bound to it.
    pub(crate) context: Arc<Context>,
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

fn json_channel(
    context: &Arc<Context>,
    topic: Topic,
    title: &str,
    schema: String,
) -> Result<Arc<RawChannel>, RecordingError> {
    context
        .channel_builder(topic.name())
        .message_encoding("json")
        .schema(Schema::new(title, "jsonschema", schema.into_bytes()))
        .build_raw()
        .map_err(|e| RecordingError(format!("channel {}: {e}", topic.name())))
}

fn at(time: f64) -> PartialMetadata {
    PartialMetadata::with_log_time(nanos(time))
}

fn json(channel: &RawChannel, time: f64, message: &impl serde::Serialize) {
    let bytes = serde_json::to_vec(message).expect("a recording's messages serialize");
    channel.log_with_meta(&bytes, at(time));
}

impl Publisher {
    /// The channels of a run of `scenario` from `seed`, on a context of their own.
    pub(crate) fn new(scenario: &Scenario, seed: u64) -> Result<Publisher, RecordingError> {
        let context = Context::new();
        let grid = coverage::Grid::new(scenario.size(), scenario.domain.resolution);
        let domain = scenario.build_domain();
        let walls = grid
            .all()
            .cells()
            .map(|(ix, iy)| !domain.free_space().is_free(grid.index(ix, iy)))
            .collect();
        let trace = Trace::empty(scenario, seed);
        let channels = Channels {
            coverage: context.channel_builder(Topic::Coverage.name()).build(),
            coverage_robots: json_channel(
                &context,
                Topic::CoverageRobots,
                "coverage.Places",
                places_schema(),
            )?,
            robots: context.channel_builder(Topic::Robots.name()).build(),
            team: json_channel(&context, Topic::Team, "coverage.Team", team_schema())?,
            snapshot_team: context.channel_builder(Topic::SnapshotTeam.name()).build(),
            snapshot_robots: json_channel(
                &context,
                Topic::SnapshotRobots,
                "coverage.Places",
                places_schema(),
            )?,
            snapshot_merged: (0..scenario.team.robots)
                .map(|i| context.channel_builder(topics::snapshot_robot(i)).build())
                .collect(),
            log: context.channel_builder(Topic::Log.name()).build(),
        };
        Ok(Publisher {
            shape: GridShape {
                nx: trace.nx,
                ny: trace.ny,
                size: trace.size,
            },
            walls,
            scene: Scene {
                body_radius: scenario.team.radius,
                ranges: trace.ranges,
            },
            channels,
            context,
        })
    }

    /// The robots of a recorded tick: `/team` and `/robots`.
    pub(crate) fn tick(&self, tick: &TickRecord) {
        json(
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
            .log_with_meta(&self.scene.update(tick), at(tick.time));
    }

    /// A frame of the team's coverage: `/coverage` and `/coverage/robots`.
    pub(crate) fn frame(&self, frame: &Frame) {
        let grid = self
            .shape
            .coverage_grid(frame.time, &frame.coverage, &self.walls);
        self.channels.coverage.log_with_meta(&grid, at(frame.time));
        json(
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
    pub(crate) fn snapshot(&self, snapshot: &Snapshot) {
        let time = snapshot.time;
        self.channels
            .snapshot_team
            .log_with_meta(&self.shape.map_grid(time, &snapshot.global), at(time));
        for (channel, merged) in self.channels.snapshot_merged.iter().zip(&snapshot.merged) {
            channel.log_with_meta(&self.shape.map_grid(time, merged), at(time));
        }
        json(
            &self.channels.snapshot_robots,
            time,
            &PlacesMessage {
                tick: snapshot.tick,
                time,
                positions: snapshot.positions.clone(),
                objectives: None,
            },
        );
    }

    /// A log line at time `time` of the run: `/log`.
    pub(crate) fn log(&self, time: f64, level: Level, name: &str, message: &str) {
        self.channels.log.log_with_meta(
            &Log {
                timestamp: Some(timestamp(time)),
                level: level as i32,
                message: message.into(),
                name: name.into(),
                file: String::new(),
                line: 0,
            },
            at(time),
        );
    }
}
