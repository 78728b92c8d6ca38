//! The hierarchical grid decomposition of Section III, eq. (20).

use nalgebra::Vector2;

use crate::grid::{CellRect, Grid};

/// A cell `ψ_jl` of the hierarchical grid: level `j ∈ 1..=J` splits each axis into `2^j`
/// equal parts, and `(ix, iy)` places the cell among them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellId {
    pub level: u8,
    pub ix: u32,
    pub iy: u32,
}

/// Largest number of levels accepted: `(2^n)^J` cells at the last level must stay countable.
pub const MAX_LEVELS: u8 = 10;

/// The `J`-level quadtree over a rectangular domain (`n = 2`, so each cell has `2^n = 4`
/// children), with the mapping from grid cells to the cells of every level.
#[derive(Clone, Debug, PartialEq)]
pub struct HierarchicalGrid {
    size: Vector2<f64>,
    levels: u8,
    /// For every storage index of the [`Grid`]: its cell's linear index at each level,
    /// `[level - 1]`, or `u32::MAX` on padding slots.
    cell_of: Vec<Vec<u32>>,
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
    /// The cell's four children `ψ_{j+1}` (Fig. 1).
    pub fn children(&self) -> [CellId; 4] {
        let (x, y, level) = (self.ix * 2, self.iy * 2, self.level + 1);
        [
            CellId {
                level,
                ix: x,
                iy: y,
            },
            CellId {
                level,
                ix: x + 1,
                iy: y,
            },
            CellId {
                level,
                ix: x,
                iy: y + 1,
            },
            CellId {
                level,
                ix: x + 1,
                iy: y + 1,
            },
        ]
    }

    /// The ancestor at `level` (itself when `level` is its own).
    pub fn ancestor(&self, level: u8) -> CellId {
        let shift = self.level - level;
        CellId {
            level,
            ix: self.ix >> shift,
            iy: self.iy >> shift,
        }
    }

    /// Cells per axis at this cell's level.
    fn side(&self) -> u32 {
        1 << self.level
    }

    /// Linear index among the cells of its level.
    pub fn linear(&self) -> usize {
        (self.iy * self.side() + self.ix) as usize
    }
}

impl HierarchicalGrid {
    /// The decomposition of `grid`'s domain into `levels` levels.
    pub fn new(grid: &Grid, levels: u8) -> HierarchicalGrid {
        let levels = levels.clamp(1, MAX_LEVELS);
        let mut cell_of = vec![vec![u32::MAX; grid.storage_len()]; levels as usize];
        let mut h = HierarchicalGrid {
            size: grid.size(),
            levels,
            cell_of: Vec::new(),
        };
        for level in 1..=levels {
            for cell in h.cells_at(level) {
                for (ix, iy) in h.grid_cells(grid, cell).cells() {
                    cell_of[level as usize - 1][grid.index(ix, iy)] = cell.linear() as u32;
                }
            }
        }
        h.cell_of = cell_of;
        h
    }

    /// `J`, the number of levels.
    pub fn levels(&self) -> u8 {
        self.levels
    }

    /// The four cells of level 1.
    pub fn top_cells(&self) -> [CellId; 4] {
        CellId {
            level: 0,
            ix: 0,
            iy: 0,
        }
        .children()
    }

    /// All cells of `level`, `Ψ_j`, in linear order.
    pub fn cells_at(&self, level: u8) -> impl Iterator<Item = CellId> + use<> {
        let side = 1u32 << level;
        (0..side * side).map(move |i| CellId {
            level,
            ix: i % side,
            iy: i / side,
        })
    }

    /// Number of cells at `level`: `(2^n)^j`.
    pub fn count_at(&self, level: u8) -> usize {
        1usize << (2 * level as u32)
    }

    /// The lower and upper corner of a cell in domain coordinates.
    pub fn bounds(&self, cell: CellId) -> (Vector2<f64>, Vector2<f64>) {
        let side = f64::from(cell.side());
        let w = Vector2::new(self.size.x / side, self.size.y / side);
        let lo = Vector2::new(f64::from(cell.ix) * w.x, f64::from(cell.iy) * w.y);
        (lo, lo + w)
    }

    /// The geometric centre of a cell.
    pub fn centre(&self, cell: CellId) -> Vector2<f64> {
        let (lo, hi) = self.bounds(cell);
        (lo + hi) / 2.0
    }

    /// The grid cells whose centres lie in `cell`.
    pub fn grid_cells(&self, grid: &Grid, cell: CellId) -> CellRect {
        let (lo, hi) = self.bounds(cell);
        grid.rect_between(lo, hi)
    }

    /// Linear index at `level` of the cell holding grid storage index `index`.
    #[inline]
    pub fn cell_of(&self, index: usize, level: u8) -> usize {
        self.cell_of[level as usize - 1][index] as usize
    }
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
    fn every_grid_cell_belongs_to_one_cell_per_level_and_nesting_holds() {
        let grid = Grid::new(Vector2::new(100.0, 60.0), 1.0);
        let h = HierarchicalGrid::new(&grid, 3);
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            let leaf_linear = h.cell_of(i, 3);
            let leaf = h.cells_at(3).nth(leaf_linear).unwrap();
            let (lo, hi) = h.bounds(leaf);
            let c = grid.centre(ix, iy);
            assert!(c.x >= lo.x && c.x < hi.x && c.y >= lo.y && c.y < hi.y);
            for level in 1..3 {
                assert_eq!(h.cell_of(i, level), leaf.ancestor(level).linear());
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
        };
        let total: usize = parent
            .children()
            .iter()
            .map(|c| {
                assert_eq!(c.ancestor(1), parent);
                let r = h.grid_cells(&grid, *c);
                (r.x1 - r.x0) * (r.y1 - r.y0)
            })
            .sum();
        let r = h.grid_cells(&grid, parent);
        assert_eq!(total, (r.x1 - r.x0) * (r.y1 - r.y0));
        assert_eq!(h.centre(parent), Vector2::new(75.0, 25.0));
    }
}
