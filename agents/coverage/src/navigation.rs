//! Geodesic distances and headings among walls: the global law (7), the distance term of
//! (22), the conflict rule of Section IV and `r_max`, measured along the free space.
//!
//! In the paper's open square every one of these is the straight line, and so it stays
//! here wherever a robot's disc can move straight from one point to the other
//! ([`FreeSpace::clear_path`]): without interior walls nothing changes. Otherwise a
//! [`DistanceField`] (Dijkstra on the passable cells, 16 moves, no corner cutting)
//! gives the geodesic distance to its source, and the heading is towards the farthest
//! point of the field's next steps of descent that the robot can reach in a straight line
//! ("string pulling", as any-angle planners such as Theta* smooth grid paths), with its
//! whole disc clear of the walls where some step allows it: a robot heads for the corner
//! it must go round or the door it must go through, never into a wall, and does not rub
//! a corner on the way.

use nalgebra::Vector2;

use crate::controller::global_direction;
use crate::domain::Domain;
use crate::free_space::{FreeSpace, NEAR_BOX};
use crate::grid::Grid;

/// Geodesic distances from one source over the passable cells, with each cell's next step
/// towards the source. Cells are indexed row-major (`iy * nx + ix`).
///
/// The search (Dial's algorithm: buckets of width `delta`, no wider than the shortest move,
/// so a cell's distance is final when its bucket comes up; cells of one bucket are taken in
/// the order they came) pauses between buckets and goes on when a query needs farther
/// cells: a robot near its objective pays for the cells between them only. Where the search
/// pauses changes no distance and no step.
#[derive(Clone, Debug, PartialEq)]
pub struct DistanceField {
    nx: usize,
    distance: Vec<f32>,
    /// The neighbour one step nearer the source (`u32::MAX`: none, source or unreached).
    next: Vec<u32>,
    /// Cells whose distance is final.
    done: Vec<bool>,
    buckets: Vec<Vec<u32>>,
    /// The next bucket to take.
    bucket: usize,
    delta: f32,
    /// Per move of [`STEPS`]: its length and its offset in the row-major index.
    lengths: [f32; 16],
    offsets: [isize; 16],
}

/// The moves of [`STEPS`] allowed from each cell (row-major, bit `k` for `STEPS[k]`): the
/// target and every cell of the step's bounding box passable, so no move cuts a corner (a
/// knight's move beside a wall's end would graze it).
pub(crate) fn allowed_moves(grid: &Grid, passable: &[bool]) -> Vec<u16> {
    let ok = |x: isize, y: isize| {
        x >= 0
            && y >= 0
            && x < grid.nx() as isize
            && y < grid.ny() as isize
            && passable[grid.index(x as usize, y as usize)]
    };
    let mut moves = vec![0u16; grid.nx() * grid.ny()];
    for (ix, iy) in grid.all().cells() {
        let (x, y) = (ix as isize, iy as isize);
        if !ok(x, y) {
            continue;
        }
        for (k, &(dx, dy)) in STEPS.iter().enumerate() {
            let clear = (dy.min(0)..=dy.max(0))
                .all(|oy| (dx.min(0)..=dx.max(0)).all(|ox| ok(x + ox, y + oy)));
            if clear {
                moves[iy * grid.nx() + ix] |= 1 << k;
            }
        }
    }
    moves
}

/// The 16 moves of the field: the 8 neighbours and the 8 knight's moves, so that straight
/// lines in 16 directions are exact and no distance is more than about 3 % too long. The
/// first 8 are the neighbours.
pub(crate) const STEPS: [(isize, isize); 16] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
    (2, 1),
    (-2, 1),
    (2, -1),
    (-2, -1),
    (1, 2),
    (-1, 2),
    (1, -2),
    (-1, -2),
];

/// Steps of a descent path looked along for the farthest visible point.
const PULL_STEPS: usize = 96;
/// Cells per side of the blocks whose centre cells anchor the fields of
/// [`Navigator::distance`].
pub const ANCHOR_BLOCK: usize = 3;
/// Fields a navigator keeps (most recently used first).
const CACHED_FIELDS: usize = 8;
/// Rings of cells around a point looked through for its entry into a field.
const ENTRY_RINGS: usize = 4;
/// Cells of the largest box of [`ENTRY_RINGS`] rings.
const ENTRY_BOX: usize = (2 * ENTRY_RINGS + 1) * (2 * ENTRY_RINGS + 1);

impl DistanceField {
    /// The field of the passable cells nearest to `source` (the cell holding it if that
    /// cell is passable, else the passable cells of the first ring around it that has
    /// any, each at its straight distance from the source cell's centre), searched to the
    /// end.
    pub fn towards(grid: &Grid, free: &FreeSpace, source: Vector2<f64>) -> DistanceField {
        let mut field = DistanceField::seeded(grid, free, source);
        field.settle(grid, free, f32::INFINITY);
        field
    }

    /// The field with its sources queued and nothing searched yet.
    fn seeded(grid: &Grid, free: &FreeSpace, source: Vector2<f64>) -> DistanceField {
        let (sx, sy) = grid.cell_at(source);
        let n = grid.nx() * grid.ny();
        let w = grid.cell_size();
        let mut field = DistanceField {
            nx: grid.nx(),
            distance: vec![f32::INFINITY; n],
            next: vec![u32::MAX; n],
            done: vec![false; n],
            buckets: Vec::new(),
            bucket: 0,
            delta: w.x.min(w.y) as f32,
            lengths: STEPS
                .map(|(dx, dy)| Vector2::new(dx as f64 * w.x, dy as f64 * w.y).norm() as f32),
            offsets: STEPS.map(|(dx, dy)| dy * grid.nx() as isize + dx),
        };
        let centre = grid.centre(sx, sy);
        let widest = grid.nx().max(grid.ny()) as isize;
        for ring in 0..=widest {
            let mut seeded = false;
            for (x, y) in ring_cells(grid, sx as isize, sy as isize, ring) {
                if free.is_passable(grid.index(x, y)) {
                    let d = (grid.centre(x, y) - centre).norm() as f32;
                    let r = y * grid.nx() + x;
                    field.distance[r] = d;
                    field.put((d / field.delta) as usize, r);
                    seeded = true;
                }
            }
            if seeded {
                break;
            }
        }
        field
    }

    fn put(&mut self, b: usize, r: usize) {
        if self.buckets.len() <= b {
            self.buckets.resize_with(b + 1, Vec::new);
        }
        self.buckets[b].push(r as u32);
    }

    /// Whether the search has reached every cell it can.
    fn finished(&self) -> bool {
        self.bucket >= self.buckets.len()
    }

    /// Goes on with the search until every cell at most `limit` from the source is final
    /// (a move from bucket k lands in bucket k + 1 or later, so a bucket's cells are final
    /// when it is taken).
    fn settle(&mut self, grid: &Grid, free: &FreeSpace, limit: f32) {
        if self.finished() || (self.bucket as f32) * self.delta > limit {
            return;
        }
        let (lengths, offsets) = (self.lengths, self.offsets);
        let moves = free.moves(grid);
        while !self.finished() && (self.bucket as f32) * self.delta <= limit {
            let b = self.bucket;
            let bucket = std::mem::take(&mut self.buckets[b]);
            for &r in &bucket {
                let r = r as usize;
                // A cell queued again after it improved is taken once, at its final
                // distance.
                if std::mem::replace(&mut self.done[r], true) {
                    continue;
                }
                let d = self.distance[r];
                let mut allowed = moves[r];
                while allowed != 0 {
                    let k = allowed.trailing_zeros() as usize;
                    allowed &= allowed - 1;
                    let m = (r as isize + offsets[k]) as usize;
                    let nd = d + lengths[k];
                    if nd < self.distance[m] {
                        self.distance[m] = nd;
                        self.next[m] = r as u32;
                        self.put(((nd / self.delta) as usize).max(b + 1), m);
                    }
                }
            }
            self.bucket += 1;
        }
    }

    /// The geodesic distance from cell `(ix, iy)` to the source (infinite if unreached).
    pub fn at(&self, ix: usize, iy: usize) -> f64 {
        f64::from(self.distance[iy * self.nx + ix])
    }

    /// The largest finite distance and the cell where it is.
    fn farthest(&self) -> Option<(f64, usize, usize)> {
        let mut best: Option<(f32, usize)> = None;
        for (r, d) in self.distance.iter().enumerate() {
            if d.is_finite() && best.is_none_or(|(b, _)| *d > b) {
                best = Some((*d, r));
            }
        }
        best.map(|(d, r)| (f64::from(d), r % self.nx, r / self.nx))
    }

    /// The point `p` enters the field through the passable cell near it that it sees
    /// (straight path clear) with the least `|p − c| + D(c)`: that cell and that sum. The
    /// search goes on as far as that needs.
    fn entry(&mut self, grid: &Grid, free: &FreeSpace, p: Vector2<f64>) -> Option<(usize, f64)> {
        self.entry_from(grid, free, p, None)
    }

    /// [`DistanceField::entry`] of `p`; `centre_of`: the cell whose centre `p` is, whose
    /// first ring is then read from [`FreeSpace::near_sight`] when measured (the same
    /// cells, in the same order, as the straight paths would give).
    fn entry_from(
        &mut self,
        grid: &Grid,
        free: &FreeSpace,
        p: Vector2<f64>,
        centre_of: Option<(usize, usize)>,
    ) -> Option<(usize, f64)> {
        let (px, py) = centre_of.unwrap_or_else(|| grid.cell_at(p));
        for ring in 1..=ENTRY_RINGS as isize {
            let (x0, x1) = (
                (px as isize - ring).max(0),
                (px as isize + ring).min(grid.nx() as isize - 1),
            );
            let (y0, y1) = (
                (py as isize - ring).max(0),
                (py as isize + ring).min(grid.ny() as isize - 1),
            );
            // The passable cells of the box that `p` sees, row by row (at most 9 x 9: on
            // the stack, as this runs for every candidate cell of the nearest baseline).
            let mut seen = [(0usize, 0.0f64); ENTRY_BOX];
            let mut count = 0;
            if ring == 1
                && let Some(sight) = centre_of.and_then(|(x, y)| free.near_sight(grid, x, y))
            {
                for (bit, (dx, dy)) in NEAR_BOX.iter().enumerate() {
                    if sight & (1 << bit) != 0 {
                        let (x, y) = ((px as isize + dx) as usize, (py as isize + dy) as usize);
                        seen[count] = (y * self.nx + x, (grid.centre(x, y) - p).norm());
                        count += 1;
                    }
                }
            } else {
                for y in y0 as usize..=y1 as usize {
                    for x in x0 as usize..=x1 as usize {
                        let c = grid.centre(x, y);
                        if free.is_passable(grid.index(x, y)) && free.clear_path(p, c) {
                            seen[count] = (y * self.nx + x, (c - p).norm());
                            count += 1;
                        }
                    }
                }
            }
            let seen = &seen[..count];
            if seen.is_empty() {
                continue;
            }
            // Search until one of them is reached, then until every one that could beat
            // the best found is final.
            let best = |f: &DistanceField, only_final: bool| {
                seen.iter()
                    .filter(|(r, _)| f.distance[*r].is_finite() && (!only_final || f.done[*r]))
                    .map(|&(r, to)| (to + f64::from(f.distance[r]), r))
                    .fold(None::<(f64, usize)>, |b, c| {
                        if b.is_none_or(|b| c.0 < b.0) {
                            Some(c)
                        } else {
                            b
                        }
                    })
            };
            while best(self, false).is_none() && !self.finished() {
                let next = (self.bucket as f32 + 1.0) * self.delta;
                self.settle(grid, free, next);
            }
            let Some((tentative, _)) = best(self, false) else {
                continue;
            };
            self.settle(grid, free, tentative as f32);
            if let Some((total, r)) = best(self, true) {
                return Some((r, total));
            }
        }
        None
    }
}

/// The cells at Chebyshev distance `ring` from `(x, y)`, inside the grid, in a fixed order.
fn ring_cells(grid: &Grid, x: isize, y: isize, ring: isize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for dy in -ring..=ring {
        for dx in -ring..=ring {
            if dx.abs().max(dy.abs()) != ring {
                continue;
            }
            let (cx, cy) = (x + dx, y + dy);
            if cx >= 0 && cy >= 0 && cx < grid.nx() as isize && cy < grid.ny() as isize {
                out.push((cx as usize, cy as usize));
            }
        }
    }
    out
}

/// The largest geodesic distance between two passable cells, found by farthest-point
/// sweeps (from a corner's nearest passable cell to the cell farthest from it, and on,
/// until the distance stops growing): the `r_max` of (22) among walls.
pub fn geodesic_diameter(grid: &Grid, free: &FreeSpace) -> f64 {
    let mut field = DistanceField::towards(grid, free, Vector2::zeros());
    let mut best = 0.0;
    for _ in 0..4 {
        let Some((d, x, y)) = field.farthest() else {
            break;
        };
        if d <= best && best > 0.0 {
            break;
        }
        best = d;
        field = DistanceField::towards(grid, free, grid.centre(x, y));
    }
    best.max(field.farthest().map_or(0.0, |f| f.0))
}

/// Geodesic distances to one point ([`Navigator::distances_to`]).
pub struct DistancesTo<'a> {
    nav: &'a mut Navigator,
    domain: &'a Domain,
    to: Vector2<f64>,
    /// Once a path was blocked: the straight step from the anchor of `to` to `to`, the
    /// anchored field being the first of the navigator's cache.
    step: Option<f64>,
}

impl DistancesTo<'_> {
    /// The geodesic distance from `from`: the straight one where a robot can move
    /// straight, else along the field anchored near the destination.
    pub fn from(&mut self, from: Vector2<f64>) -> f64 {
        self.measure(from, None)
    }

    /// [`DistancesTo::from`] the centre of cell `(ix, iy)`.
    pub fn from_cell(&mut self, ix: usize, iy: usize) -> f64 {
        self.measure(self.domain.grid().centre(ix, iy), Some((ix, iy)))
    }

    fn measure(&mut self, from: Vector2<f64>, centre_of: Option<(usize, usize)>) -> f64 {
        let (domain, to) = (self.domain, self.to);
        let free = domain.free_space();
        if free.is_open() || free.clear_path(from, to) {
            return (to - from).norm();
        }
        let step = match self.step {
            Some(step) => step,
            None => *self.step.insert(self.nav.anchored(domain, to).1),
        };
        let field = &mut self.nav.fields[0].1;
        match field.entry_from(domain.grid(), free, from, centre_of) {
            Some((_, d)) => d + step,
            None => (to - from).norm(),
        }
    }
}

/// One robot's geodesic measurements, with a small cache of distance fields keyed by the
/// grid cell of their source (a field depends on that cell alone, so caching changes no
/// result).
#[derive(Clone, Debug, Default)]
pub struct Navigator {
    fields: Vec<(usize, Box<DistanceField>)>,
    built: u64,
}

impl Navigator {
    pub fn new() -> Navigator {
        Navigator::default()
    }

    /// Distance fields computed so far (cache misses), for reports and benchmarks.
    pub fn fields_built(&self) -> u64 {
        self.built
    }

    /// The field of `source`'s cell, searched no further than queries have needed.
    fn field(&mut self, domain: &Domain, source: Vector2<f64>) -> &mut DistanceField {
        let grid = domain.grid();
        let (x, y) = grid.cell_at(source);
        let key = y * grid.nx() + x;
        if let Some(k) = self.fields.iter().position(|(c, _)| *c == key) {
            let hit = self.fields.remove(k);
            self.fields.insert(0, hit);
        } else {
            let field = DistanceField::seeded(grid, domain.free_space(), grid.centre(x, y));
            self.built += 1;
            self.fields.insert(0, (key, Box::new(field)));
            self.fields.truncate(CACHED_FIELDS);
        }
        &mut self.fields[0].1
    }

    /// The field that measures distances to `to`: that of the centre cell of `to`'s block
    /// of [`ANCHOR_BLOCK`]² cells when `to` can move straight to it, else of `to`'s own
    /// cell; and the straight step from the anchor to `to`. Anchoring lets one field serve
    /// a robot while it moves (it asks for distances from where it stands, (22)) and while
    /// its objective's centroid shifts, at an error of at most a block's half diagonal.
    fn anchored(&mut self, domain: &Domain, to: Vector2<f64>) -> (&mut DistanceField, f64) {
        let free = domain.free_space();
        let grid = domain.grid();
        let (x, y) = grid.cell_at(to);
        let anchor = (
            (x / ANCHOR_BLOCK * ANCHOR_BLOCK + ANCHOR_BLOCK / 2).min(grid.nx() - 1),
            (y / ANCHOR_BLOCK * ANCHOR_BLOCK + ANCHOR_BLOCK / 2).min(grid.ny() - 1),
        );
        let a = grid.centre(anchor.0, anchor.1);
        if free.is_passable(grid.index(anchor.0, anchor.1)) && free.clear_path(to, a) {
            (self.field(domain, a), (a - to).norm())
        } else {
            (self.field(domain, to), 0.0)
        }
    }

    /// The geodesic distance from `from` to `to`: the straight one where a robot can move
    /// straight, else along the field anchored near `to` (the centre of its block of
    /// [`ANCHOR_BLOCK`]² cells, when `to` can move straight to it).
    pub fn distance(&mut self, domain: &Domain, from: Vector2<f64>, to: Vector2<f64>) -> f64 {
        self.distances_to(domain, to).from(from)
    }

    /// [`Navigator::distance`] from many points to one `to`, its field looked up once
    /// (the nearest baseline measures every candidate cell's distance to the robot).
    pub fn distances_to<'a>(&'a mut self, domain: &'a Domain, to: Vector2<f64>) -> DistancesTo<'a> {
        DistancesTo {
            nav: self,
            domain,
            to,
            step: None,
        }
    }

    /// The global law (7) among walls: the direction `û_i^G` from `p` towards `target` and
    /// the geodesic distance `d_i^obj` to it. Where the robot can move straight this is
    /// [`global_direction`] (the paper's `f(v) = −v`); otherwise the heading is the
    /// farthest step of the descent path of `target`'s (anchored) distance field that the
    /// robot's whole disc reaches straight ([`FreeSpace::clear_for_disc`]), or, if none,
    /// the farthest it reaches touching a wall ([`FreeSpace::clear_path`]).
    pub fn heading(
        &mut self,
        domain: &Domain,
        p: Vector2<f64>,
        target: Option<Vector2<f64>>,
    ) -> (Vector2<f64>, f64) {
        let free = domain.free_space();
        let Some(t) = target else {
            return global_direction(p, None);
        };
        if free.is_open() || free.clear_path(p, t) {
            return global_direction(p, target);
        }
        let grid = domain.grid();
        let (field, last_step) = self.anchored(domain, t);
        let Some((r, _)) = field.entry(grid, free, p) else {
            return global_direction(p, target);
        };
        let centre = |r: usize| grid.centre(r % grid.nx(), r / grid.nx());
        // The farthest of the next steps of the descent path that the robot can move to
        // straight (not only up to the first it cannot: right beside a wall's end the
        // path's next cell may be hidden while a later one, round the end, is not).
        let (mut step, mut touching) = (r, None);
        let mut clear = free.clear_for_disc(p, centre(r)).then_some(r);
        for _ in 0..PULL_STEPS {
            let next = field.next[step];
            if next == u32::MAX {
                break;
            }
            step = next as usize;
            if free.clear_for_disc(p, centre(step)) {
                clear = Some(step);
            } else if clear.is_none() && free.clear_path(p, centre(step)) {
                // (Only needed while no step is clear for the disc.)
                touching = Some(step);
            }
        }
        // A step the whole disc reaches straight, if any: one reached only by touching a
        // wall sends the robot along a segment that grazes a corner its disc hits.
        let r = clear.or(touching).unwrap_or(r);
        let waypoint = centre(r);
        let (direction, to_waypoint) = global_direction(p, Some(waypoint));
        let rest = field.at(r % grid.nx(), r / grid.nx());
        (direction, to_waypoint + rest + last_step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Rect;

    /// 40 x 20, a wall at x in [19, 21] from y = 0 to 16: a door 4 wide at the top.
    fn rooms() -> Domain {
        let grid = Grid::new(Vector2::new(40.0, 20.0), 1.0);
        let free = FreeSpace::new(&grid, vec![Rect::new(19.0, 0.0, 21.0, 16.0)], 0.5, true);
        Domain::new(grid, 2, |_| 100.0, |_| 1.0, 0.0).among(free)
    }

    #[test]
    fn the_field_goes_round_the_wall_and_is_euclidean_in_the_open() {
        let d = rooms();
        let f = DistanceField::towards(d.grid(), d.free_space(), Vector2::new(30.5, 2.5));
        // Beside the source, straight.
        assert!((f.at(33, 2) - 3.0).abs() < 1e-6);
        // Across the wall: up to the door's corners (18.5, 16.5) and (21.5, 16.5), over
        // and down: hypot(8, 14) + 3 + hypot(9, 14) = 35.7, where straight it is 20.
        let across = f.at(10, 2);
        assert!(across > 35.5 && across < 36.5, "{across}");
        assert!(f.at(19, 5).is_infinite(), "inside the wall");
    }

    #[test]
    fn a_robot_behind_the_wall_heads_for_the_door() {
        let d = rooms();
        let mut nav = Navigator::new();
        let (u, round) = nav.heading(&d, Vector2::new(10.5, 2.5), Some(Vector2::new(30.5, 2.5)));
        assert!(u.y > 0.5, "up towards the door first: {u:?}");
        // The geodesic 35.7, give or take the anchoring: twice a block's half diagonal.
        let slack = ANCHOR_BLOCK as f64 * std::f64::consts::SQRT_2;
        assert!(round > 35.0 && round < 35.7 + slack, "{round}");
        // In the open part, the straight line as in the paper.
        let (u, dist) = nav.heading(&d, Vector2::new(10.5, 18.0), Some(Vector2::new(15.5, 18.0)));
        assert_eq!((u, dist), (Vector2::new(1.0, 0.0), 5.0));
        // The distance is the heading's (from one anchored field; the heading's is
        // straightened by string pulling, so it may be a little shorter).
        let g = nav.distance(&d, Vector2::new(10.5, 2.5), Vector2::new(30.5, 2.5));
        assert!(g >= round && g - round < 0.5, "{g} vs {round}");
        assert_eq!(nav.fields_built(), 1, "one field, cached");
    }

    #[test]
    fn round_a_wall_end_the_heading_keeps_the_disc_off_the_corner() {
        let d = rooms();
        let free = d.free_space();
        let corner = Vector2::new(21.0, 16.0);
        let mut nav = Navigator::new();
        // Beside the wall, below its end, for points in the other room: every heading
        // clears the corner by the robot's radius (give or take DISC_MARGIN) until it is
        // past it. A heading that only touched the wall (half the radius) would rub the
        // disc against the corner, which rapier then holds it on.
        let mut checked = 0;
        for (i, j) in (0..12).flat_map(|i| (0..16).map(move |j| (i, j))) {
            let p = Vector2::new(21.55 + 0.2 * i as f64, 13.0 + 0.2 * j as f64);
            if p.y > 16.0 || !free.clear_for_disc(p, p) {
                continue;
            }
            let (u, _) = nav.heading(&d, p, Some(Vector2::new(5.5, 2.5)));
            let past = (corner - p).norm() + 0.5;
            assert!(u.y > 0.0, "up towards the door from {p:?}: {u:?}");
            assert!(free.clear_for_disc(p, p + u * past), "from {p:?}: {u:?}");
            checked += 1;
        }
        assert!(checked > 100, "{checked}");
    }

    #[test]
    fn the_diameter_is_the_longest_way_round() {
        let d = rooms();
        let r = geodesic_diameter(d.grid(), d.free_space());
        assert_eq!(
            d.free_space().diameter(),
            Some(r),
            "measured by Domain::among"
        );
        // From a bottom corner of one room to the other's, round the wall's top:
        // about 2 x hypot(18, 16) + 3 = 51.
        assert!(r > 50.0 && r < 53.0, "{r}");
        let open = Domain::new(
            Grid::new(Vector2::new(40.0, 20.0), 1.0),
            2,
            |_| 1.0,
            |_| 1.0,
            0.0,
        );
        let r = geodesic_diameter(open.grid(), open.free_space());
        // The diagonal between the corner cells' centres is hypot(39, 19) = 43.4.
        assert!((43.3..44.0).contains(&r), "about the diagonal: {r}");
    }
}
