//! The control law of Section II: local gradient law (6), global law (7), weights (8)(9),
//! global gain (23), combination (10) and speed law (11).

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::actuator::{Actuator, flat_disc_squared};
use crate::domain::Domain;
use crate::free_space::{blocked, clear_of};
use crate::grid::{TILE, TILE_CELLS};
use crate::map_memory::{LackSource, MapMemory};

/// The gains of one robot's control law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlGains {
    /// `β` of (8)(9): above 1 it emphasises the global strategy, below 1 the local one.
    pub beta: f64,
    /// `k_i` of (11): the robot's maximum speed.
    pub max_speed: f64,
    /// The form of `k_i^G` in (10): (23) unless a study says otherwise.
    pub global_gain: GlobalGain,
}

/// The form of the global gain `k_i^G(d)` of (10). Section II asks only for `k^G(0) = 0`,
/// `k^G` in `[0, 1]` and increasing with the distance `d = d_i^obj`; Section IV chooses (23).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GlobalGain {
    /// `tanh(2d / R)`, eq. (23).
    #[default]
    Tanh,
    /// `min(1, d / R)`: a linear ramp that saturates at one actuator range.
    Linear,
    /// `1` for `d > 0` (and `0` at the objective): the global term at full weight until
    /// the objective is reached.
    Step,
}

impl GlobalGain {
    /// `k_i^G(d)` for a robot of actuator range `range`.
    pub fn at(self, distance: f64, range: f64) -> f64 {
        match self {
            GlobalGain::Tanh => global_gain(distance, range),
            GlobalGain::Linear => (distance / range).min(1.0),
            GlobalGain::Step => {
                if distance > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// What the robot measures over its actuator domain `Ω_i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalTerms {
    /// `e_{Ω_i}(t)` of eq. (5).
    pub error: f64,
    /// `u_i^L(t)` of eq. (6) (in cell-area units: only its direction is used).
    pub gradient: Vector2<f64>,
    /// `∫_{Ω_i} |P Φ ∂α/∂r| ||p_i − x|| dx`, the magnitude `u_i^L` would have if every
    /// contribution pointed the same way; a gradient far below it is a symmetric
    /// neighbourhood, whose direction is taken as `0` (Section II).
    pub scale: f64,
}

/// The action of one robot for one tick, with its components as plotted in Fig. 4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Action {
    /// `u_i(t)` of eq. (11).
    pub velocity: Vector2<f64>,
    /// Its local component `û_i^L W_i^L (1 − e_{Ω_i}) k_i`.
    pub local: Vector2<f64>,
    /// Its global component `û_i^G k_i^G W_i^G (1 − e_{Ω_i}) k_i`.
    pub global: Vector2<f64>,
    /// `e_{Ω_i}(t)` of eq. (5).
    pub local_error: f64,
}

impl Action {
    /// No action: a robot that does not move (a dead one).
    pub fn still() -> Action {
        Action {
            velocity: Vector2::zeros(),
            local: Vector2::zeros(),
            global: Vector2::zeros(),
            local_error: 0.0,
        }
    }
}

/// Relative size under which the local gradient counts as null.
const NULL_GRADIENT: f64 = 1e-9;

/// Measures `e_{Ω_i}` (5) and `u_i^L` (6) for a robot at `p` (among walls with line of
/// sight, `Ω_i` is the part of the actuator disc the robot sees):
///
/// `e_{Ω_i} = ∫_{Ω_i} P(Υ_i) Φ dx / ∫_{Ω_i} Φ dx`,
/// `u_i^L = ∫_{Ω_i} P(Υ_i) Φ (∂α/∂r) (p_i − x) dx`.
///
/// Sign: `∂α/∂r ≤ 0` for every actuator that fades with distance, so `(∂α/∂r)(p_i − x)`
/// points from the robot towards `x`; (6) as printed therefore already points towards the
/// less-covered points, and it is used with the paper's sign.
pub fn local_terms(
    domain: &Domain,
    memory: &MapMemory,
    actuator: &(impl Actuator + ?Sized),
    p: Vector2<f64>,
) -> LocalTerms {
    // With line of sight, `Ω_i` is the part of the disc the robot sees.
    let occluders = domain.free_space().occluders(p, p, actuator.range());
    let sources = memory.sources();
    if sources.uniform().is_some() {
        terms_seen(domain, actuator, p, &occluders, Settled { memory })
    } else if sources.local_error == sources.objective && sources.gradient == LackSource::Own {
        let own = memory.own();
        let lack = OwnGradient { memory, own };
        terms_seen(domain, actuator, p, &occluders, lack)
    } else {
        terms_seen(domain, actuator, p, &occluders, PerTerm { memory })
    }
}

/// [`terms_over`] the cells the robot sees: two instances of the loop, so that the open
/// square's carries no wall test at all.
#[inline(always)]
fn terms_seen(
    domain: &Domain,
    actuator: &(impl Actuator + ?Sized),
    p: Vector2<f64>,
    occluders: &[crate::Rect],
    lack: impl LackWeights,
) -> LocalTerms {
    if occluders.is_empty() {
        terms_over(domain, actuator, p, |_| true, |_| true, lack)
    } else {
        terms_over(
            domain,
            actuator,
            p,
            |swept| clear_of(occluders, &swept),
            |x| !blocked(occluders, p, x),
            lack,
        )
    }
}

/// Where (5) and (6) read a cell's coverage, a tile at a time: the tile the error reads
/// and, where the gradient reads another source, that one (`None`: the same values).
/// `scratch` holds a tile made for the call (a sum over maps) if a source needs one.
trait LackWeights {
    fn tile<'s>(
        &'s self,
        t: usize,
        scratch: &'s mut [[f32; TILE_CELLS]; 2],
    ) -> (&'s [f32; TILE_CELLS], Option<&'s [f32; TILE_CELLS]>);
}

/// Every term reads the settled coverage.
struct Settled<'a> {
    memory: &'a MapMemory,
}

impl LackWeights for Settled<'_> {
    #[inline(always)]
    fn tile<'s>(
        &'s self,
        t: usize,
        _: &'s mut [[f32; TILE_CELLS]; 2],
    ) -> (&'s [f32; TILE_CELLS], Option<&'s [f32; TILE_CELLS]>) {
        (self.memory.settled_tile(t), None)
    }
}

/// The error reads the settled coverage, the gradient the robot's own map.
struct OwnGradient<'a> {
    memory: &'a MapMemory,
    own: &'a crate::CoverageMap,
}

impl LackWeights for OwnGradient<'_> {
    #[inline(always)]
    fn tile<'s>(
        &'s self,
        t: usize,
        _: &'s mut [[f32; TILE_CELLS]; 2],
    ) -> (&'s [f32; TILE_CELLS], Option<&'s [f32; TILE_CELLS]>) {
        (self.memory.settled_tile(t), Some(self.own.tile(t)))
    }
}

/// The error and the gradient read their own sources ([`crate::LackSources`]).
struct PerTerm<'a> {
    memory: &'a MapMemory,
}

impl LackWeights for PerTerm<'_> {
    #[inline(always)]
    fn tile<'s>(
        &'s self,
        t: usize,
        scratch: &'s mut [[f32; TILE_CELLS]; 2],
    ) -> (&'s [f32; TILE_CELLS], Option<&'s [f32; TILE_CELLS]>) {
        let sources = self.memory.sources();
        let [for_error, for_gradient] = scratch;
        let error = self.memory.tile_from(sources.local_error, t, for_error);
        if sources.gradient == sources.local_error {
            (error, None)
        } else {
            let gradient = self.memory.tile_from(sources.gradient, t, for_gradient);
            (error, Some(gradient))
        }
    }
}

/// [`local_terms`] over the cells of the actuator disc whose centre `x` has `sees(x)`;
/// `lack` gives cell `i`'s `P(Υ_i) Φ` for the error (5) and for the gradient (6). Inside
/// the actuator's flat disc `∂α/∂r = 0`: those cells weigh in the error only.
#[inline(always)]
fn terms_over(
    domain: &Domain,
    actuator: &(impl Actuator + ?Sized),
    p: Vector2<f64>,
    clear: impl Fn(crate::Rect) -> bool,
    sees: impl Fn(Vector2<f64>) -> bool,
    lack: impl LackWeights,
) -> LocalTerms {
    let (mut num, mut den, mut scale) = (0.0, 0.0, 0.0);
    let mut gradient = Vector2::zeros();
    // The cells of `Grid::disc(p, R)`, in its order, written out: this loop is hot.
    let grid = domain.grid();
    let range = actuator.range();
    let r2 = range * range;
    let flat2 = flat_disc_squared(actuator);
    let w = grid.cell_size();
    let rect = grid.rect_around_segment(p, p, range);
    let (x_first, x_last) = (
        (rect.x0 as f64 + 0.5) * w.x,
        (rect.x1.max(rect.x0 + 1) as f64 - 0.5) * w.x,
    );
    let mut scratch = [[0.0f32; TILE_CELLS]; 2];
    // The first column right of the robot.
    let split = (rect.x0..rect.x1)
        .find(|&ix| p.x - (ix as f64 + 0.5) * w.x < 0.0)
        .unwrap_or(rect.x1);
    for iy in rect.y0..rect.y1 {
        let y = (iy as f64 + 0.5) * w.y;
        let dy = p.y - y;
        if dy * dy > r2 {
            continue;
        }
        // The half rows left and right of the robot that no wall can shadow (every segment
        // from the robot to one of their cells lies in its box): seen without a test.
        let (y_lo, y_hi) = (y.min(p.y), y.max(p.y));
        let left = clear(crate::Rect::new(x_first, y_lo, p.x, y_hi));
        let right = clear(crate::Rect::new(p.x, y_lo, x_last, y_hi));
        for (columns, clear) in [(rect.x0..split, left), (split..rect.x1, right)] {
            // The columns tile by tile: the maps are looked up once a tile, not per cell.
            let mut from = columns.start;
            while from < columns.end {
                let to = columns.end.min((from / TILE + 1) * TILE);
                let t = grid.index(from, iy) / TILE_CELLS;
                let (error_tile, gradient_tile) = lack.tile(t, &mut scratch);
                for ix in from..to {
                    let dx = p.x - (ix as f64 + 0.5) * w.x;
                    let d2 = dx * dx + dy * dy;
                    if d2 > r2 {
                        continue;
                    }
                    if !clear && !sees(p - Vector2::new(dx, dy)) {
                        continue;
                    }
                    let i = grid.index(ix, iy);
                    let local = i % TILE_CELLS;
                    let coverage = error_tile[local];
                    let wp_error = domain.weighted_penalty(i, coverage);
                    num += wp_error;
                    den += domain.priority(i);
                    if d2 < flat2 {
                        continue; // adds exactly 0 to (6)
                    }
                    // The same coverage gives the same penalty: computed once.
                    let wp = match gradient_tile.map(|g| g[local]) {
                        Some(c) if c.to_bits() != coverage.to_bits() => {
                            domain.weighted_penalty(i, c)
                        }
                        _ => wp_error,
                    };
                    if wp > 0.0 {
                        let r = d2.sqrt();
                        let slope = actuator.action_slope(r);
                        gradient += Vector2::new(dx, dy) * (wp * slope);
                        scale += (wp * slope).abs() * r;
                    }
                }
                from = to;
            }
        }
    }
    LocalTerms {
        error: if den > 0.0 { num / den } else { 0.0 },
        gradient,
        scale,
    }
}

/// The weights of eqs. (8) and (9): `W^L = e_{Ω_i}^β`, `W^G = 1 − e_{Ω_i}^β`.
pub fn weights(local_error: f64, beta: f64) -> (f64, f64) {
    let w = local_error.clamp(0.0, 1.0).powf(beta);
    (w, 1.0 - w)
}

/// The global gain of eq. (23): `k_i^G(d) = tanh(2d / R)`; 0 at the objective, increasing.
pub fn global_gain(distance: f64, range: f64) -> f64 {
    (2.0 * distance / range).tanh()
}

/// The direction `û_i^L` extracted from `u_i^L` (Section II): the unit vector, or `0` when
/// the gradient is null (a symmetric neighbourhood).
pub fn local_direction(terms: &LocalTerms) -> Vector2<f64> {
    let n = terms.gradient.norm();
    if n > NULL_GRADIENT * terms.scale && n > 0.0 {
        terms.gradient / n
    } else {
        Vector2::zeros()
    }
}

/// The control law: (10) `û_i = W^L û^L + k^G(d) W^G û^G`, then (11)
/// `u_i = k_i (1 − e_{Ω_i}) û_i`. `heading` is the global law (7): `û_i^G` and the
/// distance `d_i^obj` ([`crate::navigation::global_direction`] in the open,
/// [`crate::Navigator::heading`] among walls).
pub fn control(
    gains: &ControlGains,
    terms: &LocalTerms,
    heading: (Vector2<f64>, f64),
    range: f64,
) -> Action {
    let e = terms.error.clamp(0.0, 1.0);
    let (w_local, w_global) = weights(e, gains.beta);
    let (u_global, distance) = heading;
    let k_global = gains.global_gain.at(distance, range);
    let speed = gains.max_speed * (1.0 - e);
    let local = local_direction(terms) * (w_local * speed);
    let global = u_global * (k_global * w_global * speed);
    Action {
        velocity: local + global,
        local,
        global,
        local_error: e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map_memory::LackSource;
    use crate::navigation::global_direction;
    use crate::test_support::{ACT, domain, walled};

    #[test]
    fn half_rows_no_wall_can_shadow_are_seen_as_with_a_test_per_cell() {
        let d = walled(true); // a wall x in [40, 42] up to y = 60
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let at = Vector2::new(44.0, 52.0);
        m.integrate_own(&d, &ACT, at, at + Vector2::new(3.0, 1.0), 4.0, 2, 1);
        m.flush(&d);
        for (x, y) in [
            (38.0, 50.0),
            (44.5, 50.0),
            (43.0, 58.0),
            (41.0, 63.5),
            (36.0, 66.0),
        ] {
            let p = Vector2::new(x, y);
            let occluders = d.free_space().occluders(p, p, ACT.range());
            assert!(!occluders.is_empty(), "{p:?}");
            // (5) and (6) over the disc's cells in row order, each tested for a wall.
            let (mut num, mut den, mut gradient) = (0.0, 0.0, Vector2::zeros());
            for (ix, iy) in d.grid().all().cells() {
                let (x, i) = (d.grid().centre(ix, iy), d.grid().index(ix, iy));
                let r = (p - x).norm();
                if (p - x).norm_squared() > 100.0 || blocked(&occluders, p, x) {
                    continue;
                }
                let wp = d.weighted_penalty(i, m.coverage(i));
                num += wp;
                den += d.priority(i);
                if r >= 5.0 && wp > 0.0 {
                    gradient += (p - x) * (wp * ACT.action_slope(r));
                }
            }
            let terms = local_terms(&d, &m, &ACT, p);
            assert_eq!(
                (terms.error, terms.gradient),
                (num / den, gradient),
                "{p:?}"
            );
        }
    }

    const GAINS: ControlGains = ControlGains {
        beta: 0.5,
        max_speed: 1.0,
        global_gain: GlobalGain::Tanh,
    };

    #[test]
    fn the_written_out_loop_visits_exactly_the_actuator_disc() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        m.integrate_own(
            &d,
            &ACT,
            Vector2::new(20.0, 20.0),
            Vector2::new(26.0, 21.0),
            9.0,
            4,
            1,
        );
        let p = Vector2::new(23.3, 27.1);
        let terms = local_terms(&d, &m, &ACT, p);
        let (mut num, mut den, mut grad) = (0.0, 0.0, Vector2::zeros());
        for (i, x) in d.grid().disc(p, ACT.range) {
            let wp = d.weighted_penalty(i, m.coverage(i));
            num += wp;
            den += d.priority(i);
            grad += (p - x) * (wp * ACT.action_slope((p - x).norm()));
        }
        assert!((terms.error - num / den).abs() < 1e-12);
        assert!((terms.gradient - grad).norm() < 1e-9 * grad.norm());
    }

    #[test]
    fn weights_and_gain_follow_eqs_8_9_23() {
        let (wl, wg) = weights(0.25, 0.5);
        assert!((wl - 0.5).abs() < 1e-15 && (wg - 0.5).abs() < 1e-15);
        assert_eq!(weights(1.0, 0.1), (1.0, 0.0));
        assert_eq!(weights(0.0, 2.0), (0.0, 1.0));
        assert_eq!(global_gain(0.0, 10.0), 0.0);
        assert!((global_gain(5.0, 10.0) - 1f64.tanh()).abs() < 1e-15);
        assert!(global_gain(6.0, 10.0) > global_gain(5.0, 10.0));
    }

    #[test]
    fn every_form_of_the_global_gain_meets_section_ii() {
        for g in [GlobalGain::Tanh, GlobalGain::Linear, GlobalGain::Step] {
            assert_eq!(g.at(0.0, 10.0), 0.0, "{g:?}: k^G(0) = 0");
            let mut last = 0.0;
            for k in 1..400 {
                let v = g.at(k as f64 * 0.1, 10.0);
                assert!(
                    v >= last && v <= 1.0 && v > 0.0,
                    "{g:?} at {}",
                    k as f64 * 0.1
                );
                last = v;
            }
        }
        assert_eq!(GlobalGain::Tanh.at(5.0, 10.0), global_gain(5.0, 10.0));
        assert_eq!(GlobalGain::Linear.at(5.0, 10.0), 0.5);
        assert_eq!(GlobalGain::Step.at(0.01, 10.0), 1.0);
    }

    /// Two robots: robot 0 covered a patch on the left, robot 1 one on the right, and
    /// robot 0 holds both maps. Its memory sum and its own map differ around `p`.
    fn two_maps(sources: crate::LackSources) -> MapMemory {
        let d = domain();
        let mut peer = MapMemory::new(&d, 2, 1, LackSource::Memory);
        let mut m = MapMemory::new(&d, 2, 0, sources);
        for k in 0..12 {
            let left = Vector2::new(44.0, 50.0 + 0.3 * k as f64);
            m.integrate_own(&d, &ACT, left, left, 1.0, 1, k + 1);
            let right = Vector2::new(55.0, 49.0);
            peer.integrate_own(&d, &ACT, right, right, 1.0, 1, k + 1);
        }
        m.merge(peer.maps());
        m.flush(&d);
        m
    }

    #[test]
    fn each_term_reads_the_lack_from_its_own_source() {
        use crate::LackSources;
        let d = domain();
        let p = Vector2::new(50.0, 51.0);
        let all = |s| local_terms(&d, &two_maps(LackSources::all(s)), &ACT, p);
        let (memory, own) = (all(LackSource::Memory), all(LackSource::Own));
        assert!(
            memory.error < own.error,
            "the peer's coverage counts in memory"
        );
        assert!(
            memory.gradient.x < 0.1 * own.gradient.x,
            "the peer's patch on the right turns the gradient: {memory:?} {own:?}"
        );
        // Every mixed reading takes its error from one and its gradient from the other,
        // whatever the objective terms read.
        for objective in [LackSource::Memory, LackSource::Own] {
            for (error_from, gradient_from) in [
                (LackSource::Memory, LackSource::Own),
                (LackSource::Own, LackSource::Memory),
            ] {
                let sources = LackSources {
                    gradient: gradient_from,
                    local_error: error_from,
                    objective,
                };
                let m = two_maps(sources);
                let t = local_terms(&d, &m, &ACT, p);
                let pick = |s| if s == LackSource::Memory { memory } else { own };
                assert_eq!(t.error, pick(error_from).error, "{sources:?}");
                assert_eq!(t.gradient, pick(gradient_from).gradient, "{sources:?}");
                assert_eq!(t.scale, pick(gradient_from).scale, "{sources:?}");
                let i = d.grid().index(50, 50);
                let expected = if objective == LackSource::Memory {
                    two_maps(LackSources::all(LackSource::Memory)).coverage(i)
                } else {
                    m.own().value(i)
                };
                assert_eq!(
                    m.coverage(i),
                    expected,
                    "the objective terms read {objective:?}"
                );
            }
        }
    }

    #[test]
    fn an_untouched_neighbourhood_gives_error_one_and_no_motion() {
        let d = domain();
        let m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let p = Vector2::new(50.0, 50.0);
        let terms = local_terms(&d, &m, &ACT, p);
        assert_eq!(terms.error, 1.0);
        let a = control(
            &GAINS,
            &terms,
            global_direction(p, Some(Vector2::new(80.0, 50.0))),
            10.0,
        );
        assert_eq!(a.velocity, Vector2::zeros(), "(11): speed k_i (1 - e) = 0");
    }

    #[test]
    fn the_local_law_points_towards_less_covered_points() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        // Cover the left part of the neighbourhood: the gradient must point right (+x).
        for k in 0..10 {
            m.integrate_own(
                &d,
                &ACT,
                Vector2::new(40.0, 50.0),
                Vector2::new(40.0, 50.0),
                1.0,
                1,
                k + 1,
            );
        }
        let p = Vector2::new(47.0, 50.0);
        let terms = local_terms(&d, &m, &ACT, p);
        assert!(terms.error < 1.0 && terms.error > 0.0);
        let u = local_direction(&terms);
        assert!(u.x > 0.99, "towards the uncovered side: {u:?}");
        let a = control(&GAINS, &terms, global_direction(p, None), 10.0);
        let (wl, _) = weights(terms.error, GAINS.beta);
        assert!(
            (a.velocity.norm() - wl * (1.0 - terms.error)).abs() < 1e-12,
            "(10)(11)"
        );
        assert_eq!(a.global, Vector2::zeros());
    }

    #[test]
    fn in_a_symmetric_neighbourhood_the_global_law_governs() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let p = Vector2::new(50.5, 50.5);
        // Uniform 40% coverage of everything (a symmetric neighbourhood).
        for k in 0..8 {
            m.integrate_own(&d, &ACT, p, p, 1.0, 1, k + 1);
        }
        let terms = local_terms(&d, &m, &ACT, p);
        assert_eq!(
            local_direction(&terms),
            Vector2::zeros(),
            "null by symmetry"
        );
        let obj = Vector2::new(50.5, 80.5);
        let a = control(&GAINS, &terms, global_direction(p, Some(obj)), 10.0);
        let (_, wg) = weights(terms.error, 0.5);
        let expected = (1.0 - terms.error) * wg * global_gain(30.0, 10.0);
        assert!((a.velocity - Vector2::new(0.0, expected)).norm() < 1e-12);
        assert_eq!(a.local, Vector2::zeros());
    }

    #[test]
    fn speed_never_exceeds_k_i() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut p = Vector2::new(30.0, 30.0);
        for k in 0..300 {
            let terms = local_terms(&d, &m, &ACT, p);
            let a = control(
                &GAINS,
                &terms,
                global_direction(p, Some(Vector2::new(70.0, 70.0))),
                10.0,
            );
            assert!(a.velocity.norm() <= GAINS.max_speed + 1e-12);
            let q = p + a.velocity;
            m.integrate_own(&d, &ACT, p, q, 1.0, 1, k + 1);
            p = q;
        }
        assert!(
            (p - Vector2::new(30.0, 30.0)).norm() > 5.0,
            "the robot got going"
        );
    }
}
