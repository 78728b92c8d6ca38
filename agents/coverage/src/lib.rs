//! The coverage core: the model, control law and global-objective strategies of Franco et
//! al., "Hierarchical strategy for dynamic coverage", as a pure, deterministic library with
//! no inter-process communication in it. The in-process simulator and the agent processes
//! both run this code.
//!
//! Where each equation of the paper lives:
//!
//! | eq. | what | where |
//! |---|---|---|
//! | (1) | coverage `Λ_i(t,x) = ∫ α_i dt` | [`CoverageMap::integrate_step`] (not through walls: [`FreeSpace::occluders`]) |
//! | (2) (3) | coverage lack `Υ_i`, `Υ` | [`penalty::coverage_lack`], [`Domain::lack`] |
//! | (4) | domain error `e_{D_x}` | [`TeamCoverage::error`] |
//! | (5) | actuator-domain error `e_{Ω_i}` | [`controller::local_terms`] |
//! | (6) | local law `u_i^L` | [`controller::local_terms`] |
//! | (7) | global law `u_i^G = f(p_i − p_i^obj)` | [`navigation::global_direction`]; among walls [`Navigator::heading`] |
//! | (8) (9) | weights `W^L`, `W^G` | [`controller::weights`] |
//! | (10) | combination `û_i` | [`controller::control`] |
//! | (11) | speed law `u_i = k_i (1 − e_{Ω_i}) û_i` | [`controller::control`] |
//! | (12)-(17) | proof of Proposition 2.1 | `tests` of the simulator: `e_{D_x}` never increases |
//! | (18) | kinematics `p_i = p_i(0) + ∫ u_i dt` | the `world-physics` crate |
//! | (19) | the law at a blocked instant `t_b` | [`controller::control`] with `e_{Ω_i} = 0` |
//! | (20) | number of levels `J` | [`hierarchy::levels_for`] |
//! | (21) | cell error `e_{iψ_jl}` | [`MapMemory::cell_error`]; `Υ_i` of each term from [`LackSources`] |
//! | (22) | objective selection | [`objective::selection_score`], [`ObjectiveSelector`]; distances [`Navigator::distance`] |
//! | (23) | global gain `k_i^G` | [`controller::global_gain`]; other forms [`GlobalGain`] |
//! | (24) | penalisation `P(Υ)` | [`penalty::penalty`] |
//! | (25) | actuator model `α(r̂)` | [`PolynomialActuator`] |
//!
//! Besides the paper's two strategies, [`sweep`] holds this implementation's own, the lane
//! sweep (`StrategyKind::Sweep`): the same robots, actuator (25), speed limit `k_i` and
//! information (each robot's memory of maps, shared within `r_c`), with the lanes and
//! their speed planned from (1) and (25).
//!
//! The paper's domain is empty; interior walls (its free space, line of sight, geodesic
//! distances, cells cut in pieces) are in [`free_space`], [`navigation`] and
//! [`HierarchicalGrid::among`], and change nothing in the open square.

#![forbid(unsafe_code)]

pub mod actuator;
pub mod agent;
pub mod controller;
pub mod coverage_map;
pub mod domain;
pub mod free_space;
pub mod geometry;
pub mod grid;
pub mod hierarchy;
pub mod jam;
pub mod map_memory;
pub mod meeting;
pub mod navigation;
pub mod objective;
pub mod penalty;
pub mod sweep;
pub mod team_coverage;
pub mod team_meeting;
#[cfg(test)]
mod test_support;

pub use actuator::{Actuator, ActuatorModel, PolynomialActuator};
pub use agent::{Agent, AgentParams};
pub use controller::{Action, ControlGains, GlobalGain};
pub use coverage_map::CoverageMap;
pub use domain::Domain;
pub use free_space::{DistanceField, FreeSpace};
pub use geometry::Rect;
pub use grid::{CellRect, CellSet, Grid, TileCells};
pub use hierarchy::{CellId, HierarchicalGrid};
pub use map_memory::{LackSource, LackSources, MapMemory};
pub use meeting::{
    Exchange, HeldMaps, Meeting, MeetingReport, PeerMaps, PeerState, Taken, within_range,
};
pub use navigation::Navigator;
pub use objective::{
    ConflictExclusion, ConflictMemory, NearestTarget, Objective, ObjectiveSelector, Reselect,
    StrategyKind,
};
pub use sweep::{LanePlan, SweepParams, Sweeper};
pub use team_coverage::TeamCoverage;
pub use team_meeting::{TeamMeeting, meet_team};
