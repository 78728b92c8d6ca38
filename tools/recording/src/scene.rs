//! The robots as a `foxglove.SceneUpdate`: what the 3D panel draws over the `/coverage` grid.

use foxglove::messages::line_primitive::Type as LineType;
use foxglove::messages::{
    Color, CylinderPrimitive, LinePrimitive, Point3, SceneEntity, SceneUpdate, Vector3,
};
use outcome::trace::TickRecord;

use crate::messages::{pose_at, timestamp};
use crate::topics::FRAME;

/// What a scene needs beside a tick's records: every robot's body radius and actuator range.
pub struct Scene {
    pub body_radius: f64,
    pub ranges: Vec<f64>,
}

const BODY: Color = Color {
    r: 0.85,
    g: 0.1,
    b: 0.1,
    a: 1.0,
};
const RANGE: Color = Color {
    r: 1.0,
    g: 0.6,
    b: 0.1,
    a: 0.15,
};
const OBJECTIVE: Color = Color {
    r: 0.1,
    g: 0.3,
    b: 0.9,
    a: 0.8,
};

impl Scene {
    /// Robot `i` of `tick` as an entity `robot <i>`: its disc, its actuator's range `R` as a
    /// flat translucent disc, and a line to its objective `p_i^obj` (22) when it has one.
    pub fn update(&self, tick: &TickRecord) -> SceneUpdate {
        let disc = |x: f64, y: f64, radius: f64, height: f64, color: Color| CylinderPrimitive {
            pose: Some(pose_at(x, y)),
            size: Some(Vector3 {
                x: 2.0 * radius,
                y: 2.0 * radius,
                z: height,
            }),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(color),
        };
        let entities = tick
            .robots
            .iter()
            .enumerate()
            .map(|(i, robot)| {
                let [x, y] = robot.position;
                let range = self.ranges.get(i).copied().unwrap_or(0.0);
                let lines = robot
                    .objective
                    .map(|[ox, oy]| LinePrimitive {
                        r#type: LineType::LineStrip as i32,
                        pose: Some(pose_at(0.0, 0.0)),
                        thickness: 2.0,
                        scale_invariant: true,
                        points: vec![
                            Point3 { x, y, z: 0.0 },
                            Point3 {
                                x: ox,
                                y: oy,
                                z: 0.0,
                            },
                        ],
                        color: Some(OBJECTIVE),
                        colors: Vec::new(),
                        indices: Vec::new(),
                    })
                    .into_iter()
                    .collect();
                SceneEntity {
                    timestamp: Some(timestamp(tick.time)),
                    frame_id: FRAME.into(),
                    id: format!("robot {i}"),
                    cylinders: vec![
                        disc(x, y, range, 0.01, RANGE),
                        disc(x, y, self.body_radius, 0.5, BODY),
                    ],
                    lines,
                    ..SceneEntity::default()
                }
            })
            .collect();
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }
}
