//! [`Sweeper`]: one robot following the lane plan.

use std::sync::Arc;

use nalgebra::Vector2;

use super::lane_plan::{LanePlan, SweepParams};
use crate::actuator::Actuator;
use crate::controller::{Action, LocalTerms};
use crate::domain::Domain;
use crate::grid::CellRect;
use crate::map_memory::MapMemory;
use crate::navigation::Navigator;

/// How far ahead on its lane a sweeping robot aims (it steers back onto the lane when
/// pushed off it).
const LOOKAHEAD: f64 = 2.0;
/// A point counts as reached this near.
const REACHED: f64 = 1e-3;
/// Ticks without progress after which a robot gives its goal up (blocked by a peer or a
/// wall); what it leaves is taken up later as a spot.
const STALL_TICKS: u32 = 50;
/// Ticks without progress after which a moving robot turns aside, `SIDESTEP` to its
/// right of its heading (two robots that block each other head-on both keep right, and
/// pass).
const SIDESTEP_TICKS: u32 = 10;
const SIDESTEP: f64 = std::f64::consts::FRAC_PI_3;
/// Of the non-covered cells nearest in a straight line, how many are compared by their
/// geodesic distance when choosing a spot.
const SPOT_CANDIDATES: usize = 8;

/// What a robot of the sweep strategy is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Goal {
    /// Sweeping a piece of a lane: going to its start, then along it.
    Piece {
        piece: usize,
        /// From `from` to `to` (else back).
        forward: bool,
        stage: Stage,
    },
    /// Standing on a non-covered grid cell until it is covered.
    Spot { cell: (usize, usize), stage: Stage },
    /// Nothing left that the robot knows of.
    Idle,
}

/// The stages of a goal.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stage {
    /// Going to the start (of a piece, or the spot).
    Approach,
    /// Dwelling at the start of a piece that ends a run, until the cells between it and
    /// the wall or edge are covered.
    DwellStart,
    /// Along the piece.
    Sweep,
    /// Dwelling at its end, likewise; or standing on the spot.
    DwellEnd,
}

/// Progress watch: the distance left at the last tick that made progress, and the ticks
/// since then.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Progress {
    best: f64,
    stalled: u32,
}

impl Progress {
    const START: Progress = Progress {
        best: f64::INFINITY,
        stalled: 0,
    };

    /// Records `left`; whether the goal has stalled.
    fn stalled(&mut self, left: f64) -> bool {
        if left < self.best - 1e-6 {
            self.best = left;
            self.stalled = 0;
        } else {
            self.stalled += 1;
        }
        self.stalled > STALL_TICKS
    }
}

/// What a robot has at hand at a tick: the domain, its memory of maps and navigator, its
/// position and maximum speed `k_i`, and its local error `e_{Ω_i}` (5).
struct Here<'a> {
    domain: &'a Domain,
    memory: &'a mut MapMemory,
    nav: &'a mut Navigator,
    p: Vector2<f64>,
    max_speed: f64,
    error: f64,
}

/// One robot of the sweep strategy. In order, it
/// 1. sweeps its share of the plan's pieces, each from its nearer end, at the plan's speed
///    where its actuator disc holds points below target (eq. (5): `e_{Ω_i} > 0`) and at
///    full speed `k_i` where it does not, dwelling at the ends of runs (walls, the
///    domain's edges) until the cells beyond them are covered; a piece whose band it
///    believes covered (its memory of maps, Section II) is skipped, or left where the rest
///    of its band is;
/// 2. stands on the non-covered cells left in its share's bands, nearest first, until each
///    is covered;
/// 3. takes the other pieces whose bands it believes not covered, nearest first (a dead
///    robot's share, or a peer's that is late or out of reach of its maps), as in 1;
/// 4. stands on any non-covered cell it knows of, nearest first, as in 2.
#[derive(Clone, Debug)]
pub struct Sweeper {
    plan: Arc<LanePlan>,
    params: SweepParams,
    id: usize,
    done: Vec<bool>,
    goal: Option<Goal>,
    progress: Progress,
    /// Ticks spent dwelling at the current end.
    dwelt: u32,
    /// A spot given up (blocked), not taken again at the next choice unless it is the only
    /// one left.
    barred: Option<(usize, usize)>,
}

impl Sweeper {
    pub fn new(plan: Arc<LanePlan>, params: SweepParams, id: usize) -> Sweeper {
        Sweeper {
            done: vec![false; plan.pieces().len()],
            plan,
            params,
            id,
            goal: None,
            progress: Progress::START,
            dwelt: 0,
            barred: None,
        }
    }

    pub fn plan(&self) -> &LanePlan {
        &self.plan
    }

    /// The action of this tick for a robot at `p` with maximum speed `max_speed` and
    /// full action `max_action` (`α_M`), whose local terms (5)(6) are `terms`.
    #[allow(clippy::too_many_arguments)] // what a robot has at a tick, as `Agent` holds it
    pub fn act(
        &mut self,
        domain: &Domain,
        memory: &mut MapMemory,
        nav: &mut Navigator,
        p: Vector2<f64>,
        max_speed: f64,
        max_action: f64,
        terms: &LocalTerms,
    ) -> Action {
        let action = |velocity: Vector2<f64>| Action {
            velocity,
            local: Vector2::zeros(),
            global: velocity,
            local_error: terms.error.clamp(0.0, 1.0),
        };
        let mut here = Here {
            domain,
            memory,
            nav,
            p,
            max_speed,
            error: terms.error,
        };
        // The longest a robot dwells at an end: what the flat part of the actuator gives
        // the most demanding point in that time is its whole target.
        let dwell_cap = (self.plan.need() / max_action / self.params.dt).ceil() as u32;
        // A few passes: a goal may end (or be found reached) and the next begin at once.
        for _ in 0..8 {
            let goal = match self.goal {
                Some(g) => g,
                None => {
                    let g = self.choose(&mut here);
                    self.goal = Some(g);
                    self.progress = Progress::START;
                    self.dwelt = 0;
                    g
                }
            };
            let step = match goal {
                Goal::Idle => return action(Vector2::zeros()),
                Goal::Piece {
                    piece,
                    forward,
                    stage,
                } => self.piece_step(&mut here, dwell_cap, piece, forward, stage),
                Goal::Spot { cell, stage } => self.spot_step(&mut here, cell, stage),
            };
            match step {
                Step::Move(v, left) => {
                    if self.progress.stalled(left) {
                        self.give_up();
                        continue;
                    }
                    if self.progress.stalled > SIDESTEP_TICKS {
                        return action(nalgebra::Rotation2::new(-SIDESTEP) * v);
                    }
                    return action(v);
                }
                Step::Dwell => return action(Vector2::zeros()),
                Step::Next(stage) => {
                    self.goal = Some(match goal {
                        Goal::Piece { piece, forward, .. } => Goal::Piece {
                            piece,
                            forward,
                            stage,
                        },
                        Goal::Spot { cell, .. } => Goal::Spot { cell, stage },
                        Goal::Idle => Goal::Idle,
                    });
                    self.progress = Progress::START;
                    self.dwelt = 0;
                }
                Step::Done => self.give_up(),
            }
        }
        action(Vector2::zeros())
    }

    /// The current goal is over (reached, or given up): a piece counts as done; a spot
    /// given up is barred from the next choice.
    fn give_up(&mut self) {
        self.barred = match self.goal {
            Some(Goal::Spot { cell, .. }) if self.progress.stalled > STALL_TICKS => Some(cell),
            _ => None,
        };
        if let Some(Goal::Piece { piece, .. }) = self.goal {
            self.done[piece] = true;
        }
        self.goal = None;
    }

    fn piece_step(
        &mut self,
        here: &mut Here,
        dwell_cap: u32,
        k: usize,
        forward: bool,
        stage: Stage,
    ) -> Step {
        let (domain, p) = (here.domain, here.p);
        let plan = Arc::clone(&self.plan);
        let piece = &plan.pieces()[k];
        let (start, end) = if forward {
            (piece.from, piece.to)
        } else {
            (piece.to, piece.from)
        };
        let (start_ends_run, end_ends_run) = if forward {
            (piece.from_ends_run, piece.to_ends_run)
        } else {
            (piece.to_ends_run, piece.from_ends_run)
        };
        let grid = domain.grid();
        let s = plan.along_of(p);
        match stage {
            Stage::Approach => {
                let (direction, d) =
                    here.nav
                        .heading(domain, p, Some(plan.point(piece.lane, start)));
                if d <= REACHED {
                    return Step::Next(if start_ends_run {
                        Stage::DwellStart
                    } else {
                        Stage::Sweep
                    });
                }
                Step::Move(direction * here.max_speed.min(d / self.params.dt), d)
            }
            Stage::DwellStart | Stage::DwellEnd => {
                // The cells from the robot to the wall or edge behind (at the start) or
                // ahead (at the end).
                let towards_end = stage == Stage::DwellEnd;
                let beyond = plan.band_ahead(grid, piece, s, forward == towards_end);
                // Only its core: the points towards the neighbouring lanes get their share
                // from those lanes' ends too.
                let beyond =
                    plan.core(grid, piece, beyond, self.params.team_actuator.flat_radius());
                self.dwelt += 1;
                if self.dwelt > dwell_cap || here.memory.is_rect_covered(domain, &beyond) {
                    return if towards_end {
                        Step::Done
                    } else {
                        Step::Next(Stage::Sweep)
                    };
                }
                Step::Dwell
            }
            Stage::Sweep => {
                let left = if forward { end - s } else { s - end };
                if left <= REACHED {
                    return if end_ends_run {
                        Step::Next(Stage::DwellEnd)
                    } else {
                        Step::Done
                    };
                }
                if here.error <= 0.0
                    && here
                        .memory
                        .is_rect_covered(domain, &plan.band_ahead(grid, piece, s, forward))
                {
                    return Step::Done;
                }
                let speed = if here.error > 0.0 {
                    plan.speed(piece.lane).min(here.max_speed)
                } else {
                    here.max_speed
                };
                let ahead = left.min(LOOKAHEAD);
                let aim = plan.point(piece.lane, if forward { s + ahead } else { s - ahead });
                let to_aim = aim - p;
                let d = to_aim.norm();
                let direction = if d > 0.0 {
                    to_aim / d
                } else {
                    Vector2::zeros()
                };
                Step::Move(direction * speed.min(left / self.params.dt), left)
            }
        }
    }

    fn spot_step(&mut self, here: &mut Here, cell: (usize, usize), stage: Stage) -> Step {
        let (domain, p) = (here.domain, here.p);
        let grid = domain.grid();
        let one = CellRect {
            x0: cell.0,
            x1: cell.0 + 1,
            y0: cell.1,
            y1: cell.1 + 1,
        };
        if here.memory.is_rect_covered(domain, &one) {
            return Step::Done;
        }
        if stage == Stage::DwellEnd {
            return Step::Dwell;
        }
        let (direction, d) = here
            .nav
            .heading(domain, p, Some(grid.centre(cell.0, cell.1)));
        if d <= REACHED {
            return Step::Next(Stage::DwellEnd);
        }
        Step::Move(direction * here.max_speed.min(d / self.params.dt), d)
    }

    /// The next goal (see [`Sweeper`] for the order).
    fn choose(&mut self, here: &mut Here) -> Goal {
        let domain = here.domain;
        let plan = Arc::clone(&self.plan);
        let own = plan.share(self.id);
        let all = 0..plan.pieces().len();
        let bands = |range: std::ops::Range<usize>| -> Vec<CellRect> {
            range
                .map(|k| plan.band_cells(domain.grid(), &plan.pieces()[k]))
                .collect()
        };
        self.next_piece(here, own.clone())
            .or_else(|| self.nearest_spot(here, &bands(own.clone()), Some(own)))
            .or_else(|| self.next_piece(here, all))
            .or_else(|| self.nearest_spot(here, &[domain.grid().all()], None))
            .unwrap_or(Goal::Idle)
    }

    /// Of `candidates`, the piece not done whose band is not covered in the robot's memory
    /// with the nearest end (ties: the first).
    fn next_piece(&mut self, here: &mut Here, candidates: std::ops::Range<usize>) -> Option<Goal> {
        let (domain, p) = (here.domain, here.p);
        let plan = Arc::clone(&self.plan);
        let mut best: Option<(f64, usize, bool)> = None;
        for k in candidates {
            if self.done[k] {
                continue;
            }
            let piece = &plan.pieces()[k];
            if here
                .memory
                .is_rect_covered(domain, &plan.band_cells(domain.grid(), piece))
            {
                self.done[k] = true;
                continue;
            }
            for (forward, s) in [(true, piece.from), (false, piece.to)] {
                let d = here.nav.distance(domain, plan.point(piece.lane, s), p);
                if best.is_none_or(|(b, _, _)| d < b) {
                    best = Some((d, k, forward));
                }
            }
        }
        best.map(|(_, piece, forward)| Goal::Piece {
            piece,
            forward,
            stage: Stage::Approach,
        })
    }

    /// Of the free non-covered cells of `rects` (in the robot's memory), the nearest: of
    /// the few nearest in a straight line, the one nearest along the geodesic (ties: the
    /// first in row order). With `share`, cells that a piece outside it not yet done will
    /// still reach are left to that piece.
    fn nearest_spot(
        &mut self,
        here: &mut Here,
        rects: &[CellRect],
        share: Option<std::ops::Range<usize>>,
    ) -> Option<Goal> {
        let (domain, p) = (here.domain, here.p);
        let grid = domain.grid();
        let plan = Arc::clone(&self.plan);
        let range = self.params.team_actuator.range();
        let pending: Vec<usize> = match &share {
            Some(own) => (0..plan.pieces().len())
                .filter(|k| !own.contains(k) && !self.done[*k])
                .collect(),
            None => Vec::new(),
        };
        let reached_later = |x: Vector2<f64>| {
            pending
                .iter()
                .any(|&k| plan.reaches(&plan.pieces()[k], x, range))
        };
        let mut near: Vec<(f64, (usize, usize))> = Vec::new();
        let mut barred = false;
        for rect in rects {
            here.memory.settle(domain, rect);
            for (ix, iy) in rect.cells() {
                let i = grid.index(ix, iy);
                if here.memory.is_grid_cell_covered(i) || !domain.free_space().is_free(i) {
                    continue;
                }
                if reached_later(grid.centre(ix, iy)) {
                    continue;
                }
                if self.barred == Some((ix, iy)) {
                    barred = true;
                    continue;
                }
                near.push(((grid.centre(ix, iy) - p).norm_squared(), (iy, ix)));
            }
        }
        if near.is_empty() && barred {
            let (ix, iy) = self.barred.take().expect("barred");
            near.push((0.0, (iy, ix)));
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        near.dedup_by_key(|c| c.1);
        near.truncate(SPOT_CANDIDATES);
        let mut best: Option<(f64, (usize, usize))> = None;
        for &(_, (iy, ix)) in &near {
            let d = here.nav.distance(domain, grid.centre(ix, iy), p);
            if best.is_none_or(|(b, _)| d < b) {
                best = Some((d, (ix, iy)));
            }
        }
        best.map(|(_, cell)| Goal::Spot {
            cell,
            stage: Stage::Approach,
        })
    }
}

/// What one stage of a goal does this tick.
enum Step {
    /// Move with this velocity; the distance left (for the progress watch).
    Move(Vector2<f64>, f64),
    /// Stand still.
    Dwell,
    /// Go on to this stage now.
    Next(Stage),
    /// The goal is over.
    Done,
}
