//! Per-cell statistics of the hierarchy (Section III): non-covered counts, centroids
//! `π_{ijl}` and cell errors (21).

use nalgebra::Vector2;

use super::MapMemory;
use crate::domain::Domain;
use crate::hierarchy::CellId;

/// Non-covered grid cells inside one cell of the hierarchy: their number and the sums of
/// their grid coordinates (integers, so the centroid is exact and order-independent).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NonCovered {
    pub count: u32,
    pub sum_ix: u64,
    pub sum_iy: u64,
}

impl MapMemory {
    /// Settles the grid cells of hierarchy cell `cell`.
    pub(super) fn settle_cell(&mut self, domain: &Domain, cell: CellId) {
        let rect = domain.hierarchy().grid_cells(domain.grid(), cell);
        self.settle(domain, &rect);
    }

    /// The non-covered points of a hierarchy cell.
    pub fn noncovered(&mut self, domain: &Domain, cell: CellId) -> NonCovered {
        self.settle_cell(domain, cell);
        // A cell that does not exist holds nothing to cover.
        domain
            .hierarchy()
            .index(cell)
            .map_or(NonCovered::default(), |k| {
                self.noncovered[cell.level as usize - 1][k]
            })
    }

    /// Whether every point of a hierarchy cell is covered (in this robot's belief).
    pub fn is_covered(&mut self, domain: &Domain, cell: CellId) -> bool {
        self.noncovered(domain, cell).count == 0
    }

    /// Whether grid cell `index` is covered in this robot's belief (its objective terms'
    /// source). Its hierarchy cell must have been settled since its maps changed (as
    /// [`MapMemory::is_covered`] of it does).
    pub fn is_grid_cell_covered(&self, index: usize) -> bool {
        assert!(
            !self.is_pending(index / crate::grid::TILE_CELLS),
            "MapMemory::is_grid_cell_covered read before MapMemory::settle"
        );
        self.covered[index]
    }

    /// Whether every grid cell of `rect` is covered in this robot's belief (cells in walls
    /// are).
    pub fn is_rect_covered(&mut self, domain: &Domain, rect: &crate::grid::CellRect) -> bool {
        self.settle(domain, rect);
        let grid = domain.grid();
        rect.cells()
            .all(|(ix, iy)| self.covered[grid.index(ix, iy)])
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

    /// The point a robot heads for to cover `cell`: its centroid `π` (Section III), except
    /// among walls where `π` is not a place of the cell a robot can stand on (inside a wall,
    /// nearer one than a robot's radius, or in another piece of the square, from where the
    /// cell's points are behind a wall), or, for a last-level cell, where no non-covered
    /// point of the cell is within the actuator's reach of `π` ([`crate::FreeSpace::covers_from`]):
    /// then the free non-covered grid cell of `cell` nearest to `π`, a passable one if there
    /// is any. `None` if the cell is covered.
    ///
    /// The last rule is (7)'s requirement, "a position from where it can cover non covered
    /// points", which (20) gives in the open (from `π` every point of a last-level cell is
    /// within `R`) and walls can break: a cell's last non-covered points in two notches of a
    /// room put `π` in the room, where it sees neither, and a robot there stops for good
    /// (`k^G(0) = 0` (23), no local error). In the open it never applies.
    pub fn objective_point(&mut self, domain: &Domain, cell: CellId) -> Option<Vector2<f64>> {
        let pi = self.centroid(domain, cell)?;
        let free = domain.free_space();
        if free.is_open() {
            return Some(pi);
        }
        let grid = domain.grid();
        let h = domain.hierarchy();
        let k = h.index(cell)?;
        let (px, py) = grid.cell_at(pi);
        let at = grid.index(px, py);
        let covers_something = || {
            cell.level < h.levels()
                || h.cells_in(grid, cell).any(|(x, y, i)| {
                    free.is_free(i) && !self.covered[i] && free.covers_from(pi, grid.centre(x, y))
                })
        };
        if free.is_passable(at) && h.cell_of(at, cell.level) == k && covers_something() {
            return Some(pi);
        }
        let mut best: Option<(bool, f64, Vector2<f64>)> = None;
        for (x, y, i) in h.cells_in(grid, cell) {
            if !free.is_free(i) || self.covered[i] {
                continue;
            }
            let c = grid.centre(x, y);
            let key = (!free.is_passable(i), (c - pi).norm_squared());
            if best.is_none_or(|(b, d, _)| key < (b, d)) {
                best = Some((key.0, key.1, c));
            }
        }
        best.map(|(_, _, c)| c)
    }

    /// `e_{iψ_jl}`, the coverage error of a cell for this robot, eq. (21):
    /// `∫_ψ P(Υ_i) Φ dx / ∫_ψ Φ dx`, summed over the last-level cells inside `ψ`.
    pub fn cell_error(&mut self, domain: &Domain, cell: CellId) -> f64 {
        self.settle_cell(domain, cell);
        let (mut num, mut den) = (0.0, 0.0);
        for &leaf in domain.hierarchy().leaves_of(cell) {
            let leaf = leaf as usize;
            if self.leaf_dirty[leaf] {
                let merged = &self.merged;
                self.leaf_penalty[leaf] = domain.leaf_penalty(leaf, |i| merged[i]);
                self.leaf_dirty[leaf] = false;
            }
            num += self.leaf_penalty[leaf];
            den += domain.leaf_priority(leaf);
        }
        if den > 0.0 { num / den } else { 0.0 }
    }
}
