//! Global objectives `p_i^obj(t)`: the hierarchical grid strategy of Section III, the
//! nearest-centroid baseline of Section IV, and the conflict rule for robots that meet.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::domain::Domain;
use crate::hierarchy::CellId;
use crate::map_memory::MapMemory;
use crate::navigation::Navigator;

/// Which global-objective strategy a robot follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum StrategyKind {
    /// The hierarchical grid strategy of Section III.
    Hierarchical,
    /// The baseline of Section IV: the nearest non-covered cell.
    Nearest,
    /// This implementation's lane sweep ([`crate::sweep`]), not the paper's.
    Sweep,
}

impl StrategyKind {
    /// Every strategy, in the order experiments run them.
    pub const ALL: [StrategyKind; 3] = [
        StrategyKind::Hierarchical,
        StrategyKind::Nearest,
        StrategyKind::Sweep,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            StrategyKind::Hierarchical => "hierarchical",
            StrategyKind::Nearest => "nearest",
            StrategyKind::Sweep => "sweep",
        }
    }
}

impl std::str::FromStr for StrategyKind {
    type Err = String;
    /// The strategy of that [`StrategyKind::name`].
    fn from_str(s: &str) -> Result<StrategyKind, String> {
        StrategyKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = StrategyKind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown strategy {s:?} (one of {})", names.join(", "))
            })
    }
}

impl std::fmt::Display for StrategyKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a robot that yields a shared objective cell may not pick at its next selection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ConflictExclusion {
    /// The shared last-level cell only: the robot may take a sibling of it.
    #[default]
    Cell,
    /// The whole level-1 cell that holds the shared cell: the robot leaves that quarter.
    Branch,
}

/// How long a robot that yielded a cell keeps it barred (the paper does not say).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ConflictMemory {
    /// For its next selection only (the default in the open square).
    #[default]
    OneSelection,
    /// Every cell it yielded, each until it is covered; and a cell whose non-covered
    /// last-level cells are all barred is not chosen either while another is open (the
    /// default among walls: there, robots that meet in a room while heading for cells
    /// behind a wall can otherwise swap them tick after tick and never set off; in the
    /// maze, two robots yielding two cells to two nearer ones took the one not barred in
    /// turn, and yielded it again, at every tick).
    UntilCovered,
}

/// When the nearest baseline chooses its cell (Section IV says only "selecting as global
/// objective the nearest non covered cell").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Reselect {
    /// Keep the chosen cell until it is covered (or yielded), as the hierarchical strategy
    /// keeps its last-level cell.
    #[default]
    WhenCovered,
    /// Choose the nearest non-covered cell again at every tick.
    EveryTick,
}

/// What the nearest baseline heads for (Section IV: "the nearest non covered cell", in a
/// strategy "very similar to \[17\]", whose perturbation goes to the nearest point not yet
/// covered).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum NearestTarget {
    /// The last-level cell of the hierarchy whose non-covered centroid is nearest, and that
    /// centroid.
    #[default]
    Cell,
    /// The nearest non-covered grid cell (a point of the grid), and its centre; its
    /// last-level cell is the objective cell of the conflict rule.
    Point,
}

/// A global objective: the cell it belongs to and the point `p_i^obj = π` to head for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Objective {
    pub cell: CellId,
    pub point: Vector2<f64>,
}

/// The selection criterion of eq. (22) for one candidate cell:
/// `1 − ||p_i − π_ijl|| / r_max + e_{iψ_jl}`, with `distance` = `||p_i − π_ijl||` (the
/// geodesic one among walls, [`Navigator::distance`]); the candidate with the largest
/// value wins.
pub fn selection_score(distance: f64, r_max: f64, error: f64) -> f64 {
    1.0 - distance / r_max + error
}

/// Whether robot `me.0` yields a shared objective cell to robot `other.0`, each given with
/// its distance to the cell's centre (geodesic among walls): the farther one yields
/// (Section IV); at equal distance the higher id yields.
pub fn yields_to(me: (usize, f64), other: (usize, f64)) -> bool {
    me.1 > other.1 || (me.1 == other.1 && me.0 > other.0)
}

/// A robot's objective selector: either strategy, with its state.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectiveSelector {
    kind: StrategyKind,
    exclusion: ConflictExclusion,
    memory: ConflictMemory,
    reselect: Reselect,
    target: NearestTarget,
    /// Nearest baseline aiming at a point: that grid cell.
    point: Option<(usize, usize)>,
    r_max: f64,
    /// Hierarchical: the selected cell of each level, `path[j - 1]` at level `j`.
    /// Nearest: at most one last-level cell.
    path: Vec<CellId>,
    /// The cells the robot gave up in conflicts and may not pick ([`ConflictMemory`]): the
    /// last one, for its next selection, or every one not covered yet.
    barred: Vec<CellId>,
    /// Cells selected so far (at any level) and conflicts yielded, for reports.
    selections: u64,
    yields: u64,
}

impl ObjectiveSelector {
    /// A selector with no objective yet. `r_max` normalises distance in (22).
    pub fn new(kind: StrategyKind, exclusion: ConflictExclusion, r_max: f64) -> ObjectiveSelector {
        ObjectiveSelector {
            kind,
            exclusion,
            memory: ConflictMemory::OneSelection,
            reselect: Reselect::WhenCovered,
            target: NearestTarget::Cell,
            point: None,
            r_max,
            path: Vec::new(),
            barred: Vec::new(),
            selections: 0,
            yields: 0,
        }
    }

    /// The same selector keeping a yielded cell barred as `memory` says.
    pub fn remembering(mut self, memory: ConflictMemory) -> ObjectiveSelector {
        self.memory = memory;
        self
    }

    /// The same selector choosing, if it is the nearest baseline, as `reselect` says.
    pub fn reselecting(mut self, reselect: Reselect) -> ObjectiveSelector {
        self.reselect = reselect;
        self
    }

    /// The same selector aiming, if it is the nearest baseline, at `target`.
    pub fn aiming_at(mut self, target: NearestTarget) -> ObjectiveSelector {
        self.target = target;
        self
    }

    pub fn kind(&self) -> StrategyKind {
        self.kind
    }

    /// The end of a selection: a barred cell is freed after one selection, or once it is
    /// covered ([`ConflictMemory`]).
    fn selected(&mut self, domain: &Domain, memory: &mut MapMemory) {
        match self.memory {
            ConflictMemory::OneSelection => self.barred.clear(),
            ConflictMemory::UntilCovered => self.barred.retain(|&c| !memory.is_covered(domain, c)),
        }
    }

    /// Whether `cell` is barred: given up in a conflict, itself or a cell holding it
    /// ([`ConflictExclusion::Branch`] bars a level-1 cell).
    fn is_barred(&self, domain: &Domain, cell: CellId) -> bool {
        self.barred.iter().any(|&b| {
            b == cell || (b.level < cell.level && domain.hierarchy().ancestor(cell, b.level) == b)
        })
    }

    /// Whether the hierarchical descent passes over `cell` while another is open: it is
    /// barred, or ([`ConflictMemory::UntilCovered`]) every non-covered last-level cell
    /// inside it is, so that choosing it could only end on a barred cell (after one yield
    /// the open square's robots may choose such a cell, as the build before did).
    fn passed_over(&self, domain: &Domain, memory: &mut MapMemory, cell: CellId) -> bool {
        match self.memory {
            _ if self.barred.is_empty() => false,
            ConflictMemory::OneSelection => self.is_barred(domain, cell),
            ConflictMemory::UntilCovered => {
                let h = domain.hierarchy();
                let leaves = h.cells_at(h.levels());
                h.leaves_of(cell).iter().all(|&k| {
                    let leaf = leaves[k as usize];
                    memory.is_covered(domain, leaf) || self.is_barred(domain, leaf)
                })
            }
        }
    }

    /// The last-level cell of the current objective, if any.
    pub fn current_cell(&self) -> Option<CellId> {
        self.path.last().copied()
    }

    /// The cells selected at every level (hierarchical), top first.
    pub fn path(&self) -> &[CellId] {
        &self.path
    }

    /// The conflict rule: this robot yields its objective cell. Selection starts again from
    /// level 1 (hierarchical) or from all cells (nearest), without the cell given up.
    pub fn yield_cell(&mut self, domain: &Domain) {
        if let Some(cell) = self.current_cell() {
            let barred = match (self.kind, self.exclusion) {
                (StrategyKind::Hierarchical, ConflictExclusion::Branch) => {
                    domain.hierarchy().ancestor(cell, 1)
                }
                _ => cell,
            };
            if self.memory == ConflictMemory::OneSelection {
                self.barred.clear();
            }
            if !self.barred.contains(&barred) {
                self.barred.push(barred);
            }
            self.path.clear();
            self.yields += 1;
        }
    }

    /// Cells selected so far, at any level.
    pub fn selections(&self) -> u64 {
        self.selections
    }

    /// Times this robot yielded its objective cell in a conflict.
    pub fn yields(&self) -> u64 {
        self.yields
    }

    /// The objective for a robot at `p` with memory `memory`, selecting new cells where the
    /// current one is covered; distances are measured by `nav` (straight in the open,
    /// geodesic among walls). `None` when the robot believes the whole domain covered.
    pub fn objective(
        &mut self,
        domain: &Domain,
        memory: &mut MapMemory,
        nav: &mut Navigator,
        p: Vector2<f64>,
    ) -> Option<Objective> {
        match (self.kind, self.target) {
            (StrategyKind::Hierarchical, _) => self.hierarchical(domain, memory, nav, p),
            // The sweep strategy chooses no objective cells ([`crate::Sweeper`]).
            (StrategyKind::Sweep, _) => None,
            (StrategyKind::Nearest, NearestTarget::Cell) => self.nearest(domain, memory, nav, p),
            (StrategyKind::Nearest, NearestTarget::Point) => {
                let (x, y) = self.nearest_point(domain, memory, nav, p)?;
                return Some(Objective {
                    cell: self.current_cell()?,
                    point: domain.grid().centre(x, y),
                });
            }
        }?;
        let cell = self.current_cell()?;
        Some(Objective {
            cell,
            point: memory.objective_point(domain, cell)?,
        })
    }

    /// Section III: drop covered cells from the end of the path (a covered cell sends the
    /// robot back to its parent), then descend from the deepest non-covered cell, choosing
    /// among the non-covered children by (22), down to level `J`. A robot thus finishes all
    /// children of a parent before it selects another parent.
    fn hierarchical(
        &mut self,
        domain: &Domain,
        memory: &mut MapMemory,
        nav: &mut Navigator,
        p: Vector2<f64>,
    ) -> Option<()> {
        let levels = domain.hierarchy().levels() as usize;
        while self
            .path
            .last()
            .is_some_and(|c| memory.is_covered(domain, *c))
        {
            self.path.pop();
        }
        while self.path.len() < levels {
            let candidates: Vec<CellId> = match self.path.last() {
                None => domain.hierarchy().top_cells().to_vec(),
                Some(parent) => domain.hierarchy().children(*parent).to_vec(),
            };
            let chosen = self.best_by_score(domain, memory, nav, p, &candidates)?;
            self.path.push(chosen);
            self.selections += 1;
        }
        self.selected(domain, memory);
        Some(())
    }

    /// The candidate maximising (22) among the non-covered ones, avoiding those
    /// [`ObjectiveSelector::passed_over`] unless nothing else is left. Ties go to the first
    /// candidate.
    fn best_by_score(
        &self,
        domain: &Domain,
        memory: &mut MapMemory,
        nav: &mut Navigator,
        p: Vector2<f64>,
        candidates: &[CellId],
    ) -> Option<CellId> {
        let mut pick = |allow_barred: bool| {
            let mut best: Option<(f64, CellId)> = None;
            for c in candidates {
                if memory.is_covered(domain, *c) {
                    continue;
                }
                if !allow_barred && self.passed_over(domain, memory, *c) {
                    continue;
                }
                let centroid = memory.objective_point(domain, *c)?;
                let distance = nav.distance(domain, centroid, p);
                let score = selection_score(distance, self.r_max, memory.cell_error(domain, *c));
                if best.is_none_or(|(s, _)| score > s) {
                    best = Some((score, *c));
                }
            }
            best.map(|(_, c)| c)
        };
        pick(false).or_else(|| pick(true))
    }

    /// Section IV's baseline aiming at points ([`NearestTarget::Point`]): keep the current
    /// point until it is covered (or choose again at every tick), then take the free
    /// non-covered grid cell nearest to the robot (ties: the first in the order of the
    /// last-level cells, then row order; not in the barred cell unless nothing else is
    /// left). Returns the point's grid cell; the path holds its last-level cell.
    fn nearest_point(
        &mut self,
        domain: &Domain,
        memory: &mut MapMemory,
        nav: &mut Navigator,
        p: Vector2<f64>,
    ) -> Option<(usize, usize)> {
        let h = domain.hierarchy();
        let grid = domain.grid();
        let leaves = h.cells_at(h.levels());
        if let (Reselect::WhenCovered, Some((x, y)), Some(leaf)) =
            (self.reselect, self.point, self.current_cell())
            && !memory.is_covered(domain, leaf)
            && !memory.is_grid_cell_covered(grid.index(x, y))
        {
            return Some((x, y));
        }
        let previous = self.point;
        self.path.clear();
        self.point = None;
        let free = domain.free_space();
        // The nearest point is the least (distance, leaf, row, column): the first found
        // in leaf order, then row order. No point of a leaf is nearer, straight, than the
        // box of its cells' centres, and a geodesic distance is never shorter than the
        // straight one, so leaves are visited nearest box first and the search stops at a
        // box farther than the best point (the same point as a full scan). Among walls the
        // geodesic distance sums f32 steps: the stop then waits for a box 0.1 % (+ 0.001)
        // farther, far more than their rounding.
        let mut distances = nav.distances_to(domain, p);
        let mut pick = |allow_barred: bool| {
            let mut open: Vec<(f64, usize)> = Vec::new();
            for (k, &leaf) in leaves.iter().enumerate() {
                if memory.is_covered(domain, leaf)
                    || (!allow_barred && self.is_barred(domain, leaf))
                {
                    continue;
                }
                let r = h.grid_cells(grid, leaf);
                let (lo, hi) = (grid.centre(r.x0, r.y0), grid.centre(r.x1 - 1, r.y1 - 1));
                let bound = (lo - p).sup(&(p - hi)).sup(&Vector2::zeros()).norm();
                open.push((bound, k));
            }
            open.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut best: Option<(f64, usize, (usize, usize))> = None;
            let beyond = |bound: f64, d: f64| {
                if free.is_open() {
                    bound > d
                } else {
                    bound > d * 1.001 + 0.001
                }
            };
            for (bound, k) in open {
                if best.is_some_and(|(d, _, _)| beyond(bound, d)) {
                    break;
                }
                let leaf = leaves[k];
                for (x, y, i) in h.cells_in(grid, leaf) {
                    if !free.is_free(i) || memory.is_grid_cell_covered(i) {
                        continue;
                    }
                    let d = distances.from_cell(x, y);
                    let better = best.is_none_or(|(bd, bk, (bx, by))| {
                        d.total_cmp(&bd)
                            .then(k.cmp(&bk))
                            .then(y.cmp(&by))
                            .then(x.cmp(&bx))
                            == std::cmp::Ordering::Less
                    });
                    if better {
                        best = Some((d, k, (x, y)));
                    }
                }
            }
            best.map(|(d, k, at)| (d, leaves[k], at))
        };
        let (_, leaf, at) = pick(false).or_else(|| pick(true))?;
        self.path.push(leaf);
        self.point = Some(at);
        if previous != Some(at) {
            self.selections += 1;
        }
        self.selected(domain, memory);
        Some(at)
    }

    /// Section IV's baseline: keep the current cell until it is covered (or choose again at
    /// every tick, [`Reselect`]), then take the last-level cell whose non-covered centroid
    /// is nearest (ties: the first in order; geodesic distance among walls).
    fn nearest(
        &mut self,
        domain: &Domain,
        memory: &mut MapMemory,
        nav: &mut Navigator,
        p: Vector2<f64>,
    ) -> Option<()> {
        let previous = self.path.last().copied();
        if self.reselect == Reselect::WhenCovered
            && previous.is_some_and(|c| !memory.is_covered(domain, c))
        {
            return Some(());
        }
        self.path.clear();
        let h = domain.hierarchy();
        let mut pick = |allow_barred: bool| {
            let mut best: Option<(f64, CellId)> = None;
            for &c in h.cells_at(h.levels()) {
                if memory.is_covered(domain, c) || (!allow_barred && self.is_barred(domain, c)) {
                    continue;
                }
                let d = nav.distance(domain, memory.objective_point(domain, c)?, p);
                if best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, c));
                }
            }
            best.map(|(_, c)| c)
        };
        let chosen = pick(false).or_else(|| pick(true))?;
        self.path.push(chosen);
        if previous != Some(chosen) {
            self.selections += 1;
        }
        self.selected(domain, memory);
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use crate::map_memory::LackSource;
    use crate::test_support::{ACT, domain};

    /// Covers a cell completely by dwelling at grid points of it for a long time.
    fn cover(memory: &mut MapMemory, d: &Domain, cell: CellId, label: &mut u64) {
        let (lo, hi) = d.hierarchy().bounds(cell);
        let mut y = lo.y + 2.5;
        while y < hi.y + 2.5 {
            let mut x = lo.x + 2.5;
            while x < hi.x + 2.5 {
                let p = Vector2::new(x.min(99.0), y.min(99.0));
                *label += 1;
                memory.integrate_own(d, &ACT, p, p, 20.0, 1, *label);
                x += 5.0;
            }
            y += 5.0;
        }
        assert!(memory.is_covered(d, cell));
    }

    #[test]
    fn eq_22_trades_distance_against_error() {
        let near_low = selection_score(10.0, 100.0, 0.2);
        let far_high = selection_score(50.0, 100.0, 0.9);
        assert!((near_low - 1.1).abs() < 1e-12 && (far_high - 1.4).abs() < 1e-12);
        assert!(far_high > near_low);
    }

    #[test]
    fn the_first_objective_is_the_cell_the_robot_stands_in() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut s =
            ObjectiveSelector::new(StrategyKind::Hierarchical, ConflictExclusion::Cell, 141.4);
        let o = s
            .objective(&d, &mut m, &mut Navigator::new(), Vector2::new(30.0, 70.0))
            .unwrap();
        // Level 1: (0, 1); level 2: (1, 2); level 3: (2, 5) holds (30, 70) (cells of 12.5).
        assert_eq!(
            s.path(),
            &[
                CellId {
                    level: 1,
                    ix: 0,
                    iy: 1,
                    part: 0
                },
                CellId {
                    level: 2,
                    ix: 1,
                    iy: 2,
                    part: 0
                },
                CellId {
                    level: 3,
                    ix: 2,
                    iy: 5,
                    part: 0
                },
            ]
        );
        // The centroid of its grid points: centres 25.5..=36.5 and 62.5..=74.5.
        assert!((o.point - Vector2::new(31.0, 68.5)).norm() < 1e-9, "{o:?}");
    }

    #[test]
    fn a_robot_finishes_all_children_of_a_parent_before_another_parent() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut s =
            ObjectiveSelector::new(StrategyKind::Hierarchical, ConflictExclusion::Cell, 141.4);
        let mut label = 0;
        let mut p = Vector2::new(5.0, 5.0);
        let mut visited = Vec::new();
        // Follow the objectives, covering each cell when it is selected, for 20 leaves.
        for _ in 0..20 {
            let o = s.objective(&d, &mut m, &mut Navigator::new(), p).unwrap();
            visited.push(o.cell);
            p = o.point;
            cover(&mut m, &d, o.cell, &mut label);
        }
        // Each level-2 parent's 4 children come consecutively, and so do the 16 leaves
        // of a level-1 cell, unless coverage spilled over (then children are skipped).
        let parents: Vec<CellId> = visited
            .iter()
            .map(|c| d.hierarchy().ancestor(*c, 2))
            .collect();
        for w in parents.windows(2) {
            if w[0] != w[1] {
                assert!(
                    m.is_covered(&d, w[0]),
                    "left parent {:?} before finishing it",
                    w[0]
                );
            }
        }
        let tops: Vec<CellId> = visited
            .iter()
            .map(|c| d.hierarchy().ancestor(*c, 1))
            .collect();
        let switches = tops.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(switches <= 2, "one level-1 cell at a time: {tops:?}");
        for w in tops.windows(2) {
            if w[0] != w[1] {
                assert!(m.is_covered(&d, w[0]));
            }
        }
        // No leaf twice.
        let mut sorted = visited.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), visited.len());
    }

    #[test]
    fn yielding_restarts_from_level_1_without_the_shared_cell() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut s =
            ObjectiveSelector::new(StrategyKind::Hierarchical, ConflictExclusion::Cell, 141.4);
        let p = Vector2::new(30.0, 70.0);
        let first = s
            .objective(&d, &mut m, &mut Navigator::new(), p)
            .unwrap()
            .cell;
        s.yield_cell(&d);
        assert!(s.path().is_empty(), "selection starts again from level 1");
        let second = s
            .objective(&d, &mut m, &mut Navigator::new(), p)
            .unwrap()
            .cell;
        assert_ne!(first, second);
        assert_eq!(
            d.hierarchy().ancestor(second, 2),
            d.hierarchy().ancestor(first, 2),
            "a sibling: the nearest other leaf"
        );

        let mut b =
            ObjectiveSelector::new(StrategyKind::Hierarchical, ConflictExclusion::Branch, 141.4);
        let first = b
            .objective(&d, &mut m, &mut Navigator::new(), p)
            .unwrap()
            .cell;
        b.yield_cell(&d);
        let second = b
            .objective(&d, &mut m, &mut Navigator::new(), p)
            .unwrap()
            .cell;
        assert_ne!(
            d.hierarchy().ancestor(first, 1),
            d.hierarchy().ancestor(second, 1),
            "branch exclusion leaves the quarter"
        );
        assert!(b.barred.is_empty(), "the exclusion lasts one selection");
    }

    #[test]
    fn until_covered_bars_every_yielded_cell_and_the_parents_holding_only_those() {
        let d = domain();
        let h = d.hierarchy();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut s =
            ObjectiveSelector::new(StrategyKind::Hierarchical, ConflictExclusion::Cell, 141.4)
                .remembering(ConflictMemory::UntilCovered);
        let p = Vector2::new(30.0, 70.0);
        let mut nav = Navigator::new();
        let mut given_up = Vec::new();
        let first = s.objective(&d, &mut m, &mut nav, p).unwrap().cell;
        let parent = h.ancestor(first, h.levels() - 1);
        let siblings = h.children(parent).len();
        // Yield every child of the first cell's parent in turn: each choice is a child not
        // given up yet (one cell barred at a time would send the robot back to the first).
        let mut cell = first;
        for _ in 1..siblings {
            given_up.push(cell);
            s.yield_cell(&d);
            cell = s.objective(&d, &mut m, &mut nav, p).unwrap().cell;
            assert!(
                !given_up.contains(&cell),
                "{cell:?} was given up: {given_up:?}"
            );
            assert_eq!(
                h.ancestor(cell, h.levels() - 1),
                parent,
                "the nearest: a sibling"
            );
        }
        // With all its children barred, the parent itself is passed over.
        s.yield_cell(&d);
        let next = s.objective(&d, &mut m, &mut nav, p).unwrap().cell;
        assert_ne!(
            h.ancestor(next, h.levels() - 1),
            parent,
            "{next:?} is in the barred parent"
        );

        // Covering a barred cell frees it; with one selection of memory nothing stays.
        let mut label = 1;
        cover(&mut m, &d, first, &mut label);
        s.objective(&d, &mut m, &mut nav, p);
        assert!(
            !s.barred.is_empty() && !s.barred.contains(&first),
            "{:?}",
            s.barred
        );
        let mut once =
            ObjectiveSelector::new(StrategyKind::Hierarchical, ConflictExclusion::Cell, 141.4);
        let a = once.objective(&d, &mut m, &mut nav, p).unwrap().cell;
        once.yield_cell(&d);
        let b = once.objective(&d, &mut m, &mut nav, p).unwrap().cell;
        once.yield_cell(&d);
        let c = once.objective(&d, &mut m, &mut nav, p).unwrap().cell;
        assert!(
            a != b && c == a,
            "one selection of memory: {a:?} {b:?} {c:?}"
        );
    }

    #[test]
    fn the_farther_robot_yields() {
        let near = (3, 1.0);
        let far = (1, 10.0);
        assert!(yields_to(far, near));
        assert!(!yields_to(near, far));
        let twin = (0, 1.0);
        assert!(
            yields_to(near, twin),
            "equal distance: the higher id yields"
        );
        assert!(!yields_to(twin, near));
    }

    #[test]
    fn nearest_takes_the_nearest_open_cell_and_keeps_it_until_covered() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut s = ObjectiveSelector::new(StrategyKind::Nearest, ConflictExclusion::Cell, 141.4);
        let mut label = 0;
        let o = s
            .objective(&d, &mut m, &mut Navigator::new(), Vector2::new(51.0, 3.0))
            .unwrap();
        assert_eq!(
            o.cell,
            CellId {
                level: 3,
                ix: 4,
                iy: 0,
                part: 0
            }
        );
        // It keeps its cell even when another becomes nearer.
        let o2 = s
            .objective(&d, &mut m, &mut Navigator::new(), Vector2::new(90.0, 90.0))
            .unwrap();
        assert_eq!(o2.cell, o.cell);
        cover(&mut m, &d, o.cell, &mut label);
        let o3 = s
            .objective(&d, &mut m, &mut Navigator::new(), Vector2::new(55.0, 6.0))
            .unwrap();
        assert_ne!(o3.cell, o.cell);
        s.yield_cell(&d);
        let o4 = s
            .objective(&d, &mut m, &mut Navigator::new(), Vector2::new(55.0, 6.0))
            .unwrap();
        assert_ne!(o4.cell, o3.cell);
    }

    #[test]
    fn nearest_aiming_at_points_takes_the_nearest_open_grid_cell() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut s = ObjectiveSelector::new(StrategyKind::Nearest, ConflictExclusion::Cell, 141.4)
            .aiming_at(NearestTarget::Point);
        let mut nav = Navigator::new();
        let o = s
            .objective(&d, &mut m, &mut nav, Vector2::new(51.2, 3.7))
            .unwrap();
        assert_eq!(
            o.point,
            Vector2::new(51.5, 3.5),
            "the grid cell it stands in"
        );
        assert_eq!((o.cell.ix, o.cell.iy), (4, 0), "and its last-level cell");
        let mut label = 0;
        cover(&mut m, &d, o.cell, &mut label);
        let p = Vector2::new(55.0, 6.0);
        let o = s.objective(&d, &mut m, &mut nav, p).unwrap();
        // No open grid cell is nearer than the one chosen.
        let grid = d.grid();
        m.flush(&d);
        let nearest = grid
            .all()
            .cells()
            .filter(|&(x, y)| !m.is_grid_cell_covered(grid.index(x, y)))
            .map(|(x, y)| (grid.centre(x, y) - p).norm())
            .fold(f64::INFINITY, f64::min);
        assert_eq!((o.point - p).norm(), nearest);
        assert!(!m.is_grid_cell_covered(grid.index(o.point.x as usize, o.point.y as usize)));
        assert_eq!(
            d.hierarchy()
                .cell_of(grid.index(o.point.x as usize, o.point.y as usize), 3),
            d.hierarchy().index(o.cell).unwrap()
        );
        // Kept until covered, wherever the robot goes.
        let kept = s
            .objective(&d, &mut m, &mut nav, Vector2::new(90.0, 90.0))
            .unwrap();
        assert_eq!(kept.point, o.point);
    }

    #[test]
    fn nearest_choosing_again_every_tick_follows_the_robot() {
        let d = domain();
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut s = ObjectiveSelector::new(StrategyKind::Nearest, ConflictExclusion::Cell, 141.4)
            .reselecting(Reselect::EveryTick);
        let mut nav = Navigator::new();
        let mut at = |s: &mut ObjectiveSelector, x: f64, y: f64| {
            s.objective(&d, &mut m, &mut nav, Vector2::new(x, y))
                .unwrap()
                .cell
        };
        let first = at(&mut s, 51.0, 3.0);
        let far = at(&mut s, 90.0, 90.0);
        assert_ne!(far, first, "the nearest cell where the robot is now");
        assert_eq!((far.ix, far.iy), (7, 7));
        assert_eq!(at(&mut s, 90.0, 90.0), far);
        assert_eq!(s.selections(), 2, "a cell chosen again is no new selection");
        // A yielded cell is barred for the next choice only.
        s.yield_cell(&d);
        assert_ne!(at(&mut s, 90.0, 90.0), far);
        assert_eq!(at(&mut s, 90.0, 90.0), far);
    }

    #[test]
    fn no_objective_once_everything_is_covered() {
        let d = Domain::new(
            Grid::new(Vector2::new(20.0, 20.0), 1.0),
            1,
            |_| 100.0,
            |_| 1.0,
            0.0,
        );
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        let mut label = 0;
        for &top in d.hierarchy().top_cells() {
            cover(&mut m, &d, top, &mut label);
        }
        for kind in [StrategyKind::Hierarchical, StrategyKind::Nearest] {
            let mut s = ObjectiveSelector::new(kind, ConflictExclusion::Cell, 28.0);
            assert_eq!(
                s.objective(&d, &mut m, &mut Navigator::new(), Vector2::new(3.0, 3.0)),
                None
            );
        }
    }
}
