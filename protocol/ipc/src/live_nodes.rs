//! One complete listing of a swarm's live nodes, from its iceoryx2 configuration alone
//! (below the swarm's ports: [`crate::namespace`] asks it whether a swarm is in use, and
//! [`crate::NodeWatch`] until it has found the node it watches).

use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

/// How many times a node listing that failed is tried again before its answer is "cannot
/// tell".
pub const LISTING_TRIES: usize = 5;

/// One complete listing of a swarm's live nodes: each one's name and process id (a live
/// node whose details cannot be read yet has no name, and 0 for a process).
#[derive(Debug)]
pub struct LiveNodes(Vec<(String, i32)>);

impl LiveNodes {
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
