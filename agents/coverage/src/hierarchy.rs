//! The hierarchical grid decomposition of Section III, eq. (20).

use nalgebra::Vector2;

use crate::grid::{CellRect, Grid};

/// A cell `ψ_jl` of the hierarchical grid: level `j ∈ 1..=J` splits each axis into `2^j`
/// equal parts, and `(ix, iy)` places the cell among them. Among walls a cell whose free
/// points fall apart in pieces that do not touch inside it (a wall runs across it) is as
/// many cells, one per piece, told apart by `part` (0 in the open square).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellId {
    pub level: u8,
    pub ix: u32,
    pub iy: u32,
    pub part: u16,
}

/// Per square of a level along one axis, its grid cells' `(first, end)` indices.
type Ranges = Vec<(usize, usize)>;

/// Largest number of levels accepted: `(2^n)^J` cells at the last level must stay countable.
pub const MAX_LEVELS: u8 = 10;

/// The `J`-level quadtree over a rectangular domain (`n = 2`, so each square has `2^n = 4`
/// children), with the mapping from grid cells to the cells of every level.
#[derive(Clone, Debug, PartialEq)]
pub struct HierarchicalGrid {
    size: Vector2<f64>,
    levels: u8,
    /// For every storage index of the [`Grid`]: its last-level cell's index, or `u32::MAX`
    /// on padding slots (the cells above are reached through `parent`: one table of the
    /// grid's size, not one per level, which on 800 x 800 was 15 MB in every agent).
    leaf_of: Vec<u32>,
    /// `[level - 1]`: the cells of the level, ordered by square (row-major) then part, so
    /// that in the open square a cell's index is its square's linear index.
    cells: Vec<Vec<CellId>>,
    /// `[level - 1][square]`: the index of the square's first part.
    first_part: Vec<Vec<u32>>,
    /// `[level - 1][cell]`: its children at the next level, in the order of the squares
    /// of Fig. 1 (then by part); empty at the last level.
    children: Vec<Vec<Vec<CellId>>>,
    /// `[level - 1][cell]`: its parent's index at the level above (level 1: 0).
    parent: Vec<Vec<u32>>,
    /// `[level - 1][cell]`: the last-level cells inside it, in index order.
    leaves: Vec<Vec<Vec<u32>>>,
}

/// Number of levels `J` of eq. (20): the first `j` at which the diagonal of a level-`j`
/// cell, `D_j = sqrt(Σ_i (L_i / 2^j)²)`, is smaller than `2R`, so that from any cell's
/// centroid a robot reaches every point of the cell. At least 1, at most [`MAX_LEVELS`].
pub fn levels_for(size: Vector2<f64>, range: f64) -> u8 {
    let mut j = 1u8;
    while j < MAX_LEVELS && diagonal_at(size, j) >= 2.0 * range {
        j += 1;
    }
    j
}

/// `D_j` of eq. (20).
pub fn diagonal_at(size: Vector2<f64>, level: u8) -> f64 {
    let split = f64::from(1u32 << level);
    ((size.x / split).powi(2) + (size.y / split).powi(2)).sqrt()
}

impl CellId {
    /// Squares per axis at this cell's level.
    fn side(&self) -> u32 {
        1 << self.level
    }

    /// Linear index of its square among the squares of its level.
    pub fn square(&self) -> usize {
        (self.iy * self.side() + self.ix) as usize
    }
}

impl HierarchicalGrid {
    /// The decomposition of `grid`'s domain into `levels` levels, one cell per square.
    ///
    /// Every square is one piece; where the squares' grid cells nest (each square holds
    /// some, no two share one, each lies in its parent's: the usual case, see
    /// `squares_nest`) the tree follows from the squares alone and the
    /// grid cells are visited once, for the last level's table, not once per level as
    /// [`HierarchicalGrid::among`] must (every agent process builds it: at 400 x 400 a
    /// quarter of an agent's start before the ticks). The same as `among` with every cell
    /// free (tested).
    pub fn new(grid: &Grid, levels: u8) -> HierarchicalGrid {
        let levels = levels.clamp(1, MAX_LEVELS);
        let mut h = HierarchicalGrid::empty(grid, levels);
        if !h.squares_nest(grid) {
            return HierarchicalGrid::among(grid, levels, |_| true);
        }
        for level in 1..=levels {
            let side = 1u32 << level;
            h.cells.push(
                (0..side * side)
                    .map(|square| CellId {
                        level,
                        ix: square % side,
                        iy: square / side,
                        part: 0,
                    })
                    .collect(),
            );
            h.first_part.push((0..side * side).collect());
        }
        for level in 1..=levels {
            let l = level as usize - 1;
            let mut parent = vec![0u32; h.cells[l].len()];
            if level > 1 {
                let parent_side = 1u32 << (level - 1);
                // Every square holds grid cells (`squares_nest`), inside its parent's.
                for (k, cell) in h.cells[l].iter().enumerate() {
                    parent[k] = (cell.iy / 2) * parent_side + cell.ix / 2;
                }
            }
            h.parent.push(parent);
        }
        let mut leaf_of = vec![u32::MAX; grid.storage_len()];
        for (k, cell) in h.cells[levels as usize - 1].iter().enumerate() {
            for (x, y) in h.square_cells(grid, levels, cell.ix, cell.iy).cells() {
                leaf_of[grid.index(x, y)] = k as u32;
            }
        }
        h.link();
        h.leaf_of = leaf_of;
        h
    }

    /// Whether at every level each square's grid cells (those whose centres lie in it)
    /// are some, shared with no other square, and inside its parent square's: each axis
    /// on its own, since a square's cells are a rectangle of a column range and a row
    /// range. Squares smaller than a grid cell, or bounds that rounding puts on both sides
    /// of a cell's centre, fail it.
    fn squares_nest(&self, grid: &Grid) -> bool {
        // The columns and the rows of the level above: `(first, end)` per square.
        let mut above: Option<(Ranges, Ranges)> = None;
        for level in 1..=self.levels {
            let side = 1u32 << level;
            let columns: Ranges = (0..side)
                .map(|ix| {
                    let r = self.square_cells(grid, level, ix, 0);
                    (r.x0, r.x1)
                })
                .collect();
            let rows: Ranges = (0..side)
                .map(|iy| {
                    let r = self.square_cells(grid, level, 0, iy);
                    (r.y0, r.y1)
                })
                .collect();
            for (ranges, parents) in [
                (&columns, above.as_ref().map(|a| &a.0)),
                (&rows, above.as_ref().map(|a| &a.1)),
            ] {
                let apart = ranges.iter().all(|&(a, b)| a < b)
                    && ranges.windows(2).all(|w| w[0].1 <= w[1].0);
                let inside = parents.is_none_or(|p| {
                    ranges
                        .iter()
                        .enumerate()
                        .all(|(k, &(a, b))| p[k / 2].0 <= a && b <= p[k / 2].1)
                });
                if !(apart && inside) {
                    return false;
                }
            }
            above = Some((columns, rows));
        }
        true
    }

    /// No level yet.
    fn empty(grid: &Grid, levels: u8) -> HierarchicalGrid {
        HierarchicalGrid {
            size: grid.size(),
            levels,
            leaf_of: Vec::new(),
            cells: Vec::new(),
            first_part: Vec::new(),
            children: Vec::new(),
            parent: Vec::new(),
            leaves: Vec::new(),
        }
    }

    /// The decomposition among walls: every square is cut into the pieces of its free grid
    /// cells (`free(index)`) that touch (side by side) inside it; the grid cells that are
    /// not free go with the square's first piece (they are covered from the start and
    /// weigh nothing, so where they go changes no count or error).
    pub fn among(grid: &Grid, levels: u8, free: impl Fn(usize) -> bool) -> HierarchicalGrid {
        HierarchicalGrid::build(grid, levels, free)
    }

    fn build(grid: &Grid, levels: u8, free: impl Fn(usize) -> bool) -> HierarchicalGrid {
        let levels = levels.clamp(1, MAX_LEVELS);
        // Each level's cell of every slot while the tree is built; the last level's kept.
        let mut cell_of = vec![vec![u32::MAX; grid.storage_len()]; levels as usize];
        let mut h = HierarchicalGrid::empty(grid, levels);
        for level in 1..=levels {
            let side = 1u32 << level;
            let mut cells = Vec::new();
            let mut first = Vec::new();
            for square in 0..side * side {
                let (ix, iy) = (square % side, square / side);
                first.push(cells.len() as u32);
                let rect = h.square_cells(grid, level, ix, iy);
                // A square whose cells are all free (every square of an open domain) is one
                // piece: no fill, no list of its cells (every agent process of a swarm
                // builds the hierarchy; on 800 x 800 this was a sixth of the domain's build).
                if rect.cells().all(|(x, y)| free(grid.index(x, y))) {
                    let k = cells.len() as u32;
                    for (x, y) in rect.cells() {
                        cell_of[level as usize - 1][grid.index(x, y)] = k;
                    }
                    cells.push(CellId {
                        level,
                        ix,
                        iy,
                        part: 0,
                    });
                    continue;
                }
                let parts = pieces(grid, &rect, &free);
                for (part, members) in parts.iter().enumerate() {
                    for &i in members {
                        cell_of[level as usize - 1][i] = cells.len() as u32;
                    }
                    cells.push(CellId {
                        level,
                        ix,
                        iy,
                        part: part as u16,
                    });
                }
            }
            h.cells.push(cells);
            h.first_part.push(first);
        }
        // Parents and children: a piece lies inside one piece of its parent square (its
        // cells touch inside the child square, so inside the parent too).
        for level in 1..=levels {
            let l = level as usize - 1;
            let mut parent = vec![0u32; h.cells[l].len()];
            if level > 1 {
                for (k, cell) in h.cells[l].iter().enumerate() {
                    // A free member decides (the walled ones join any first piece).
                    let rect = h.square_cells(grid, level, cell.ix, cell.iy);
                    let members = || {
                        rect.cells()
                            .map(|(x, y)| grid.index(x, y))
                            .filter(|&i| cell_of[l][i] == k as u32)
                    };
                    let mine = members().find(|&i| free(i)).or_else(|| members().next());
                    parent[k] = mine.map_or(0, |i| cell_of[l - 1][i]);
                }
            }
            h.parent.push(parent);
        }
        h.link();
        h.leaf_of = cell_of.pop().unwrap_or_default();
        h
    }

    /// Children and leaves from the cells and parents of every level.
    fn link(&mut self) {
        let h = self;
        let levels = h.levels;
        for level in 1..=levels {
            let l = level as usize - 1;
            let mut children = vec![Vec::new(); h.cells[l].len()];
            if level < levels {
                // In the order of the squares of Fig. 1, then by part.
                for (k, cell) in h.cells[l].iter().enumerate() {
                    let (x, y) = (cell.ix * 2, cell.iy * 2);
                    for (cx, cy) in [(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)] {
                        let side = 1u32 << (level + 1);
                        let s = (cy * side + cx) as usize;
                        for c in h.parts(l + 1, s) {
                            if h.parent[l + 1][c] == k as u32 {
                                children[k].push(h.cells[l + 1][c]);
                            }
                        }
                    }
                }
            }
            h.children.push(children);
        }
        let last = levels as usize - 1;
        let mut leaves: Vec<Vec<Vec<u32>>> =
            h.cells.iter().map(|c| vec![Vec::new(); c.len()]).collect();
        for leaf in 0..h.cells[last].len() {
            let mut k = leaf;
            for l in (0..=last).rev() {
                leaves[l][k].push(leaf as u32);
                k = h.parent[l][k] as usize;
            }
        }
        h.leaves = leaves;
    }

    /// The grid cells whose centres lie in square `(ix, iy)` of `level`.
    fn square_cells(&self, grid: &Grid, level: u8, ix: u32, iy: u32) -> CellRect {
        self.grid_cells(
            grid,
            CellId {
                level,
                ix,
                iy,
                part: 0,
            },
        )
    }

    /// `J`, the number of levels.
    pub fn levels(&self) -> u8 {
        self.levels
    }

    /// The cells of level 1.
    pub fn top_cells(&self) -> &[CellId] {
        &self.cells[0]
    }

    /// A cell's children at the next level (Fig. 1): the pieces of its four sub-squares
    /// that lie in it. Empty at the last level.
    pub fn children(&self, cell: CellId) -> &[CellId] {
        self.index(cell)
            .map_or(&[], |k| &self.children[cell.level as usize - 1][k])
    }

    /// The ancestor of `cell` at `level` (itself when `level` is its own).
    pub fn ancestor(&self, cell: CellId, level: u8) -> CellId {
        let k = self.ancestor_index(self.index(cell).unwrap_or(0), cell.level, level);
        self.cells[level as usize - 1][k]
    }

    /// The index at `to` of the ancestor of the cell of index `k` at level `from` (`to` at
    /// most `from`): up the parents one level at a time.
    #[inline]
    fn ancestor_index(&self, mut k: usize, from: u8, to: u8) -> usize {
        for l in (to..from).rev() {
            k = self.parent[l as usize][k] as usize;
        }
        k
    }

    /// All cells of `level`, `Ψ_j`, in index order.
    pub fn cells_at(&self, level: u8) -> &[CellId] {
        &self.cells[level as usize - 1]
    }

    /// Number of cells at `level`: `(2^n)^j` in the open square.
    pub fn count_at(&self, level: u8) -> usize {
        self.cells[level as usize - 1].len()
    }

    /// The index of `cell` among the cells of its level (`None` if there is no such cell,
    /// e.g. one read from a hostile message).
    pub fn index(&self, cell: CellId) -> Option<usize> {
        if cell.level == 0
            || cell.level > self.levels
            || cell.ix >= cell.side()
            || cell.iy >= cell.side()
        {
            return None;
        }
        let l = cell.level as usize - 1;
        let square = cell.square();
        let parts = self.parts(l, square);
        let k = parts.start + usize::from(cell.part);
        parts.contains(&k).then_some(k)
    }

    /// The indices of the pieces of square `square` at level `l + 1`.
    fn parts(&self, l: usize, square: usize) -> std::ops::Range<usize> {
        let first = self.first_part[l][square] as usize;
        let end = self.first_part[l]
            .get(square + 1)
            .map_or(self.cells[l].len(), |&n| n as usize);
        first..end
    }

    /// The last-level cells inside `cell`, as indices, in index order.
    pub fn leaves_of(&self, cell: CellId) -> &[u32] {
        self.index(cell)
            .map_or(&[], |k| &self.leaves[cell.level as usize - 1][k])
    }

    /// The lower and upper corner of a cell's square in domain coordinates.
    pub fn bounds(&self, cell: CellId) -> (Vector2<f64>, Vector2<f64>) {
        let side = f64::from(cell.side());
        let w = Vector2::new(self.size.x / side, self.size.y / side);
        let lo = Vector2::new(f64::from(cell.ix) * w.x, f64::from(cell.iy) * w.y);
        (lo, lo + w)
    }

    /// The geometric centre of a cell's square.
    pub fn centre(&self, cell: CellId) -> Vector2<f64> {
        let (lo, hi) = self.bounds(cell);
        (lo + hi) / 2.0
    }

    /// The grid cells whose centres lie in a cell's square (a piece among walls holds
    /// some of them).
    pub fn grid_cells(&self, grid: &Grid, cell: CellId) -> CellRect {
        let (lo, hi) = self.bounds(cell);
        grid.rect_between(lo, hi)
    }

    /// The grid cells of `cell` itself, in row order, as `(ix, iy, storage index)`: those
    /// of its square ([`HierarchicalGrid::grid_cells`]) that it holds, among walls its
    /// piece's (with the wall cells its square's first piece holds); none if there is no
    /// such cell.
    pub fn cells_in<'a>(
        &'a self,
        grid: &'a Grid,
        cell: CellId,
    ) -> impl Iterator<Item = (usize, usize, usize)> + 'a {
        let k = self.index(cell);
        let rect = match k {
            Some(_) => self.grid_cells(grid, cell),
            None => CellRect::default(),
        };
        rect.cells().filter_map(move |(ix, iy)| {
            let i = grid.index(ix, iy);
            (Some(self.cell_of(i, cell.level)) == k).then_some((ix, iy, i))
        })
    }

    /// Index at `level` of the cell holding grid storage index `index` (`u32::MAX` on a
    /// padding slot): its last-level cell's, then its ancestors' up to `level`.
    #[inline]
    pub fn cell_of(&self, index: usize, level: u8) -> usize {
        match self.leaf_of[index] {
            u32::MAX => u32::MAX as usize,
            leaf => self.ancestor_index(leaf as usize, self.levels, level),
        }
    }

    /// Index at `level - 1` of the parent of the cell of index `k` at `level` (> 1).
    #[inline]
    pub fn parent_of(&self, level: u8, k: usize) -> usize {
        self.parent[level as usize - 1][k] as usize
    }
}

/// The pieces of the free grid cells of `rect` that touch side by side, in the order of
/// their first cell (row by row): each a list of storage indices; the cells that are not
/// free join the first piece (or make the only one when none is free).
fn pieces(grid: &Grid, rect: &CellRect, free: &impl Fn(usize) -> bool) -> Vec<Vec<usize>> {
    let width = rect.x1 - rect.x0;
    let local = |x: usize, y: usize| (y - rect.y0) * width + (x - rect.x0);
    let mut label = vec![u32::MAX; width * (rect.y1 - rect.y0)];
    let mut parts: Vec<Vec<usize>> = Vec::new();
    let mut walled = Vec::new();
    for (x, y) in rect.cells() {
        let i = grid.index(x, y);
        if !free(i) {
            walled.push(i);
            continue;
        }
        if label[local(x, y)] != u32::MAX {
            continue;
        }
        let id = parts.len() as u32;
        let mut members = Vec::new();
        let mut stack = vec![(x, y)];
        label[local(x, y)] = id;
        while let Some((cx, cy)) = stack.pop() {
            members.push(grid.index(cx, cy));
            let mut visit = |nx: usize, ny: usize| {
                if label[local(nx, ny)] == u32::MAX && free(grid.index(nx, ny)) {
                    label[local(nx, ny)] = id;
                    stack.push((nx, ny));
                }
            };
            if cx > rect.x0 {
                visit(cx - 1, cy);
            }
            if cx + 1 < rect.x1 {
                visit(cx + 1, cy);
            }
            if cy > rect.y0 {
                visit(cx, cy - 1);
            }
            if cy + 1 < rect.y1 {
                visit(cx, cy + 1);
            }
        }
        parts.push(members);
    }
    match parts.first_mut() {
        Some(first) => first.extend(walled),
        None => parts.push(walled),
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_follow_eq_20() {
        // Paper: 100 × 100, R = 10. D_1 = 70.7, D_2 = 35.4, D_3 = 17.7 < 20.
        let s = Vector2::new(100.0, 100.0);
        assert_eq!(levels_for(s, 10.0), 3);
        assert!(diagonal_at(s, 3) < 20.0 && diagonal_at(s, 2) >= 20.0);
        assert_eq!(levels_for(s, 5.0), 4);
        assert_eq!(levels_for(s, 1000.0), 1, "at least one division");
        assert_eq!(levels_for(s, 1e-9), MAX_LEVELS);
        assert_eq!(levels_for(Vector2::new(200.0, 50.0), 10.0), 4);
    }

    #[test]
    fn the_open_tree_is_the_tree_among_walls_with_every_cell_free() {
        // Squares of many cells, squares of a cell or none (more levels than cells), and
        // sizes that the resolution does not divide.
        for (size, resolution) in [
            ((100.0, 100.0), 1.0),
            ((100.0, 60.0), 1.0),
            ((95.0, 95.0), 1.0),
            ((37.5, 61.3), 0.7),
            ((3.0, 5.0), 1.0),
            ((400.0, 400.0), 1.0),
        ] {
            let grid = Grid::new(Vector2::new(size.0, size.1), resolution);
            for levels in 1..=MAX_LEVELS.min(7) {
                assert_eq!(
                    HierarchicalGrid::new(&grid, levels),
                    HierarchicalGrid::among(&grid, levels, |_| true),
                    "{size:?} at {resolution}, {levels} levels"
                );
            }
        }
        let grid = Grid::new(Vector2::new(3.0, 2.0), 1.0);
        assert_eq!(
            HierarchicalGrid::new(&grid, MAX_LEVELS),
            HierarchicalGrid::among(&grid, MAX_LEVELS, |_| true)
        );
    }

    #[test]
    fn every_grid_cell_belongs_to_one_cell_per_level_and_nesting_holds() {
        let grid = Grid::new(Vector2::new(100.0, 60.0), 1.0);
        let h = HierarchicalGrid::new(&grid, 3);
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            let leaf_linear = h.cell_of(i, 3);
            let leaf = h.cells_at(3)[leaf_linear];
            assert_eq!(
                leaf.square(),
                leaf_linear,
                "open square: one cell per square"
            );
            let (lo, hi) = h.bounds(leaf);
            let c = grid.centre(ix, iy);
            assert!(c.x >= lo.x && c.x < hi.x && c.y >= lo.y && c.y < hi.y);
            for level in 1..3 {
                assert_eq!(h.cell_of(i, level), h.ancestor(leaf, level).square());
            }
        }
    }

    #[test]
    fn children_partition_their_parent() {
        let grid = Grid::new(Vector2::new(100.0, 100.0), 1.0);
        let h = HierarchicalGrid::new(&grid, 3);
        let parent = CellId {
            level: 1,
            ix: 1,
            iy: 0,
            part: 0,
        };
        let children = h.children(parent);
        assert_eq!(
            children.iter().map(|c| (c.ix, c.iy)).collect::<Vec<_>>(),
            vec![(2, 0), (3, 0), (2, 1), (3, 1)],
            "in the order of Fig. 1"
        );
        let total: usize = children
            .iter()
            .map(|c| {
                assert_eq!(h.ancestor(*c, 1), parent);
                let r = h.grid_cells(&grid, *c);
                (r.x1 - r.x0) * (r.y1 - r.y0)
            })
            .sum();
        let r = h.grid_cells(&grid, parent);
        assert_eq!(total, (r.x1 - r.x0) * (r.y1 - r.y0));
        assert_eq!(h.centre(parent), Vector2::new(75.0, 25.0));
    }

    #[test]
    fn a_wall_across_a_square_makes_two_cells_and_the_tree_follows_it() {
        // 40 x 40, two levels; a wall x in [4, 6] from y = 0 to 20 cuts square (0, 0)
        // of level 1 (20 x 20) in two pieces, and squares (0, 0), (0, 1) of level 2 too.
        let grid = Grid::new(Vector2::new(40.0, 40.0), 1.0);
        let free = |i: usize| {
            let c = (0..grid.ny())
                .flat_map(|y| (0..grid.nx()).map(move |x| (x, y)))
                .find(|&(x, y)| grid.index(x, y) == i)
                .map(|(x, y)| grid.centre(x, y))
                .unwrap();
            !(c.x > 4.0 && c.x < 6.0 && c.y < 20.0)
        };
        let h = HierarchicalGrid::among(&grid, 2, free);
        assert_eq!(h.count_at(1), 5, "square (0, 0) is two cells");
        assert_eq!(h.count_at(2), 18);
        let left = CellId {
            level: 1,
            ix: 0,
            iy: 0,
            part: 0,
        };
        let right = CellId { part: 1, ..left };
        // The left piece's children: the left pieces of the two level-2 squares the wall
        // cuts; the right piece's: their right pieces and the two squares beside them.
        let kids: Vec<_> = h
            .children(left)
            .iter()
            .map(|c| (c.ix, c.iy, c.part))
            .collect();
        assert_eq!(kids, vec![(0, 0, 0), (0, 1, 0)]);
        let kids: Vec<_> = h
            .children(right)
            .iter()
            .map(|c| (c.ix, c.iy, c.part))
            .collect();
        assert_eq!(kids, vec![(0, 0, 1), (1, 0, 0), (0, 1, 1), (1, 1, 0)]);
        for c in h.children(right) {
            assert_eq!(h.ancestor(*c, 1), right);
        }
        let leaves: usize = h.top_cells().iter().map(|c| h.leaves_of(*c).len()).sum();
        assert_eq!(
            leaves,
            h.count_at(2),
            "the leaves of the top cells are every leaf once"
        );
        assert_eq!(h.index(CellId { part: 2, ..left }), None, "no third piece");
        // Each piece holds its own grid cells: the left one x < 4 (and the wall's, which
        // go with the first piece), the right one x > 6, both y < 20; no third piece any.
        let cells = |c: CellId| -> Vec<(usize, usize)> {
            h.cells_in(&grid, c)
                .map(|(x, y, i)| {
                    assert_eq!(grid.index(x, y), i);
                    (x, y)
                })
                .collect()
        };
        let (l, r) = (cells(left), cells(right));
        assert_eq!(l.len() + r.len(), 20 * 20);
        assert!(l.iter().all(|&(x, y)| x <= 5 && y < 20), "{l:?}");
        assert!(r.iter().all(|&(x, y)| x >= 6 && y < 20), "{r:?}");
        assert_eq!(r.len(), 14 * 20);
        assert!(
            l.windows(2).all(|w| (w[0].1, w[0].0) < (w[1].1, w[1].0)),
            "row order"
        );
        assert!(cells(CellId { part: 2, ..left }).is_empty());
    }
}
