//! Per-cell statistics of the hierarchy (Section III): non-covered counts, centroids
//! `π_{ijl}` and cell errors (21).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use nalgebra::Vector2;

use super::MapMemory;
use crate::domain::Domain;
use crate::free_space::NEIGHBOURS;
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
    /// among walls where no robot can stand at `π` (inside a wall or nearer one than a
    /// robot's radius): then the free non-covered grid cell of `cell` nearest to `π` along
    /// the free space, a passable one if there is any (the search leaves a wall by the
    /// shortest way, then moves through free cells only). `None` if the cell is covered.
    pub fn objective_point(&mut self, domain: &Domain, cell: CellId) -> Option<Vector2<f64>> {
        let pi = self.centroid(domain, cell)?;
        let free = domain.free_space();
        let grid = domain.grid();
        let (px, py) = grid.cell_at(pi);
        if free.is_open() || free.is_passable(grid.index(px, py)) {
            return Some(pi);
        }
        let rect = domain.hierarchy().grid_cells(grid, cell);
        let (px, py) = (
            px.clamp(rect.x0, rect.x1 - 1),
            py.clamp(rect.y0, rect.y1 - 1),
        );
        let width = rect.x1 - rect.x0;
        let local = |x: usize, y: usize| (y - rect.y0) * width + (x - rect.x0);
        let mut distance = vec![f64::INFINITY; width * (rect.y1 - rect.y0)];
        let mut heap = BinaryHeap::new();
        distance[local(px, py)] = 0.0;
        heap.push(Reverse((0u64, local(px, py))));
        let (mut passable, mut any) = (None::<usize>, None::<usize>);
        let w = grid.cell_size();
        while let Some(Reverse((bits, k))) = heap.pop() {
            let d = f64::from_bits(bits);
            if d > distance[k] {
                continue;
            }
            let (x, y) = (rect.x0 + k % width, rect.y0 + k / width);
            let i = grid.index(x, y);
            if free.is_free(i) && !self.covered[i] {
                any = any.or(Some(k));
                if free.is_passable(i) {
                    passable = Some(k);
                    break;
                }
            }
            for (dx, dy) in NEIGHBOURS {
                let (nx, ny) = (x as isize + dx, y as isize + dy);
                if nx < rect.x0 as isize || ny < rect.y0 as isize {
                    continue;
                }
                let (nx, ny) = (nx as usize, ny as usize);
                if nx >= rect.x1 || ny >= rect.y1 {
                    continue;
                }
                let j = grid.index(nx, ny);
                if free.is_free(i) && !free.is_free(j) {
                    continue;
                }
                let step = (Vector2::new(dx as f64 * w.x, dy as f64 * w.y)).norm();
                let m = local(nx, ny);
                if d + step < distance[m] {
                    distance[m] = d + step;
                    heap.push(Reverse(((d + step).to_bits(), m)));
                }
            }
        }
        let k = passable.or(any)?;
        Some(grid.centre(rect.x0 + k % width, rect.y0 + k / width))
    }

    /// `e_{iψ_jl}`, the coverage error of a cell for this robot, eq. (21):
    /// `∫_ψ P(Υ_i) Φ dx / ∫_ψ Φ dx`, summed over the last-level cells inside `ψ`.
    pub fn cell_error(&mut self, domain: &Domain, cell: CellId) -> f64 {
        self.settle_cell(domain, cell);
        let h = domain.hierarchy();
        let grid = domain.grid();
        let levels = h.levels();
        let (mut num, mut den) = (0.0, 0.0);
        for &leaf in h.leaves_of(cell) {
            let leaf = leaf as usize;
            if self.leaf_dirty[leaf] {
                let id = h.cells_at(levels)[leaf];
                self.leaf_penalty[leaf] = h
                    .grid_cells(grid, id)
                    .cells()
                    .map(|(gx, gy)| grid.index(gx, gy))
                    .filter(|&i| h.cell_of(i, levels) == leaf)
                    .map(|i| domain.weighted_penalty(i, self.merged[i]))
                    .sum();
                self.leaf_dirty[leaf] = false;
            }
            num += self.leaf_penalty[leaf];
            den += domain.leaf_priority(leaf);
        }
        if den > 0.0 { num / den } else { 0.0 }
    }
}
