//! The team's true coverage `Λ(t, x) = Σ_i Λ_i(t, x)` and the domain error `e_{D_x}` (4).

use crate::coverage_map::CoverageMap;
use crate::domain::Domain;
use crate::grid::{CellRect, Grid, TILE_CELLS};

/// The true coverage of the whole team, summed from every robot's own map, with the domain
/// error `e_{D_x}(t)` of eq. (4) kept up to date incrementally: a per-cell cache of
/// `P(Υ_x) Φ(x)` and per-tile sums recomputed only where coverage changed, so the error is
/// exact (no drift from adding and subtracting) and cheap.
#[derive(Clone, Debug)]
pub struct TeamCoverage {
    total: Vec<f32>,
    weighted_penalty: Vec<f64>,
    tile_sums: Vec<f64>,
    noncovered: usize,
    total_priority: f64,
}

impl TeamCoverage {
    /// Nothing covered yet: `e_{D_x}(0) = 1`.
    pub fn new(domain: &Domain) -> TeamCoverage {
        let grid = domain.grid();
        let mut team = TeamCoverage {
            total: vec![0.0; grid.storage_len()],
            weighted_penalty: vec![0.0; grid.storage_len()],
            tile_sums: vec![0.0; grid.tile_count()],
            noncovered: 0,
            total_priority: domain.total_priority(),
        };
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            team.weighted_penalty[i] = domain.weighted_penalty(i, 0.0);
            team.noncovered += usize::from(!domain.is_covered(i, 0.0));
        }
        for t in 0..grid.tile_count() {
            team.sum_tile(t);
        }
        team
    }

    /// Recomputes the cells of `rect` from the robots' own maps (`own[i]` is robot `i`'s).
    pub fn update<'a>(
        &mut self,
        domain: &Domain,
        own: impl Iterator<Item = &'a CoverageMap> + Clone,
        rect: CellRect,
    ) {
        let grid = domain.grid();
        let mut sum = [0.0f32; TILE_CELLS];
        for (t, clip) in grid.tile_clips(&rect) {
            sum.fill(0.0);
            for m in own.clone() {
                for (s, v) in sum.iter_mut().zip(m.tile(t)) {
                    *s += *v;
                }
            }
            let base = t * TILE_CELLS;
            let mut changed = false;
            for (ix, iy) in clip.cells() {
                let local = Grid::local_index(ix, iy);
                let (i, value) = (base + local, sum[local]);
                if value == self.total[i] {
                    continue;
                }
                changed = true;
                let before = domain.is_covered(i, self.total[i]);
                self.total[i] = value;
                self.weighted_penalty[i] = domain.weighted_penalty(i, value);
                match (before, domain.is_covered(i, value)) {
                    (false, true) => self.noncovered -= 1,
                    (true, false) => self.noncovered += 1,
                    _ => {}
                }
            }
            if changed {
                self.sum_tile(t);
            }
        }
    }

    fn sum_tile(&mut self, t: usize) {
        self.tile_sums[t] = self.weighted_penalty[t * TILE_CELLS..(t + 1) * TILE_CELLS]
            .iter()
            .sum();
    }

    /// `e_{D_x}(t) = ∫_{D_x} P(Υ_x) Φ dx / ∫_{D_x} Φ dx`, eq. (4).
    pub fn error(&self) -> f64 {
        self.tile_sums.iter().sum::<f64>() / self.total_priority
    }

    /// Number of grid cells not yet covered.
    pub fn noncovered(&self) -> usize {
        self.noncovered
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
        assert_eq!(team.error(), 1.0);
        let mut p = [Vector2::new(5.0, 5.0), Vector2::new(50.0, 30.0)];
        for k in 1..=60 {
            for r in 0..2 {
                let q = p[r] + Vector2::new(0.4, 0.3 - 0.6 * r as f64);
                let rect = maps[r].integrate_step(d.grid(), &act, p[r], q, 1.0, 2, k);
                p[r] = q;
                team.update(&d, maps.iter(), rect);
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
        assert!((team.error() - num / den).abs() < 1e-12);
        assert!(team.error() < 0.95 && team.error() > 0.5);
        assert_eq!(team.noncovered(), open);
    }
}
