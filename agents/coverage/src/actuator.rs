//! Actuator models: the covering action `α_i(r)` of a robot on a point at distance `r`.

use serde::{Deserialize, Serialize};

/// A robot's covering action as a function of the distance `r = ||x − p_i||`.
///
/// Section II restricts actuators to a positive action inside the actuator domain `Ω_i` and
/// none outside; `range()` is the radius `R` of that (disc-shaped) domain.
pub trait Actuator {
    /// Radius `R` of the actuator domain `Ω_i`: `α(r) = 0` for `r > R`.
    fn range(&self) -> f64;
    /// The covering action `α(r)`, integrated over time in eq. (1).
    fn action(&self, r: f64) -> f64;
    /// Its derivative `∂α/∂r`, used by the local law (6).
    fn action_slope(&self, r: f64) -> f64;
    /// A radius below which the action is flat: `α(r) = α(0)` and `∂α/∂r = 0` exactly for
    /// every `r` under it (`r_m R` for (25)), so that loops over a disc may skip evaluating
    /// them there ([`flat_disc_squared`]). 0 when there is none.
    fn flat_radius(&self) -> f64 {
        0.0
    }
    /// `∫_{Ω_i} α dx = 2π ∫_0^R α(r) r dr`: the coverage a robot whose actuator disc lies
    /// wholly in the domain deposits per unit of time, eq. (1) (by the midpoint rule on
    /// 4096 rings).
    fn disc_rate(&self) -> f64 {
        let n = 4096;
        let dr = self.range() / n as f64;
        (0..n)
            .map(|k| {
                let r = (k as f64 + 0.5) * dr;
                self.action(r) * r
            })
            .sum::<f64>()
            * dr
            * std::f64::consts::TAU
    }
    /// `α(√d2)` where `d2 ≤ range²` and 0 beyond, for a row of squared distances at once:
    /// the same values as [`Actuator::action`], in a form a model may write for the
    /// compiler to vectorize (no branch per lane).
    #[inline]
    fn actions(&self, d2: &[f64; ROW], out: &mut [f64; ROW]) {
        let r2 = self.range() * self.range();
        for (o, &d2) in out.iter_mut().zip(d2) {
            *o = if d2 <= r2 {
                self.action(d2.sqrt())
            } else {
                0.0
            };
        }
    }
}

/// Lanes of [`Actuator::actions`]: one row of a tile.
pub const ROW: usize = crate::grid::TILE;

/// The squared distance under which [`Actuator::flat_radius`] holds even after the rounding
/// of `sqrt` and of the division by `R` in the actuator's own test: a margin of `1e-9`.
pub fn flat_disc_squared(actuator: &(impl Actuator + ?Sized)) -> f64 {
    let r = actuator.flat_radius() * (1.0 - 1e-9);
    r * r
}

/// The actuator model of Section IV, eq. (25): full action `α_M` up to `r_m R`, then a cubic
/// fall to zero at `R`:
///
/// `α(r̂) = α_M` for `r̂ < r_m`,
/// `α_M (1 + 2s³ − 3s²)` with `s = (r̂ − r_m)/(1 − r_m)` for `r_m ≤ r̂ ≤ 1`,
/// `0` for `r̂ > 1`, where `r̂ = r / R`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolynomialActuator {
    /// `α_M`, the maximum action (paper: 5).
    pub max_action: f64,
    /// `r_m`, the fraction of the range where the action is maximum (paper: 0.5).
    pub full_action_fraction: f64,
    /// `R`, the total actuator range (paper: 10).
    pub range: f64,
}

impl Actuator for PolynomialActuator {
    fn range(&self) -> f64 {
        self.range
    }

    fn action(&self, r: f64) -> f64 {
        let r_hat = r / self.range;
        let r_m = self.full_action_fraction;
        if r_hat < r_m {
            self.max_action
        } else if r_hat <= 1.0 {
            let s = (r_hat - r_m) / (1.0 - r_m);
            self.max_action * (1.0 + 2.0 * s * s * s - 3.0 * s * s)
        } else {
            0.0
        }
    }

    fn flat_radius(&self) -> f64 {
        self.full_action_fraction * self.range
    }

    #[inline]
    fn actions(&self, d2: &[f64; ROW], out: &mut [f64; ROW]) {
        let r2 = self.range * self.range;
        let r_m = self.full_action_fraction;
        for (o, &d2) in out.iter_mut().zip(d2) {
            // `action`'s arithmetic, every piece computed and one selected.
            let r_hat = d2.sqrt() / self.range;
            let s = (r_hat - r_m) / (1.0 - r_m);
            let fall = self.max_action * (1.0 + 2.0 * s * s * s - 3.0 * s * s);
            let outer = if r_hat <= 1.0 { fall } else { 0.0 };
            let inside = if r_hat < r_m { self.max_action } else { outer };
            *o = if d2 <= r2 { inside } else { 0.0 };
        }
    }

    fn action_slope(&self, r: f64) -> f64 {
        let r_hat = r / self.range;
        let r_m = self.full_action_fraction;
        if r_hat < r_m || r_hat > 1.0 {
            0.0
        } else {
            // d/dr of α_M(1 + 2s³ − 3s²), with ds/dr = 1 / ((1 − r_m) R).
            let s = (r_hat - r_m) / (1.0 - r_m);
            self.max_action * (6.0 * s * s - 6.0 * s) / ((1.0 - r_m) * self.range)
        }
    }
}

/// The actuator models a scenario can name; each implements [`Actuator`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum ActuatorModel {
    /// Eq. (25).
    Polynomial(PolynomialActuator),
}

impl Actuator for ActuatorModel {
    #[inline]
    fn range(&self) -> f64 {
        match self {
            ActuatorModel::Polynomial(a) => a.range(),
        }
    }
    #[inline]
    fn action(&self, r: f64) -> f64 {
        match self {
            ActuatorModel::Polynomial(a) => a.action(r),
        }
    }
    #[inline]
    fn action_slope(&self, r: f64) -> f64 {
        match self {
            ActuatorModel::Polynomial(a) => a.action_slope(r),
        }
    }
    #[inline]
    fn flat_radius(&self) -> f64 {
        match self {
            ActuatorModel::Polynomial(a) => a.flat_radius(),
        }
    }
    fn disc_rate(&self) -> f64 {
        match self {
            ActuatorModel::Polynomial(a) => a.disc_rate(),
        }
    }
    #[inline]
    fn actions(&self, d2: &[f64; ROW], out: &mut [f64; ROW]) {
        match self {
            ActuatorModel::Polynomial(a) => a.actions(d2, out),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: PolynomialActuator = PolynomialActuator {
        max_action: 5.0,
        full_action_fraction: 0.5,
        range: 10.0,
    };

    #[test]
    fn the_disc_rate_of_eq_25_is_its_closed_form() {
        // 2π ∫ α r dr: α_M r_m² R² / 2 over the flat part, and over the cubic
        // α_M R² (1 − r_m) ∫_0^1 (1 + 2s³ − 3s²)(r_m + (1 − r_m) s) ds
        // = α_M R² (1 − r_m) (r_m / 2 + (1 − r_m) 3 / 20).
        let (a, m, r) = (5.0, 0.5, 10.0);
        let exact = std::f64::consts::TAU
            * a
            * r
            * r
            * (m * m / 2.0 + (1.0 - m) * (m / 2.0 + (1.0 - m) * 3.0 / 20.0));
        assert!(
            (PAPER.disc_rate() - exact).abs() < 1e-4 * exact,
            "{}",
            PAPER.disc_rate()
        );
        assert!((PAPER.disc_rate() - 903.2).abs() < 0.1, "the issue's 903.2");
    }

    #[test]
    fn action_follows_eq_25() {
        assert_eq!(PAPER.action(0.0), 5.0);
        assert_eq!(PAPER.action(4.99), 5.0);
        assert!(
            (PAPER.action(5.0) - 5.0).abs() < 1e-12,
            "continuous at r_m R"
        );
        assert!(
            (PAPER.action(7.5) - 2.5).abs() < 1e-12,
            "half way down the cubic"
        );
        assert!(PAPER.action(10.0).abs() < 1e-12, "zero at R");
        assert_eq!(PAPER.action(10.01), 0.0);
    }

    #[test]
    fn slope_is_the_derivative_and_never_positive() {
        for k in 0..=120 {
            let r = k as f64 * 0.1;
            let h = 1e-6;
            let numeric = (PAPER.action(r + h) - PAPER.action(r - h)) / (2.0 * h);
            if (r - 5.0).abs() > 1e-3 && (r - 10.0).abs() > 1e-3 {
                assert!((PAPER.action_slope(r) - numeric).abs() < 1e-5, "r = {r}");
            }
            assert!(PAPER.action_slope(r) <= 0.0);
        }
        assert!((PAPER.action_slope(7.5) - (-1.5)).abs() < 1e-12);
    }

    #[test]
    fn a_row_of_actions_is_the_action_to_the_bit() {
        let odd = PolynomialActuator {
            max_action: 3.3,
            full_action_fraction: 0.37,
            range: 7.1,
        };
        for a in [PAPER, odd] {
            let r2 = a.range * a.range;
            let edges = [0.0, a.flat_radius(), a.range];
            let mut d2s: Vec<f64> = (0..4000).map(|k| k as f64 * 0.0371).collect();
            for e in edges {
                let mut x = e * e;
                for _ in 0..50 {
                    d2s.push(x);
                    d2s.push(f64::from_bits(x.to_bits() + 50));
                    x = f64::from_bits(x.to_bits().saturating_sub(1));
                }
            }
            for row in d2s.chunks(ROW) {
                let mut d2 = [r2 * 4.0; ROW];
                d2[..row.len()].copy_from_slice(row);
                let mut out = [f64::NAN; ROW];
                a.actions(&d2, &mut out);
                for (d2, got) in d2.iter().zip(out) {
                    let want = if *d2 <= r2 { a.action(d2.sqrt()) } else { 0.0 };
                    assert_eq!(got.to_bits(), want.to_bits(), "d2 = {d2}");
                }
            }
        }
    }

    #[test]
    fn inside_the_flat_disc_the_action_is_exactly_flat() {
        for a in [
            PAPER,
            PolynomialActuator {
                max_action: 3.3,
                full_action_fraction: 0.37,
                range: 7.1,
            },
        ] {
            let flat2 = flat_disc_squared(&a);
            assert!(flat2 > 0.0 && flat2.sqrt() < a.flat_radius());
            // The last representable squared distances below the bound, and a sweep.
            let mut d2 = flat2;
            for _ in 0..1000 {
                d2 = f64::from_bits(d2.to_bits() - 1);
                assert_eq!(a.action(d2.sqrt()), a.action(0.0));
                assert_eq!(a.action_slope(d2.sqrt()), 0.0);
            }
            for k in 0..10_000 {
                let r = flat2.sqrt() * k as f64 / 10_000.0;
                assert_eq!(a.action(r), a.action(0.0), "r = {r}");
                assert_eq!(a.action_slope(r), 0.0, "r = {r}");
            }
        }
    }
}
