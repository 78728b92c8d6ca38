//! The free space of a domain with interior walls: which cells belong to `D_x`, where a
//! robot may stand, and what the actuator sees.
//!
//! The paper's domain is an empty square. Among walls (solid axis-aligned boxes), three
//! things change, all decided here once for the simulator and the processes alike:
//!
//! * `D_x` is the free part of the domain: a cell whose centre lies inside a wall needs no
//!   coverage and counts in no error, (4), (5), (21) ([`crate::Domain`] gives it `Φ = 0`
//!   and counts it covered from the start).
//! * With line of sight on, the actuator does not act through walls: `α(x) = 0` where the
//!   segment from the robot to `x` crosses a wall, in (1), (5) and (6)
//!   ([`FreeSpace::occluders`], [`crosses`]).
//! * A robot's centre can only be where its disc clears every wall: the *passable* cells,
//!   on which [`crate::navigation`] measures geodesic distances for (7), (22) and the
//!   conflict rule.

use std::collections::VecDeque;

use nalgebra::Vector2;

use crate::geometry::Rect;
use crate::grid::Grid;
mod distance_field;

pub use distance_field::DistanceField;
pub(crate) use distance_field::{STEPS, allowed_moves, geodesic_diameter};

/// The share of the clearance by which [`FreeSpace::clear_for_disc`] grows the walls.
pub const DISC_MARGIN: f64 = 0.95;

/// Which cells of a grid are free, which are passable, and the walls that occlude.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeSpace {
    walls: Vec<Rect>,
    /// The walls grown by half the clearance: what [`FreeSpace::clear_path`] tests.
    path_walls: Vec<Rect>,
    /// The walls grown by nearly the clearance: what [`FreeSpace::clear_for_disc`] tests.
    disc_walls: Vec<Rect>,
    line_of_sight: bool,
    clearance: f64,
    /// Per storage index: the cell's centre is not inside a wall (padding: false).
    free: Vec<bool>,
    /// Per storage index: a robot's centre may be at the cell's centre (its disc of radius
    /// `clearance` clears every wall and the domain's border).
    passable: Vec<bool>,
    /// Per cell (row-major): the moves of a distance field allowed from it.
    moves: Vec<u16>,
    /// Per cell (row-major): see [`FreeSpace::near_sight`]; empty in the open square.
    near_sight: Vec<u16>,
    /// The largest geodesic distance between passable cells; `None` without interior walls.
    diameter: Option<f64>,
    /// The actuator range of the team's shortest-reaching robot (unbounded unless given,
    /// [`FreeSpace::reaching`]): how near an objective point must be to a non-covered
    /// point it is meant to cover ([`FreeSpace::covers_from`]).
    reach: f64,
}

/// Whether the segment `a → b` passes through the interior of `wall` (touching its border
/// or running along a face does not count). Liang-Barsky clipping of the segment against
/// the box: the segment is inside over the parameter interval `(t0, t1)`.
#[inline]
pub fn crosses(wall: &Rect, a: Vector2<f64>, b: Vector2<f64>) -> bool {
    // Most segments miss the box's span on one axis: no division for them.
    if !wall.overlaps(&Rect {
        min: a.inf(&b),
        max: a.sup(&b),
    }) {
        return false;
    }
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for axis in 0..2 {
        let (lo, hi, from, d) = (wall.min[axis], wall.max[axis], a[axis], b[axis] - a[axis]);
        if d == 0.0 {
            if from <= lo || from >= hi {
                return false;
            }
            continue;
        }
        let (mut ta, mut tb) = ((lo - from) / d, (hi - from) / d);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
        if t0 >= t1 {
            return false;
        }
    }
    true
}

/// The 3 x 3 box of cells around a cell, row by row: `(dx, dy)`.
pub(crate) const NEAR_BOX: [(isize, isize); 9] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (0, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Whether no wall of `walls` can block a segment lying in `area` (none meets its interior).
#[inline]
pub fn clear_of(walls: &[Rect], area: &Rect) -> bool {
    !walls.iter().any(|w| w.overlaps(area))
}

/// Whether any of `walls` blocks the segment `a → b`.
#[inline]
pub fn blocked(walls: &[Rect], a: Vector2<f64>, b: Vector2<f64>) -> bool {
    walls.iter().any(|w| crosses(w, a, b))
}

/// A free region that no robot can reach from the others: its bounding box and size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unreachable {
    pub cells: usize,
    pub min: Vector2<f64>,
    pub max: Vector2<f64>,
}

impl FreeSpace {
    /// The free space of `grid` among `walls`, for robots of radius `clearance`; with
    /// `line_of_sight`, the walls occlude the actuator.
    pub fn new(grid: &Grid, walls: Vec<Rect>, clearance: f64, line_of_sight: bool) -> FreeSpace {
        let mut free = vec![false; grid.storage_len()];
        let mut passable = vec![false; grid.storage_len()];
        let size = grid.size();
        // The border's distance, `min(x, y, L_x - x, L_y - y) >= clearance`, is a test of
        // the column and one of the row: made once per column and per row.
        let columns: Vec<bool> = (0..grid.nx())
            .map(|ix| {
                let x = grid.centre(ix, 0).x;
                x.min(size.x - x) >= clearance
            })
            .collect();
        let rows: Vec<bool> = (0..grid.ny())
            .map(|iy| {
                let y = grid.centre(0, iy).y;
                y.min(size.y - y) >= clearance
            })
            .collect();
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            if walls.is_empty() {
                free[i] = true;
                passable[i] = columns[ix] && rows[iy];
                continue;
            }
            let c = grid.centre(ix, iy);
            free[i] = !walls.iter().any(|w| w.contains(c));
            passable[i] = free[i]
                && columns[ix]
                && rows[iy]
                && walls.iter().all(|w| w.distance(c) >= clearance);
        }
        FreeSpace {
            // No distance field is ever built in the open square.
            moves: if walls.is_empty() {
                Vec::new()
            } else {
                allowed_moves(grid, &passable)
            },
            path_walls: walls.iter().map(|w| w.grown(0.5 * clearance)).collect(),
            disc_walls: walls
                .iter()
                .map(|w| w.grown(DISC_MARGIN * clearance))
                .collect(),
            walls,
            line_of_sight,
            clearance,
            free,
            passable,
            near_sight: Vec::new(),
            diameter: None,
            reach: f64::INFINITY,
        }
    }

    /// The same free space for a team whose shortest actuator range is `range`.
    pub fn reaching(mut self, range: f64) -> FreeSpace {
        self.reach = range;
        self
    }

    /// Whether a robot at `at` acts on the point `x`: nearer than the actuator range and,
    /// with line of sight, not behind a wall (the integration of (1) skips hidden cells).
    pub fn covers_from(&self, at: Vector2<f64>, x: Vector2<f64>) -> bool {
        (x - at).norm() < self.reach && !(self.line_of_sight && blocked(&self.walls, at, x))
    }

    /// Of the 3 x 3 box of cells around cell `(ix, iy)`, the passable ones whose centre a
    /// robot at this cell's centre can move straight to: bit `k` for [`NEAR_BOX`]`[k]`
    /// (the first ring of a distance field's entry); `None` before
    /// [`FreeSpace::measured`] and in the open square.
    #[inline]
    pub(crate) fn near_sight(&self, grid: &Grid, ix: usize, iy: usize) -> Option<u16> {
        self.near_sight.get(iy * grid.nx() + ix).copied()
    }

    /// The same free space knowing its geodesic diameter (several distance fields) and
    /// every cell's first ring of sight (`near_sight`): done once, by [`crate::Domain::among`], not
    /// by every check of a scenario.
    pub fn measured(mut self, grid: &Grid) -> FreeSpace {
        if !self.is_open() {
            self.near_sight = grid
                .all()
                .cells()
                .map(|(ix, iy)| {
                    let c = grid.centre(ix, iy);
                    let mut sight = 0u16;
                    for (bit, (dx, dy)) in NEAR_BOX.iter().enumerate() {
                        let (x, y) = (ix as isize + dx, iy as isize + dy);
                        if x >= 0
                            && y >= 0
                            && x < grid.nx() as isize
                            && y < grid.ny() as isize
                            && self.passable[grid.index(x as usize, y as usize)]
                            && self.clear_path(c, grid.centre(x as usize, y as usize))
                        {
                            sight |= 1 << bit;
                        }
                    }
                    sight
                })
                .collect();
            self.diameter = Some(geodesic_diameter(grid, &self));
        }
        self
    }

    /// The largest geodesic distance between two places of the free space (`r_max` of (22)
    /// among walls); `None` without interior walls (where it is the domain's diagonal) or
    /// before [`FreeSpace::measured`].
    pub fn diameter(&self) -> Option<f64> {
        self.diameter
    }

    /// The open domain of the paper: no interior wall, every cell free.
    pub fn open(grid: &Grid) -> FreeSpace {
        FreeSpace::new(grid, Vec::new(), 0.0, false)
    }

    /// No interior walls: every rule of the paper applies unchanged.
    pub fn is_open(&self) -> bool {
        self.walls.is_empty()
    }

    pub fn walls(&self) -> &[Rect] {
        &self.walls
    }

    /// Whether the actuator is blocked by walls.
    pub fn line_of_sight(&self) -> bool {
        self.line_of_sight
    }

    /// The robots' radius the passable cells clear.
    pub fn clearance(&self) -> f64 {
        self.clearance
    }

    /// Whether the cell at storage index `index` belongs to `D_x` (not inside a wall).
    #[inline]
    pub fn is_free(&self, index: usize) -> bool {
        self.free[index]
    }

    /// Whether a robot's centre may be at the centre of the cell at `index`.
    #[inline]
    pub fn is_passable(&self, index: usize) -> bool {
        self.passable[index]
    }

    /// The moves of a distance field allowed from each cell (row-major; see
    /// [`crate::navigation`]).
    pub(crate) fn moves(&self, grid: &Grid) -> std::borrow::Cow<'_, [u16]> {
        if self.moves.is_empty() {
            // The open square keeps none (robots there never need a field): made here.
            std::borrow::Cow::Owned(allowed_moves(grid, &self.passable))
        } else {
            std::borrow::Cow::Borrowed(&self.moves)
        }
    }

    /// Number of free cells.
    pub fn free_count(&self) -> usize {
        self.free.iter().filter(|f| **f).count()
    }

    /// The walls that may occlude the actuator of a robot anywhere in `[lo, hi]`, grown by
    /// its range `range`: empty when line of sight is off or no wall is near, so the
    /// caller's test costs nothing in the open square.
    pub fn occluders(&self, lo: Vector2<f64>, hi: Vector2<f64>, range: f64) -> Vec<Rect> {
        if !self.line_of_sight {
            return Vec::new();
        }
        let (lo, hi) = (lo.add_scalar(-range), hi.add_scalar(range));
        self.walls
            .iter()
            .filter(|w| w.max.x > lo.x && w.min.x < hi.x && w.max.y > lo.y && w.min.y < hi.y)
            .copied()
            .collect()
    }

    /// Whether a robot's disc can move straight from `a` to `b` without running into a
    /// wall (the walls grown by half the clearance: contact is allowed, cutting a corner
    /// is not).
    pub fn clear_path(&self, a: Vector2<f64>, b: Vector2<f64>) -> bool {
        !blocked(&self.path_walls, a, b)
    }

    /// Whether a robot's whole disc can move straight from `a` to `b` without touching a
    /// wall (the walls grown by [`DISC_MARGIN`] of the clearance: a segment between
    /// passable cells along a wall, at the clearance from it, still counts).
    pub fn clear_for_disc(&self, a: Vector2<f64>, b: Vector2<f64>) -> bool {
        !blocked(&self.disc_walls, a, b)
    }

    /// The passable cells that cannot be reached from the largest passable region (rooms
    /// without a door, or with doors narrower than a robot), and the free cells that no
    /// passable reached cell sees within `range`: grouped in regions (8-connected), largest
    /// first. Empty when the whole free space can be covered.
    pub fn unreachable(&self, grid: &Grid, range: f64) -> Vec<Unreachable> {
        let n = grid.storage_len();
        let mut label = vec![u32::MAX; n];
        let mut regions: Vec<Vec<(usize, usize)>> = Vec::new();
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            if self.passable[i] && label[i] == u32::MAX {
                let id = regions.len() as u32;
                regions.push(flood(grid, ix, iy, &mut label, id, |j| self.passable[j]));
            }
        }
        let main = (0..regions.len()).max_by_key(|&r| (regions[r].len(), usize::MAX - r));
        let mut reached = vec![false; n];
        if let Some(m) = main {
            for &(x, y) in &regions[m] {
                reached[grid.index(x, y)] = true;
            }
        }
        // Free cells the reached region cannot cover: not reached, and no reached cell
        // within `range` sees them.
        let w = grid.cell_size();
        let mut orphan = vec![false; n];
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            if !self.free[i] || reached[i] {
                continue;
            }
            let c = grid.centre(ix, iy);
            let seen = grid
                .disc(c, range)
                .any(|(j, q)| reached[j] && !blocked(&self.walls, q, c));
            orphan[i] = !seen;
        }
        let mut label = vec![u32::MAX; n];
        let mut out = Vec::new();
        for (ix, iy) in grid.all().cells() {
            let i = grid.index(ix, iy);
            if orphan[i] && label[i] == u32::MAX {
                let cells = flood(grid, ix, iy, &mut label, 0, |j| orphan[j]);
                let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(0.0f64));
                for &(jx, jy) in &cells {
                    let c0 = Vector2::new(jx as f64 * w.x, jy as f64 * w.y);
                    lo = lo.inf(&c0);
                    hi = hi.sup(&(c0 + w));
                }
                out.push(Unreachable {
                    cells: cells.len(),
                    min: lo,
                    max: hi,
                });
            }
        }
        out.sort_by_key(|u| std::cmp::Reverse(u.cells));
        out
    }
}

/// The 8-connected region of cells where `inside` holds that holds `(ix, iy)`, labelled
/// `id`: its cells.
fn flood(
    grid: &Grid,
    ix: usize,
    iy: usize,
    label: &mut [u32],
    id: u32,
    inside: impl Fn(usize) -> bool,
) -> Vec<(usize, usize)> {
    let mut cells = Vec::new();
    let mut queue = VecDeque::from([(ix, iy)]);
    label[grid.index(ix, iy)] = id;
    while let Some((x, y)) = queue.pop_front() {
        cells.push((x, y));
        // The first 8 moves of a distance field are the 8 neighbours.
        for &(dx, dy) in &STEPS[..8] {
            let (nx, ny) = (x as isize + dx, y as isize + dy);
            if nx < 0 || ny < 0 || nx >= grid.nx() as isize || ny >= grid.ny() as isize {
                continue;
            }
            let j = grid.index(nx as usize, ny as usize);
            if label[j] == u32::MAX && inside(j) {
                label[j] = id;
                queue.push_back((nx as usize, ny as usize));
            }
        }
    }
    cells
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_crosses_a_wall_only_through_its_interior() {
        let w = Rect::new(4.0, 0.0, 6.0, 10.0);
        let v = Vector2::new;
        assert!(crosses(&w, v(0.0, 5.0), v(10.0, 5.0)));
        assert!(crosses(&w, v(5.0, 5.0), v(5.0, 6.0)), "inside");
        assert!(!crosses(&w, v(0.0, 5.0), v(3.9, 5.0)), "stops short");
        assert!(!crosses(&w, v(4.0, 1.0), v(4.0, 9.0)), "along a face");
        assert!(!crosses(&w, v(0.0, 12.0), v(10.0, 12.0)), "above it");
        assert!(
            !crosses(&w, v(2.0, 12.0), v(6.0, 10.0)),
            "touches the corner only"
        );
        assert!(crosses(&w, v(2.0, 12.0), v(7.0, 7.0)), "cuts the corner");
    }

    #[test]
    fn cells_inside_walls_are_not_free_and_near_walls_not_passable() {
        let g = Grid::new(Vector2::new(20.0, 10.0), 1.0);
        let fs = FreeSpace::new(&g, vec![Rect::new(9.0, 0.0, 11.0, 10.0)], 0.8, true);
        assert!(!fs.is_free(g.index(9, 5)) && !fs.is_free(g.index(10, 5)));
        assert!(
            fs.is_free(g.index(8, 5)) && !fs.is_passable(g.index(8, 5)),
            "0.5 from it"
        );
        assert!(fs.is_passable(g.index(7, 5)));
        assert!(!fs.is_passable(g.index(0, 5)), "0.5 from the border");
        assert_eq!(fs.free_count(), 200 - 20);
        // The wall splits the domain in two: the smaller (or later, at equal size) half
        // is the unreachable one.
        let lost = fs.unreachable(&g, 5.0);
        assert_eq!(lost.len(), 1);
        assert_eq!(lost[0].cells, 90);
        assert_eq!(lost[0].min, Vector2::new(11.0, 0.0));
        assert_eq!(lost[0].max, Vector2::new(20.0, 10.0));
        // A door joins them.
        let door = FreeSpace::new(
            &g,
            vec![
                Rect::new(9.0, 0.0, 11.0, 6.0),
                Rect::new(9.0, 8.5, 11.0, 10.0),
            ],
            0.5,
            true,
        );
        assert!(door.unreachable(&g, 5.0).is_empty());
    }

    #[test]
    fn occluders_are_only_the_walls_near_and_none_without_line_of_sight() {
        let g = Grid::new(Vector2::new(50.0, 50.0), 1.0);
        let walls = vec![
            Rect::new(9.0, 0.0, 11.0, 10.0),
            Rect::new(40.0, 40.0, 45.0, 45.0),
        ];
        let fs = FreeSpace::new(&g, walls.clone(), 0.5, true);
        let p = Vector2::new(5.0, 5.0);
        assert_eq!(fs.occluders(p, p, 10.0), vec![walls[0]]);
        let blind = FreeSpace::new(&g, walls, 0.5, false);
        assert!(blind.occluders(p, p, 10.0).is_empty());
        assert!(!fs.clear_path(p, Vector2::new(15.0, 5.0)));
        assert!(fs.clear_path(p, Vector2::new(15.0, 20.0)));
    }
}
