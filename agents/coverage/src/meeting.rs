//! The meeting of Section II and IV: who meets whom (the communication radius `r_c`), the
//! sharing rule (of every robot's map the newest copy wins), and what a robot reads of the
//! peers it meets. [`crate::Agent::meet`] composes them; this module holds the parts.
//!
//! A robot reads its peers' maps through [`PeerMaps`], "the peers' maps at the start of the
//! tick", whatever holds them: the simulator's team in one process
//! ([`crate::meet_team`]), or the samples an agent process reads from shared memory (the
//! `protocol` crate's parsed deltas). The rule itself is written once, here
//! ([`choose_newest`], applied by [`crate::MapMemory::take_newest`]).

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::coverage_map::CoverageMap;
use crate::hierarchy::CellId;

/// When two robots within the communication radius count as meeting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Meeting {
    /// At every tick they are within `r_c` of each other: they share maps and apply the
    /// conflict rule each tick.
    #[default]
    WhileInRange,
    /// Only at the tick they come within `r_c` (after having been apart).
    OnEntry,
}

/// When the states robots send (positions, objective cells, maps) reach the peers that
/// meet them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Exchange {
    /// At the tick they are sent, as the paper has it (Section II: robots that meet share
    /// their maps at once). A swarm of processes needs two barriers a tick for it: the
    /// states of tick `k` are all out before any robot meets them.
    #[default]
    SameTick,
    /// One tick later: the meeting of tick `k` reads the states sent at tick `k − 1` and
    /// is the meeting of `k − 1` (who is within `r_c`, who is nearer a contested cell:
    /// the positions of `k − 1`, the sender's and the reader's) applied to the reader's
    /// memory and objective of tick `k`; nobody meets at the first tick. A swarm of
    /// processes then needs one barrier a tick (a robot's states of `k − 1` are out once
    /// it has commanded at `k − 1`).
    NextTick,
}

/// Whether robots at `a` and `b` are within the communication radius `r_c` of each other
/// (Section II: "two robots meet if their distance is lower than ... `r_c`"). The one range
/// test of the system: the meeting, the delta writer's readers and an agent process's
/// choice of samples all use it.
///
/// ```
/// use nalgebra::Vector2;
/// let (a, b) = (Vector2::new(0.0, 0.0), Vector2::new(12.0, 16.0)); // 20 apart
/// assert!(coverage::within_range(a, b, 20.0));
/// assert!(!coverage::within_range(a, b, 19.9));
/// ```
#[inline]
pub fn within_range(a: Vector2<f64>, b: Vector2<f64>, comm_radius: f64) -> bool {
    (b - a).norm_squared() <= comm_radius * comm_radius
}

/// What a robot learns of a peer at a tick besides its maps: where it is and which cell it
/// is heading for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeerState {
    pub id: usize,
    pub position: Vector2<f64>,
    pub objective_cell: Option<CellId>,
}

/// The peers' collections of maps at the start of a tick, as a robot meeting them reads
/// them. `peer` is a robot id, `m` the robot whose map is meant.
///
/// A copy is read whole or not at all: [`choose_newest`] asks [`PeerMaps::check`] before it
/// writes anything of a peer's.
pub trait PeerMaps {
    /// The label of `peer`'s copy of robot `m`'s map; 0 when nothing of `peer` can be read.
    fn label(&self, peer: usize, m: usize) -> u64;

    /// Raises each `newest[m]` to [`PeerMaps::label`]`(peer, m)` where that is larger: the
    /// labels of a peer's whole collection at once, which [`choose_newest`] scans for the
    /// few maps a meeting may bring news of.
    fn raise_to_labels(&self, peer: usize, newest: &mut [u64]) {
        let labels = (0..newest.len()).map(|m| self.label(peer, m));
        raise_to(newest, labels);
    }

    /// Whether `peer`'s copy of map `m` holds every tile that a copy labelled `held` lacks
    /// (a delta may not reach back that far). Copies held whole always do.
    fn reaches(&self, _peer: usize, _m: usize, _held: u64) -> bool {
        true
    }

    /// Whether the tiles of `peer`'s copy of map `m` newer than `held` are coverage values
    /// (finite, non-negative). Copies of this process's own making always are.
    fn check(&self, _peer: usize, _m: usize, _held: u64) -> bool {
        true
    }

    /// Brings `into` (an older copy of map `m`) up to `peer`'s copy: the tiles newer than
    /// `into`'s label, then the label. Calls `changed` with every tile written.
    fn copy_into(
        &self,
        peer: usize,
        m: usize,
        into: &mut CoverageMap,
        changed: &mut dyn FnMut(usize),
    );
}

/// Whole collections held in this process, indexed by robot id (`None`: nothing to read).
pub struct HeldMaps<'a>(pub Vec<Option<&'a [CoverageMap]>>);

impl<'a> HeldMaps<'a> {
    /// Only `peer`'s collection, in a team of `team`.
    pub fn one(team: usize, peer: usize, maps: &'a [CoverageMap]) -> HeldMaps<'a> {
        let mut held = vec![None; team.max(peer + 1)];
        held[peer] = Some(maps);
        HeldMaps(held)
    }
}

impl PeerMaps for HeldMaps<'_> {
    fn label(&self, peer: usize, m: usize) -> u64 {
        self.0
            .get(peer)
            .copied()
            .flatten()
            .map_or(0, |maps| maps[m].label())
    }
    fn copy_into(
        &self,
        peer: usize,
        m: usize,
        into: &mut CoverageMap,
        changed: &mut dyn FnMut(usize),
    ) {
        if let Some(maps) = self.0[peer] {
            into.update_from(&maps[m]).into_iter().for_each(changed);
        }
    }
}

/// What happened when a robot met its peers at one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeetingReport {
    /// Peers met.
    pub met: usize,
    /// What the sharing rule took.
    pub taken: Taken,
    /// Whether the robot yielded its objective cell (conflict rule).
    pub yielded: bool,
}

/// What taking the newest copies from the peers met did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Taken {
    /// Maps brought up to a peer's copy.
    pub maps: usize,
    /// Maps a peer had newer than the copy taken (or than the reader's, if none was taken)
    /// whose copy does not reach back to the reader's (see [`PeerMaps::reaches`]): left as
    /// they are.
    pub unreachable: usize,
    /// Peers refused for a bad tile value: nothing of them was taken.
    pub refused: usize,
}

/// Raises each `newest[m]` to the `m`-th of `labels` where that is larger (see
/// [`PeerMaps::raise_to_labels`]).
pub fn raise_to(newest: &mut [u64], labels: impl IntoIterator<Item = u64>) {
    for (n, l) in newest.iter_mut().zip(labels) {
        *n = (*n).max(l);
    }
}

/// The sharing rule of Section II: of each robot's map, the newest copy among the peers
/// `met` is kept, if newer than `held[m]`, the reader's (ties go to the smallest peer id;
/// copies with one label are equal). Each map is taken once, from one peer. A peer with a
/// bad tile value is refused whole, before anything is written, and the maps are chosen
/// again without it. Returns, per map taken, `(m, peer)`.
pub fn choose_newest(
    maps: &dyn PeerMaps,
    met: &[usize],
    held: &[u64],
) -> (Vec<(usize, usize)>, Taken) {
    let mut refused = vec![false; met.len()];
    let mut newest = Vec::with_capacity(held.len());
    'choose: loop {
        let live = || met.iter().enumerate().filter(|(k, _)| !refused[*k]);
        // Per map, the newest label of all: most maps no peer holds newer than the reader,
        // and only their labels are read.
        newest.clear();
        newest.extend_from_slice(held);
        for (_, &peer) in live() {
            maps.raise_to_labels(peer, &mut newest);
        }
        let mut chosen = Vec::new();
        let mut unreachable = 0;
        for ((m, &held), &newest) in held.iter().enumerate().zip(&newest) {
            if newest == held {
                continue;
            }
            // The newest complete copy `(label, peer id, index in met)`.
            let mut best: Option<(u64, usize, usize)> = None;
            for (k, &peer) in live() {
                let label = maps.label(peer, m);
                let better = best.is_none_or(|(l, p, _)| label > l || (label == l && peer < p));
                if label > held && better && maps.reaches(peer, m, held) {
                    best = Some((label, peer, k));
                }
            }
            unreachable += usize::from(newest > best.map_or(held, |b| b.0));
            let Some((_, peer, k)) = best else { continue };
            if !maps.check(peer, m, held) {
                refused[k] = true;
                continue 'choose;
            }
            chosen.push((m, peer));
        }
        let taken = Taken {
            maps: chosen.len(),
            unreachable,
            refused: refused.iter().filter(|r| **r).count(),
        };
        return (chosen, taken);
    }
}
