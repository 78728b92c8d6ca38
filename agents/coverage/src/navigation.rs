//! Geodesic distances and headings among walls: the global law (7), the distance term of
//! (22), the conflict rule of Section IV and `r_max`, measured along the free space.
//!
//! In the paper's open square every one of these is the straight line, and so it stays
//! here wherever a robot's disc can move straight from one point to the other
//! ([`crate::FreeSpace::clear_path`]): without interior walls nothing changes. Otherwise a
//! [`DistanceField`] (Dijkstra on the passable cells, 16 moves, no corner cutting)
//! gives the geodesic distance to its source, and the heading is towards the farthest
//! point of the field's next steps of descent that the robot can reach in a straight line
//! ("string pulling", as any-angle planners such as Theta* smooth grid paths), with its
//! whole disc clear of the walls where some step allows it: a robot heads for the corner
//! it must go round or the door it must go through, never into a wall, and does not rub
//! a corner on the way.

use nalgebra::Vector2;

use crate::domain::Domain;
use crate::free_space::DistanceField;

/// Steps of a descent path looked along for the farthest visible point.
const PULL_STEPS: usize = 96;
/// Cells per side of the blocks whose centre cells anchor the fields of
/// [`Navigator::distance`].
pub const ANCHOR_BLOCK: usize = 3;
/// Fields a navigator keeps (most recently used first).
const CACHED_FIELDS: usize = 8;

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
    /// robot's whole disc reaches straight ([`crate::FreeSpace::clear_for_disc`]), or, if none,
    /// the farthest it reaches touching a wall ([`crate::FreeSpace::clear_path`]).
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

/// The global law (7) with `f(v) = −v`: the direction `û_i^G` from `p` towards the
/// objective, and the distance `d_i^obj` to it (zero vector and 0 without an objective).
pub fn global_direction(p: Vector2<f64>, objective: Option<Vector2<f64>>) -> (Vector2<f64>, f64) {
    match objective {
        Some(o) => {
            let v = o - p;
            let d = v.norm();
            if d > 0.0 {
                (v / d, d)
            } else {
                (Vector2::zeros(), 0.0)
            }
        }
        None => (Vector2::zeros(), 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::free_space::{FreeSpace, geodesic_diameter};
    use crate::geometry::Rect;
    use crate::grid::Grid;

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
