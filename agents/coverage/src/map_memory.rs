//! A robot's collection of coverage maps `{M_{c_i}(t_i) | i ∈ A}` (Section II) and what
//! it derives from them.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::actuator::Actuator;
use crate::coverage_map::CoverageMap;
use crate::domain::Domain;
use crate::grid::{CellRect, Grid, TILE_CELLS};
use crate::meeting::{self, HeldMaps, PeerMaps, Taken};
use settle::mark;

mod cell_stats;
mod settle;

pub use cell_stats::NonCovered;

/// What a robot's coverage lack `Υ_i` in (5), (6) and (21) is computed from.
///
/// The paper writes `Υ_{i_x}` with the robot's own coverage `Λ_i` in (2), but also says that
/// "each robot computes a coverage action with the merging of information of all the maps
/// in its memory". The default follows the second sentence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LackSource {
    /// The sum of every map in the robot's memory (its belief of the team's coverage).
    #[default]
    Memory,
    /// The robot's own map only.
    Own,
}

/// One robot's memory: a map per robot of the team, each with its time label, the merged
/// coverage it acts on, and incremental per-cell bookkeeping for the hierarchy.
///
/// Coverage only grows (maps are integrals of a non-negative action and copies are only
/// replaced by newer ones), so a point, once covered, stays covered; the per-level
/// non-covered counts change only where the merged value changes.
#[derive(Clone, Debug)]
pub struct MapMemory {
    owner: usize,
    source: LackSource,
    maps: Vec<CoverageMap>,
    merged: Vec<f32>,
    covered: Vec<bool>,
    /// `[level - 1][linear cell index]`.
    noncovered: Vec<Vec<NonCovered>>,
    /// Per last-level cell: `∫ P(Υ_i) Φ dx` over it, recomputed from scratch when dirty
    /// (a grid cell in it changed since), so (21) costs a sum over last-level cells.
    leaf_penalty: Vec<f64>,
    leaf_dirty: Vec<bool>,
    /// Tiles of maps changed since the merged values and counts over them were last
    /// brought up to date: settled when something reads them ([`MapMemory::settle`]), so
    /// a tile that changes tick after tick far from where the robot looks is summed once
    /// when looked at, not every tick. `pending` may list a tile settled since; the flags
    /// say.
    pending: Vec<usize>,
    is_pending: Vec<bool>,
}

impl MapMemory {
    /// A memory for robot `owner` of a team of `team`, all maps at `Λ = 0`, label 0.
    pub fn new(domain: &Domain, team: usize, owner: usize, source: LackSource) -> MapMemory {
        let grid = domain.grid();
        let h = domain.hierarchy();
        let mut memory = MapMemory {
            owner,
            source,
            maps: vec![CoverageMap::new(grid); team],
            // NaN differs from every value, so the first refresh below visits every cell.
            merged: vec![f32::NAN; grid.storage_len()],
            covered: vec![true; grid.storage_len()],
            noncovered: (1..=h.levels())
                .map(|l| vec![NonCovered::default(); h.count_at(l)])
                .collect(),
            leaf_penalty: vec![0.0; h.count_at(h.levels())],
            leaf_dirty: vec![true; h.count_at(h.levels())],
            pending: Vec::new(),
            is_pending: vec![false; grid.tile_count()],
        };
        memory.refresh(domain, grid.all());
        memory
    }

    /// The robot this memory belongs to.
    pub fn owner(&self) -> usize {
        self.owner
    }

    /// Every map in memory, indexed by robot.
    pub fn maps(&self) -> &[CoverageMap] {
        &self.maps
    }

    /// A copy of this memory whose maps share no tile with this one's (see
    /// [`CoverageMap::detached`]).
    pub fn detached(&self) -> MapMemory {
        MapMemory {
            maps: self.maps.iter().map(CoverageMap::detached).collect(),
            ..self.clone()
        }
    }

    /// The robot's own map `M_{c_i}`.
    pub fn own(&self) -> &CoverageMap {
        &self.maps[self.owner]
    }

    /// The coverage the robot acts on at `index` (see [`LackSource`]). The cell must have
    /// been settled ([`MapMemory::settle`] or [`MapMemory::flush`]) since its maps changed.
    #[inline]
    pub fn coverage(&self, index: usize) -> f32 {
        assert!(
            !self.is_pending[index / TILE_CELLS],
            "MapMemory::coverage read before MapMemory::settle"
        );
        self.merged[index]
    }

    /// Integrates the owner's own coverage over one tick (eq. (1)), not through walls when
    /// the domain's line of sight is on, and takes label `label`.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate_own(
        &mut self,
        domain: &Domain,
        actuator: &dyn Actuator,
        from: Vector2<f64>,
        to: Vector2<f64>,
        dt: f64,
        samples: u32,
        label: u64,
    ) -> CellRect {
        let occluders =
            domain
                .free_space()
                .occluders(from.inf(&to), from.sup(&to), actuator.range());
        let rect = self.maps[self.owner].integrate_step(
            domain.grid(),
            actuator,
            &occluders,
            from,
            to,
            dt,
            samples,
            label,
        );
        // The robot acts on these cells next: settled at once.
        for t in domain.grid().tiles_of(&rect) {
            self.mark(t);
        }
        self.settle(domain, &rect);
        rect
    }

    /// The sharing rule of Section II against the peers `met` (robot ids), read through
    /// `peers`: of each robot's map the newest copy among them replaces the one in memory
    /// if newer ([`meeting::choose_newest`]). Only the tiles newer than the copy held are
    /// taken; what the robot acts on there is brought up to date when read
    /// ([`MapMemory::settle`]), once for all the tiles written meanwhile.
    ///
    /// The owner's own map is taken from a peer only if the peer's copy is newer, which
    /// happens only when this memory was restarted empty: that is how a restarted robot
    /// recovers its map.
    pub fn take_newest(&mut self, peers: &dyn PeerMaps, met: &[usize]) -> Taken {
        if met.is_empty() {
            return Taken::default();
        }
        let held: Vec<u64> = self.maps.iter().map(CoverageMap::label).collect();
        let (chosen, taken) = meeting::choose_newest(peers, met, &held);
        for (m, peer) in chosen {
            let acts_on = self.source == LackSource::Memory || m == self.owner;
            let MapMemory {
                maps,
                pending,
                is_pending,
                ..
            } = self;
            peers.copy_into(peer, m, &mut maps[m], &mut |t| {
                if acts_on {
                    mark(pending, is_pending, t);
                }
            });
        }
        self.compact();
        taken
    }

    /// [`MapMemory::take_newest`] from one peer's whole collection. Returns how many maps
    /// were replaced.
    pub fn merge(&mut self, peer: &[CoverageMap]) -> usize {
        let team = self.maps.len();
        self.take_newest(&HeldMaps::one(team, 0, peer), &[0]).maps
    }
}

/// The coverage robot `owner` acts on over tile `t` of its collection `maps` (see
/// [`LackSource`]): its own map, or the sum of every map in robot order. The one sum of
/// maps in the system: the settle cache and a monitor's record of what a robot sees both
/// use it, so they agree to the bit.
pub fn acted_on_tile(
    maps: &[CoverageMap],
    source: LackSource,
    owner: usize,
    t: usize,
    sum: &mut [f32; TILE_CELLS],
) {
    match source {
        LackSource::Own => sum.copy_from_slice(maps[owner].tile(t)),
        LackSource::Memory => {
            sum.fill(0.0);
            // A tile at version 0 was never covered: adding its zeros changes no sum (of
            // non-negative values), so the sum is the same without it.
            for m in maps.iter().filter(|m| m.tile_version(t) != 0) {
                for (s, v) in sum.iter_mut().zip(m.tile(t)) {
                    *s += *v;
                }
            }
        }
    }
}

/// What robot `owner` with collection `maps` acts on, everywhere, row-major over the grid
/// (cell `(ix, iy)` at `iy * nx + ix`).
pub fn acted_on_row_major(
    grid: &Grid,
    maps: &[CoverageMap],
    source: LackSource,
    owner: usize,
) -> Vec<f32> {
    let mut by_storage = vec![0f32; grid.storage_len()];
    let mut sum = [0f32; TILE_CELLS];
    for t in 0..grid.tile_count() {
        acted_on_tile(maps, source, owner, t, &mut sum);
        by_storage[t * TILE_CELLS..(t + 1) * TILE_CELLS].copy_from_slice(&sum);
    }
    grid.all()
        .cells()
        .map(|(ix, iy)| by_storage[grid.index(ix, iy)])
        .collect()
}

#[cfg(test)]
mod tests;
