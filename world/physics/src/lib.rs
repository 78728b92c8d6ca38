//! The physical world of the swarm: holonomic disc robots commanded by velocity in a
//! rectangular domain with walls, integrated by rapier2d.
//!
//! This crate has one job: given every robot's commanded velocity for a tick, advance the
//! world by one tick (in a fixed number of sub-steps) and report where the robots are.
//! It knows nothing about coverage or inter-process communication; of a scenario it reads
//! only the domain, walls, robot bodies and time step ([`WorldConfig::of`], the one place
//! a world is built from a scenario). The in-process simulator and the `world` process
//! both drive it.
//!
//! Robots are *dynamic* rapier bodies with locked rotation, zero gravity, zero friction and
//! zero restitution, whose linear velocity is set before every sub-step: kinematic bodies
//! would pass straight through walls and each other. The paper's kinematics `ṗ_i = u_i`
//! (Section II, eq. (18)) hold exactly while a robot is free; contacts with walls or other
//! robots are what make the realised motion differ from the command.
//!
//! A tick in which every robot stays well clear of walls and of the others (most ticks of
//! the paper's square) does not run rapier's pipeline: the robots are moved by the same
//! `f32` steps rapier's solver takes for a body without contacts, to the bit. Rapier's
//! contact recycling is off, so that a tick's physics depends on its start alone and the
//! pipeline, taking over again, gives what it would have given had it run all along.

#![forbid(unsafe_code)]

mod physics_world;

pub use physics_world::{Rect, Robot, World, WorldConfig, WorldError};
