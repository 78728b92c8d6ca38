//! The settle cache: the merged coverage, "covered" flags and per-cell counts are
//! brought up to date tile by tile where read, not after every write, and within a tile
//! only over the cells that changed.

use super::{MapMemory, acted_on_tile};
use crate::domain::Domain;
use crate::grid::{CellRect, Grid, TILE_CELLS, TileCells};

/// Lists cells `cells` of tile `t` as changed since they were last settled.
pub(super) fn mark(
    pending: &mut Vec<usize>,
    changed: &mut [TileCells],
    t: usize,
    cells: TileCells,
) {
    if changed[t].is_empty() {
        pending.push(t);
    }
    changed[t] = changed[t].union(cells);
}

impl MapMemory {
    /// Cells `cells` of tile `t` of a map the robot acts on changed.
    pub(super) fn mark(&mut self, t: usize, cells: TileCells) {
        mark(&mut self.pending, &mut self.changed, t, cells);
    }

    /// Whether tile `t` has changed cells not yet settled.
    #[inline]
    pub(super) fn is_pending(&self, t: usize) -> bool {
        !self.changed[t].is_empty()
    }

    /// Keeps `pending` from growing past a few times the tiles (it keeps settled tiles
    /// until the next flush).
    pub(super) fn compact(&mut self) {
        if self.pending.len() > 4 * self.changed.len() {
            let changed = &self.changed;
            self.pending.retain(|t| !changed[*t].is_empty());
            self.pending.sort_unstable();
            self.pending.dedup();
        }
    }

    /// Brings the merged coverage and the hierarchy's counts up to the maps over the
    /// changed tiles that `rect` touches.
    pub fn settle(&mut self, domain: &Domain, rect: &CellRect) {
        for t in domain.grid().tiles_of(rect) {
            self.settle_tile(domain, t);
        }
        self.compact();
    }

    /// [`MapMemory::settle`] of tile `t` alone (`pending` is left to [`MapMemory::compact`]).
    pub(super) fn settle_tile(&mut self, domain: &Domain, t: usize) {
        let cells = std::mem::take(&mut self.changed[t]);
        if !cells.is_empty() {
            self.refresh(domain, t, cells);
        }
    }

    /// [`MapMemory::settle`] over the whole grid.
    pub fn flush(&mut self, domain: &Domain) {
        let mut pending = std::mem::take(&mut self.pending);
        for &t in &pending {
            self.settle_tile(domain, t);
        }
        pending.clear();
        self.pending = pending;
    }

    /// Recomputes merged coverage and the hierarchy's counts over cells `cells` of tile
    /// `t` (padding slots ignored).
    pub(super) fn refresh(&mut self, domain: &Domain, t: usize, cells: TileCells) {
        let grid = domain.grid();
        let h = domain.hierarchy();
        let MapMemory {
            owner,
            sources,
            maps,
            merged,
            covered,
            noncovered,
            leaf_dirty,
            covering,
            ..
        } = self;
        let mut sum = [0.0f32; TILE_CELLS];
        acted_on_tile(
            &maps[*owner],
            covering[t].iter().map(|&m| &maps[m as usize]),
            sources.objective,
            t,
            &mut sum,
        );
        let base = t * TILE_CELLS;
        let corner = grid.tile_rect(t);
        let held: &mut [f32; TILE_CELLS] = (&mut merged[base..base + TILE_CELLS])
            .try_into()
            .expect("a tile's slots");
        let cells = cells
            .intersection(grid.tile_cells(t))
            .intersection(TileCells::differing(&sum, held));
        for local in cells.locals() {
            let (i, value) = (base + local, sum[local]);
            held[local] = value;
            leaf_dirty[h.cell_of(i, h.levels())] = true;
            let now = domain.is_covered(i, value);
            if now == covered[i] {
                continue;
            }
            covered[i] = now;
            let (ix, iy) = Grid::cell_of_local(corner.x0, corner.y0, local);
            // From the last-level cell up through its ancestors.
            let mut k = h.cell_of(i, h.levels());
            for level in (1..=h.levels()).rev() {
                let n = &mut noncovered[level as usize - 1][k];
                if level > 1 {
                    k = h.parent_of(level, k);
                }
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
