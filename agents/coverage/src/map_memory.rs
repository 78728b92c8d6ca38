//! A robot's collection of coverage maps `{M_{c_i}(t_i) | i ∈ A}` (Section II) and what
//! it derives from them.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::actuator::Actuator;
use crate::coverage_map::CoverageMap;
use crate::domain::Domain;
use crate::grid::{CellRect, Grid, TILE_CELLS};
use crate::hierarchy::CellId;
use crate::meeting::{self, HeldMaps, PeerMaps, Taken};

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

/// Lists tile `t` as changed since it was last settled.
fn mark(pending: &mut Vec<usize>, is_pending: &mut [bool], t: usize) {
    if !is_pending[t] {
        is_pending[t] = true;
        pending.push(t);
    }
}

/// Non-covered grid cells inside one cell of the hierarchy: their number and the sums of
/// their grid coordinates (integers, so the centroid is exact and order-independent).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NonCovered {
    pub count: u32,
    pub sum_ix: u64,
    pub sum_iy: u64,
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

    /// Integrates the owner's own coverage over one tick (eq. (1)) and takes label `label`.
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
        let rect = self.maps[self.owner].integrate_step(
            domain.grid(),
            actuator,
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

    /// Tile `t` of a map the robot acts on changed.
    fn mark(&mut self, t: usize) {
        mark(&mut self.pending, &mut self.is_pending, t);
    }

    /// Keeps `pending` from growing past a few times the tiles (it keeps settled tiles
    /// until the next flush).
    fn compact(&mut self) {
        if self.pending.len() > 4 * self.is_pending.len() {
            let flags = &self.is_pending;
            self.pending.retain(|t| flags[*t]);
            self.pending.sort_unstable();
            self.pending.dedup();
        }
    }

    /// Brings the merged coverage and the hierarchy's counts up to the maps over the
    /// changed tiles that `rect` touches.
    pub fn settle(&mut self, domain: &Domain, rect: &CellRect) {
        let grid = domain.grid();
        for t in grid.tiles_of(rect) {
            if std::mem::take(&mut self.is_pending[t]) {
                self.refresh(domain, grid.tile_rect(t));
            }
        }
        self.compact();
    }

    /// [`MapMemory::settle`] over the whole grid.
    pub fn flush(&mut self, domain: &Domain) {
        let mut pending = std::mem::take(&mut self.pending);
        for &t in &pending {
            if std::mem::take(&mut self.is_pending[t]) {
                self.refresh(domain, domain.grid().tile_rect(t));
            }
        }
        pending.clear();
        self.pending = pending;
    }

    /// Settles the grid cells of hierarchy cell `cell`.
    fn settle_cell(&mut self, domain: &Domain, cell: CellId) {
        let rect = domain.hierarchy().grid_cells(domain.grid(), cell);
        self.settle(domain, &rect);
    }

    /// Recomputes merged coverage and the hierarchy's counts over `rect`.
    fn refresh(&mut self, domain: &Domain, rect: CellRect) {
        let grid = domain.grid();
        let h = domain.hierarchy();
        let MapMemory {
            owner,
            source,
            maps,
            merged,
            covered,
            noncovered,
            leaf_dirty,
            ..
        } = self;
        let mut sum = [0.0f32; TILE_CELLS];
        for (t, clip) in grid.tile_clips(&rect) {
            match source {
                LackSource::Own => sum.copy_from_slice(maps[*owner].tile(t)),
                LackSource::Memory => {
                    sum.fill(0.0);
                    // A tile at version 0 was never covered: adding its zeros changes no
                    // sum (of non-negative values), so the sum is the same without it.
                    for m in maps.iter().filter(|m| m.tile_version(t) != 0) {
                        for (s, v) in sum.iter_mut().zip(m.tile(t)) {
                            *s += *v;
                        }
                    }
                }
            }
            let base = t * TILE_CELLS;
            for (ix, iy) in clip.cells() {
                let local = Grid::local_index(ix, iy);
                let (i, value) = (base + local, sum[local]);
                if merged[i] == value {
                    continue;
                }
                merged[i] = value;
                leaf_dirty[h.cell_of(i, h.levels())] = true;
                let now = domain.is_covered(i, value);
                if now == covered[i] {
                    continue;
                }
                covered[i] = now;
                for level in 1..=h.levels() {
                    let n = &mut noncovered[level as usize - 1][h.cell_of(i, level)];
                    if now {
                        n.count -= 1;
                        n.sum_ix -= ix as u64;
                        n.sum_iy -= iy as u64;
                    } else {
                        n.count += 1;
                        n.sum_ix += ix as u64;
                        n.sum_iy += iy as u64;
                    }
                }
            }
        }
    }

    /// The non-covered points of a hierarchy cell.
    pub fn noncovered(&mut self, domain: &Domain, cell: CellId) -> NonCovered {
        self.settle_cell(domain, cell);
        self.noncovered[cell.level as usize - 1][cell.linear()]
    }

    /// Whether every point of a hierarchy cell is covered (in this robot's belief).
    pub fn is_covered(&mut self, domain: &Domain, cell: CellId) -> bool {
        self.noncovered(domain, cell).count == 0
    }

    /// Number of non-covered grid cells in the whole domain.
    pub fn noncovered_total(&mut self, domain: &Domain) -> usize {
        self.flush(domain);
        self.noncovered[0].iter().map(|n| n.count as usize).sum()
    }

    /// `π_{ijl}`, the centroid of the non-covered points of a cell (Section III); `None` if
    /// the cell is covered.
    pub fn centroid(&mut self, domain: &Domain, cell: CellId) -> Option<Vector2<f64>> {
        let n = self.noncovered(domain, cell);
        (n.count > 0).then(|| {
            let w = domain.grid().cell_size();
            let c = f64::from(n.count);
            Vector2::new(
                (n.sum_ix as f64 / c + 0.5) * w.x,
                (n.sum_iy as f64 / c + 0.5) * w.y,
            )
        })
    }

    /// `e_{iψ_jl}`, the coverage error of a cell for this robot, eq. (21):
    /// `∫_ψ P(Υ_i) Φ dx / ∫_ψ Φ dx`, summed over the last-level cells inside `ψ`.
    pub fn cell_error(&mut self, domain: &Domain, cell: CellId) -> f64 {
        self.settle_cell(domain, cell);
        let h = domain.hierarchy();
        let grid = domain.grid();
        let levels = h.levels();
        let shift = levels - cell.level;
        let side = 1u32 << levels;
        let (mut num, mut den) = (0.0, 0.0);
        for iy in (cell.iy << shift)..((cell.iy + 1) << shift) {
            for ix in (cell.ix << shift)..((cell.ix + 1) << shift) {
                let leaf = (iy * side + ix) as usize;
                if self.leaf_dirty[leaf] {
                    let id = CellId {
                        level: levels,
                        ix,
                        iy,
                    };
                    self.leaf_penalty[leaf] = h
                        .grid_cells(grid, id)
                        .cells()
                        .map(|(gx, gy)| {
                            let i = grid.index(gx, gy);
                            domain.weighted_penalty(i, self.merged[i])
                        })
                        .sum();
                    self.leaf_dirty[leaf] = false;
                }
                num += self.leaf_penalty[leaf];
                den += domain.leaf_priority(leaf);
            }
        }
        if den > 0.0 { num / den } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{ACT, domain};
    use proptest::prelude::*;

    /// Robot `id` rests at `p` for `ticks` ticks of 1 s, from label `start`.
    fn dwell(memory: &mut MapMemory, d: &Domain, p: Vector2<f64>, ticks: u64, start: u64) {
        for k in start..start + ticks {
            memory.integrate_own(d, &ACT, p, p, 1.0, 1, k + 1);
        }
    }

    #[test]
    fn newest_copy_wins_and_merged_is_the_sum() {
        let d = domain();
        let mut a = MapMemory::new(&d, 3, 0, LackSource::Memory);
        let mut b = MapMemory::new(&d, 3, 1, LackSource::Memory);
        dwell(&mut a, &d, Vector2::new(20.0, 20.0), 4, 0);
        dwell(&mut b, &d, Vector2::new(24.0, 20.0), 6, 0);
        assert_eq!(a.merge(b.maps()), 1);
        assert_eq!(b.merge(a.maps()), 1);
        a.flush(&d);
        b.flush(&d);
        let i = d.grid().index(22, 20);
        assert_eq!(a.coverage(i), a.maps()[0].value(i) + a.maps()[1].value(i));
        assert_eq!(
            a.coverage(i),
            b.coverage(i),
            "after an exchange both see the same"
        );
        assert!(
            (a.coverage(i) - 50.0).abs() < 1e-4,
            "4 s + 6 s at full action 5"
        );

        // An older copy never replaces a newer one.
        let stale = b.maps().to_vec();
        dwell(&mut b, &d, Vector2::new(24.0, 20.0), 2, 6);
        assert_eq!(a.merge(b.maps()), 1);
        a.flush(&d);
        let before = a.coverage(i);
        assert_eq!(a.merge(&stale), 0);
        a.flush(&d);
        assert_eq!(a.coverage(i), before);
        assert_eq!(a.maps()[1].label(), 8);
    }

    #[test]
    fn maps_of_third_robots_are_relayed() {
        let d = domain();
        let mut a = MapMemory::new(&d, 3, 0, LackSource::Memory);
        let mut b = MapMemory::new(&d, 3, 1, LackSource::Memory);
        let mut c = MapMemory::new(&d, 3, 2, LackSource::Memory);
        dwell(&mut c, &d, Vector2::new(80.0, 80.0), 5, 0);
        b.merge(c.maps()); // b meets c
        a.merge(b.maps()); // later a meets b, never c
        a.flush(&d);
        assert_eq!(a.maps()[2], *c.own(), "c's map reached a through b");
        let i = d.grid().index(80, 80);
        assert!((a.coverage(i) - 25.0).abs() < 1e-4);
    }

    #[test]
    fn a_restarted_robot_recovers_its_own_map_from_a_peer() {
        let d = domain();
        let mut a = MapMemory::new(&d, 2, 0, LackSource::Own);
        let mut b = MapMemory::new(&d, 2, 1, LackSource::Own);
        dwell(&mut a, &d, Vector2::new(50.0, 50.0), 3, 0);
        b.merge(a.maps());
        let mut restarted = MapMemory::new(&d, 2, 0, LackSource::Own);
        restarted.merge(b.maps());
        restarted.flush(&d);
        assert_eq!(restarted.own(), a.own());
        let i = d.grid().index(50, 50);
        assert_eq!(restarted.coverage(i), a.coverage(i));
    }

    #[test]
    fn own_source_ignores_peers_maps_for_the_lack() {
        let d = domain();
        let mut a = MapMemory::new(&d, 2, 0, LackSource::Own);
        let mut b = MapMemory::new(&d, 2, 1, LackSource::Own);
        dwell(&mut b, &d, Vector2::new(50.0, 50.0), 30, 0);
        a.merge(b.maps());
        let i = d.grid().index(50, 50);
        assert_eq!(a.coverage(i), 0.0);
        assert_eq!(a.maps()[1].value(i), b.coverage(i), "but the map is kept");
    }

    /// A peer whose copy of map `m` is newer in one tile only, as read from shared memory.
    struct OneTile {
        m: usize,
        t: usize,
        label: u64,
        values: [f32; TILE_CELLS],
    }

    impl PeerMaps for OneTile {
        fn label(&self, _: usize, m: usize) -> u64 {
            if m == self.m { self.label } else { 0 }
        }
        fn copy_into(
            &self,
            _: usize,
            _: usize,
            into: &mut CoverageMap,
            changed: &mut dyn FnMut(usize),
        ) {
            into.write_tile(self.t, self.label, &self.values);
            into.set_label(self.label);
            changed(self.t);
        }
    }

    /// The sum of the maps memory acts on at `i`, in robot order, from scratch.
    fn scratch(m: &MapMemory, i: usize) -> f32 {
        let maps: Vec<&CoverageMap> = match m.source {
            LackSource::Memory => m.maps().iter().collect(),
            LackSource::Own => vec![m.own()],
        };
        maps.iter().fold(0.0f32, |s, map| s + map.value(i))
    }

    /// Memory acts on the sum of its maps in robot order (or its own map), as from scratch:
    /// the counts of every level-1 cell (which settle it), then every cell's coverage.
    fn check_against_scratch(d: &Domain, m: &mut MapMemory) -> Result<(), TestCaseError> {
        let grid = d.grid();
        let h = d.hierarchy();
        let mut counts = vec![0u32; h.count_at(1)];
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            if !d.is_covered(i, scratch(m, i)) {
                counts[h.cell_of(i, 1)] += 1;
            }
        }
        for cell in h.cells_at(1) {
            prop_assert_eq!(m.noncovered(d, cell).count, counts[cell.linear()]);
        }
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            prop_assert_eq!(m.coverage(i), scratch(m, i), "cell ({}, {})", ix, iy);
        }
        Ok(())
    }

    #[derive(Clone, Debug)]
    enum Step {
        /// Robot `0` of memory `.0` moves by `.1` from where it is, covering.
        Cover(usize, (f64, f64)),
        /// Memory `.0` merges memory `.1`'s collection.
        Merge(usize, usize),
        /// Memory `.0` takes a newer copy of map `.1`'s tile `.2`, as from shared memory.
        Write(usize, usize, usize, f32),
        /// Memory `.0` reads the cells around `.1` (settling them only).
        Look(usize, (usize, usize)),
        /// Every memory is read whole.
        Check,
    }

    fn step() -> impl Strategy<Value = Step> {
        prop_oneof![
            (0..3usize, (-3.0..3.0f64, -3.0..3.0f64)).prop_map(|(a, v)| Step::Cover(a, v)),
            (0..3usize, 0..3usize).prop_map(|(a, b)| Step::Merge(a, b)),
            (0..3usize, 0..3usize, 0..20usize, 0.0..40.0f32)
                .prop_map(|(a, m, t, v)| Step::Write(a, m, t, v)),
            (0..3usize, (0..37usize, 0..29usize)).prop_map(|(a, c)| Step::Look(a, c)),
            Just(Step::Check),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// The merged coverage and the hierarchy's counts, brought up to date tile by tile
        /// when read, equal what the maps give from scratch wherever read, on a grid with
        /// partial edge tiles.
        #[test]
        fn merged_coverage_is_always_the_sum_of_the_maps(
            steps in proptest::collection::vec(step(), 1..40),
            own in any::<bool>(),
        ) {
            let d = Domain::new(Grid::new(Vector2::new(37.0, 29.0), 1.0), 2, |_| 30.0, |_| 1.0, 0.0);
            let source = if own { LackSource::Own } else { LackSource::Memory };
            let mut memories: Vec<MapMemory> =
                (0..3).map(|i| MapMemory::new(&d, 3, i, source)).collect();
            let mut at = [Vector2::new(5.0, 5.0), Vector2::new(18.0, 14.0), Vector2::new(30.0, 20.0)];
            for (k, s) in steps.into_iter().enumerate() {
                let label = k as u64 + 1;
                match s {
                    Step::Cover(a, (dx, dy)) => {
                        let to = (at[a] + Vector2::new(dx, dy)).map(|c| c.clamp(0.0, 28.0));
                        memories[a].integrate_own(&d, &ACT, at[a], to, 2.0, 2, label);
                        at[a] = to;
                    }
                    Step::Merge(a, b) => {
                        let theirs = memories[b].maps().to_vec();
                        memories[a].merge(&theirs);
                    }
                    Step::Write(a, m, t, v) => {
                        let t = t % d.grid().tile_count();
                        let mut values = *memories[a].maps()[m].tile(t);
                        for (c, x) in values.iter_mut().enumerate() {
                            *x += v * (c % 3) as f32;
                        }
                        memories[a].take_newest(&OneTile { m, t, label, values }, &[9]);
                    }
                    Step::Look(a, (x, y)) => {
                        let rect = CellRect { x0: x, x1: (x + 9).min(37), y0: y, y1: (y + 5).min(29) };
                        memories[a].settle(&d, &rect);
                        for (ix, iy) in rect.cells() {
                            let i = d.grid().index(ix, iy);
                            prop_assert_eq!(memories[a].coverage(i), scratch(&memories[a], i));
                        }
                    }
                    Step::Check => {
                        for m in &mut memories {
                            check_against_scratch(&d, m)?;
                        }
                    }
                }
            }
            for m in &mut memories {
                check_against_scratch(&d, m)?;
            }
        }
    }

    /// Eq. (21) from scratch, over the grid cells of `cell`.
    fn brute_cell_error(d: &Domain, m: &MapMemory, cell: CellId) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for (ix, iy) in d.hierarchy().grid_cells(d.grid(), cell).cells() {
            let i = d.grid().index(ix, iy);
            num += crate::penalty::penalty(d.lack(i, m.coverage(i))) * d.priority(i);
            den += d.priority(i);
        }
        num / den
    }

    #[test]
    fn cell_errors_follow_eq_21_through_own_updates_and_merges() {
        let d = Domain::new(
            Grid::new(Vector2::new(100.0, 100.0), 1.0),
            3,
            |_| 100.0,
            |x| if x.x < 50.0 { 1.0 } else { 0.3 },
            0.0,
        );
        let mut a = MapMemory::new(&d, 2, 0, LackSource::Memory);
        let mut b = MapMemory::new(&d, 2, 1, LackSource::Memory);
        let mut label = 0;
        for round in 0..6 {
            for k in 0..5 {
                label += 1;
                let p = Vector2::new(10.0 + 12.0 * round as f64, 20.0 + 3.0 * k as f64);
                a.integrate_own(&d, &ACT, p, p + Vector2::new(1.0, 0.0), 2.0, 1, label);
                let q = Vector2::new(80.0 - 10.0 * round as f64, 70.0);
                b.integrate_own(&d, &ACT, q, q, 2.0, 1, label);
            }
            if round % 2 == 1 {
                a.merge(b.maps()); // settled cell by cell by `cell_error`
            }
            for level in 1..=3 {
                for cell in d.hierarchy().cells_at(level) {
                    let cached = a.cell_error(&d, cell);
                    let brute = brute_cell_error(&d, &a, cell);
                    assert!(
                        (cached - brute).abs() < 1e-12,
                        "{cell:?}: {cached} vs {brute}"
                    );
                }
            }
        }
    }

    #[test]
    fn counts_and_centroids_track_covered_points() {
        let d = domain();
        let mut a = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let top = CellId {
            level: 1,
            ix: 0,
            iy: 0,
        };
        assert_eq!(a.noncovered(&d, top).count, 2500);
        assert_eq!(a.noncovered_total(&d), 10_000);
        let c = a.centroid(&d, top).unwrap();
        assert!((c - Vector2::new(25.0, 25.0)).norm() < 1e-12);
        assert_eq!(a.cell_error(&d, top), 1.0);
        // 20 s at full action covers (Λ = 100) the disc of radius 5 around (10, 10).
        dwell(&mut a, &d, Vector2::new(10.0, 10.0), 20, 0);
        let covered_now = 10_000 - a.noncovered_total(&d);
        let brute = d
            .grid()
            .all()
            .cells()
            .filter(|(ix, iy)| {
                d.is_covered(
                    d.grid().index(*ix, *iy),
                    a.coverage(d.grid().index(*ix, *iy)),
                )
            })
            .count();
        assert_eq!(covered_now, brute);
        assert!(
            covered_now >= 78,
            "at least the disc r_m R = 5: {covered_now}"
        );
        let c = a.centroid(&d, top).unwrap();
        assert!(
            c.x > 25.0 && c.y > 25.0,
            "the centroid moves away from the covered corner"
        );
        let e = a.cell_error(&d, top);
        assert!(e < 1.0 && e > 0.9);
    }
}
