//! A robot's collection of coverage maps `{M_{c_i}(t_i) | i ∈ A}` (Section II) and what
//! it derives from them.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::actuator::Actuator;
use crate::coverage_map::CoverageMap;
use crate::domain::Domain;
use crate::grid::{CellSet, Grid, TILE_CELLS, TileCells};
use crate::meeting::{self, HeldMaps, PeerMaps, Taken};
use settle::mark;

mod cell_stats;
mod settle;

pub use cell_stats::NonCovered;

/// What a robot's coverage lack `Υ_i` of one term is computed from.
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

impl LackSource {
    pub fn name(self) -> &'static str {
        match self {
            LackSource::Memory => "memory",
            LackSource::Own => "own",
        }
    }
}

/// The source of `Υ_i` for each term that reads it: the gradient (6), the local error
/// `e_{Ω_i}` (5) that sets the weights (8)(9) and the speed (11), and the objective terms
/// (21)(22) (cell errors, centroids, which cells are covered).
///
/// In a scenario file either one string for all three (`lack_source = "memory"`) or a
/// table (`lack_source = { gradient = "own", local_error = "memory", objective = "memory" }`,
/// a missing key meaning `memory`); written back as one string when the three agree.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct LackSources {
    pub gradient: LackSource,
    pub local_error: LackSource,
    pub objective: LackSource,
}

impl LackSources {
    /// The same source for every term.
    pub fn all(source: LackSource) -> LackSources {
        LackSources {
            gradient: source,
            local_error: source,
            objective: source,
        }
    }

    /// The one source of every term, if they agree.
    pub fn uniform(&self) -> Option<LackSource> {
        (self.gradient == self.local_error && self.local_error == self.objective)
            .then_some(self.gradient)
    }
}

impl From<LackSource> for LackSources {
    fn from(source: LackSource) -> LackSources {
        LackSources::all(source)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PerTerm {
    #[serde(default)]
    gradient: LackSource,
    #[serde(default)]
    local_error: LackSource,
    #[serde(default)]
    objective: LackSource,
}

impl Serialize for LackSources {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.uniform() {
            Some(one) => one.serialize(s),
            None => PerTerm {
                gradient: self.gradient,
                local_error: self.local_error,
                objective: self.objective,
            }
            .serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for LackSources {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<LackSources, D::Error> {
        struct Either;
        impl<'de> serde::de::Visitor<'de> for Either {
            type Value = LackSources;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "\"memory\", \"own\", or a table of `gradient`, `local_error` and \
                     `objective`, each \"memory\" or \"own\"",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<LackSources, E> {
                LackSource::deserialize(serde::de::value::StrDeserializer::<E>::new(v))
                    .map(LackSources::all)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<LackSources, A::Error> {
                let t = PerTerm::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(LackSources {
                    gradient: t.gradient,
                    local_error: t.local_error,
                    objective: t.objective,
                })
            }
        }
        d.deserialize_any(Either)
    }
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
    sources: LackSources,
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
    /// Per tile, its cells changed since last settled (empty: the tile is settled).
    changed: Vec<TileCells>,
    /// Per tile, the maps that covered it (version above 0), in robot order: the merged
    /// sum over a tile visits them, not the whole team (with hundreds of robots a tile is
    /// covered by a few).
    covering: Vec<Vec<u32>>,
}

impl MapMemory {
    /// A memory for robot `owner` of a team of `team`, all maps at `Λ = 0`, label 0, whose
    /// terms read `Υ_i` from `sources` (one [`LackSource`] for all, or [`LackSources`]).
    pub fn new(
        domain: &Domain,
        team: usize,
        owner: usize,
        sources: impl Into<LackSources>,
    ) -> MapMemory {
        let grid = domain.grid();
        let h = domain.hierarchy();
        let levels = h.levels();
        let mut memory = MapMemory {
            owner,
            sources: sources.into(),
            maps: vec![CoverageMap::new(grid); team],
            // Padding slots hold NaN, as a refresh leaves them.
            merged: vec![f32::NAN; grid.storage_len()],
            covered: vec![true; grid.storage_len()],
            noncovered: (1..=levels)
                .map(|l| vec![NonCovered::default(); h.count_at(l)])
                .collect(),
            leaf_penalty: domain.leaf_penalty_at_zero().to_vec(),
            leaf_dirty: vec![false; h.count_at(levels)],
            pending: Vec::new(),
            changed: vec![TileCells::NONE; grid.tile_count()],
            covering: vec![Vec::new(); grid.tile_count()],
        };
        // Every map is at 0, so what a refresh of every tile would find is known: each
        // cell's merged value is 0, covered as the domain has it at 0 (cells in walls), and
        // the non-covered cells are counted at the last level, then summed up the
        // hierarchy (integers: the order of the sums changes nothing); the leaves'
        // penalties at 0 are the domain's. With 256 robots on 800 x 800 the refresh of
        // every tile and the first sums of penalties took most of a run's start.
        let last = &mut memory.noncovered[levels as usize - 1];
        for t in 0..grid.tile_count() {
            let (base, corner) = (t * TILE_CELLS, grid.tile_rect(t));
            for local in grid.tile_cells(t).locals() {
                let i = base + local;
                memory.merged[i] = 0.0;
                if domain.is_covered(i, 0.0) {
                    continue;
                }
                memory.covered[i] = false;
                let (ix, iy) = Grid::cell_of_local(corner.x0, corner.y0, local);
                let n = &mut last[h.cell_of(i, levels)];
                n.count += 1;
                n.sum_ix += ix as u64;
                n.sum_iy += iy as u64;
            }
        }
        for level in 1..levels {
            for (k, &cell) in h.cells_at(level).iter().enumerate() {
                let mut total = NonCovered::default();
                for &leaf in h.leaves_of(cell) {
                    let n = memory.noncovered[levels as usize - 1][leaf as usize];
                    total.count += n.count;
                    total.sum_ix += n.sum_ix;
                    total.sum_iy += n.sum_iy;
                }
                memory.noncovered[level as usize - 1][k] = total;
            }
        }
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

    /// Where each term reads `Υ_i` from.
    pub fn sources(&self) -> LackSources {
        self.sources
    }

    /// The coverage the objective terms (21)(22) act on at `index` (see [`LackSources`]).
    /// The cell must have been settled ([`MapMemory::settle`] or [`MapMemory::flush`])
    /// since its maps changed.
    #[inline]
    pub fn coverage(&self, index: usize) -> f32 {
        assert!(
            !self.is_pending(index / TILE_CELLS),
            "MapMemory::coverage read before MapMemory::settle"
        );
        self.merged[index]
    }

    /// [`MapMemory::coverage`] of every cell of tile `t` (padding slots hold NaN), the
    /// tile's settledness checked once.
    #[inline]
    pub fn settled_tile(&self, t: usize) -> &[f32; TILE_CELLS] {
        assert!(
            !self.is_pending(t),
            "MapMemory::settled_tile read before MapMemory::settle"
        );
        self.merged[t * TILE_CELLS..(t + 1) * TILE_CELLS]
            .try_into()
            .expect("a tile's slots")
    }

    /// [`MapMemory::coverage_from`] of every cell of tile `t`: the settled tile, the
    /// owner's, or the sum of every map in robot order made in `sum` by [`sum_tiles`]
    /// (cell by cell the same additions in the same order, so the same bits).
    #[inline]
    pub fn tile_from<'a>(
        &'a self,
        source: LackSource,
        t: usize,
        sum: &'a mut [f32; TILE_CELLS],
    ) -> &'a [f32; TILE_CELLS] {
        if source == self.sources.objective {
            return self.settled_tile(t);
        }
        match source {
            LackSource::Own => self.maps[self.owner].tile(t),
            LackSource::Memory => {
                sum_tiles(self.maps.iter(), t, sum);
                sum
            }
        }
    }

    /// The coverage at `index` as `source` reads it: the settled value when it is the
    /// objective terms' source ([`MapMemory::coverage`]), else the owner's map or the sum
    /// of every map in robot order (the sum [`acted_on_tile`] makes, to the bit).
    #[inline]
    pub fn coverage_from(&self, source: LackSource, index: usize) -> f32 {
        if source == self.sources.objective {
            return self.coverage(index);
        }
        match source {
            LackSource::Own => self.maps[self.owner].value(index),
            LackSource::Memory => self.sum_of_maps(index),
        }
    }

    /// The sum of every map in the memory at `index`, in robot order, read from the maps
    /// themselves (settled or not).
    #[inline]
    pub fn sum_of_maps(&self, index: usize) -> f32 {
        self.maps.iter().fold(0.0, |sum, m| sum + m.value(index))
    }

    /// Integrates the owner's own coverage over one tick (eq. (1)), not through walls when
    /// the domain's line of sight is on, and takes label `label`.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate_own(
        &mut self,
        domain: &Domain,
        actuator: &(impl Actuator + ?Sized),
        from: Vector2<f64>,
        to: Vector2<f64>,
        dt: f64,
        samples: u32,
        label: u64,
    ) -> CellSet {
        let occluders =
            domain
                .free_space()
                .occluders(from.inf(&to), from.sup(&to), actuator.range());
        let written = self.maps[self.owner].integrate_step(
            domain.grid(),
            actuator,
            &occluders,
            from,
            to,
            dt,
            samples,
            label,
        );
        // The robot acts on these cells next: settled at once (with whatever else changed
        // in their tiles).
        for &(t, cells) in written.tiles() {
            self.note_covering(self.owner, t);
            self.mark(t, cells);
        }
        for &(t, _) in written.tiles() {
            self.settle_tile(domain, t);
        }
        self.compact();
        written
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
        let mut taken_tiles = Vec::new();
        for (m, peer) in chosen {
            let acts_on = self.sources.objective == LackSource::Memory || m == self.owner;
            let MapMemory {
                maps,
                pending,
                changed,
                ..
            } = self;
            taken_tiles.clear();
            peers.copy_into(peer, m, &mut maps[m], &mut |t| {
                taken_tiles.push(t);
                if acts_on {
                    mark(pending, changed, t, TileCells::ALL);
                }
            });
            for &t in &taken_tiles {
                self.note_covering(m, t);
            }
        }
        self.compact();
        taken
    }

    /// Map `m` changed over tile `t`: listed among the tile's covering maps if it covers
    /// it now (versions only grow, so a map once listed stays).
    fn note_covering(&mut self, m: usize, t: usize) {
        let covering = &mut self.covering[t];
        if self.maps[m].tile_version(t) != 0
            && let Err(k) = covering.binary_search(&(m as u32))
        {
            covering.insert(k, m as u32);
        }
    }

    /// [`MapMemory::take_newest`] from one peer's whole collection. Returns how many maps
    /// were replaced.
    pub fn merge(&mut self, peer: &[CoverageMap]) -> usize {
        let team = self.maps.len();
        self.take_newest(&HeldMaps::one(team, 0, peer), &[0]).maps
    }
}

/// The coverage a robot's objective terms act on over tile `t` when they read `source`
/// (see [`LackSources`]): its own map `own`, or the sum of `maps`, the maps of its
/// collection in robot order (all of them, or only those that covered tile `t`: maps at
/// version 0 there add nothing, see [`sum_tiles`]). The settle cache and a monitor's
/// record of what a robot sees both use it, so they agree to the bit.
pub fn acted_on_tile<'a>(
    own: &CoverageMap,
    maps: impl Iterator<Item = &'a CoverageMap>,
    source: LackSource,
    t: usize,
    sum: &mut [f32; TILE_CELLS],
) {
    match source {
        LackSource::Own => sum.copy_from_slice(own.tile(t)),
        LackSource::Memory => sum_tiles(maps, t, sum),
    }
}

/// `Σ_m Λ_m` over tile `t` of `maps`, in their order: the one sum of maps in the system
/// (the settle cache, a monitor's record of what a robot sees and the team's coverage
/// use it, so they agree to the bit).
#[inline]
pub fn sum_tiles<'a>(
    maps: impl Iterator<Item = &'a CoverageMap>,
    t: usize,
    sum: &mut [f32; TILE_CELLS],
) {
    // A tile at version 0 was never covered: adding its zeros changes no sum (of
    // non-negative values), so the sum is the same without it; and `0 + x = x`, so the
    // first map is copied rather than added to zeros.
    let mut maps = maps.filter(|m| m.tile_version(t) != 0);
    match maps.next() {
        None => sum.fill(0.0),
        Some(first) => {
            sum.copy_from_slice(first.tile(t));
            for m in maps {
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
        acted_on_tile(&maps[owner], maps.iter(), source, t, &mut sum);
        by_storage[t * TILE_CELLS..(t + 1) * TILE_CELLS].copy_from_slice(&sum);
    }
    grid.all()
        .cells()
        .map(|(ix, iy)| by_storage[grid.index(ix, iy)])
        .collect()
}

#[cfg(test)]
mod tests;
