//! The settle cache: the merged coverage, "covered" flags and per-cell counts are
//! brought up to date tile by tile where read, not after every write.

use super::{MapMemory, acted_on_tile};
use crate::domain::Domain;
use crate::grid::{CellRect, Grid, TILE_CELLS};

/// Lists tile `t` as changed since it was last settled.
pub(super) fn mark(pending: &mut Vec<usize>, is_pending: &mut [bool], t: usize) {
    if !is_pending[t] {
        is_pending[t] = true;
        pending.push(t);
    }
}

impl MapMemory {
    /// Tile `t` of a map the robot acts on changed.
    pub(super) fn mark(&mut self, t: usize) {
        mark(&mut self.pending, &mut self.is_pending, t);
    }

    /// Keeps `pending` from growing past a few times the tiles (it keeps settled tiles
    /// until the next flush).
    pub(super) fn compact(&mut self) {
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

    /// Recomputes merged coverage and the hierarchy's counts over `rect`.
    pub(super) fn refresh(&mut self, domain: &Domain, rect: CellRect) {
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
            ..
        } = self;
        let mut sum = [0.0f32; TILE_CELLS];
        for (t, clip) in grid.tile_clips(&rect) {
            acted_on_tile(maps, sources.objective, *owner, t, &mut sum);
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
}
