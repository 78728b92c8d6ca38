//! [`LanePlan`]: the lanes of the sweep strategy, their speed and their share-out.

use std::ops::Range;

use nalgebra::Vector2;

use crate::actuator::Actuator;
use crate::actuator::ActuatorModel;
use crate::domain::Domain;
use crate::geometry::Rect;
use crate::grid::{CellRect, Grid};

/// Steps of the table of the lateral profile over `[0, R]`.
const PROFILE_STEPS: usize = 512;

/// What fixes a plan besides the domain and the actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepParams {
    /// The fraction of the highest speed at which the lanes still bring every point to
    /// its target that the robots sweep at, in `(0, 1]` (below 1: a margin for the
    /// robots' deviations from the lane, collisions and the tick's sampling of (1)).
    pub speed_margin: f64,
    /// The robots' disc radius: a lane keeps this far from the domain's edges.
    pub robot_radius: f64,
    /// The tick `dt`, so that a robot lands on a lane's end instead of overshooting it.
    pub dt: f64,
    /// The team's actuator and maximum speed `k` (before any robot's own overrides): every
    /// robot plans with these, so that all compute the same plan.
    pub team_actuator: ActuatorModel,
    pub team_max_speed: f64,
}

impl SweepParams {
    /// The speed margin a scenario that sets none sweeps with.
    pub const DEFAULT_SPEED_MARGIN: f64 = 0.97;

    /// The parameters of a team with `actuator` and maximum speed `max_speed`, robots of
    /// radius `robot_radius`, ticks of `dt`, and the default margin.
    pub fn new(actuator: ActuatorModel, max_speed: f64, robot_radius: f64, dt: f64) -> SweepParams {
        SweepParams {
            speed_margin: SweepParams::DEFAULT_SPEED_MARGIN,
            robot_radius,
            dt,
            team_actuator: actuator,
            team_max_speed: max_speed,
        }
    }
}

/// One piece of a lane: the part of lane `lane` between `from` and `to` (coordinates
/// along the lanes, `from < to`), and the cells it is responsible for.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    pub lane: usize,
    pub from: f64,
    pub to: f64,
    /// The box of the points nearer to this lane than to its neighbours, between the
    /// piece's ends (to the wall or the domain's edge where the piece ends a run).
    pub band: Rect,
    /// Whether `from` (and `to`) ends a run of the lane, at a wall or the domain's edge,
    /// rather than where a robot's share begins or ends mid-run.
    pub from_ends_run: bool,
    pub to_ends_run: bool,
}

/// The lanes of a sweep (boustrophedon) over the domain: parallel lines along its longer
/// side, at positions and speeds chosen so that a team sweeping every lane once at its
/// speed brings every point to its target `Λ*` in the least time, eq. (1) integrated along
/// straight lines with the actuator of (25). Walls along the lanes cut the domain into
/// slabs, each planned on its own (one speed per slab); walls across them cut lanes into
/// runs of passable cells. The runs, in boustrophedon order, are shared out in contiguous
/// stretches of equal length, one per robot, cut mid-lane where needed.
///
/// Every robot computes the same plan from what it knows before the start (the domain,
/// the actuator, the team's size): no communication is needed to share the work out.
#[derive(Clone, Debug, PartialEq)]
pub struct LanePlan {
    /// Which coordinate the lanes run along: 0 (lanes along `x`) or 1.
    along: usize,
    /// Positions of the lanes across them.
    lanes: Vec<f64>,
    /// The sweeping speed of each lane.
    speeds: Vec<f64>,
    /// The highest coverage at which a free point counts as covered.
    need: f64,
    pieces: Vec<Piece>,
    /// Robot `i`'s pieces: `shares[i]` indexes `pieces`.
    shares: Vec<Range<usize>>,
}

/// `g(y) = ∫ α(√(y² + s²)) ds` over the line at distance `y` from a robot's path: the
/// coverage a robot moving at unit speed along a straight line leaves at lateral offset
/// `y`, eq. (1) along a line; tabulated at `PROFILE_STEPS + 1` points of `[0, R]`.
fn lateral_profile(actuator: &(impl Actuator + ?Sized)) -> Vec<f64> {
    let range = actuator.range();
    (0..=PROFILE_STEPS)
        .map(|k| {
            let y = range * k as f64 / PROFILE_STEPS as f64;
            let half = (range * range - y * y).max(0.0).sqrt();
            let n = 256;
            let ds = 2.0 * half / n as f64;
            (0..n)
                .map(|i| {
                    let s = -half + (i as f64 + 0.5) * ds;
                    actuator.action((y * y + s * s).sqrt())
                })
                .sum::<f64>()
                * ds
        })
        .collect()
}

/// `g(|y|)` from the table, linearly interpolated; 0 beyond `R`.
fn profile_at(table: &[f64], range: f64, y: f64) -> f64 {
    let u = y.abs() / range * PROFILE_STEPS as f64;
    if u >= PROFILE_STEPS as f64 {
        return 0.0;
    }
    let k = u as usize;
    let f = u - k as f64;
    table[k] * (1.0 - f) + table[k + 1] * f
}

/// The lowest coverage, per unit of sweeping speed, that lanes at `lanes` (ascending)
/// leave at the cell centres `centres`: at each, the sum over the lanes within `R`.
fn lowest_coverage(table: &[f64], range: f64, lanes: &[f64], centres: &[f64]) -> f64 {
    centres
        .iter()
        .map(|&y| {
            let first = lanes.partition_point(|&l| l <= y - range);
            lanes[first..]
                .iter()
                .take_while(|&&l| l < y + range)
                .map(|&l| profile_at(table, range, y - l))
                .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min)
}

/// `n` lanes over `[lo, hi]`, the outer ones `edge` from its ends, evenly spaced.
fn evenly(n: usize, edge: f64, (lo, hi): (f64, f64)) -> Vec<f64> {
    if n == 1 {
        return vec![(lo + hi) / 2.0];
    }
    let step = (hi - lo - 2.0 * edge) / (n - 1) as f64;
    (0..n).map(|k| lo + edge + k as f64 * step).collect()
}

/// The parts of `[0, width]` (across the lanes) that no wall along the lanes covers: a
/// wall is along the lanes if it is at least as long that way as across.
fn slabs(walls: &[Rect], along: usize, width: f64) -> Vec<(f64, f64)> {
    let across = 1 - along;
    let mut cuts: Vec<(f64, f64)> = walls
        .iter()
        .filter(|w| w.max[along] - w.min[along] >= w.max[across] - w.min[across])
        .map(|w| (w.min[across].max(0.0), w.max[across].min(width)))
        .collect();
    cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut slabs = Vec::new();
    let mut at = 0.0;
    for (a, b) in cuts {
        if a > at {
            slabs.push((at, a));
        }
        at = f64::max(at, b);
    }
    if width > at {
        slabs.push((at, width));
    }
    slabs
}

/// Lanes over the slab `[lo, hi]` (cell centres `centres` in it), the outer ones at least
/// `radius` from its ends, and their speed: of a few counts and edge offsets, evenly
/// spaced, those that sweep the slab to `need` in the least time (lanes / speed, the
/// speed at most `max_speed`). `None` if no robot fits in the slab.
fn best_lanes(
    table: &[f64],
    range: f64,
    centres: &[f64],
    (lo, hi): (f64, f64),
    radius: f64,
    need: f64,
    max_speed: f64,
) -> Option<(Vec<f64>, f64)> {
    let width = hi - lo;
    if width < 2.0 * radius || centres.is_empty() {
        return None;
    }
    let edge_lo = radius;
    let edge_hi = range.min(width / 2.0).max(edge_lo);
    let mut best: Option<(f64, Vec<f64>, f64)> = None;
    let fewest = ((width / (2.0 * range)).floor() as usize).max(1);
    // Lanes closer than R / 2 overlap so much that they only cost time.
    let most = ((width / (0.5 * range)).ceil() as usize).max(fewest);
    const OFFSETS: usize = 40;
    for n in fewest..=most {
        for k in 0..=OFFSETS {
            let edge = edge_lo + (edge_hi - edge_lo) * k as f64 / OFFSETS as f64;
            let lanes = evenly(n, edge, (lo, hi));
            let speed = (lowest_coverage(table, range, &lanes, centres) / need).min(max_speed);
            let time = n as f64 / speed;
            if speed > 0.0 && best.as_ref().is_none_or(|b| time < b.0) {
                best = Some((time, lanes, speed));
            }
            if n == 1 {
                break;
            }
        }
    }
    best.map(|(_, lanes, speed)| (lanes, speed))
}

impl LanePlan {
    /// The plan for a team of `team` robots in `domain`, with the team's actuator and
    /// maximum speed of `params`.
    pub fn new(domain: &Domain, team: usize, params: &SweepParams) -> LanePlan {
        let actuator = &params.team_actuator;
        let max_speed = params.team_max_speed;
        let grid = domain.grid();
        let size = grid.size();
        let along = if size.x >= size.y { 0 } else { 1 };
        let across = 1 - along;
        let width = size[across];
        let cell = grid.cell_size()[across];
        let cells_across = if across == 0 { grid.nx() } else { grid.ny() };
        let need = domain
            .free_cells()
            .map(|i| domain.cover_level(i))
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let range = actuator.range();
        let table = lateral_profile(actuator);

        // Walls along the lanes cut the domain into slabs, each planned on its own (the
        // actuator does not reach across a wall, eq. (1) among walls).
        let mut lanes = Vec::new();
        let mut speeds = Vec::new();
        for (lo, hi) in slabs(domain.free_space().walls(), along, width) {
            let centres: Vec<f64> = (0..cells_across)
                .map(|j| (j as f64 + 0.5) * cell)
                .filter(|&c| c > lo && c < hi)
                .collect();
            let Some((slab_lanes, speed)) = best_lanes(
                &table,
                range,
                &centres,
                (lo, hi),
                params.robot_radius,
                need,
                max_speed,
            ) else {
                continue;
            };
            speeds.extend(slab_lanes.iter().map(|_| speed * params.speed_margin));
            lanes.extend(slab_lanes);
        }

        let runs = runs_of(domain, along, &lanes, params.robot_radius);
        let (pieces, shares) = share_out(domain, along, &lanes, &runs, team);
        LanePlan {
            along,
            lanes,
            speeds,
            need,
            pieces,
            shares,
        }
    }

    /// The sweeping speed of lane `lane` (at most the team's `k`).
    pub fn speed(&self, lane: usize) -> f64 {
        self.speeds[lane]
    }
    /// The highest coverage at which a free point counts as covered (`Λ*` of the most
    /// demanding point).
    pub fn need(&self) -> f64 {
        self.need
    }
    /// The positions of the lanes across them.
    pub fn lanes(&self) -> &[f64] {
        &self.lanes
    }
    /// Which coordinate the lanes run along (0: `x`).
    pub fn along(&self) -> usize {
        self.along
    }
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }
    /// Robot `id`'s share of the pieces.
    pub fn share(&self, id: usize) -> Range<usize> {
        self.shares.get(id).cloned().unwrap_or(0..0)
    }

    /// The point of lane `lane` at coordinate `s` along it.
    pub fn point(&self, lane: usize, s: f64) -> Vector2<f64> {
        let mut p = Vector2::zeros();
        p[self.along] = s;
        p[1 - self.along] = self.lanes[lane];
        p
    }

    /// The coordinate of `p` along the lanes.
    pub fn along_of(&self, p: Vector2<f64>) -> f64 {
        p[self.along]
    }

    /// The cells of `piece`'s band ahead of coordinate `s` along the lanes, towards `to`
    /// if `forward`, else towards `from` (the cell under `s` included).
    pub fn band_ahead(&self, grid: &Grid, piece: &Piece, s: f64, forward: bool) -> CellRect {
        let mut b = piece.band;
        let margin = grid.cell_size()[self.along];
        if forward {
            b.min[self.along] = (s - margin).max(b.min[self.along]);
        } else {
            b.max[self.along] = (s + margin).min(b.max[self.along]);
        }
        grid.rect_between(b.min, b.max)
    }

    /// The cells of `cells` (a part of `piece`'s band) within `half_width` of its lane.
    pub fn core(&self, grid: &Grid, piece: &Piece, cells: CellRect, half_width: f64) -> CellRect {
        let across = 1 - self.along;
        let mut lo = Vector2::zeros();
        let mut hi = grid.size();
        lo[across] = self.lanes[piece.lane] - half_width;
        hi[across] = self.lanes[piece.lane] + half_width;
        let core = grid.rect_between(lo, hi);
        CellRect {
            x0: cells.x0.max(core.x0),
            x1: cells.x1.min(core.x1).max(cells.x0.max(core.x0)),
            y0: cells.y0.max(core.y0),
            y1: cells.y1.min(core.y1).max(cells.y0.max(core.y0)),
        }
    }

    /// Whether a robot sweeping `piece` passes within `range` of `x`.
    pub fn reaches(&self, piece: &Piece, x: Vector2<f64>, range: f64) -> bool {
        let s = x[self.along].clamp(piece.from, piece.to);
        (self.point(piece.lane, s) - x).norm() < range
    }

    /// All the cells of `piece`'s band.
    pub fn band_cells(&self, grid: &Grid, piece: &Piece) -> CellRect {
        grid.rect_between(piece.band.min, piece.band.max)
    }
}

/// A run of a lane: the robot's centre may sweep from `a` to `b` (along); the run's cells
/// reach from `lo` to `hi` (the wall or edge beyond each end).
#[derive(Clone, Copy, Debug)]
struct Run {
    a: f64,
    b: f64,
    lo: f64,
    hi: f64,
}

/// The runs of each lane: maximal intervals (along) of passable cells, the robot's centre
/// kept `radius` from the domain's edges. In the open: one run per lane, the whole length.
fn runs_of(domain: &Domain, along: usize, lanes: &[f64], radius: f64) -> Vec<Vec<Run>> {
    let grid = domain.grid();
    let free = domain.free_space();
    let length = grid.size()[along];
    let cell = grid.cell_size()[along];
    let n_along = if along == 0 { grid.nx() } else { grid.ny() };
    let (lo, hi) = (radius, length - radius);
    lanes
        .iter()
        .map(|&l| {
            if free.is_open() {
                return vec![Run {
                    a: lo,
                    b: hi,
                    lo: 0.0,
                    hi: length,
                }];
            }
            let mut p = Vector2::zeros();
            p[1 - along] = l;
            let (cx, cy) = grid.cell_at(p);
            let mut runs = Vec::new();
            let mut start: Option<usize> = None;
            for k in 0..=n_along {
                let passable = k < n_along && {
                    let (ix, iy) = if along == 0 { (k, cy) } else { (cx, k) };
                    free.is_passable(grid.index(ix, iy))
                };
                match (passable, start) {
                    (true, None) => start = Some(k),
                    (false, Some(s)) => {
                        let a = ((s as f64 + 0.5) * cell).max(lo);
                        let b = ((k as f64 - 0.5) * cell).min(hi);
                        if b >= a {
                            // The cells between the run and the wall (too near it for a
                            // robot's centre) belong to the run's band too.
                            runs.push(Run {
                                a,
                                b,
                                lo: ((s as f64 - 1.0) * cell).max(0.0),
                                hi: ((k as f64 + 1.0) * cell).min(length),
                            });
                        }
                        start = None;
                    }
                    _ => {}
                }
            }
            runs
        })
        .collect()
}

/// Cuts the runs, in boustrophedon order (lane by lane, every other lane reversed), into
/// `team` stretches of equal length, and gives each piece its band.
fn share_out(
    domain: &Domain,
    along: usize,
    lanes: &[f64],
    runs: &[Vec<Run>],
    team: usize,
) -> (Vec<Piece>, Vec<Range<usize>>) {
    let size = domain.grid().size();
    let across = 1 - along;
    // A band reaches across half way to the neighbouring lanes (to the domain's edges
    // beyond the outer lanes), and along to the wall or edge where its piece ends a run.
    let band = |lane: usize, from: f64, to: f64, run: &Run| {
        let mut b = Rect::new(0.0, 0.0, 0.0, 0.0);
        b.min[across] = if lane == 0 {
            0.0
        } else {
            (lanes[lane - 1] + lanes[lane]) / 2.0
        };
        b.max[across] = if lane + 1 == lanes.len() {
            size[across]
        } else {
            (lanes[lane] + lanes[lane + 1]) / 2.0
        };
        b.min[along] = if from <= run.a + 1e-9 { run.lo } else { from };
        b.max[along] = if to >= run.b - 1e-9 { run.hi } else { to };
        b
    };
    let mut order: Vec<(usize, Run, bool)> = Vec::new();
    for (lane, lane_runs) in runs.iter().enumerate() {
        let reversed = lane % 2 == 1;
        let mut these: Vec<(usize, Run, bool)> =
            lane_runs.iter().map(|r| (lane, *r, reversed)).collect();
        if reversed {
            these.reverse();
        }
        order.extend(these);
    }
    let total: f64 = order.iter().map(|(_, r, _)| r.b - r.a).sum();
    let team = team.max(1);
    let boundary = |robot: usize| total * (robot + 1) as f64 / team as f64;
    let mut pieces = Vec::new();
    let mut shares = Vec::with_capacity(team);
    let (mut done, mut robot, mut first) = (0.0, 0, 0);
    for (lane, run, reversed) in order {
        // Walk the run in its direction, cutting it where a robot's share ends.
        let length = run.b - run.a;
        let mut start = 0.0;
        loop {
            let left = length - start;
            let cut = robot + 1 < team && done + left > boundary(robot) + 1e-9;
            let len = if cut { boundary(robot) - done } else { left };
            let (from, to) = if reversed {
                (run.b - start - len, run.b - start)
            } else {
                (run.a + start, run.a + start + len)
            };
            if len > 1e-9 || (!cut && length <= 1e-9) {
                pieces.push(Piece {
                    lane,
                    from,
                    to,
                    band: band(lane, from, to, &run),
                    from_ends_run: from <= run.a + 1e-9,
                    to_ends_run: to >= run.b - 1e-9,
                });
            }
            done += len;
            start += len;
            if !cut {
                break;
            }
            shares.push(first..pieces.len());
            first = pieces.len();
            robot += 1;
        }
    }
    shares.push(first..pieces.len());
    while shares.len() < team {
        shares.push(pieces.len()..pieces.len());
    }
    (pieces, shares)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{ACT, domain, walled};

    fn params() -> SweepParams {
        SweepParams::new(ActuatorModel::Polynomial(ACT), 1.0, 0.5, 0.2)
    }

    #[test]
    fn the_lateral_profile_integrates_to_the_disc_rate() {
        let table = lateral_profile(&ACT);
        let n = 2000;
        let dy = 2.0 * ACT.range / n as f64;
        let total: f64 = (0..n)
            .map(|k| profile_at(&table, ACT.range, -ACT.range + (k as f64 + 0.5) * dy))
            .sum::<f64>()
            * dy;
        assert!((total - ACT.disc_rate()).abs() < 1e-3 * total, "{total}");
        // Along the path itself: 2 ∫_0^R α = 2 (α_M r_m R + α_M (1 − r_m) R / 2).
        assert!((table[0] - 75.0).abs() < 1e-2, "{}", table[0]);
    }

    /// Every lane swept once at its speed brings every cell centre across the domain to
    /// the target (the margin included), and no lane is faster than `k`.
    #[test]
    fn lanes_swept_at_their_speeds_bring_every_point_to_its_target() {
        let d = domain();
        let p = params();
        let plan = LanePlan::new(&d, 4, &p);
        let table = lateral_profile(&ACT);
        for j in 0..100 {
            let y = j as f64 + 0.5;
            let got: f64 = (0..plan.lanes().len())
                .map(|k| profile_at(&table, ACT.range, y - plan.lanes()[k]) / plan.speed(k))
                .sum();
            assert!(got >= 100.0 - 1e-9, "cell {j}: {got}");
        }
        for k in 0..plan.lanes().len() {
            assert!(plan.speed(k) > 0.0 && plan.speed(k) <= 1.0);
        }
        // The paper's square: 8 lanes, about 13 apart, each at about 0.6.
        assert_eq!(plan.lanes().len(), 8, "{:?}", plan.lanes());
    }

    /// The shares are contiguous stretches of equal length that cover every run once.
    #[test]
    fn shares_are_equal_and_cover_every_lane_once() {
        for team in [1, 3, 4, 7] {
            let d = domain();
            let plan = LanePlan::new(&d, team, &params());
            let length =
                |r: Range<usize>| -> f64 { plan.pieces()[r].iter().map(|p| p.to - p.from).sum() };
            let total = length(0..plan.pieces().len());
            assert!((total - plan.lanes().len() as f64 * 99.0).abs() < 1e-6);
            let mut next = 0;
            for id in 0..team {
                let share = plan.share(id);
                assert_eq!(share.start, next, "team {team}: contiguous");
                next = share.end;
                let l = length(share);
                assert!((l - total / team as f64).abs() < 1e-6, "team {team}: {l}");
            }
            assert_eq!(next, plan.pieces().len());
            // Per lane, the pieces tile [0.5, 99.5] without overlap.
            for lane in 0..plan.lanes().len() {
                let mut spans: Vec<(f64, f64)> = plan
                    .pieces()
                    .iter()
                    .filter(|p| p.lane == lane)
                    .map(|p| (p.from, p.to))
                    .collect();
                spans.sort_by(|a, b| a.0.total_cmp(&b.0));
                assert!((spans[0].0 - 0.5).abs() < 1e-9);
                assert!((spans[spans.len() - 1].1 - 99.5).abs() < 1e-9);
                for w in spans.windows(2) {
                    assert!((w[0].1 - w[1].0).abs() < 1e-9, "lane {lane}: {spans:?}");
                }
            }
        }
    }

    /// Among walls, lanes are cut where a wall crosses them: every point of every piece is
    /// a place a robot's centre can be, and the pieces' bands hold every free cell.
    #[test]
    fn among_walls_pieces_keep_to_passable_cells_and_bands_hold_every_free_cell() {
        let d = walled(true);
        let plan = LanePlan::new(&d, 4, &params());
        let g = d.grid();
        let mut in_band = vec![false; g.storage_len()];
        for piece in plan.pieces() {
            let steps = ((piece.to - piece.from) / 0.25).ceil() as usize;
            for k in 0..=steps {
                let s = piece.from + (piece.to - piece.from) * k as f64 / steps.max(1) as f64;
                let (ix, iy) = g.cell_at(plan.point(piece.lane, s));
                assert!(
                    d.free_space().is_passable(g.index(ix, iy)),
                    "{piece:?} at {s}"
                );
            }
            for (ix, iy) in plan.band_cells(g, piece).cells() {
                in_band[g.index(ix, iy)] = true;
            }
        }
        for i in d.free_cells() {
            assert!(in_band[i], "free cell {i} in no band");
        }
        // The wall (x in [40, 42], y < 60) cuts the lanes below its top in two.
        let below = plan.lanes().iter().filter(|&&y| y < 60.0).count();
        let cut = (0..plan.lanes().len())
            .filter(|&k| {
                plan.pieces().iter().any(|p| p.lane == k && p.to < 41.0)
                    && plan.pieces().iter().any(|p| p.lane == k && p.from > 41.0)
            })
            .count();
        assert_eq!(cut, below);
    }

    #[test]
    fn walls_along_the_lanes_cut_the_domain_into_slabs() {
        let walls = [
            Rect::new(0.0, 43.0, 20.0, 44.0),
            Rect::new(28.0, 43.0, 72.0, 44.0),
        ];
        assert_eq!(slabs(&walls, 0, 100.0), vec![(0.0, 43.0), (44.0, 100.0)]);
        // A wall across the lanes cuts none.
        assert_eq!(
            slabs(&[Rect::new(49.0, 0.0, 51.0, 45.0)], 0, 100.0),
            vec![(0.0, 100.0)]
        );
    }
}
