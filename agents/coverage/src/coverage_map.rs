//! One robot's coverage map `Λ_i(t, x)`, eq. (1), stored tile by tile with versions.

use std::sync::Arc;

use nalgebra::Vector2;

use crate::actuator::{Actuator, ROW, flat_disc_squared};
use crate::free_space::{blocked, clear_of};
use crate::geometry::Rect;
use crate::grid::{CellRect, CellSet, Grid, TILE_CELLS, TileCells};

/// The values of one tile of a map.
#[derive(Clone, Debug, PartialEq)]
pub struct Tile(pub [f32; TILE_CELLS]);

/// The coverage `Λ_i(t, x)` developed by one robot, eq. (1), at every cell of the grid,
/// with the time label `t_i` of Section II (the tick at which its owner last updated it).
///
/// Every tile carries the label at which it last changed. Two copies of robot `i`'s map
/// are snapshots of the same history (only the owner writes, everyone else copies), so a
/// copy labelled `t` differs from a newer one only in the tiles whose version exceeds `t`:
/// bringing a copy up to date moves just those tiles.
///
/// Tiles are stored in chunks of [`CHUNK_TILES`] consecutive tiles, and only where
/// something was written: a robot's map covers the part of the domain it has been near,
/// and every robot holds a copy of every other's (hundreds of robots' maps of a large
/// domain cost what they hold, not the domain's size each). Chunks and tiles are shared
/// (`Arc`) between copies in one process and cloned only when the owner writes one that
/// others hold.
#[derive(Clone, Debug)]
pub struct CoverageMap {
    label: u64,
    /// Per chunk of tiles; empty while nothing was written, `None` for a chunk nothing
    /// was written to (every value 0, every version 0).
    chunks: Vec<Option<Arc<Chunk>>>,
    tile_count: usize,
}

/// Tiles per chunk of a [`CoverageMap`]'s storage.
pub const CHUNK_TILES: usize = 64;

/// [`CHUNK_TILES`] consecutive tiles of a map, each stored only once written.
#[derive(Clone, Debug)]
struct Chunk {
    /// At least the newest of `versions`: a chunk with `newest <= t` has no tile newer
    /// than `t`.
    newest: u64,
    versions: [u64; CHUNK_TILES],
    /// `None`: never written (zeros).
    tiles: [Option<Arc<Tile>>; CHUNK_TILES],
}

/// A chunk nothing was written to.
static EMPTY_CHUNK: Chunk = Chunk::new();

impl Chunk {
    const fn new() -> Chunk {
        Chunk {
            newest: 0,
            versions: [0; CHUNK_TILES],
            tiles: [const { None }; CHUNK_TILES],
        }
    }

    /// Whether tile `s` holds the same version and values as in `other` (a tile never
    /// written equals one written with zeros).
    fn same_tile(&self, other: &Chunk, s: usize) -> bool {
        fn values(tile: &Option<Arc<Tile>>) -> &[f32; TILE_CELLS] {
            tile.as_ref().map_or(&ZERO_TILE, |tile| &tile.0)
        }
        self.versions[s] == other.versions[s]
            && match (&self.tiles[s], &other.tiles[s]) {
                (None, None) => true,
                (Some(a), Some(b)) if Arc::ptr_eq(a, b) => true,
                (a, b) => values(a) == values(b),
            }
    }

    /// Tile `s` to write at version `version` (created as zeros if never written; cloned
    /// first if a copy shares it).
    fn tile_mut(&mut self, s: usize, version: u64) -> &mut [f32; TILE_CELLS] {
        self.versions[s] = version;
        self.newest = self.newest.max(version);
        &mut Arc::make_mut(self.tiles[s].get_or_insert_with(|| Arc::new(Tile([0.0; TILE_CELLS])))).0
    }
}

/// The values of a tile nothing was written to.
static ZERO_TILE: [f32; TILE_CELLS] = [0.0; TILE_CELLS];

/// Two maps are equal when they hold the same label, values and versions, whether or not
/// their unwritten tiles are stored.
impl PartialEq for CoverageMap {
    fn eq(&self, other: &CoverageMap) -> bool {
        self.label == other.label
            && self.tile_count == other.tile_count
            && (0..self.tile_count).all(|t| {
                self.tile_version(t) == other.tile_version(t) && self.tile(t) == other.tile(t)
            })
    }
}

/// The actuator's reach, squared, for the loops of [`CoverageMap::integrate_step`]: `α` is
/// `flat_action` under `flat2` ([`flat_disc_squared`]) and 0 beyond `r2`.
struct Reach {
    r2: f64,
    flat2: f64,
    flat_action: f64,
}

/// `Σ α(||c − p||)` over the sample positions `points` within the range that `sees(p)`.
#[inline(always)]
fn action_at(
    c: Vector2<f64>,
    points: &[Vector2<f64>],
    reach: &Reach,
    actuator: &(impl Actuator + ?Sized),
    sees: impl Fn(&Vector2<f64>) -> bool,
) -> f64 {
    let mut action = 0.0;
    for p in points {
        let d2 = (c - p).norm_squared();
        if d2 <= reach.r2 && sees(p) {
            action += if d2 < reach.flat2 {
                reach.flat_action
            } else {
                actuator.action(d2.sqrt())
            };
        }
    }
    action
}

/// The gains `weight Σ_p α(||x − p||)` of the cells `(ix0 + k, iy)` of one row of a tile
/// (cells of edge `w`), from the sample positions `points`, with no wall in the way.
#[inline(always)]
fn open_row(
    w: Vector2<f64>,
    ix0: usize,
    iy: usize,
    actuator: &(impl Actuator + ?Sized),
    points: &[Vector2<f64>],
    weight: f64,
    gains: &mut [f64; ROW],
) {
    let y = (iy as f64 + 0.5) * w.y;
    let mut d2 = [0.0; ROW];
    let mut action = [0.0; ROW];
    gains.fill(0.0);
    for p in points {
        for (k, d2) in d2.iter_mut().enumerate() {
            let c = Vector2::new(((ix0 + k) as f64 + 0.5) * w.x, y);
            *d2 = (c - p).norm_squared();
        }
        actuator.actions(&d2, &mut action);
        for (g, a) in gains.iter_mut().zip(&action) {
            *g += *a;
        }
    }
    for g in gains.iter_mut() {
        *g *= weight;
    }
}

impl CoverageMap {
    /// `Λ_i(0, x) = 0` everywhere, label 0 (Section II: at the start nothing is serviced).
    pub fn new(grid: &Grid) -> CoverageMap {
        CoverageMap {
            label: 0,
            chunks: Vec::new(),
            tile_count: grid.tile_count(),
        }
    }

    /// Chunk `c`, to write into (created if never written; cloned first if a copy shares it).
    fn chunk_mut(&mut self, c: usize) -> &mut Chunk {
        if self.chunks.is_empty() {
            self.chunks = vec![None; self.tile_count.div_ceil(CHUNK_TILES)];
        }
        Arc::make_mut(self.chunks[c].get_or_insert_with(|| Arc::new(Chunk::new())))
    }

    /// Chunk `c`, if anything was written to it.
    #[inline]
    fn chunk(&self, c: usize) -> Option<&Chunk> {
        self.chunks.get(c).and_then(|c| c.as_deref())
    }

    /// The time label `t_i`: the tick of the owner's last update.
    pub fn label(&self) -> u64 {
        self.label
    }

    /// Coverage at storage index `index` (see [`Grid::index`]).
    #[inline]
    pub fn value(&self, index: usize) -> f32 {
        debug_assert!(index / TILE_CELLS < self.tile_count, "index {index}");
        let t = index / TILE_CELLS;
        self.chunk(t / CHUNK_TILES)
            .and_then(|c| c.tiles[t % CHUNK_TILES].as_ref())
            .map_or(0.0, |tile| tile.0[index % TILE_CELLS])
    }

    /// Number of tiles.
    pub fn tile_count(&self) -> usize {
        self.tile_count
    }

    /// Tiles held in memory: the ones written to.
    pub fn stored_tiles(&self) -> usize {
        self.chunks
            .iter()
            .flatten()
            .map(|c| c.tiles.iter().flatten().count())
            .sum()
    }

    /// The label at which tile `t` last changed.
    #[inline]
    pub fn tile_version(&self, t: usize) -> u64 {
        debug_assert!(t < self.tile_count, "tile {t}");
        self.chunk(t / CHUNK_TILES)
            .map_or(0, |c| c.versions[t % CHUNK_TILES])
    }

    /// The values of tile `t`.
    #[inline]
    pub fn tile(&self, t: usize) -> &[f32; TILE_CELLS] {
        debug_assert!(t < self.tile_count, "tile {t}");
        self.chunk(t / CHUNK_TILES)
            .and_then(|c| c.tiles[t % CHUNK_TILES].as_ref())
            .map_or(&ZERO_TILE, |tile| &tile.0)
    }

    /// The chunks holding a tile that changed after label `since`, with their indices.
    fn chunks_changed_since(&self, since: u64) -> impl Iterator<Item = (usize, &Chunk)> + '_ {
        self.chunks
            .iter()
            .enumerate()
            .filter_map(move |(c, chunk)| {
                Some((c, chunk.as_deref()?)).filter(|(_, k)| k.newest > since)
            })
    }

    /// The tiles that changed after label `since`, in increasing order.
    pub fn tiles_changed_since(&self, since: u64) -> impl Iterator<Item = usize> + '_ {
        // No tile is newer than the map's label: at or after it (most maps of a delta, whose
        // readers hold them already) the chunks are not looked into.
        (since < self.label)
            .then(|| self.chunks_changed_since(since))
            .into_iter()
            .flatten()
            .flat_map(move |(c, chunk)| {
                (0..CHUNK_TILES)
                    .filter(move |&s| chunk.versions[s] > since)
                    .map(move |s| c * CHUNK_TILES + s)
            })
    }

    /// Integrates eq. (1) over one tick: the robot moved from `from` to `to` during `dt`,
    /// and every cell receives `∫ α(||x − p(t)||) dt`, evaluated with the midpoint rule on
    /// `samples` equal sub-intervals of the (straight) segment. A point hidden from a
    /// sample position by one of `occluders` (the walls, with line of sight on) receives
    /// nothing from it: `α = 0` through walls. The map takes the label `label`. Returns the
    /// cells that received coverage (the only ones that may have changed).
    #[allow(clippy::too_many_arguments)]
    pub fn integrate_step(
        &mut self,
        grid: &Grid,
        actuator: &(impl Actuator + ?Sized),
        occluders: &[Rect],
        from: Vector2<f64>,
        to: Vector2<f64>,
        dt: f64,
        samples: u32,
        label: u64,
    ) -> CellSet {
        let range = actuator.range();
        let rect = grid.rect_around_segment(from, to, range);
        let samples = samples.max(1);
        // The midpoints of `samples` equal parts of the segment; on the stack when few (the
        // usual one), as this runs for every robot at every tick.
        let at = |s: u32| from + (to - from) * ((s as f64 + 0.5) / samples as f64);
        let mut few = [Vector2::zeros(); 8];
        let many: Vec<Vector2<f64>>;
        let points: &[Vector2<f64>] = match few.get_mut(..samples as usize) {
            Some(few) => {
                for (s, p) in (0..samples).zip(few.iter_mut()) {
                    *p = at(s);
                }
                few
            }
            None => {
                many = (0..samples).map(at).collect();
                &many
            }
        };
        let weight = dt / samples as f64;
        let w = grid.cell_size();
        // Two instances: in the open square a row of a tile at a time, without a branch per
        // cell (so that it vectorizes); among walls, a row that no wall near the robot can
        // shadow the same way, the others cell by cell with the wall test (the same values:
        // `action_at` is the row's arithmetic, lane by lane).
        let written = if occluders.is_empty() {
            self.accumulate(grid, &rect, label, |ix0, iy, _, gains| {
                open_row(w, ix0, iy, actuator, points, weight, gains)
            })
        } else {
            let reach = Reach {
                r2: range * range,
                flat2: flat_disc_squared(actuator),
                flat_action: actuator.action(0.0),
            };
            let sources = Rect::around(points).expect("at least one sample");
            self.accumulate(grid, &rect, label, |ix0, iy, lanes, gains| {
                // Every segment from a sample to a cell of the row lies in this box.
                let first = grid.centre(ix0 + lanes.start, iy);
                let last = grid.centre((ix0 + lanes.end).saturating_sub(1), iy);
                let swept = Rect {
                    min: sources.min.inf(&first),
                    max: sources.max.sup(&last),
                };
                if clear_of(occluders, &swept) {
                    return open_row(w, ix0, iy, actuator, points, weight, gains);
                }
                for k in lanes {
                    let c = grid.centre(ix0 + k, iy);
                    gains[k] =
                        action_at(c, points, &reach, actuator, |p| !blocked(occluders, *p, c))
                            * weight;
                }
            })
        };
        self.label = label;
        written
    }

    /// Adds the gains to every cell of `rect` where they are positive, and labels the
    /// tiles touched `label`. `gains(ix0, iy, lanes, g)` writes the gains of the cells
    /// `(ix0 + k, iy)` of one row of a tile into `g[k]` for `k` in `lanes` (the row's part
    /// of `rect`; other lanes are ignored). Returns the cells it added to.
    #[inline(always)]
    fn accumulate(
        &mut self,
        grid: &Grid,
        rect: &CellRect,
        label: u64,
        gains: impl Fn(usize, usize, std::ops::Range<usize>, &mut [f64; ROW]),
    ) -> CellSet {
        let mut written = CellSet::with_capacity(grid.tiles_of(rect).count());
        let mut g = [0.0; ROW];
        for (t, clip) in grid.tile_clips(rect) {
            let tile = self
                .chunk_mut(t / CHUNK_TILES)
                .tile_mut(t % CHUNK_TILES, label);
            let mut cells = TileCells::NONE;
            let ix0 = clip.x0 - clip.x0 % ROW;
            for iy in clip.y0..clip.y1 {
                gains(ix0, iy, clip.x0 - ix0..clip.x1 - ix0, &mut g);
                for ix in clip.x0..clip.x1 {
                    let gain = g[ix - ix0];
                    if gain > 0.0 {
                        let local = Grid::local_index(ix, iy);
                        let cell = &mut tile[local];
                        *cell = (*cell as f64 + gain) as f32;
                        cells.insert(local);
                    }
                }
            }
            written.push(t, cells);
        }
        written
    }

    /// Brings this copy up to the newer copy `newer` of the same robot's map: takes the
    /// tiles that changed after this copy's label, and the newer label. Returns the tiles
    /// taken (nothing if `newer` is not newer), in increasing order.
    ///
    /// Both copies are snapshots of one history, so a chunk of `newer` with a tile newer
    /// than this copy's label equals this copy's chunk in every other tile: the chunk is
    /// shared as a whole (one reference count), not rebuilt tile by tile. (Should a copy
    /// have diverged, an older tile that differs is taken and returned too.)
    pub fn update_from(&mut self, newer: &CoverageMap) -> Vec<usize> {
        if newer.label <= self.label {
            return Vec::new();
        }
        let since = self.label;
        if self.chunks.is_empty() {
            self.chunks = vec![None; self.tile_count.div_ceil(CHUNK_TILES)];
        }
        let mut changed = Vec::new();
        for (c, chunk) in newer.chunks_changed_since(since) {
            let own = self.chunk(c).unwrap_or(&EMPTY_CHUNK);
            changed.extend(
                (0..CHUNK_TILES)
                    .filter(|&s| chunk.versions[s] > since || !own.same_tile(chunk, s))
                    .map(|s| c * CHUNK_TILES + s),
            );
            self.chunks[c].clone_from(&newer.chunks[c]);
        }
        self.label = newer.label;
        changed
    }

    /// A copy that shares no chunk or tile with this one, as a process that received the
    /// map through shared memory holds it.
    pub fn detached(&self) -> CoverageMap {
        let chunks = self
            .chunks
            .iter()
            .map(|c| {
                c.as_ref().map(|c| {
                    let mut copy = Chunk::new();
                    copy.newest = c.newest;
                    copy.versions = c.versions;
                    for (to, from) in copy.tiles.iter_mut().zip(&c.tiles) {
                        *to = from.as_ref().map(|t| Arc::new((**t).clone()));
                    }
                    Arc::new(copy)
                })
            })
            .collect();
        CoverageMap {
            label: self.label,
            chunks,
            tile_count: self.tile_count,
        }
    }

    /// Writes tile `t` as received from a newer copy (e.g. read from shared memory).
    pub fn write_tile(&mut self, t: usize, version: u64, values: &[f32; TILE_CELLS]) {
        // In place unless a copy shares the chunk or the tile.
        *self
            .chunk_mut(t / CHUNK_TILES)
            .tile_mut(t % CHUNK_TILES, version) = *values;
    }

    /// Sets the label after the tiles of a newer copy have been written.
    pub fn set_label(&mut self, label: u64) {
        self.label = label;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::ACT;

    fn grid() -> Grid {
        Grid::new(Vector2::new(100.0, 100.0), 1.0)
    }

    #[test]
    fn a_map_nothing_was_written_to_stores_no_tile_and_reads_as_zeros() {
        let g = Grid::new(Vector2::new(800.0, 800.0), 1.0);
        let blank = CoverageMap::new(&g);
        assert_eq!((blank.stored_tiles(), blank.tile_count()), (0, 10_000));
        assert_eq!(blank.value(g.index(799, 799)), 0.0);
        assert_eq!(blank.tile(9_999), &[0.0; TILE_CELLS]);
        assert_eq!(blank.tile_version(5), 0);
        assert_eq!(blank.tiles_changed_since(0).count(), 0);
        // Taking nothing stores nothing; a written tile is stored alone, and the map is
        // equal to the blank one while what it holds is the same.
        let mut copy = blank.clone();
        assert!(copy.update_from(&blank).is_empty());
        assert_eq!(copy.stored_tiles(), 0);
        let mut written = blank.clone();
        written.write_tile(3, 0, &[0.0; TILE_CELLS]);
        assert_eq!(written.stored_tiles(), 1);
        assert_eq!(written, blank);
        written.write_tile(3, 2, &[1.0; TILE_CELLS]);
        written.set_label(2);
        assert_ne!(written, blank);
        // A blank copy brought up to a written one takes its tiles.
        assert_eq!(copy.update_from(&written), vec![3]);
        assert_eq!((copy.value(3 * TILE_CELLS + 5), copy.label()), (1.0, 2));
        assert_eq!(copy, written);
        // A robot's step stores the tiles of the box around its disc and nothing else (the
        // 4 x 4 tiles round a disc of radius 10 at a tile corner), and so does a copy of it.
        let mut owner = CoverageMap::new(&g);
        let p = Vector2::new(400.0, 400.0);
        owner.integrate_step(&g, &ACT, &[], p, p, 1.0, 1, 1);
        assert_eq!(owner.stored_tiles(), 16);
        let mut far = CoverageMap::new(&g);
        assert_eq!(far.update_from(&owner).len(), 16);
        assert_eq!(far.stored_tiles(), 16);
    }

    #[test]
    fn a_resting_robot_integrates_its_action_over_time() {
        let g = grid();
        let mut m = CoverageMap::new(&g);
        let p = Vector2::new(50.0, 50.0);
        for k in 1..=10 {
            m.integrate_step(&g, &ACT, &[], p, p, 0.1, 1, k);
        }
        // Cell (50, 50) has its centre at (50.5, 50.5): inside r_m R, full action 5 for 1 s.
        assert!((m.value(g.index(50, 50)) - 5.0).abs() < 1e-5);
        // A cell at distance 7.5 gets α = 2.5 per unit time.
        let i = g.index(57, 49); // centre (57.5, 49.5): r = sqrt(7.5² + 0.5²)
        let r = (7.5f64 * 7.5 + 0.25).sqrt();
        assert!((m.value(i) as f64 - ACT.action(r)).abs() < 1e-4);
        assert_eq!(
            m.value(g.index(61, 50)),
            0.0,
            "outside the range nothing changes"
        );
        assert_eq!(m.label(), 10);
    }

    #[test]
    fn a_step_returns_exactly_the_cells_it_added_to() {
        let g = grid();
        let mut m = CoverageMap::new(&g);
        let (a, b) = (Vector2::new(3.7, 50.2), Vector2::new(4.9, 51.0));
        let before = m.clone();
        let written = m.integrate_step(&g, &ACT, &[], a, b, 0.2, 2, 1);
        let mut listed = vec![false; g.storage_len()];
        for &(t, cells) in written.tiles() {
            for local in cells.locals() {
                listed[t * TILE_CELLS + local] = true;
            }
        }
        for (ix, iy) in g.all().cells() {
            let i = g.index(ix, iy);
            assert_eq!(listed[i], m.value(i) > before.value(i), "cell ({ix}, {iy})");
        }
        assert!(
            written.len() > 200,
            "a disc of radius 10 cut by the edge: {}",
            written.len()
        );
    }

    #[test]
    fn a_moving_robot_integrates_along_its_path() {
        let g = grid();
        let (a, b) = (Vector2::new(20.0, 20.5), Vector2::new(21.0, 20.5));
        let mut coarse = CoverageMap::new(&g);
        coarse.integrate_step(&g, &ACT, &[], a, b, 1.0, 1, 1);
        let mut fine = CoverageMap::new(&g);
        fine.integrate_step(&g, &ACT, &[], a, b, 1.0, 64, 1);
        // At the edge of the footprint the integral depends on the path, the midpoint
        // value is close to it.
        let i = g.index(29, 20); // centre (29.5, 20.5): r from 9.5 down to 8.5
        let exact: f64 = (0..10_000)
            .map(|k| ACT.action(9.5 - (k as f64 + 0.5) / 10_000.0) / 10_000.0)
            .sum();
        assert!((fine.value(i) as f64 - exact).abs() < 1e-4);
        // One midpoint over a whole unit of path at the cubic edge: within 10%.
        assert!(
            (coarse.value(i) as f64 - exact).abs() < 0.1 * exact,
            "{} vs {exact}",
            coarse.value(i)
        );
    }

    #[test]
    fn updating_a_copy_moves_only_newer_tiles_and_gives_the_same_map() {
        let g = grid();
        let mut owner = CoverageMap::new(&g);
        let mut copy = CoverageMap::new(&g);
        let mut p = Vector2::new(5.0, 5.0);
        for k in 1..=40 {
            let q = p + Vector2::new(1.0, 0.7);
            owner.integrate_step(&g, &ACT, &[], p, q, 1.0, 2, k);
            p = q;
            if k == 20 {
                assert!(!copy.update_from(&owner).is_empty());
                assert_eq!(copy, owner);
            }
        }
        let moved = copy.update_from(&owner);
        assert_eq!(
            copy, owner,
            "a copy brought up to date equals the owner's map"
        );
        assert!(moved.len() < g.tile_count(), "only the changed tiles moved");
        assert!(
            copy.update_from(&owner).is_empty(),
            "an equal label moves nothing"
        );
        // The moved tiles are exactly those that changed after label 20.
        assert!(moved.iter().all(|&t| owner.tile_version(t) > 20));
    }

    #[test]
    fn a_diverged_copy_takes_the_newer_chunk_whole_and_says_which_tiles_changed() {
        let g = grid();
        let mut owner = CoverageMap::new(&g);
        let (p, q) = (Vector2::new(20.0, 20.0), Vector2::new(45.0, 20.0));
        owner.integrate_step(&g, &ACT, &[], p, p, 1.0, 1, 1);
        let mut copy = owner.clone();
        // A tile of the copy written by someone other than the owner (as a corrupt peer
        // would), at an old version, next to one the owner writes later.
        let old = g.index(20, 20) / TILE_CELLS;
        copy.write_tile(old, 1, &[7.0; TILE_CELLS]);
        owner.integrate_step(&g, &ACT, &[], q, q, 1.0, 1, 2);
        let newer: Vec<usize> = owner.tiles_changed_since(1).collect();
        let moved = copy.update_from(&owner);
        assert_eq!(copy, owner);
        assert!(!newer.contains(&old) && newer.iter().all(|t| t / CHUNK_TILES == 0));
        let mut expected = [newer, vec![old]].concat();
        expected.sort_unstable();
        assert_eq!(
            moved, expected,
            "the repaired old tile is listed with the newer ones"
        );
    }

    #[test]
    fn writing_shares_nothing_with_copies() {
        let g = grid();
        let mut owner = CoverageMap::new(&g);
        let p = Vector2::new(50.0, 50.0);
        owner.integrate_step(&g, &ACT, &[], p, p, 1.0, 1, 1);
        let mut copy = CoverageMap::new(&g);
        copy.update_from(&owner);
        owner.integrate_step(&g, &ACT, &[], p, p, 1.0, 1, 2);
        assert!(
            (copy.value(g.index(50, 50)) - 5.0).abs() < 1e-6,
            "copy keeps label 1"
        );
        assert!((owner.value(g.index(50, 50)) - 10.0).abs() < 1e-6);
    }
}
