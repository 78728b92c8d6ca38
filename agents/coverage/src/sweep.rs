//! The sweep strategy, this implementation's own (not the paper's): the robots share the
//! domain's lanes out without communicating and sweep them at the speed that brings every
//! point to its target in one pass, then take over what their memory says is left, and
//! finish with the paper's hierarchical strategy (Section III).
//!
//! It builds on boustrophedon coverage (Choset, "Coverage of known spaces: the
//! boustrophedon cellular decomposition", Autonomous Robots 2000) and on the partition of
//! the work into equal shares of multi-robot coverage (Kapoutsis et al., "DARP: divide
//! areas algorithm for optimal multi-robot coverage path planning", JINT 2017), with the
//! speed set by the actuator's lateral profile, eqs. (1) and (25).

mod lane_plan;
mod sweeper;

pub use lane_plan::{LanePlan, Piece, SweepParams};
pub use sweeper::Sweeper;
