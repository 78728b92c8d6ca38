//! Geodesic distances over the free space: a [`DistanceField`] (Dijkstra on the passable
//! cells, 16 moves, no corner cutting) from one source, the moves it takes, and the
//! longest way round (`r_max` among walls). `crate::navigation` measures and heads along
//! these fields for (7), (22) and the conflict rule.

use nalgebra::Vector2;

use super::{FreeSpace, NEAR_BOX};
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
    pub(crate) next: Vec<u32>,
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
    pub(crate) fn seeded(grid: &Grid, free: &FreeSpace, source: Vector2<f64>) -> DistanceField {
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

    pub(crate) fn put(&mut self, b: usize, r: usize) {
        if self.buckets.len() <= b {
            self.buckets.resize_with(b + 1, Vec::new);
        }
        self.buckets[b].push(r as u32);
    }

    /// Whether the search has reached every cell it can.
    pub(crate) fn finished(&self) -> bool {
        self.bucket >= self.buckets.len()
    }

    /// Goes on with the search until every cell at most `limit` from the source is final
    /// (a move from bucket k lands in bucket k + 1 or later, so a bucket's cells are final
    /// when it is taken).
    pub(crate) fn settle(&mut self, grid: &Grid, free: &FreeSpace, limit: f32) {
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
    pub(crate) fn farthest(&self) -> Option<(f64, usize, usize)> {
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
    pub(crate) fn entry(
        &mut self,
        grid: &Grid,
        free: &FreeSpace,
        p: Vector2<f64>,
    ) -> Option<(usize, f64)> {
        self.entry_from(grid, free, p, None)
    }

    /// [`DistanceField::entry`] of `p`; `centre_of`: the cell whose centre `p` is, whose
    /// first ring is then read from [`FreeSpace::near_sight`] when measured (the same
    /// cells, in the same order, as the straight paths would give).
    pub(crate) fn entry_from(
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
