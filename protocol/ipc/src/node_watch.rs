//! Watching one process of a swarm (the world, a referee, an agent) for its end at a cost
//! that does not grow with the swarm.
//!
//! iceoryx2 tells whether a node is alive only through a listing of every node, which reads
//! each node's details and monitor: at 256 agents each agent looking for its world once a
//! second of silence (the start-up wait is one long silence) read 66,000 node states a
//! second between them, enough to take both cores and to stretch the start-up and the first
//! ticks (docs/benchmarks/history.md). A [`NodeWatch`] lists the nodes only until it has found the one it
//! watches alive; from then on it holds a pidfd of that node's process, and "gone" is one
//! `poll` of it (readable once the process has ended, reaped or not).
//!
//! The processes of a swarm must share one pid namespace (as `swarm run` starts them: in
//! another, the pid a node recorded may name another process). A pid that cannot be opened
//! (the process just ended) leaves the watch on listings, so that the next check sees the
//! node gone.

use std::os::fd::OwnedFd;

use rustix::event::{PollFd, PollFlags, poll};
use rustix::process::{Pid, PidfdFlags, pidfd_open};

pub use crate::live_nodes::{LISTING_TRIES, LiveNodes};
use crate::services::Swarm;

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

impl LiveNodes {
    /// The live nodes of `swarm` (see [`LiveNodes::of`]).
    pub fn list(swarm: &Swarm) -> Option<LiveNodes> {
        LiveNodes::of(swarm.node().config())
    }
}
