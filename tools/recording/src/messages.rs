//! The JSON messages of a recording (`/team`, `/coverage/robots`, `/snapshot/robots`),
//! their JSON Schemas, and the grids' layout.

use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{Grid, PackedElementField, Pose, Quaternion, Timestamp, Vector2, Vector3};
use outcome::trace::RobotRecord;
use serde::{Deserialize, Serialize};

use crate::topics::FRAME;

/// `/team`: the team at one recorded tick.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct TeamMessage {
    pub tick: u64,
    pub time: f64,
    /// `e_Dx` (4) at the start of the tick.
    pub e_dx: f64,
    pub robots: Vec<RobotRecord>,
}

/// `/coverage/robots` and `/snapshot/robots`: where the robots are at a grid's tick.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacesMessage {
    pub tick: u64,
    pub time: f64,
    pub positions: Vec<[f64; 2]>,
    /// At `/coverage/robots` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objectives: Option<Vec<Option<[f64; 2]>>>,
}

const POINT: &str =
    r#"{"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}"#;

/// The JSON Schema of `/team`.
pub fn team_schema() -> String {
    format!(
        r#"{{"type": "object", "title": "coverage.Team", "properties": {{
  "tick": {{"type": "integer"}}, "time": {{"type": "number"}},
  "e_dx": {{"type": "number", "description": "the team's coverage error e_Dx (4)"}},
  "robots": {{"type": "array", "items": {{"type": "object", "properties": {{
    "position": {POINT}, "velocity": {POINT}, "local": {POINT}, "global": {POINT},
    "objective": {{"oneOf": [{POINT}, {{"type": "null"}}]}},
    "cell": {{"oneOf": [{{"type": "array", "items": {{"type": "integer"}}}}, {{"type": "null"}}]}}
  }}}}}}
}}}}"#
    )
}

/// The JSON Schema of `/coverage/robots` and `/snapshot/robots`.
pub fn places_schema() -> String {
    format!(
        r#"{{"type": "object", "title": "coverage.Places", "properties": {{
  "tick": {{"type": "integer"}}, "time": {{"type": "number"}},
  "positions": {{"type": "array", "items": {POINT}}},
  "objectives": {{"type": "array", "items": {{"oneOf": [{POINT}, {{"type": "null"}}]}}}}
}}}}"#
    )
}

/// A time in time units as a timestamp (one time unit, one second).
pub fn timestamp(time: f64) -> Timestamp {
    Timestamp::saturating_from_epoch_secs_f64(time)
}

/// A time in time units as nanoseconds, a message's log time.
pub fn nanos(time: f64) -> u64 {
    (time * 1e9).round().clamp(0.0, u64::MAX as f64) as u64
}

/// The identity pose at `(x, y)`.
pub fn pose_at(x: f64, y: f64) -> Pose {
    Pose {
        position: Some(Vector3 { x, y, z: 0.0 }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

/// The layout of a recording's grids: `nx × ny` cells over `size`, row-major from the
/// corner `(0, 0)` (the trace's own order).
#[derive(Clone, Copy, Debug)]
pub struct GridShape {
    pub nx: usize,
    pub ny: usize,
    pub size: [f64; 2],
}

impl GridShape {
    fn grid(
        &self,
        time: f64,
        fields: Vec<PackedElementField>,
        cell_bytes: usize,
        data: Vec<u8>,
    ) -> Grid {
        Grid {
            timestamp: Some(timestamp(time)),
            frame_id: FRAME.into(),
            pose: Some(pose_at(0.0, 0.0)),
            column_count: self.nx as u32,
            cell_size: Some(Vector2 {
                x: self.size[0] / self.nx as f64,
                y: self.size[1] / self.ny as f64,
            }),
            row_stride: (self.nx * cell_bytes) as u32,
            cell_stride: cell_bytes as u32,
            fields,
            data: data.into(),
        }
    }

    /// The team's coverage as a fraction of `Λ*` (0-255) beside the walls (255 where blocked).
    pub fn coverage_grid(&self, time: f64, coverage: &[u8], walls: &[bool]) -> Grid {
        let data = coverage
            .iter()
            .zip(walls)
            .flat_map(|(&c, &w)| [c, if w { 255 } else { 0 }])
            .collect();
        let fields = vec![
            field("coverage", 0, NumericType::Uint8),
            field("wall", 1, NumericType::Uint8),
        ];
        self.grid(time, fields, 2, data)
    }

    /// A map of coverage values (`Λ` or a merged map), float32.
    pub fn map_grid(&self, time: f64, values: &[f32]) -> Grid {
        let data = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.grid(
            time,
            vec![field("coverage", 0, NumericType::Float32)],
            4,
            data,
        )
    }

    /// Whether `grid` is laid out as this shape's coverage grid (`cell_bytes` 2) or map grid (4).
    fn matches(&self, grid: &Grid, cell_bytes: usize) -> Result<(), String> {
        let cells = self.nx * self.ny;
        if grid.column_count as usize != self.nx
            || grid.cell_stride as usize != cell_bytes
            || grid.row_stride as usize != self.nx * cell_bytes
            || grid.data.len() != cells * cell_bytes
        {
            return Err(format!(
                "a grid of {} columns and {} bytes, not {} x {} cells of {cell_bytes} bytes",
                grid.column_count,
                grid.data.len(),
                self.nx,
                self.ny
            ));
        }
        Ok(())
    }

    /// The coverage fractions of a `/coverage` grid.
    pub fn coverage_of(&self, grid: &Grid) -> Result<Vec<u8>, String> {
        self.matches(grid, 2)?;
        Ok(grid.data.chunks_exact(2).map(|c| c[0]).collect())
    }

    /// The values of a map grid.
    pub fn map_of(&self, grid: &Grid) -> Result<Vec<f32>, String> {
        self.matches(grid, 4)?;
        Ok(grid
            .data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
}

fn field(name: &str, offset: u32, kind: NumericType) -> PackedElementField {
    PackedElementField {
        name: name.into(),
        offset,
        r#type: kind as i32,
    }
}
