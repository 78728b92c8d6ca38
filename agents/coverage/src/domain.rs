//! The domain to cover: grid, target coverage `Λ*(x)`, priority `Φ(x)` and hierarchy.

use nalgebra::Vector2;

use crate::free_space::FreeSpace;
use crate::grid::{Grid, TILE_CELLS};
use crate::hierarchy::HierarchicalGrid;
use crate::penalty::penalty;

/// Everything about `D_x` that every robot shares and nobody changes: the grid, the target
/// map `Λ*(x) > 0`, the priority map `Φ(x) ∈ (0, 1]` (Section II), the hierarchical grid of
/// Section III and the rule for when a point counts as covered; among interior walls, its
/// free space ([`FreeSpace`]): `D_x` is the free cells only.
#[derive(Clone, Debug, PartialEq)]
pub struct Domain {
    grid: Grid,
    free: FreeSpace,
    hierarchy: HierarchicalGrid,
    target: SlotValues,
    /// `1 / Λ*(x)`, so that the lack is a multiplication.
    inverse_target: SlotValues,
    priority: SlotValues,
    /// `Λ*(x) (1 − covered_lack)`: the coverage at which a point counts as covered.
    cover_level: SlotValues,
    /// `∫ Φ dx` over each last-level cell of the hierarchy.
    leaf_priority: Vec<f64>,
    /// `∫ P(Υ) Φ dx` over each last-level cell with no coverage yet (every map at 0): what
    /// every new memory starts from, computed once per domain, not once per robot.
    leaf_penalty_at_zero: Vec<f64>,
}

impl Domain {
    /// Builds the domain; `target(x)` and `priority(x)` are sampled at cell centres.
    /// A point counts as covered once its lack `Υ` is at most `covered_lack` (0: the
    /// target is reached exactly, `Λ ≥ Λ*`).
    pub fn new(
        grid: Grid,
        levels: u8,
        target: impl Fn(Vector2<f64>) -> f64,
        priority: impl Fn(Vector2<f64>) -> f64,
        covered_lack: f64,
    ) -> Domain {
        // Padding slots (outside the domain, in its last tiles): target 1, priority 0.
        let t = SlotValues::sampled(&grid, target, 1.0);
        let p = SlotValues::sampled(&grid, priority, 0.0);
        let hierarchy = HierarchicalGrid::new(&grid, levels);
        let leaf_priority = leaf_priorities(&grid, &hierarchy, &p);
        let mut domain = Domain {
            inverse_target: t.map(|t| 1.0 / t),
            cover_level: t.map(|t| t * (1.0 - covered_lack)),
            hierarchy,
            free: FreeSpace::open(&grid),
            grid,
            target: t,
            priority: p,
            leaf_priority,
            leaf_penalty_at_zero: Vec::new(),
        };
        domain.leaf_penalty_at_zero = domain.leaf_penalties_at_zero();
        domain
    }

    /// The domain among interior walls: the cells that are not free leave `D_x`, so they
    /// need no coverage (counted covered from the start, `Λ* (1 − covered_lack)` set to 0)
    /// and weigh nothing in the errors (4), (5), (21) (`Φ = 0`); a hierarchy cell with no
    /// free cell is covered from the start. A square of the hierarchy that walls cut in
    /// pieces is as many cells of it, one per piece ([`HierarchicalGrid::among`]).
    pub fn among(mut self, free: FreeSpace) -> Domain {
        for (ix, iy) in self.grid.all().cells() {
            let i = self.grid.index(ix, iy);
            if !free.is_free(i) {
                self.priority[i] = 0.0;
                self.cover_level[i] = 0.0;
            }
        }
        self.hierarchy =
            HierarchicalGrid::among(&self.grid, self.hierarchy.levels(), |i| free.is_free(i));
        self.leaf_priority = leaf_priorities(&self.grid, &self.hierarchy, &self.priority);
        self.leaf_penalty_at_zero = self.leaf_penalties_at_zero();
        self.free = free.measured(&self.grid);
        self
    }

    fn leaf_penalties_at_zero(&self) -> Vec<f64> {
        let leaves = self.hierarchy.count_at(self.hierarchy.levels());
        (0..leaves).map(|l| self.leaf_penalty(l, |_| 0.0)).collect()
    }

    /// `∫_ψ P(Υ) Φ dx` over last-level cell `leaf` (by index), the numerator of (21) over
    /// it, with coverage `coverage(i)` at grid cell `i`: summed in the row order of the
    /// leaf's square, the one order every caller uses.
    pub fn leaf_penalty(&self, leaf: usize, coverage: impl Fn(usize) -> f32) -> f64 {
        let h = &self.hierarchy;
        let levels = h.levels();
        h.cells_in(&self.grid, h.cells_at(levels)[leaf])
            .map(|(_, _, i)| self.weighted_penalty(i, coverage(i)))
            .sum()
    }

    /// [`Domain::leaf_penalty`] of every last-level cell with no coverage yet.
    pub fn leaf_penalty_at_zero(&self) -> &[f64] {
        &self.leaf_penalty_at_zero
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The free space: walls, free and passable cells, line of sight.
    pub fn free_space(&self) -> &FreeSpace {
        &self.free
    }
    pub fn hierarchy(&self) -> &HierarchicalGrid {
        &self.hierarchy
    }

    /// `Λ*(x)` at storage index `index`.
    #[inline]
    pub fn target(&self, index: usize) -> f64 {
        self.target[index]
    }

    /// `Φ(x)` at storage index `index` (0 on padding slots).
    #[inline]
    pub fn priority(&self, index: usize) -> f64 {
        self.priority[index]
    }

    /// The lack `Υ` (2)(3) of coverage `coverage` at `index`, as
    /// [`crate::penalty::coverage_lack`] computes it but multiplying by `1 / Λ*`.
    #[inline]
    pub fn lack(&self, index: usize, coverage: f32) -> f64 {
        1.0 - f64::from(coverage) * self.inverse_target[index]
    }

    /// `Φ(x) / Λ*(x)`: by how much a unit of coverage at `index` lowers `Υ Φ`.
    #[inline]
    pub fn lack_weight(&self, index: usize) -> f64 {
        self.priority[index] * self.inverse_target[index]
    }

    /// `P(Υ) Φ(x)`, the integrand of (4), (5) and (21), for coverage `coverage` at `index`.
    #[inline]
    pub fn weighted_penalty(&self, index: usize, coverage: f32) -> f64 {
        penalty(self.lack(index, coverage)) * self.priority[index]
    }

    /// `∫ Φ dx` over the last-level cell of linear index `leaf`.
    pub fn leaf_priority(&self, leaf: usize) -> f64 {
        self.leaf_priority[leaf]
    }

    /// Whether coverage `coverage` at `index` counts as covered: its lack (2)(3) is at most
    /// `covered_lack`, i.e. `Λ ≥ Λ* (1 − covered_lack)`.
    #[inline]
    pub fn is_covered(&self, index: usize, coverage: f32) -> bool {
        f64::from(coverage) >= self.cover_level[index]
    }

    /// `Λ*(x) (1 − covered_lack)`, the coverage at which the point at `index` counts as
    /// covered.
    #[inline]
    pub fn cover_level(&self, index: usize) -> f64 {
        self.cover_level[index]
    }

    /// `∫_{D_x} Λ*(x)(1 − covered_lack) dx` over the free cells, in units of area: the
    /// coverage the team must deposit at the least before every point counts as covered.
    pub fn required_coverage(&self) -> f64 {
        let area = self.grid.cell_size().x * self.grid.cell_size().y;
        self.free_cells().map(|i| self.cover_level[i]).sum::<f64>() * area
    }

    /// The storage indices of the free cells (`D_x` among walls), in row order.
    pub fn free_cells(&self) -> impl Iterator<Item = usize> + '_ {
        let g = &self.grid;
        (0..g.ny())
            .flat_map(move |iy| (0..g.nx()).map(move |ix| g.index(ix, iy)))
            .filter(|&i| self.free.is_free(i))
    }

    /// `∫_{D_x} Φ(x) dx` in cell units, the denominator of (4).
    pub fn total_priority(&self) -> f64 {
        self.grid
            .all()
            .cells()
            .map(|(ix, iy)| self.priority[self.grid.index(ix, iy)])
            .sum()
    }
}

/// A value per storage slot of the grid, held once when it is the same at every slot (a
/// uniform target or priority over a grid of whole tiles: a domain of 640,000 cells is
/// built by every agent process, and four such maps would be 20 MB each). Read without a
/// branch: slot `i` is `values[i & mask]`, the mask 0 when one value is held.
#[derive(Clone, Debug, PartialEq)]
struct SlotValues {
    values: Vec<f64>,
    mask: usize,
    len: usize,
}

impl SlotValues {
    /// `value` at the centre of every cell of `grid` and `padding` at its padding slots,
    /// stored slot by slot only once two differ.
    fn sampled(grid: &Grid, value: impl Fn(Vector2<f64>) -> f64, padding: f64) -> SlotValues {
        let len = grid.storage_len();
        let mut first: Option<f64> = None;
        let mut values = Vec::new();
        for t in 0..grid.tile_count() {
            let (rect, real) = (grid.tile_rect(t), grid.tile_cells(t));
            for local in 0..TILE_CELLS {
                let v = if real.contains(local) {
                    let (ix, iy) = Grid::cell_of_local(rect.x0, rect.y0, local);
                    value(grid.centre(ix, iy))
                } else {
                    padding
                };
                if !values.is_empty() {
                    values.push(v);
                    continue;
                }
                match first {
                    None => first = Some(v),
                    Some(f) if f.to_bits() == v.to_bits() => {}
                    Some(f) => {
                        values = Vec::with_capacity(len);
                        values.resize(t * TILE_CELLS + local, f);
                        values.push(v);
                    }
                }
            }
        }
        if values.is_empty() {
            values.push(first.unwrap_or(padding));
            return SlotValues {
                values,
                mask: 0,
                len,
            };
        }
        SlotValues {
            values,
            mask: usize::MAX,
            len,
        }
    }

    /// `f` of every slot's value (held once again if the results agree).
    fn map(&self, f: impl Fn(f64) -> f64) -> SlotValues {
        if self.mask == 0 {
            return SlotValues {
                values: vec![f(self.values[0])],
                ..*self
            };
        }
        SlotValues::new(self.values.iter().map(|v| f(*v)).collect())
    }

    fn new(values: Vec<f64>) -> SlotValues {
        let len = values.len();
        match values.first() {
            Some(&v) if values.iter().all(|x| x.to_bits() == v.to_bits()) => SlotValues {
                values: vec![v],
                mask: 0,
                len,
            },
            _ => SlotValues {
                values,
                mask: usize::MAX,
                len,
            },
        }
    }
}

impl std::ops::Index<usize> for SlotValues {
    type Output = f64;
    #[inline]
    fn index(&self, i: usize) -> &f64 {
        debug_assert!(i < self.len, "slot {i} of {}", self.len);
        &self.values[i & self.mask]
    }
}

impl std::ops::IndexMut<usize> for SlotValues {
    /// Stores every slot first if they were held once.
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        if self.mask == 0 {
            self.values = vec![self.values[0]; self.len];
            self.mask = usize::MAX;
        }
        &mut self.values[i]
    }
}

/// `∫ Φ dx` over each last-level cell of the hierarchy (its grid cells taken row by row).
fn leaf_priorities(
    grid: &Grid,
    hierarchy: &HierarchicalGrid,
    priority: &impl std::ops::Index<usize, Output = f64>,
) -> Vec<f64> {
    let levels = hierarchy.levels();
    let mut sums = vec![0.0; hierarchy.count_at(levels)];
    for (ix, iy) in grid.all().cells() {
        let i = grid.index(ix, iy);
        sums[hierarchy.cell_of(i, levels)] += priority[i];
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The values as the build before stored them: every slot written, then held once if
    /// all agree.
    fn stored(grid: &Grid, value: impl Fn(Vector2<f64>) -> f64, padding: f64) -> SlotValues {
        let mut v = vec![padding; grid.storage_len()];
        for (ix, iy) in grid.all().cells() {
            v[grid.index(ix, iy)] = value(grid.centre(ix, iy));
        }
        SlotValues::new(v)
    }

    #[test]
    fn sampled_values_are_the_stored_ones_held_once_when_they_agree() {
        let padded = Grid::new(Vector2::new(37.0, 29.0), 1.0);
        let whole = Grid::new(Vector2::new(32.0, 16.0), 1.0);
        let region = |c: Vector2<f64>| if c.x > 20.0 { 0.5 } else { 1.0 };
        let late = |c: Vector2<f64>| if c.x > 31.0 && c.y > 15.0 { 2.0 } else { 1.0 };
        for grid in [&padded, &whole] {
            for (f, padding) in [
                (&(|_| 1.0) as &dyn Fn(Vector2<f64>) -> f64, 0.0),
                (&(|_| 1.0), 1.0),
                (&region, 0.0),
                (&late, 1.0),
            ] {
                let (s, before) = (
                    SlotValues::sampled(grid, f, padding),
                    stored(grid, f, padding),
                );
                assert_eq!(s, before);
                for i in 0..grid.storage_len() {
                    assert_eq!(s[i].to_bits(), before[i].to_bits());
                }
                let m = s.map(|v| 1.0 / v);
                assert_eq!(m, SlotValues::new((0..s.len).map(|i| 1.0 / s[i]).collect()));
            }
        }
        // Held once: a uniform value over whole tiles; not over padding that differs.
        assert_eq!(SlotValues::sampled(&whole, |_| 1.0, 0.0).mask, 0);
        assert_eq!(SlotValues::sampled(&padded, |_| 1.0, 0.0).mask, usize::MAX);
        assert_eq!(SlotValues::sampled(&padded, |_| 1.0, 1.0).mask, 0);
        // The last cell differing alone still stores every slot.
        assert_eq!(SlotValues::sampled(&whole, late, 1.0).mask, usize::MAX);
    }
}
