//! Where the robots start: fixed, or drawn from a seed.

use nalgebra::Vector2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{Scenario, ScenarioError, err};

impl Scenario {
    /// The start positions: `team.starts` if given, else drawn uniformly at random over the
    /// free part of the domain from `seed`, with no two robots' discs overlapping.
    pub fn start_positions(&self, seed: u64) -> Result<Vec<Vector2<f64>>, ScenarioError> {
        if let Some(starts) = &self.team.starts {
            return Ok(starts.iter().map(|s| Vector2::new(s[0], s[1])).collect());
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let r = self.team.radius;
        let mut starts: Vec<Vector2<f64>> = Vec::with_capacity(self.team.robots);
        for i in 0..self.team.robots {
            let free = self.draw_free_place(&mut rng, |p| {
                starts.iter().all(|q| (p - q).norm() >= 2.0 * r + 1e-6)
            });
            if let Some(p) = free {
                starts.push(p);
            } else {
                return Err(err(
                    "team.robots",
                    format!(
                        "no free start position found for robot {i}: the domain is too crowded"
                    ),
                ));
            }
        }
        Ok(starts)
    }

    /// A place drawn uniformly (up to 100,000 tries) where a robot's disc fits clear of the
    /// walls and where `also` holds.
    pub(crate) fn draw_free_place(
        &self,
        rng: &mut ChaCha8Rng,
        also: impl Fn(Vector2<f64>) -> bool,
    ) -> Option<Vector2<f64>> {
        let r = self.team.radius;
        let [lx, ly] = self.domain.size;
        (0..100_000)
            .map(|_| Vector2::new(rng.random_range(r..=lx - r), rng.random_range(r..=ly - r)))
            .find(|p| self.start_is_free(*p) && also(*p))
    }
}
