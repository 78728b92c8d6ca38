use super::*;
use crate::grid::{CellRect, Grid};
use crate::hierarchy::CellId;
use crate::test_support::{ACT, domain, walled};
use proptest::prelude::*;

/// Robot `id` rests at `p` for `ticks` ticks of 1 s, from label `start`.
fn dwell(memory: &mut MapMemory, d: &Domain, p: Vector2<f64>, ticks: u64, start: u64) {
    for k in start..start + ticks {
        memory.integrate_own(d, &ACT, p, p, 1.0, 1, k + 1);
    }
}

#[test]
fn newest_copy_wins_and_merged_is_the_sum() {
    let d = domain();
    let mut a = MapMemory::new(&d, 3, 0, LackSource::Memory);
    let mut b = MapMemory::new(&d, 3, 1, LackSource::Memory);
    dwell(&mut a, &d, Vector2::new(20.0, 20.0), 4, 0);
    dwell(&mut b, &d, Vector2::new(24.0, 20.0), 6, 0);
    assert_eq!(a.merge(b.maps()), 1);
    assert_eq!(b.merge(a.maps()), 1);
    a.flush(&d);
    b.flush(&d);
    let i = d.grid().index(22, 20);
    assert_eq!(a.coverage(i), a.maps()[0].value(i) + a.maps()[1].value(i));
    assert_eq!(
        a.coverage(i),
        b.coverage(i),
        "after an exchange both see the same"
    );
    assert!(
        (a.coverage(i) - 50.0).abs() < 1e-4,
        "4 s + 6 s at full action 5"
    );

    // An older copy never replaces a newer one.
    let stale = b.maps().to_vec();
    dwell(&mut b, &d, Vector2::new(24.0, 20.0), 2, 6);
    assert_eq!(a.merge(b.maps()), 1);
    a.flush(&d);
    let before = a.coverage(i);
    assert_eq!(a.merge(&stale), 0);
    a.flush(&d);
    assert_eq!(a.coverage(i), before);
    assert_eq!(a.maps()[1].label(), 8);
}

#[test]
fn maps_of_third_robots_are_relayed() {
    let d = domain();
    let mut a = MapMemory::new(&d, 3, 0, LackSource::Memory);
    let mut b = MapMemory::new(&d, 3, 1, LackSource::Memory);
    let mut c = MapMemory::new(&d, 3, 2, LackSource::Memory);
    dwell(&mut c, &d, Vector2::new(80.0, 80.0), 5, 0);
    b.merge(c.maps()); // b meets c
    a.merge(b.maps()); // later a meets b, never c
    a.flush(&d);
    assert_eq!(a.maps()[2], *c.own(), "c's map reached a through b");
    let i = d.grid().index(80, 80);
    assert!((a.coverage(i) - 25.0).abs() < 1e-4);
}

#[test]
fn a_restarted_robot_recovers_its_own_map_from_a_peer() {
    let d = domain();
    let mut a = MapMemory::new(&d, 2, 0, LackSource::Own);
    let mut b = MapMemory::new(&d, 2, 1, LackSource::Own);
    dwell(&mut a, &d, Vector2::new(50.0, 50.0), 3, 0);
    b.merge(a.maps());
    let mut restarted = MapMemory::new(&d, 2, 0, LackSource::Own);
    restarted.merge(b.maps());
    restarted.flush(&d);
    assert_eq!(restarted.own(), a.own());
    let i = d.grid().index(50, 50);
    assert_eq!(restarted.coverage(i), a.coverage(i));
}

#[test]
fn own_source_ignores_peers_maps_for_the_lack() {
    let d = domain();
    let mut a = MapMemory::new(&d, 2, 0, LackSource::Own);
    let mut b = MapMemory::new(&d, 2, 1, LackSource::Own);
    dwell(&mut b, &d, Vector2::new(50.0, 50.0), 30, 0);
    a.merge(b.maps());
    let i = d.grid().index(50, 50);
    assert_eq!(a.coverage(i), 0.0);
    assert_eq!(a.maps()[1].value(i), b.coverage(i), "but the map is kept");
}

/// A peer whose copy of map `m` is newer in one tile only, as read from shared memory.
struct OneTile {
    m: usize,
    t: usize,
    label: u64,
    values: [f32; TILE_CELLS],
}

impl PeerMaps for OneTile {
    fn label(&self, _: usize, m: usize) -> u64 {
        if m == self.m { self.label } else { 0 }
    }
    fn copy_into(
        &self,
        _: usize,
        _: usize,
        into: &mut CoverageMap,
        changed: &mut dyn FnMut(usize),
    ) {
        into.write_tile(self.t, self.label, &self.values);
        into.set_label(self.label);
        changed(self.t);
    }
}

/// The sum of the maps memory acts on at `i`, in robot order, from scratch.
fn scratch(m: &MapMemory, i: usize) -> f32 {
    let maps: Vec<&CoverageMap> = match m.sources.objective {
        LackSource::Memory => m.maps().iter().collect(),
        LackSource::Own => vec![m.own()],
    };
    maps.iter().fold(0.0f32, |s, map| s + map.value(i))
}

/// Memory acts on the sum of its maps in robot order (or its own map), as from scratch:
/// the counts of every level-1 cell (which settle it), then every cell's coverage.
fn check_against_scratch(d: &Domain, m: &mut MapMemory) -> Result<(), TestCaseError> {
    let grid = d.grid();
    let h = d.hierarchy();
    let mut counts = vec![0u32; h.count_at(1)];
    for (ix, iy) in grid.all().cells() {
        let i = grid.index(ix, iy);
        if !d.is_covered(i, scratch(m, i)) {
            counts[h.cell_of(i, 1)] += 1;
        }
    }
    for (k, &cell) in h.cells_at(1).iter().enumerate() {
        prop_assert_eq!(m.noncovered(d, cell).count, counts[k]);
    }
    for (ix, iy) in grid.all().cells() {
        let i = grid.index(ix, iy);
        prop_assert_eq!(m.coverage(i), scratch(m, i), "cell ({}, {})", ix, iy);
    }
    Ok(())
}

#[derive(Clone, Debug)]
enum Step {
    /// Robot `0` of memory `.0` moves by `.1` from where it is, covering.
    Cover(usize, (f64, f64)),
    /// Memory `.0` merges memory `.1`'s collection.
    Merge(usize, usize),
    /// Memory `.0` takes a newer copy of map `.1`'s tile `.2`, as from shared memory.
    Write(usize, usize, usize, f32),
    /// Memory `.0` reads the cells around `.1` (settling them only).
    Look(usize, (usize, usize)),
    /// Every memory is read whole.
    Check,
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        (0..3usize, (-3.0..3.0f64, -3.0..3.0f64)).prop_map(|(a, v)| Step::Cover(a, v)),
        (0..3usize, 0..3usize).prop_map(|(a, b)| Step::Merge(a, b)),
        (0..3usize, 0..3usize, 0..20usize, 0.0..40.0f32)
            .prop_map(|(a, m, t, v)| Step::Write(a, m, t, v)),
        (0..3usize, (0..37usize, 0..29usize)).prop_map(|(a, c)| Step::Look(a, c)),
        Just(Step::Check),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// The merged coverage and the hierarchy's counts, brought up to date tile by tile
    /// when read, equal what the maps give from scratch wherever read, on a grid with
    /// partial edge tiles.
    #[test]
    fn merged_coverage_is_always_the_sum_of_the_maps(
        steps in proptest::collection::vec(step(), 1..40),
        own in any::<bool>(),
    ) {
        let d = Domain::new(Grid::new(Vector2::new(37.0, 29.0), 1.0), 2, |_| 30.0, |_| 1.0, 0.0);
        let source = if own { LackSource::Own } else { LackSource::Memory };
        let mut memories: Vec<MapMemory> =
            (0..3).map(|i| MapMemory::new(&d, 3, i, source)).collect();
        let mut at = [Vector2::new(5.0, 5.0), Vector2::new(18.0, 14.0), Vector2::new(30.0, 20.0)];
        for (k, s) in steps.into_iter().enumerate() {
            let label = k as u64 + 1;
            match s {
                Step::Cover(a, (dx, dy)) => {
                    let to = (at[a] + Vector2::new(dx, dy)).map(|c| c.clamp(0.0, 28.0));
                    memories[a].integrate_own(&d, &ACT, at[a], to, 2.0, 2, label);
                    at[a] = to;
                }
                Step::Merge(a, b) => {
                    let theirs = memories[b].maps().to_vec();
                    memories[a].merge(&theirs);
                }
                Step::Write(a, m, t, v) => {
                    let t = t % d.grid().tile_count();
                    let mut values = *memories[a].maps()[m].tile(t);
                    for (c, x) in values.iter_mut().enumerate() {
                        *x += v * (c % 3) as f32;
                    }
                    memories[a].take_newest(&OneTile { m, t, label, values }, &[9]);
                }
                Step::Look(a, (x, y)) => {
                    let rect = CellRect { x0: x, x1: (x + 9).min(37), y0: y, y1: (y + 5).min(29) };
                    memories[a].settle(&d, &rect);
                    for (ix, iy) in rect.cells() {
                        let i = d.grid().index(ix, iy);
                        prop_assert_eq!(memories[a].coverage(i), scratch(&memories[a], i));
                    }
                }
                Step::Check => {
                    for m in &mut memories {
                        check_against_scratch(&d, m)?;
                    }
                }
            }
        }
        for m in &mut memories {
            check_against_scratch(&d, m)?;
        }
    }
}

/// Eq. (21) from scratch, over the grid cells of `cell`.
fn brute_cell_error(d: &Domain, m: &MapMemory, cell: CellId) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (ix, iy) in d.hierarchy().grid_cells(d.grid(), cell).cells() {
        let i = d.grid().index(ix, iy);
        num += crate::penalty::penalty(d.lack(i, m.coverage(i))) * d.priority(i);
        den += d.priority(i);
    }
    num / den
}

#[test]
fn cell_errors_follow_eq_21_through_own_updates_and_merges() {
    let d = Domain::new(
        Grid::new(Vector2::new(100.0, 100.0), 1.0),
        3,
        |_| 100.0,
        |x| if x.x < 50.0 { 1.0 } else { 0.3 },
        0.0,
    );
    let mut a = MapMemory::new(&d, 2, 0, LackSource::Memory);
    let mut b = MapMemory::new(&d, 2, 1, LackSource::Memory);
    let mut label = 0;
    for round in 0..6 {
        for k in 0..5 {
            label += 1;
            let p = Vector2::new(10.0 + 12.0 * round as f64, 20.0 + 3.0 * k as f64);
            a.integrate_own(&d, &ACT, p, p + Vector2::new(1.0, 0.0), 2.0, 1, label);
            let q = Vector2::new(80.0 - 10.0 * round as f64, 70.0);
            b.integrate_own(&d, &ACT, q, q, 2.0, 1, label);
        }
        if round % 2 == 1 {
            a.merge(b.maps()); // settled cell by cell by `cell_error`
        }
        for level in 1..=3 {
            for &cell in d.hierarchy().cells_at(level) {
                let cached = a.cell_error(&d, cell);
                let brute = brute_cell_error(&d, &a, cell);
                assert!(
                    (cached - brute).abs() < 1e-12,
                    "{cell:?}: {cached} vs {brute}"
                );
            }
        }
    }
}

#[test]
fn counts_and_centroids_track_covered_points() {
    let d = domain();
    let mut a = MapMemory::new(&d, 1, 0, LackSource::Memory);
    let top = CellId {
        level: 1,
        ix: 0,
        iy: 0,
        part: 0,
    };
    assert_eq!(a.noncovered(&d, top).count, 2500);
    assert_eq!(a.noncovered_total(&d), 10_000);
    let c = a.centroid(&d, top).unwrap();
    assert!((c - Vector2::new(25.0, 25.0)).norm() < 1e-12);
    assert_eq!(a.cell_error(&d, top), 1.0);
    // 20 s at full action covers (Λ = 100) the disc of radius 5 around (10, 10).
    dwell(&mut a, &d, Vector2::new(10.0, 10.0), 20, 0);
    let covered_now = 10_000 - a.noncovered_total(&d);
    let brute = d
        .grid()
        .all()
        .cells()
        .filter(|(ix, iy)| {
            d.is_covered(
                d.grid().index(*ix, *iy),
                a.coverage(d.grid().index(*ix, *iy)),
            )
        })
        .count();
    assert_eq!(covered_now, brute);
    assert!(
        covered_now >= 78,
        "at least the disc r_m R = 5: {covered_now}"
    );
    let c = a.centroid(&d, top).unwrap();
    assert!(
        c.x > 25.0 && c.y > 25.0,
        "the centroid moves away from the covered corner"
    );
    let e = a.cell_error(&d, top);
    assert!(e < 1.0 && e > 0.9);
}

#[test]
fn the_actuator_does_not_act_through_a_wall_with_line_of_sight() {
    let p = Vector2::new(38.0, 30.0); // 2 from the wall's face x = 40
    let behind = |d: &Domain| d.grid().index(44, 30); // (44.5, 30.5): 6.5 away, behind
    let beside = |d: &Domain| d.grid().index(35, 30);
    for (los, expect_behind) in [(true, false), (false, true)] {
        let d = walled(los);
        let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
        dwell(&mut m, &d, p, 3, 0);
        assert!(m.coverage(beside(&d)) > 0.0);
        assert_eq!(
            m.coverage(behind(&d)) > 0.0,
            expect_behind,
            "line of sight {los}"
        );
    }
    // Over the top of the wall (y > 60) it sees round: a point beyond the wall's end.
    let d = walled(true);
    let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
    dwell(&mut m, &d, Vector2::new(38.0, 63.0), 3, 0);
    assert!(m.coverage(d.grid().index(44, 64)) > 0.0);
}

#[test]
fn cells_inside_walls_need_no_coverage_and_weigh_nothing() {
    let d = walled(true);
    let m = MapMemory::new(&d, 1, 0, LackSource::Memory);
    let mut m = m;
    let inside = d.grid().index(40, 10);
    assert!(!d.free_space().is_free(inside));
    assert!(d.is_covered(inside, 0.0), "covered from the start");
    assert_eq!(d.priority(inside), 0.0);
    // 120 cells of the wall are not in D_x.
    assert_eq!(m.noncovered_total(&d), 10_000 - 120);
    assert_eq!(d.total_priority(), 10_000.0 - 120.0);
    // The square x in [37.5, 50), y in [0, 12.5) of level 3 is cut in two by the wall:
    // two cells, with 2.5 x 12.5 and 8 x 12.5 free cells (centres 37.5..39.5; 42.5..49.5).
    let h = d.hierarchy();
    let parts: Vec<CellId> = h
        .cells_at(3)
        .iter()
        .copied()
        .filter(|c| (c.ix, c.iy) == (3, 0))
        .collect();
    assert_eq!(parts.len(), 2);
    assert_eq!(m.noncovered(&d, parts[0]).count, 3 * 12);
    assert_eq!(m.noncovered(&d, parts[1]).count, 8 * 12);
}

#[test]
fn an_objective_no_robot_can_stand_on_moves_to_the_nearest_free_open_cell() {
    // A wall right through the middle of level-3 square (3, 4) (x in [37.5, 50),
    // y in [50, 62.5)) with a door above: the square is one piece (round the wall's end,
    // y > 60), so its centroid lies inside the wall.
    let grid = Grid::new(Vector2::new(100.0, 100.0), 1.0);
    let free = crate::FreeSpace::new(
        &grid,
        vec![crate::Rect::new(42.0, 0.0, 45.0, 60.0)],
        0.5,
        true,
    );
    let d = Domain::new(grid, 3, |_| 100.0, |_| 1.0, 0.0).among(free);
    let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
    let cell = CellId {
        level: 3,
        ix: 3,
        iy: 4,
        part: 0,
    };
    let pi = m.centroid(&d, cell).unwrap();
    let (px, py) = d.grid().cell_at(pi);
    assert!(
        !d.free_space().is_free(d.grid().index(px, py)),
        "{pi:?} is in the wall"
    );
    let o = m.objective_point(&d, cell).unwrap();
    let (ox, oy) = d.grid().cell_at(o);
    let i = d.grid().index(ox, oy);
    assert!(d.free_space().is_passable(i) && !d.is_covered(i, m.coverage(i)));
    assert!(
        (o - pi).norm() < 2.5,
        "the nearest such cell: {o:?} for {pi:?}"
    );
    // Once that side is covered, the objective moves to the other side.
    dwell(&mut m, &d, Vector2::new(40.0, 55.0), 40, 0);
    let o2 = m.objective_point(&d, cell).unwrap();
    assert!(o2.x > 45.0, "{o2:?}");
}

/// A new memory is what a refresh of every tile of empty maps gives (the build before
/// computed it so), to the bit: merged values (padding slots NaN), covered flags, every
/// level's counts and the leaves' penalties, in the open square, among walls and with
/// cells whose target is 0.
#[test]
fn a_new_memory_is_every_tile_refreshed_from_empty_maps() {
    let grid = Grid::new(Vector2::new(37.0, 29.0), 1.0); // tiles with padding slots
    let zero_target = Domain::new(
        grid,
        2,
        |c| if c.x < 10.0 && c.y > 20.0 { 0.0 } else { 100.0 },
        |_| 1.0,
        0.0,
    );
    for d in [domain(), walled(true), zero_target] {
        for source in [LackSource::Memory, LackSource::Own] {
            let new = MapMemory::new(&d, 3, 1, source);
            let h = d.hierarchy();
            let mut reference = MapMemory {
                merged: vec![f32::NAN; d.grid().storage_len()],
                covered: vec![true; d.grid().storage_len()],
                noncovered: (1..=h.levels())
                    .map(|l| vec![NonCovered::default(); h.count_at(l)])
                    .collect(),
                ..new.clone()
            };
            for t in 0..d.grid().tile_count() {
                reference.refresh(&d, t, TileCells::ALL);
            }
            let bits = |m: &MapMemory| m.merged.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&new), bits(&reference));
            assert_eq!(new.covered, reference.covered);
            assert_eq!(new.noncovered, reference.noncovered);
            // The leaves' penalties: the domain's at 0, as summed from the values above.
            assert!(new.leaf_dirty.iter().all(|d| !d));
            for leaf in 0..h.count_at(h.levels()) {
                let sum = d.leaf_penalty(leaf, |i| reference.merged[i]);
                assert_eq!(new.leaf_penalty[leaf].to_bits(), sum.to_bits());
            }
            assert!(new.leaf_penalty.iter().any(|p| *p > 0.0));
            assert!(new.covered.iter().any(|c| !c), "something to cover");
        }
    }
    // Covered from the start: the cells in the wall, none in the open square.
    let covered_cells = |d: &Domain| {
        let m = MapMemory::new(d, 3, 0, LackSource::Memory);
        let g = d.grid();
        g.all()
            .cells()
            .filter(|&(x, y)| m.covered[g.index(x, y)])
            .count()
    };
    assert_eq!(covered_cells(&domain()), 0);
    assert_eq!(covered_cells(&walled(true)), 2 * 60);
}

/// A cell's last non-covered points in two notches of a room (the top-left room of the
/// benchmark's room-32-32-4 at 3 m a cell): their centroid `π` lies in the room, where a
/// robot sees neither point, and a robot heading there stopped for good (every hierarchical
/// run of that map reached the time cap). The objective point is one from where a
/// non-covered point of the cell is within reach and in sight, as (7) asks.
#[test]
fn an_objective_point_covers_something_of_its_cell() {
    let grid = Grid::new(Vector2::new(96.0, 96.0), 1.0);
    let walls = vec![
        crate::Rect::new(0.0, 93.0, 9.0, 96.0),
        crate::Rect::new(0.0, 87.0, 3.0, 93.0),
        crate::Rect::new(12.0, 84.0, 15.0, 96.0),
    ];
    let free = crate::FreeSpace::new(&grid, walls, 0.5, true).reaching(10.0);
    // Only the two notches' cells need coverage: (9, 95) at the top, (0, 86) on the left.
    let notch = |c: Vector2<f64>| {
        (c.x < 1.0 && (86.0..87.0).contains(&c.y)) || ((9.0..10.0).contains(&c.x) && c.y > 95.0)
    };
    let d = Domain::new(
        grid,
        3,
        |c| if notch(c) { 100.0 } else { 0.0 },
        |_| 1.0,
        0.0,
    )
    .among(free);
    let g = d.grid();
    let leaf = d.hierarchy().cells_at(3)[d.hierarchy().cell_of(g.index(9, 95), 3)];
    let mut m = MapMemory::new(&d, 1, 0, LackSource::Memory);
    assert_eq!(m.noncovered(&d, leaf).count, 2);
    let pi = m.centroid(&d, leaf).unwrap();
    let targets = [g.centre(9, 95), g.centre(0, 86)];
    assert!(
        targets.iter().all(|t| !d.free_space().covers_from(pi, *t)),
        "the centroid {pi:?} sees neither notch: the situation of the stall"
    );
    let o = m.objective_point(&d, leaf).unwrap();
    assert!(
        targets.iter().any(|t| d.free_space().covers_from(o, *t)),
        "the objective {o:?} covers a notch"
    );
    // In the open, the centroid stays (20): the rule never applies there.
    let open = Domain::new(
        Grid::new(Vector2::new(96.0, 96.0), 1.0),
        3,
        |c| if notch(c) { 100.0 } else { 0.0 },
        |_| 1.0,
        0.0,
    );
    let mut m = MapMemory::new(&open, 1, 0, LackSource::Memory);
    let leaf = open.hierarchy().cells_at(3)[open.hierarchy().cell_of(g.index(9, 95), 3)];
    assert_eq!(m.objective_point(&open, leaf), m.centroid(&open, leaf));
}
