//! Coverage lack (2)(3) and the penalisation function P (24).

use std::f64::consts::PI;

/// Coverage lack of a point, eqs. (2) and (3): `Υ = 1 − Λ(t, x) / Λ*(x)`.
///
/// With a single robot's coverage `Λ_i` this is `Υ_{i_x}` (2); with the team's summed
/// coverage `Λ = Σ_i Λ_i` it is the global lack `Υ_x` (3).
#[inline]
pub fn coverage_lack(coverage: f64, target: f64) -> f64 {
    1.0 - coverage / target
}

/// The penalisation of a coverage lack, eq. (24):
/// `P(Υ) = 0` for `Υ < 0`, `½(1 − cos(πΥ))` for `0 ≤ Υ ≤ 1`, `1` for `Υ > 1`.
///
/// It satisfies the requirements of Section II: `0 < P ≤ 1` for `Υ > 0`, `P = 0` for
/// `Υ ≤ 0`, and `∂P/∂Υ ≥ 0`.
///
/// It is the hottest function of a run (every cell of every robot's actuator domain, every
/// tick), so it is evaluated as `sin²(πΥ/2)`, the same function, with `sin` on
/// `[0, π/2]` by its Taylor polynomial to degree 17 (error below 5e-14; see the test
/// against `cos`), several times cheaper than a general-purpose `cos`.
#[inline]
pub fn penalty(lack: f64) -> f64 {
    if lack <= 0.0 {
        0.0
    } else if lack >= 1.0 {
        1.0
    } else {
        let s = half_turn_sin(lack);
        s * s
    }
}

/// `sin(πΥ/2)` for `Υ ∈ [0, 1]`: Horner's form of the Taylor series to `x^17`.
#[inline]
fn half_turn_sin(lack: f64) -> f64 {
    let x = 0.5 * PI * lack;
    let x2 = x * x;
    let mut p = 1.0 - x2 * (1.0 / 272.0);
    for inv in [
        1.0 / 210.0,
        1.0 / 156.0,
        1.0 / 110.0,
        1.0 / 72.0,
        1.0 / 42.0,
        1.0 / 20.0,
        1.0 / 6.0,
    ] {
        p = 1.0 - x2 * inv * p;
    }
    x * p
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn lack_is_one_uncovered_and_zero_at_target() {
        assert_eq!(coverage_lack(0.0, 100.0), 1.0);
        assert_eq!(coverage_lack(100.0, 100.0), 0.0);
        assert!(
            coverage_lack(150.0, 100.0) < 0.0,
            "excess coverage is a negative lack"
        );
        assert_eq!(coverage_lack(25.0, 100.0), 0.75);
    }

    #[test]
    fn penalty_matches_eq_24() {
        assert_eq!(penalty(-0.3), 0.0);
        assert_eq!(penalty(0.0), 0.0);
        assert!((penalty(0.5) - 0.5).abs() < 1e-15);
        assert!((penalty(0.25) - 0.5 * (1.0 - (PI / 4.0).cos())).abs() < 1e-15);
        assert_eq!(penalty(1.0), 1.0);
        assert_eq!(penalty(7.0), 1.0);
    }

    #[test]
    fn the_fast_form_is_eq_24_to_rounding() {
        let worst = (0..=1_000_000)
            .map(|k| {
                let lack = k as f64 / 1_000_000.0;
                (penalty(lack) - 0.5 * (1.0 - (PI * lack).cos())).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-13, "{worst}");
    }

    proptest! {
        #[test]
        fn penalty_is_bounded_and_monotone(a in -2.0f64..3.0, b in -2.0f64..3.0) {
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            prop_assert!(penalty(lo) <= penalty(hi));
            prop_assert!((0.0..=1.0).contains(&penalty(a)));
            prop_assert_eq!(penalty(a) > 0.0, a > 0.0);
        }
    }
}
