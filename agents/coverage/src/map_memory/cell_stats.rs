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
