//! The discretisation of the domain `D_x` into a grid of cells.

use nalgebra::Vector2;

/// Edge length of a square tile, in cells. Maps are stored tile by tile (see [`Grid::index`]),
/// and a tile is the unit in which map versions are tracked and maps are exchanged.
pub const TILE: usize = 8;
/// Cells per tile.
pub const TILE_CELLS: usize = TILE * TILE;

/// The domain `D_x = [0, L_x] × [0, L_y]` cut into `nx × ny` equal cells; a cell stands for
/// its centre point, and the integrals of the paper ((4), (5), (6), (21)) become sums over
/// cells (the cell area cancels in every normalised error).
///
/// Per-cell arrays are laid out tile-major: the cells of one `TILE × TILE` tile are
/// contiguous, so a tile is a slice. Tiles on the upper edges are padded; padding slots
/// belong to no cell and are never visited by the iterators here.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    size: Vector2<f64>,
    nx: usize,
    ny: usize,
    cell: Vector2<f64>,
    tiles_x: usize,
    tiles_y: usize,
}

/// A half-open rectangle of cell coordinates `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct CellRect {
    pub x0: usize,
    pub x1: usize,
    pub y0: usize,
    pub y1: usize,
}

impl CellRect {
    pub fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    /// The smallest rectangle holding both.
    pub fn union(&self, other: &CellRect) -> CellRect {
        if self.is_empty() {
            return *other;
        }
        if other.is_empty() {
            return *self;
        }
        CellRect {
            x0: self.x0.min(other.x0),
            x1: self.x1.max(other.x1),
            y0: self.y0.min(other.y0),
            y1: self.y1.max(other.y1),
        }
    }

    /// Every `(ix, iy)` in the rectangle, row by row.
    pub fn cells(&self) -> impl Iterator<Item = (usize, usize)> + use<> {
        let (x0, x1) = (self.x0, self.x1);
        (self.y0..self.y1).flat_map(move |iy| (x0..x1).map(move |ix| (ix, iy)))
    }
}

/// A set of cells of one tile, one bit per slot: bit `Grid::local_index(ix, iy)` for cell
/// `(ix, iy)`. What changed in a tile is kept this way, so that the work that follows a
/// change visits the changed cells only, without a test per cell of the tile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TileCells(u64);

const _: () = assert!(TILE_CELLS == u64::BITS as usize);

impl TileCells {
    /// No cell.
    pub const NONE: TileCells = TileCells(0);
    /// Every slot of the tile (padding included: intersect with [`Grid::tile_cells`]).
    pub const ALL: TileCells = TileCells(u64::MAX);

    /// The cells of `clip`, a rectangle inside one tile.
    pub fn of_rect(clip: &CellRect) -> TileCells {
        if clip.is_empty() {
            return TileCells::NONE;
        }
        let width = clip.x1 - clip.x0;
        debug_assert!(clip.x0 % TILE + width <= TILE && clip.y1 - clip.y0 <= TILE);
        let row = ((1u64 << width) - 1) << (clip.x0 % TILE);
        let mut bits = 0;
        for iy in clip.y0..clip.y1 {
            bits |= row << ((iy % TILE) * TILE);
        }
        TileCells(bits)
    }

    /// Adds the cell of local index `local`.
    #[inline]
    pub fn insert(&mut self, local: usize) {
        self.0 |= 1 << local;
    }

    /// The slots where two tiles' values differ (`NaN` differs from everything).
    #[inline]
    pub fn differing(a: &[f32; TILE_CELLS], b: &[f32; TILE_CELLS]) -> TileCells {
        // Eight lanes at a time, so that the comparison vectorizes (a mask per eight).
        let mut bits = 0u64;
        for (k, (xs, ys)) in a.chunks_exact(8).zip(b.chunks_exact(8)).enumerate() {
            let mut byte = 0u64;
            for (j, (x, y)) in xs.iter().zip(ys).enumerate() {
                byte |= u64::from(x != y) << j;
            }
            bits |= byte << (8 * k);
        }
        TileCells(bits)
    }

    /// Whether the cell of local index `local` is in the set.
    #[inline]
    pub fn contains(self, local: usize) -> bool {
        self.0 >> local & 1 == 1
    }

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The cells in either set.
    pub fn union(self, other: TileCells) -> TileCells {
        TileCells(self.0 | other.0)
    }

    /// The cells in both sets.
    pub fn intersection(self, other: TileCells) -> TileCells {
        TileCells(self.0 & other.0)
    }

    /// The local indices of the cells, in increasing order (row by row within the tile).
    #[inline]
    pub fn locals(self) -> impl Iterator<Item = usize> {
        let mut bits = self.0;
        std::iter::from_fn(move || {
            (bits != 0).then(|| {
                let local = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                local
            })
        })
    }
}

/// Cells of the grid listed tile by tile, each tile once: what one write changed (e.g.
/// [`crate::CoverageMap::integrate_step`]) and what must follow it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CellSet {
    tiles: Vec<(usize, TileCells)>,
}

impl CellSet {
    /// No cell yet, with room for `tiles` tiles.
    pub fn with_capacity(tiles: usize) -> CellSet {
        CellSet {
            tiles: Vec::with_capacity(tiles),
        }
    }

    /// Every cell of the tiles `tiles` (listed once each).
    pub fn whole_tiles(grid: &Grid, tiles: impl IntoIterator<Item = usize>) -> CellSet {
        CellSet {
            tiles: tiles.into_iter().map(|t| (t, grid.tile_cells(t))).collect(),
        }
    }

    /// Adds tile `t`'s cells `cells`; a tile may be pushed only once.
    pub fn push(&mut self, t: usize, cells: TileCells) {
        debug_assert!(self.tiles.iter().all(|(u, _)| *u != t), "tile {t} twice");
        if !cells.is_empty() {
            self.tiles.push((t, cells));
        }
    }

    /// The tiles, each with its cells.
    pub fn tiles(&self) -> &[(usize, TileCells)] {
        &self.tiles
    }

    pub fn is_empty(&self) -> bool {
        self.tiles.is_empty()
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.tiles
            .iter()
            .map(|(_, c)| c.0.count_ones() as usize)
            .sum()
    }
}

impl Grid {
    /// A grid over `[0, size.x] × [0, size.y]` whose cells are at most `resolution` wide
    /// (the cell count per axis is rounded up so that cells tile the domain exactly).
    pub fn new(size: Vector2<f64>, resolution: f64) -> Grid {
        let count = |l: f64| ((l / resolution) - 1e-9).ceil().max(1.0) as usize;
        let (nx, ny) = (count(size.x), count(size.y));
        Grid {
            size,
            nx,
            ny,
            cell: Vector2::new(size.x / nx as f64, size.y / ny as f64),
            tiles_x: nx.div_ceil(TILE),
            tiles_y: ny.div_ceil(TILE),
        }
    }

    pub fn size(&self) -> Vector2<f64> {
        self.size
    }
    pub fn nx(&self) -> usize {
        self.nx
    }
    pub fn ny(&self) -> usize {
        self.ny
    }
    /// Number of cells in the domain (padding excluded).
    pub fn cell_count(&self) -> usize {
        self.nx * self.ny
    }
    /// Length of per-cell arrays (padding included).
    pub fn storage_len(&self) -> usize {
        self.tile_count() * TILE_CELLS
    }
    pub fn tile_count(&self) -> usize {
        self.tiles_x * self.tiles_y
    }
    /// Width and height of one cell.
    pub fn cell_size(&self) -> Vector2<f64> {
        self.cell
    }

    /// Storage index of cell `(ix, iy)` (tile-major).
    #[inline]
    pub fn index(&self, ix: usize, iy: usize) -> usize {
        let tile = (iy / TILE) * self.tiles_x + ix / TILE;
        tile * TILE_CELLS + (iy % TILE) * TILE + ix % TILE
    }

    /// The centre point of cell `(ix, iy)`.
    #[inline]
    pub fn centre(&self, ix: usize, iy: usize) -> Vector2<f64> {
        Vector2::new(
            (ix as f64 + 0.5) * self.cell.x,
            (iy as f64 + 0.5) * self.cell.y,
        )
    }

    /// The cell holding point `p` (clamped to the grid).
    pub fn cell_at(&self, p: Vector2<f64>) -> (usize, usize) {
        let clamp = |v: f64, n: usize| (v.max(0.0) as usize).min(n - 1);
        (
            clamp(p.x / self.cell.x, self.nx),
            clamp(p.y / self.cell.y, self.ny),
        )
    }

    /// The cells of tile `t`, as a rectangle of cell coordinates (clipped to the grid).
    pub fn tile_rect(&self, t: usize) -> CellRect {
        let (tx, ty) = (t % self.tiles_x, t / self.tiles_x);
        CellRect {
            x0: tx * TILE,
            x1: ((tx + 1) * TILE).min(self.nx),
            y0: ty * TILE,
            y1: ((ty + 1) * TILE).min(self.ny),
        }
    }

    /// The cells of tile `t` that are cells of the grid (not padding).
    pub fn tile_cells(&self, t: usize) -> TileCells {
        TileCells::of_rect(&self.tile_rect(t))
    }

    /// Cell `(ix, iy)` of the tile whose first cell is `(x0, y0)`, from its local index.
    #[inline]
    pub fn cell_of_local(x0: usize, y0: usize, local: usize) -> (usize, usize) {
        (x0 + local % TILE, y0 + local / TILE)
    }

    /// The tiles that a rectangle of cells touches.
    pub fn tiles_of(&self, rect: &CellRect) -> impl Iterator<Item = usize> + use<> {
        let tiles_x = self.tiles_x;
        let (tx0, tx1) = (rect.x0 / TILE, rect.x1.div_ceil(TILE));
        let (ty0, ty1) = (rect.y0 / TILE, rect.y1.div_ceil(TILE));
        let empty = rect.is_empty();
        (ty0..ty1)
            .flat_map(move |ty| (tx0..tx1).map(move |tx| ty * tiles_x + tx))
            .filter(move |_| !empty)
    }

    /// The tiles a rectangle touches, each with the part of the rectangle inside it.
    pub fn tile_clips(&self, rect: &CellRect) -> impl Iterator<Item = (usize, CellRect)> + '_ {
        let rect = *rect;
        self.tiles_of(&rect).map(move |t| {
            let tr = self.tile_rect(t);
            let clip = CellRect {
                x0: tr.x0.max(rect.x0),
                x1: tr.x1.min(rect.x1),
                y0: tr.y0.max(rect.y0),
                y1: tr.y1.min(rect.y1),
            };
            (t, clip)
        })
    }

    /// Index of cell `(ix, iy)` inside its tile.
    #[inline]
    pub fn local_index(ix: usize, iy: usize) -> usize {
        ((iy % TILE) * TILE + ix % TILE) & (TILE_CELLS - 1)
    }

    /// All cells of the grid.
    pub fn all(&self) -> CellRect {
        CellRect {
            x0: 0,
            x1: self.nx,
            y0: 0,
            y1: self.ny,
        }
    }

    /// The cells whose centres lie in the axis-aligned box `[lo, hi)`.
    pub fn rect_between(&self, lo: Vector2<f64>, hi: Vector2<f64>) -> CellRect {
        // Centre of cell i is (i + 0.5) w, so lo <= centre < hi <=> i in [ceil(lo/w - 0.5), ceil(hi/w - 0.5)).
        let first = |v: f64, w: f64, n: usize| ((v / w - 0.5).ceil().max(0.0) as usize).min(n);
        CellRect {
            x0: first(lo.x, self.cell.x, self.nx),
            x1: first(hi.x, self.cell.x, self.nx),
            y0: first(lo.y, self.cell.y, self.ny),
            y1: first(hi.y, self.cell.y, self.ny),
        }
    }

    /// A rectangle that holds every cell whose centre is within `radius` of the segment
    /// `a → b` (its bounding box grown by `radius`).
    pub fn rect_around_segment(&self, a: Vector2<f64>, b: Vector2<f64>, radius: f64) -> CellRect {
        let lo = a.inf(&b).add_scalar(-radius);
        let hi = b.sup(&a).add_scalar(radius);
        // `rect_between` is half-open; nudge the upper bound so a centre exactly on it counts.
        self.rect_between(lo, hi.add_scalar(1e-9))
    }

    /// Cells whose centre is within `radius` of `p` (`||x - p|| <= radius`): `(index, centre)`.
    pub fn disc(
        &self,
        p: Vector2<f64>,
        radius: f64,
    ) -> impl Iterator<Item = (usize, Vector2<f64>)> + '_ {
        let r2 = radius * radius;
        self.rect_around_segment(p, p, radius)
            .cells()
            .filter_map(move |(ix, iy)| {
                let c = self.centre(ix, iy);
                ((c - p).norm_squared() <= r2).then(|| (self.index(ix, iy), c))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_cells_of_a_rect_are_its_cells_in_local_order() {
        let g = Grid::new(Vector2::new(21.0, 13.0), 1.0);
        for t in 0..g.tile_count() {
            let tr = g.tile_rect(t);
            for (x0, x1, y0, y1) in [(0, 8, 0, 8), (1, 4, 2, 7), (3, 4, 5, 6), (2, 2, 0, 8)] {
                let clip = CellRect {
                    x0: (tr.x0 + x0).min(tr.x1),
                    x1: (tr.x0 + x1).min(tr.x1),
                    y0: (tr.y0 + y0).min(tr.y1),
                    y1: (tr.y0 + y1).min(tr.y1),
                };
                let want: Vec<usize> = clip
                    .cells()
                    .map(|(ix, iy)| Grid::local_index(ix, iy))
                    .collect();
                let got: Vec<usize> = TileCells::of_rect(&clip).locals().collect();
                assert_eq!(got, want, "tile {t}, clip {clip:?}");
                for &local in &got {
                    let (ix, iy) = Grid::cell_of_local(tr.x0, tr.y0, local);
                    assert_eq!(g.index(ix, iy), t * TILE_CELLS + local);
                }
            }
        }
        // A tile on the upper edges holds padding: its cells are the grid's only.
        let last = g.tile_count() - 1;
        assert_eq!(g.tile_cells(last).locals().count(), 5 * 5);
        assert_eq!(
            TileCells::ALL.intersection(g.tile_cells(last)),
            g.tile_cells(last)
        );
    }

    #[test]
    fn differing_slots_are_exactly_those_that_differ() {
        let a = [1.0f32; TILE_CELLS];
        let mut b = a;
        b[0] = 2.0;
        b[37] = f32::NAN;
        b[63] = 0.5;
        let mut set = TileCells::NONE;
        for k in [0, 37, 63] {
            set.insert(k);
        }
        assert_eq!(TileCells::differing(&a, &b), set);
        assert!(TileCells::differing(&a, &a).is_empty());
        assert!(set.contains(37) && !set.contains(36));
    }

    #[test]
    fn indices_are_a_bijection_onto_storage_without_padding() {
        let g = Grid::new(Vector2::new(40.0, 23.0), 1.0);
        assert_eq!((g.nx(), g.ny()), (40, 23));
        let mut seen = vec![false; g.storage_len()];
        for (ix, iy) in g.all().cells() {
            let i = g.index(ix, iy);
            assert!(!seen[i]);
            seen[i] = true;
        }
        assert_eq!(seen.iter().filter(|s| **s).count(), g.cell_count());
        let from_tiles: usize = (0..g.tile_count())
            .map(|t| {
                let r = g.tile_rect(t);
                r.cells()
                    .filter(|(ix, iy)| g.index(*ix, *iy) / TILE_CELLS == t)
                    .count()
            })
            .sum();
        assert_eq!(
            from_tiles,
            g.cell_count(),
            "every tile's cells map into that tile"
        );
    }

    #[test]
    fn cell_iteration_is_row_by_row_and_handles_empty_rects() {
        let r = CellRect {
            x0: 2,
            x1: 4,
            y0: 5,
            y1: 7,
        };
        assert_eq!(
            r.cells().collect::<Vec<_>>(),
            vec![(2, 5), (3, 5), (2, 6), (3, 6)]
        );
        assert_eq!(
            CellRect {
                x0: 3,
                x1: 3,
                y0: 0,
                y1: 9
            }
            .cells()
            .count(),
            0
        );
        assert_eq!(
            CellRect {
                x0: 0,
                x1: 3,
                y0: 4,
                y1: 4
            }
            .cells()
            .count(),
            0
        );
        let g = Grid::new(Vector2::new(20.0, 20.0), 1.0);
        let clipped: usize = g.tile_clips(&r).map(|(_, c)| c.cells().count()).sum();
        assert_eq!(clipped, 4, "tile clips partition a rectangle");
    }

    #[test]
    fn cells_tile_the_domain_exactly() {
        let g = Grid::new(Vector2::new(10.0, 5.0), 0.3);
        assert_eq!((g.nx(), g.ny()), (34, 17));
        assert!((g.cell_size().x * 34.0 - 10.0).abs() < 1e-12);
        assert!((g.centre(33, 16).y - (5.0 - g.cell_size().y / 2.0)).abs() < 1e-12);
    }

    #[test]
    fn disc_holds_exactly_the_cells_within_the_radius() {
        let g = Grid::new(Vector2::new(30.0, 30.0), 1.0);
        let p = Vector2::new(3.2, 14.7);
        let from_disc: Vec<usize> = {
            let mut v: Vec<_> = g.disc(p, 5.0).map(|(i, _)| i).collect();
            v.sort();
            v
        };
        let mut brute: Vec<usize> = g
            .all()
            .cells()
            .filter(|(ix, iy)| (g.centre(*ix, *iy) - p).norm() <= 5.0)
            .map(|(ix, iy)| g.index(ix, iy))
            .collect();
        brute.sort();
        assert_eq!(from_disc, brute);
    }

    #[test]
    fn rect_between_takes_centres_in_the_half_open_box() {
        let g = Grid::new(Vector2::new(8.0, 8.0), 1.0);
        let r = g.rect_between(Vector2::new(0.0, 2.5), Vector2::new(4.0, 3.6));
        assert_eq!(
            r,
            CellRect {
                x0: 0,
                x1: 4,
                y0: 2,
                y1: 4
            }
        );
    }
}
