//! Watching one process of a swarm (the world, a referee, an agent) for its end at a cost
//! that does not grow with the swarm.
//!
//! iceoryx2 tells whether a node is alive only through a listing of every node, which reads
//! each node's details and monitor: at 256 agents each agent looking for its world once a
//! second of silence (the start-up wait is one long silence) read 66,000 node states a
//! second between them, enough to take both cores and to stretch the start-up and the first
//! ticks (BENCHMARKS.md). A [`NodeWatch`] lists the nodes only until it has found the one it
//! watches alive; from then on it holds a pidfd of that node's process, and "gone" is one
//! `poll` of it (readable once the process has ended, reaped or not).
//!
//! The processes of a swarm must share one pid namespace (as `swarm run` starts them: in
//! another, the pid a node recorded may name another process). A pid that cannot be opened
//! (the process just ended) leaves the watch on listings, so that the next check sees the
//! node gone.

use std::os::fd::OwnedFd;

use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use rustix::event::{PollFd, PollFlags, poll};
use rustix::process::{Pid, PidfdFlags, pidfd_open};

use crate::services::Swarm;

/// How many times a node listing that failed is tried again before its answer is "cannot
/// tell".
pub const LISTING_TRIES: usize = 5;

/// Watches the node of a given name (see the module's doc).
#[derive(Debug)]
pub struct NodeWatch {
    name: String,
    /// The watched node's process, once a listing found the node alive and its pid opened.
    process: Option<OwnedFd>,
}

impl NodeWatch {
    /// A watch of the node named `name`, not found yet.
    pub fn new(name: &str) -> NodeWatch {
        NodeWatch {
            name: name.to_string(),
            process: None,
        }
    }

    /// Whether the node is surely gone from `swarm`. Until it has been found alive, each
    /// call lists the swarm's nodes: a complete listing without a live node of that name
    /// says gone, a listing that failed says nothing (false). Once found, its process is
    /// watched: gone once it has ended.
    pub fn gone(&mut self, swarm: &Swarm) -> bool {
        self.gone_in(swarm, &mut None)
    }

    /// [`NodeWatch::gone`] with a listing shared by several watches: `listing` is made here
    /// if this watch needs one and none was made yet (so a round of checks lists at most
    /// once).
    pub fn gone_in(&mut self, swarm: &Swarm, listing: &mut Option<Option<LiveNodes>>) -> bool {
        if let Some(process) = &self.process {
            return ended(process);
        }
        let Some(live) = listing.get_or_insert_with(|| LiveNodes::list(swarm)) else {
            return false;
        };
        match live.process_of(&self.name) {
            None => true,
            Some(pid) => {
                self.process =
                    Pid::from_raw(pid).and_then(|p| pidfd_open(p, PidfdFlags::empty()).ok());
                false
            }
        }
    }

    /// Whether the node's process is watched (found alive, its pid opened).
    pub fn watching(&self) -> bool {
        self.process.is_some()
    }
}

/// Whether the process of `pidfd` has ended (an error of `poll` says nothing: false).
fn ended(pidfd: &OwnedFd) -> bool {
    let mut fds = [PollFd::new(pidfd, PollFlags::IN)];
    let zero = rustix::event::Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    matches!(poll(&mut fds, Some(&zero)), Ok(n) if n > 0)
}

/// One complete listing of a swarm's live nodes: each one's name and process id (a live
/// node whose details cannot be read yet has no name, and 0 for a process).
#[derive(Debug)]
pub struct LiveNodes(Vec<(String, i32)>);

impl LiveNodes {
    /// The live nodes of `swarm` (see [`LiveNodes::of`]).
    pub fn list(swarm: &Swarm) -> Option<LiveNodes> {
        LiveNodes::of(swarm.node().config())
    }

    /// The live nodes of the swarm of `config`, or `None` when iceoryx2 could not list them
    /// in [`LISTING_TRIES`] tries (its listing gives up whole when the node folder cannot
    /// be read or a signal interrupts it): an incomplete list must not pass for one in
    /// which a process is gone, nor a swarm that could not be listed for an empty one.
    pub fn of(config: &Config) -> Option<LiveNodes> {
        for _ in 0..LISTING_TRIES {
            let mut live = Vec::new();
            let listed = Node::<crate::SwarmService>::list(config, |state| {
                if let NodeState::Alive(view) = state {
                    live.push(view.details().as_ref().map_or((String::new(), 0), |d| {
                        (d.name().as_str().to_string(), d.process_id().value())
                    }));
                }
                CallbackProgression::Continue
            });
            if listed.is_ok() {
                return Some(LiveNodes(live));
            }
        }
        None
    }

    /// The names of the live nodes.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.0.iter().map(|(name, _)| name.as_str())
    }

    /// The process of the live node named `name` (`None`: no such node).
    pub fn process_of(&self, name: &str) -> Option<i32> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, pid)| *pid)
    }
}
