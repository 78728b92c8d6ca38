//! What a scenario file holds: one struct per table of the TOML file.

use coverage::{
    ActuatorModel, ConflictExclusion, ConflictMemory, Exchange, GlobalGain, LackSources, Meeting,
    NearestTarget, Rect, Reselect, StrategyKind,
};
use serde::{Deserialize, Serialize};

/// A complete scenario. See `default.toml` for every field with its meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub domain: DomainSpec,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<Box2>,
    pub coverage: CoverageSpec,
    pub actuator: ActuatorSpec,
    pub team: TeamSpec,
    pub strategy: StrategySpec,
    pub time: TimeSpec,
    pub completion: CompletionSpec,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// `L_x, L_y`. With a `map`, it may be left out (it follows from the map and its
    /// cell) or given, and then must be the map's.
    #[serde(default)]
    pub size: [f64; 2],
    pub resolution: f64,
    /// Walls from a grid map of the MovingAI / MAPF benchmark (`.map`), read when the
    /// scenario file is loaded ([`crate::Scenario::load`]): its blocked cells become
    /// `walls`, and this entry becomes [`DomainSpec::source`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<MapSource>,
    /// Where the walls came from, when a map was read: the map, its cell, and what the
    /// import made of it. Only said, never read again: the walls are in the scenario.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

/// A grid map to read walls from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSource {
    /// The `.map` file, relative to the scenario file.
    pub file: String,
    /// The edge of one map cell, in the domain's units.
    pub cell: f64,
}

/// An axis-aligned box `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Box2 {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

impl Box2 {
    /// The box as plane geometry.
    pub fn rect(&self) -> Rect {
        Rect::new(self.min[0], self.min[1], self.max[0], self.max[1])
    }
}

/// A box with a value, overriding a uniform map inside it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    pub min: [f64; 2],
    pub max: [f64; 2],
    pub value: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoverageSpec {
    /// `Λ*(x)` outside every target region.
    pub target: f64,
    /// `Φ(x)` outside every priority region.
    pub priority: f64,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub target_regions: Vec<Region>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub priority_regions: Vec<Region>,
    #[serde(default)]
    pub covered_lack: f64,
    /// Where `Υ_i` of each term is read from: one source or one per term.
    #[serde(default)]
    pub lack_source: LackSources,
}

/// The `[actuator]` table: the model of (25) and whether walls block it. (Unknown keys are
/// refused by the model's own fields.)
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActuatorSpec {
    #[serde(flatten)]
    pub model: ActuatorModel,
    /// Whether the actuator acts through walls (`false`) or only where the segment from the
    /// robot to the point crosses none (`true`); unset: true when there are interior walls.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line_of_sight: Option<bool>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeamSpec {
    pub robots: usize,
    pub radius: f64,
    pub max_speed: f64,
    pub comm_radius: f64,
    #[serde(default)]
    pub meeting: Meeting,
    /// When the states sent reach the peers that meet them; unset: the paper's same tick.
    #[serde(default, skip_serializing_if = "is_default")]
    pub exchange: Exchange,
    #[serde(default)]
    pub seed: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub starts: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<RobotOverride>,
}

/// Per-robot differences from the team's values (`k_i` and `R` may differ per robot).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotOverride {
    pub id: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategySpec {
    pub kind: StrategyKind,
    #[serde(default)]
    pub conflict_exclusion: ConflictExclusion,
    /// How long a yielded cell stays barred; unset: `one_selection` in the open square,
    /// `until_covered` among walls.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conflict_memory: Option<ConflictMemory>,
    /// `r_max` of (22); unset: the domain's diameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_max: Option<RMax>,
    /// The form of `k^G` in (10); default (23).
    #[serde(default, skip_serializing_if = "is_default")]
    pub global_gain: GlobalGain,
    pub hierarchical: StrategyParams,
    pub nearest: NearestParams,
    /// The sweep strategy's parameters; unset: [`SweepSpec::default`].
    #[serde(default, skip_serializing_if = "is_default")]
    pub sweep: SweepSpec,
}

/// The sweep strategy ([`coverage::sweep`]): how far below the planned speed it sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The fraction of the plan's speed the robots sweep at, in `(0, 1]`.
    pub speed_margin: f64,
}

impl Default for SweepSpec {
    fn default() -> SweepSpec {
        SweepSpec {
            speed_margin: coverage::SweepParams::DEFAULT_SPEED_MARGIN,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategyParams {
    pub beta: f64,
}

/// `r_max` of (22), which the paper does not define: a length, or one relative to the
/// domain's diameter (its diagonal in the open, the largest geodesic distance among walls),
/// so that it follows the domain. In a file: a number, `"diameter"` or `"half_diameter"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RMax {
    Length(f64),
    Diameter,
    HalfDiameter,
}

impl Serialize for RMax {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            RMax::Length(l) => s.serialize_f64(*l),
            RMax::Diameter => s.serialize_str("diameter"),
            RMax::HalfDiameter => s.serialize_str("half_diameter"),
        }
    }
}

impl<'de> Deserialize<'de> for RMax {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<RMax, D::Error> {
        struct Either;
        impl serde::de::Visitor<'_> for Either {
            type Value = RMax;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a length, \"diameter\" or \"half_diameter\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<RMax, E> {
                Ok(RMax::Length(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<RMax, E> {
                Ok(RMax::Length(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<RMax, E> {
                Ok(RMax::Length(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RMax, E> {
                match v {
                    "diameter" => Ok(RMax::Diameter),
                    "half_diameter" => Ok(RMax::HalfDiameter),
                    other => Err(E::invalid_value(serde::de::Unexpected::Str(other), &self)),
                }
            }
        }
        d.deserialize_any(Either)
    }
}

/// The nearest baseline's `β` and when it chooses its cell.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NearestParams {
    pub beta: f64,
    #[serde(default, skip_serializing_if = "is_default")]
    pub reselect: Reselect,
    #[serde(default, skip_serializing_if = "is_default")]
    pub target: NearestTarget,
}

fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub dt: f64,
    pub substeps: u32,
    #[serde(default = "one")]
    pub coverage_samples: u32,
    pub max_time: f64,
}

fn one() -> u32 {
    1
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompletionSpec {
    pub max_error: f64,
}
