//! A recorded run, for figures and animations: per tick every robot's pose, velocity, the
//! local and global components of its action (10)(11), its objective; frames of the team's
//! coverage; and, at chosen times, the global map and every robot's merged map. Written to
//! and read from a file as MCAP by the `recording` crate; the same trace comes from one
//! process or many.

use coverage::{Action, Agent, Domain, StrategyKind};
use serde::{Deserialize, Serialize};

/// How many times the fastest robot's speed a recorded speed may reach (an action and
/// its two components are each at most that speed, (10)(11)).
const SPEED_ROOM: f64 = 2.0;

/// Format version written into every trace.
pub const TRACE_VERSION: u32 = 1;

/// What to record.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordOptions {
    /// Record robots every this many ticks.
    pub every: u64,
    /// Times (in time units) at which full maps are kept: the global map and every robot's
    /// merged map (Figs. 5 and 6). A run that reaches its time cap without completing also
    /// keeps them at its last tick ([`Trace::end_snapshot`]), so that a stall can be seen.
    pub snapshot_times: Vec<f64>,
    /// A frame of the global coverage (8-bit) every this many time units (the animation).
    pub frame_every: f64,
}

impl Default for RecordOptions {
    fn default() -> RecordOptions {
        RecordOptions {
            every: 1,
            snapshot_times: vec![1.0, 200.0, 600.0],
            frame_every: 10.0,
        }
    }
}

/// One robot at one tick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotRecord {
    pub position: [f64; 2],
    /// `u_i` (11).
    pub velocity: [f64; 2],
    /// Its local component `û^L W^L (1 − e_Ω) k_i`.
    pub local: [f64; 2],
    /// Its global component `û^G k^G W^G (1 − e_Ω) k_i`.
    pub global: [f64; 2],
    /// `p_i^obj`, if any.
    pub objective: Option<[f64; 2]>,
    /// The objective's last-level cell `[level, ix, iy]`, if any.
    pub cell: Option<[u32; 3]>,
}

impl RobotRecord {
    /// The same record without an objective (a dead robot has none).
    pub fn without_objective(self) -> RobotRecord {
        RobotRecord {
            objective: None,
            cell: None,
            ..self
        }
    }
}

/// The team at tick `tick` (positions at the start of the tick, the action of the tick).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    pub tick: u64,
    pub time: f64,
    /// `e_Dx` (4) at the start of the tick.
    pub error: f64,
    pub robots: Vec<RobotRecord>,
}

/// Full maps at one time, row-major `nx × ny` (cell `(ix, iy)` at `iy * nx + ix`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub tick: u64,
    pub time: f64,
    /// The team's coverage `Λ`.
    pub global: Vec<f32>,
    /// Every robot's merged coverage (what it acts on).
    pub merged: Vec<Vec<f32>>,
    pub positions: Vec<[f64; 2]>,
}

/// A frame of the animation: the team's coverage as a fraction of `Λ*`, 0..=255.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    pub tick: u64,
    pub time: f64,
    pub coverage: Vec<u8>,
    pub positions: Vec<[f64; 2]>,
    pub objectives: Vec<Option<[f64; 2]>>,
}

/// A recorded run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    pub version: u32,
    /// The scenario, as TOML.
    pub scenario: String,
    pub seed: u64,
    pub strategy: StrategyKind,
    pub dt: f64,
    pub nx: usize,
    pub ny: usize,
    pub size: [f64; 2],
    /// Every robot's actuator range `R`.
    pub ranges: Vec<f64>,
    pub comm_radius: f64,
    pub t_complete: Option<f64>,
    pub ticks: Vec<TickRecord>,
    pub snapshots: Vec<Snapshot>,
    pub frames: Vec<Frame>,
}

impl Trace {
    /// A trace of a run of `scenario` from `seed` with nothing recorded yet: what the
    /// scenario alone says (its grid, size, team, `dt`, communication radius).
    pub fn empty(scenario: &scenario::Scenario, seed: u64) -> Trace {
        let grid = coverage::Grid::new(scenario.size(), scenario.domain.resolution);
        Trace {
            version: TRACE_VERSION,
            scenario: scenario.to_toml(),
            seed,
            strategy: scenario.strategy.kind,
            dt: scenario.time.dt,
            nx: grid.nx(),
            ny: grid.ny(),
            size: scenario.domain.size,
            ranges: (0..scenario.team.robots)
                .map(|i| coverage::Actuator::range(&scenario.actuator_of(i)))
                .collect(),
            comm_radius: scenario.team.comm_radius,
            t_complete: None,
            ticks: Vec::new(),
            snapshots: Vec::new(),
            frames: Vec::new(),
        }
    }

    /// Everything a reader of a trace indexes by is as the trace's own scenario makes it:
    /// the grid (`nx`, `ny`, counted without overflow), the size, the team, every map and
    /// every robot's record, the actuator ranges, `dt` and the communication radius; and
    /// every value lies where a run of that scenario can put it (times within the run,
    /// places within a domain's size of the domain, speeds within twice the fastest
    /// robot's, `e_Dx` in `[0, 1]`, coverage finite and not negative), so that no figure
    /// drawn from a trace can be sent out of its range by a damaged file.
    pub fn check(&self) -> Result<(), String> {
        if self.version != TRACE_VERSION {
            return Err(format!(
                "trace version {} (this build reads {TRACE_VERSION})",
                self.version
            ));
        }
        let cells = self
            .nx
            .checked_mul(self.ny)
            .filter(|c| (1..=scenario::MAX_CELLS).contains(c))
            .ok_or_else(|| format!("a grid of {} x {} cells", self.nx, self.ny))?;
        let scenario = scenario::Scenario::from_toml(&self.scenario)
            .map_err(|e| format!("its scenario: {e}"))?;
        let grid = coverage::Grid::new(scenario.size(), scenario.domain.resolution);
        if (grid.nx(), grid.ny()) != (self.nx, self.ny) || scenario.domain.size != self.size {
            return Err(format!(
                "a grid of {} x {} cells over {:?}, its scenario's {} x {} over {:?}",
                self.nx,
                self.ny,
                self.size,
                grid.nx(),
                grid.ny(),
                scenario.domain.size
            ));
        }
        let robots = scenario.team.robots;
        let ranges: Vec<f64> = (0..robots)
            .map(|i| coverage::Actuator::range(&scenario.actuator_of(i)))
            .collect();
        if self.ranges != ranges {
            return Err(format!(
                "{} actuator ranges for {robots} robots, not its scenario's",
                self.ranges.len()
            ));
        }
        if self.dt != scenario.time.dt || self.comm_radius != scenario.team.comm_radius {
            return Err(format!(
                "dt {} and communication radius {}, its scenario's {} and {}",
                self.dt, self.comm_radius, scenario.time.dt, scenario.team.comm_radius
            ));
        }
        // What a run can record, with room to spare: a figure's axes and shapes follow
        // these values, and one far out of range would make it draw without end.
        let [w, h] = self.size;
        let place = |p: &[f64; 2]| (-w..=2.0 * w).contains(&p[0]) && (-h..=2.0 * h).contains(&p[1]);
        let top_speed = SPEED_ROOM * scenario.fastest_speed();
        let speed = |v: &[f64; 2]| v.iter().all(|x| x.is_finite()) && v[0].hypot(v[1]) <= top_speed;
        let end = scenario.time.max_time + self.dt;
        let time = |t: f64| (0.0..=end).contains(&t);
        let robot_ok = |r: &RobotRecord| {
            place(&r.position)
                && speed(&r.velocity)
                && speed(&r.local)
                && speed(&r.global)
                && r.objective.as_ref().is_none_or(place)
        };
        let consistent = self.t_complete.is_none_or(time)
            && self.ticks.iter().all(|t| {
                time(t.time)
                    && (0.0..=1.0 + 1e-9).contains(&t.error)
                    && t.robots.len() == robots
                    && t.robots.iter().all(robot_ok)
            })
            && self.snapshots.iter().all(|s| {
                time(s.time)
                    && s.global.len() == cells
                    && s.merged.len() == robots
                    && s.merged.iter().all(|m| m.len() == cells)
                    && s.positions.len() == robots
                    && s.positions.iter().all(place)
                    && s.global
                        .iter()
                        .chain(s.merged.iter().flatten())
                        .all(|v| v.is_finite() && *v >= 0.0)
            })
            && self.frames.iter().all(|f| {
                time(f.time)
                    && f.coverage.len() == cells
                    && f.positions.len() == robots
                    && f.positions.iter().all(place)
                    && f.objectives.len() == robots
                    && f.objectives.iter().flatten().all(place)
            });
        if !consistent {
            return Err(
                "its maps or robots do not match its grid and team, or hold times, places, \
                 speeds or errors no run of its scenario reaches"
                    .into(),
            );
        }
        Ok(())
    }

    /// The maps of the last tick of a run that reached its time cap without completing
    /// (recorded whatever the snapshot times), if this is such a run.
    pub fn end_snapshot(&self) -> Option<&Snapshot> {
        if self.t_complete.is_some() {
            return None;
        }
        let last = last_map_tick(&scenario::Scenario::from_toml(&self.scenario).ok()?);
        self.snapshots.last().filter(|s| s.tick == last)
    }
}

/// The last tick whose maps a run of `scenario` records (none are at the tick it ends):
/// where a run cut by its time cap keeps its end ([`Trace::end_snapshot`]).
fn last_map_tick(scenario: &scenario::Scenario) -> u64 {
    scenario.max_ticks().saturating_sub(1)
}

/// Where a recorder's records also go as they are made (a live view): each record once, in
/// the order the recorder makes them.
pub trait RecordSink: Send {
    fn tick(&self, tick: &TickRecord);
    fn frame(&self, frame: &Frame);
    fn snapshot(&self, snapshot: &Snapshot);
}

/// Builds a trace tick by tick; fed by the simulator or by a monitor of a process swarm.
pub struct Recorder {
    options: RecordOptions,
    trace: Trace,
    next_frame: f64,
    pending_snapshots: Vec<u64>,
    sink: Option<Box<dyn RecordSink>>,
    /// Whether records are kept in the trace (not when they only go to the sink).
    keep: bool,
}

impl Recorder {
    pub fn new(scenario: &scenario::Scenario, seed: u64, options: RecordOptions) -> Recorder {
        let dt = scenario.time.dt;
        // Kept in case the run ends at its time cap without completing.
        let mut pending: Vec<u64> = options
            .snapshot_times
            .iter()
            .map(|t| (t / dt).round().max(0.0) as u64)
            .chain(std::iter::once(last_map_tick(scenario)))
            .collect();
        pending.sort_unstable();
        pending.dedup();
        Recorder {
            trace: Trace::empty(scenario, seed),
            options,
            next_frame: 0.0,
            pending_snapshots: pending,
            sink: None,
            keep: true,
        }
    }

    /// The same recorder, every record also given to `sink` as it is made.
    pub fn with_sink(mut self, sink: Box<dyn RecordSink>) -> Recorder {
        self.sink = Some(sink);
        self
    }

    /// The same recorder, its records given to `sink` only: its trace keeps none (a live
    /// view of a run not recorded holds no memory that grows with the run).
    pub fn only_to(mut self, sink: Box<dyn RecordSink>) -> Recorder {
        self.sink = Some(sink);
        self.keep = false;
        self
    }

    /// Gives `record` to the sink, and keeps it in `records` unless only the sink has it.
    fn emit<T>(
        sink: &Option<Box<dyn RecordSink>>,
        keep: bool,
        records: &mut Vec<T>,
        record: T,
        give: fn(&dyn RecordSink, &T),
    ) {
        if let Some(sink) = sink {
            give(sink.as_ref(), &record);
        }
        if keep {
            records.push(record);
        }
    }

    /// Whether tick `tick`'s maps are wanted (a snapshot or a frame).
    pub fn wants_maps(&self, tick: u64) -> bool {
        self.wants_merged_maps(tick) || tick as f64 * self.trace.dt >= self.next_frame
    }

    /// Whether tick `tick`'s robots' merged maps are wanted (a snapshot; a frame needs the
    /// team's coverage only).
    pub fn wants_merged_maps(&self, tick: u64) -> bool {
        self.pending_snapshots.contains(&tick)
    }

    /// Records the maps of tick `tick`: `global(ix, iy)` is the team's coverage, `merged(i)`
    /// robot `i`'s merged map (row-major), asked for only at snapshot ticks.
    pub fn maps(
        &mut self,
        domain: &Domain,
        tick: u64,
        global: &dyn Fn(usize) -> f32,
        merged: &dyn Fn(usize) -> Vec<f32>,
        positions: &[[f64; 2]],
        objectives: &[Option<[f64; 2]>],
    ) {
        let grid = domain.grid();
        let time = tick as f64 * self.trace.dt;
        let row_major = |f: &dyn Fn(usize) -> f32| -> Vec<f32> {
            grid.all()
                .cells()
                .map(|(ix, iy)| f(grid.index(ix, iy)))
                .collect()
        };
        if self.wants_merged_maps(tick) {
            let snapshot = Snapshot {
                tick,
                time,
                global: row_major(global),
                merged: (0..positions.len()).map(merged).collect(),
                positions: positions.to_vec(),
            };
            Recorder::emit(
                &self.sink,
                self.keep,
                &mut self.trace.snapshots,
                snapshot,
                |s, r| s.snapshot(r),
            );
        }
        if time >= self.next_frame {
            let coverage = grid
                .all()
                .cells()
                .map(|(ix, iy)| {
                    let i = grid.index(ix, iy);
                    (f64::from(global(i)) / domain.target(i) * 255.0)
                        .round()
                        .clamp(0.0, 255.0) as u8
                })
                .collect();
            let frame = Frame {
                tick,
                time,
                coverage,
                positions: positions.to_vec(),
                objectives: objectives.to_vec(),
            };
            Recorder::emit(
                &self.sink,
                self.keep,
                &mut self.trace.frames,
                frame,
                |s, r| s.frame(r),
            );
            while self.next_frame <= time {
                self.next_frame += self.options.frame_every;
            }
        }
    }

    /// Records the robots of tick `tick` (kept every `every` ticks).
    pub fn robots(&mut self, tick: u64, error: f64, robots: Vec<RobotRecord>) {
        if tick.is_multiple_of(self.options.every) {
            let record = TickRecord {
                tick,
                time: tick as f64 * self.trace.dt,
                error,
                robots,
            };
            Recorder::emit(
                &self.sink,
                self.keep,
                &mut self.trace.ticks,
                record,
                |s, r| s.tick(r),
            );
        }
    }

    /// The trace recorded, `None` if the records went to the sink only ([`Recorder::only_to`]).
    pub fn finish(mut self, t_complete: Option<f64>) -> Option<Trace> {
        self.trace.t_complete = t_complete;
        self.keep.then_some(self.trace)
    }
}

/// A robot's record from its agent and the action it just computed.
pub fn robot_record(agent: &Agent, position: [f64; 2], action: &Action) -> RobotRecord {
    let v = |x: nalgebra::Vector2<f64>| [x.x, x.y];
    RobotRecord {
        position,
        velocity: v(action.velocity),
        local: v(action.local),
        global: v(action.global),
        objective: agent.objective().map(|o| v(o.point)),
        cell: agent
            .objective()
            .map(|o| [u32::from(o.cell.level), o.cell.ix, o.cell.iy]),
    }
}
