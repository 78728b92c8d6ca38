//! The team's true coverage `Λ(t, x) = Σ_i Λ_i(t, x)` and the domain error `e_{D_x}` (4).

use std::f64::consts::FRAC_PI_2;

use crate::coverage_map::CoverageMap;
use crate::domain::Domain;
use crate::grid::{CellSet, TILE_CELLS, TileCells};
use crate::map_memory::sum_tiles;

/// The true coverage of the whole team, summed from every robot's own map, and the domain
/// error `e_{D_x}(t)` of eq. (4).
///
/// Updating coverage is cheap (sums of maps, and the count of non-covered cells, exact at
/// every tick); the error is evaluated on demand, from per-tile sums of `P(Υ_x) Φ(x)`
/// summed again from scratch for the tiles that changed since the last evaluation, so it
/// is exact (no drift) whenever it is read. Each cell's `P(Υ_x) Φ(x)` is kept and computed
/// again at an evaluation only where the cell's coverage changed since the last one.
/// Between evaluations [`TeamCoverage::error_lower_bound`] bounds it from below
/// (`|∂P/∂Υ| ≤ π/2` for (24)), which lets a caller that only needs to know when the error
/// crosses a level skip most evaluations.
#[derive(Clone, Debug)]
pub struct TeamCoverage {
    total: Vec<f32>,
    /// Per storage slot, `P(Υ_x) Φ(x)` at `total` as of the last evaluation (0 in padding).
    weighted_penalty: Vec<f64>,
    tile_sums: Vec<f64>,
    /// Per tile, the cells whose coverage changed since the last evaluation.
    stale: Vec<TileCells>,
    noncovered: usize,
    total_priority: f64,
    /// The error at the last evaluation.
    evaluated: f64,
    /// `Σ ΔΛ Φ / Λ*` over every change since the last evaluation.
    lack_drop: f64,
    /// Per tile, the robots whose own map covered it (version above 0), in robot order:
    /// the team's sum over a tile visits them, not the whole team (with hundreds of robots
    /// a tile is covered by a few).
    covering: Vec<Vec<u32>>,
}

impl TeamCoverage {
    /// Nothing covered yet: `e_{D_x}(0) = 1`.
    pub fn new(domain: &Domain) -> TeamCoverage {
        let grid = domain.grid();
        let mut team = TeamCoverage {
            total: vec![0.0; grid.storage_len()],
            weighted_penalty: vec![0.0; grid.storage_len()],
            tile_sums: vec![0.0; grid.tile_count()],
            stale: (0..grid.tile_count()).map(|t| grid.tile_cells(t)).collect(),
            noncovered: 0,
            total_priority: domain.total_priority(),
            evaluated: 1.0,
            lack_drop: 0.0,
            covering: vec![Vec::new(); grid.tile_count()],
        };
        for (ix, iy) in grid.all().cells() {
            team.noncovered += usize::from(!domain.is_covered(grid.index(ix, iy), 0.0));
        }
        team.error(domain);
        team
    }

    /// Recomputes the cells `cells` of robot `writer`'s own map from the robots' own maps
    /// (`own(i)` is robot `i`'s): the cells its step wrote
    /// ([`crate::CoverageMap::integrate_step`]), or whole tiles received
    /// ([`CellSet::whole_tiles`]). Every change of an own map must come through here.
    pub fn update<'a>(
        &mut self,
        domain: &Domain,
        writer: usize,
        own: impl Fn(usize) -> &'a CoverageMap,
        cells: &CellSet,
    ) {
        let mut sum = [0.0f32; TILE_CELLS];
        for &(t, changed) in cells.tiles() {
            let covering = &mut self.covering[t];
            if own(writer).tile_version(t) != 0
                && let Err(k) = covering.binary_search(&(writer as u32))
            {
                covering.insert(k, writer as u32);
            }
            // The maps that ever covered `t`, in robot order: the sum of all of them.
            sum_tiles(covering.iter().map(|&m| own(m as usize)), t, &mut sum);
            let base = t * TILE_CELLS;
            let slots: &[f32; TILE_CELLS] = self.total[base..base + TILE_CELLS]
                .try_into()
                .expect("a tile's slots");
            // A padding slot sums to 0 as it started: left out with the unchanged.
            let differ = TileCells::differing(&sum, slots).intersection(changed);
            if differ.is_empty() {
                continue;
            }
            self.stale[t] = self.stale[t].union(differ);
            for local in differ.locals() {
                let (i, value) = (base + local, sum[local]);
                let before = self.total[i];
                self.total[i] = value;
                // Only the lower bound reads it (with slack for rounding): a product will do.
                self.lack_drop += f64::from(value - before).abs() * domain.lack_weight(i);
                match (domain.is_covered(i, before), domain.is_covered(i, value)) {
                    (false, true) => self.noncovered -= 1,
                    (true, false) => self.noncovered += 1,
                    _ => {}
                }
            }
        }
    }

    /// `e_{D_x}(t) = ∫_{D_x} P(Υ_x) Φ dx / ∫_{D_x} Φ dx`, eq. (4), exact.
    pub fn error(&mut self, domain: &Domain) -> f64 {
        let grid = domain.grid();
        for t in 0..self.tile_sums.len() {
            let stale = std::mem::replace(&mut self.stale[t], TileCells::NONE);
            if stale.is_empty() {
                continue;
            }
            let base = t * TILE_CELLS;
            for local in stale.locals() {
                let i = base + local;
                self.weighted_penalty[i] = domain.weighted_penalty(i, self.total[i]);
            }
            // Every cell of the tile, in the order of its cells: the sum from scratch.
            self.tile_sums[t] = grid
                .tile_cells(t)
                .locals()
                .map(|local| self.weighted_penalty[base + local])
                .sum();
        }
        self.evaluated = self.tile_sums.iter().sum::<f64>() / self.total_priority;
        self.lack_drop = 0.0;
        self.evaluated
    }

    /// A number the current error is certainly not below: the last evaluated error less
    /// the most that the coverage added since can have removed (`P` falls at most by
    /// `π/2` times the fall of `Υ`).
    pub fn error_lower_bound(&self) -> f64 {
        let slack = 1e-12 + 1e-12 * self.lack_drop;
        self.evaluated - FRAC_PI_2 * self.lack_drop / self.total_priority - slack
    }

    /// Number of grid cells not yet covered.
    pub fn noncovered(&self) -> usize {
        self.noncovered
    }

    /// The over-coverage factor: the mean of `Λ / Λ*` over the free cells (1 when every
    /// point holds exactly its target).
    pub fn over_coverage(&self, domain: &Domain) -> f64 {
        let (sum, n) = domain.free_cells().fold((0.0, 0usize), |(s, n), i| {
            (s + f64::from(self.total[i]) / domain.target(i), n + 1)
        });
        if n == 0 { 0.0 } else { sum / n as f64 }
    }

    /// `Λ(t, x)` at storage index `index`.
    pub fn coverage(&self, index: usize) -> f32 {
        self.total[index]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::PolynomialActuator;
    use crate::grid::Grid;
    use crate::penalty::{coverage_lack, penalty};
    use nalgebra::Vector2;

    #[test]
    fn incremental_error_equals_eq_4_computed_from_scratch() {
        let d = Domain::new(
            Grid::new(Vector2::new(60.0, 40.0), 1.0),
            2,
            |x| if x.x < 30.0 { 100.0 } else { 50.0 },
            |x| if x.y < 20.0 { 1.0 } else { 0.25 },
            0.0,
        );
        let act = PolynomialActuator {
            max_action: 5.0,
            full_action_fraction: 0.5,
            range: 10.0,
        };
        let mut maps = vec![CoverageMap::new(d.grid()); 2];
        let mut team = TeamCoverage::new(&d);
        assert_eq!(team.error(&d), 1.0);
        let mut p = [Vector2::new(5.0, 5.0), Vector2::new(50.0, 30.0)];
        for k in 1..=60 {
            for r in 0..2 {
                let q = p[r] + Vector2::new(0.4, 0.3 - 0.6 * r as f64);
                let written = maps[r].integrate_step(d.grid(), &act, &[], p[r], q, 1.0, 2, k);
                p[r] = q;
                let before = team.error(&d);
                team.update(&d, r, |j| &maps[j], &written);
                let bound = team.error_lower_bound();
                let after = team.error(&d);
                assert!(
                    bound <= after && after <= before,
                    "{bound} <= {after} <= {before}"
                );
            }
        }
        let g = d.grid();
        let (mut num, mut den, mut open) = (0.0, 0.0, 0);
        for (ix, iy) in g.all().cells() {
            let i = g.index(ix, iy);
            let lambda: f32 = maps.iter().map(|m| m.value(i)).sum();
            let lack = coverage_lack(lambda as f64, d.target(i));
            num += penalty(lack) * d.priority(i);
            den += d.priority(i);
            open += usize::from(lack > 0.0);
        }
        let e = team.error(&d);
        assert!((e - num / den).abs() < 1e-12);
        assert!(e < 0.95 && e > 0.5);
        assert_eq!(team.noncovered(), open);
    }

    /// The error read at any tick, after any number of unread ticks, is the sum from
    /// scratch of (4) tile by tile, to the last bit: no cell's kept penalty is left stale.
    #[test]
    fn error_read_now_and_then_is_the_sum_from_scratch_exactly() {
        let d = Domain::new(
            Grid::new(Vector2::new(45.0, 30.0), 1.0),
            2,
            |x| if x.x < 20.0 { 100.0 } else { 60.0 },
            |x| if x.y < 12.0 { 1.0 } else { 0.5 },
            0.0,
        );
        let act = PolynomialActuator {
            max_action: 5.0,
            full_action_fraction: 0.5,
            range: 8.0,
        };
        let g = d.grid();
        let mut maps = vec![CoverageMap::new(g); 3];
        let (mut often, mut seldom) = (TeamCoverage::new(&d), TeamCoverage::new(&d));
        let mut p = [
            Vector2::new(4.0, 4.0),
            Vector2::new(40.0, 26.0),
            Vector2::new(22.0, 15.0),
        ];
        for k in 1..=120 {
            for r in 0..3 {
                let turn = (k as f64 * 0.11 + r as f64).sin();
                let q = p[r] + Vector2::new(0.35 * turn, 0.3 * (1.0 - turn.abs()) - 0.1);
                let q = q
                    .sup(&Vector2::new(1.0, 1.0))
                    .inf(&Vector2::new(44.0, 29.0));
                let written = maps[r].integrate_step(g, &act, &[], p[r], q, 1.0, 2, k);
                p[r] = q;
                often.update(&d, r, |j| &maps[j], &written);
                // Whole tiles, as a monitor receives them.
                let tiles: Vec<usize> = written.tiles().iter().map(|&(t, _)| t).collect();
                seldom.update(&d, r, |j| &maps[j], &CellSet::whole_tiles(g, tiles));
            }
            let e = often.error(&d);
            if k % 7 == 0 {
                assert_eq!(seldom.error(&d).to_bits(), e.to_bits(), "tick {k}");
            }
            let scratch: f64 = (0..g.tile_count())
                .map(|t| {
                    g.tile_rect(t)
                        .cells()
                        .map(|(ix, iy)| {
                            let i = g.index(ix, iy);
                            let lambda: f32 = maps.iter().map(|m| m.value(i)).sum();
                            d.weighted_penalty(i, lambda)
                        })
                        .sum::<f64>()
                })
                .sum::<f64>()
                / d.total_priority();
            assert_eq!(e.to_bits(), scratch.to_bits(), "tick {k}");
        }
        assert!(often.error(&d) < 0.9);
    }
}
