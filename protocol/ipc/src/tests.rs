//! Everything read from shared memory is checked: arbitrary headers and payloads are
//! accepted or refused, never a panic, and a refused collection changes nothing.

use coverage::{Domain, Grid, LackSource, MapMemory};
use nalgebra::Vector2;
use proptest::prelude::*;

use crate::collection::{merge_collection, own_map_into, write_collection};
use crate::messages::*;

fn domain() -> Domain {
    Domain::new(
        Grid::new(Vector2::new(20.0, 20.0), 1.0),
        1,
        |_| 100.0,
        |_| 1.0,
        0.0,
    )
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        -1e3f64..1e3
    ]
}

proptest! {
    #[test]
    fn clock_checks_never_panic(tick in any::<u64>(), phase in any::<u32>(), robots in 0u32..10,
                                xs in proptest::collection::vec(any_f64(), 0..10)) {
        let h = ClockHeader { tick, phase, robots, subject: 0, _reserved: 0 };
        let poses: Vec<RobotPose> = xs.iter().map(|x| RobotPose { x: *x, y: 1.0, alive: 1, _reserved: 0 }).collect();
        if check_clock(&h, &poses, 4).is_ok() {
            prop_assert_eq!(poses.len(), 4);
            prop_assert!(poses.iter().all(|p| p.x.is_finite()));
        }
    }

    #[test]
    fn report_checks_never_panic(robot in any::<u32>(), kind in any::<u32>(), vx in any_f64(), vy in any_f64()) {
        let r = Report { tick: 1, robot, kind, vx, vy };
        if check_report(&r, 4).is_ok() {
            prop_assert!(robot < 4 || robot == MONITOR || robot == LAUNCHER);
            prop_assert!(vx.is_finite() && vy.is_finite());
        }
    }

    #[test]
    fn state_checks_never_panic(robot in any::<u32>(), team in any::<u32>(), tiles in any::<u32>(),
                                words in 0usize..100_000, x in any_f64()) {
        let h = StateHeader { robot, team, tiles_per_map: tiles, x, y: 0.0, ..StateHeader::default() };
        if check_state(&h, words, 2, 9).is_ok() {
            prop_assert!(robot < 2 && team == 2 && tiles == 9 && x.is_finite());
            prop_assert_eq!(words, 2 * map_words(9));
        }
    }

    /// A payload of the right length but arbitrary words: merging it never panics, and a
    /// map is taken only if it is consistent (label within the tick, versions within the
    /// label, values finite and non-negative).
    #[test]
    fn merging_arbitrary_collections_never_panics(words in proptest::collection::vec(any::<u32>(), 2 * map_words(9)),
                                                  tick in 0u64..1_000_000) {
        let d = domain();
        let mut memory = MapMemory::new(&d, 2, 0, LackSource::Memory);
        let before = memory.maps().to_vec();
        match merge_collection(&mut memory, &d, &words, tick) {
            Ok(taken) => {
                prop_assert!(taken <= 2);
                for (now, then) in memory.maps().iter().zip(&before) {
                    if now != then {
                        prop_assert!(now.label() <= tick);
                    }
                }
            }
            Err(_) => prop_assert_eq!(memory.maps(), &before[..], "a refused collection changes nothing"),
        }
        let mut own = coverage::CoverageMap::new(d.grid());
        let _ = own_map_into(&mut own, &words, 1, 9, tick);
    }
}

#[test]
fn a_written_collection_merges_back_exactly() {
    let d = domain();
    let act = coverage::PolynomialActuator {
        max_action: 5.0,
        full_action_fraction: 0.5,
        range: 5.0,
    };
    let mut writer = MapMemory::new(&d, 2, 1, LackSource::Memory);
    for k in 1..=7 {
        writer.integrate_own(
            &d,
            &act,
            Vector2::new(5.0 + k as f64, 8.0),
            Vector2::new(6.0 + k as f64, 8.0),
            1.0,
            1,
            k,
        );
    }
    let mut words = vec![std::mem::MaybeUninit::uninit(); 2 * map_words(9)];
    write_collection(writer.maps(), &mut words);
    let words: Vec<u32> = words
        .into_iter()
        .map(|w| unsafe { w.assume_init() })
        .collect();
    let mut reader = MapMemory::new(&d, 2, 0, LackSource::Memory);
    assert_eq!(merge_collection(&mut reader, &d, &words, 7), Ok(1));
    assert_eq!(reader.maps()[1], writer.maps()[1]);
    // The same sample claiming a label beyond its tick is refused.
    let mut fresh = MapMemory::new(&d, 2, 0, LackSource::Memory);
    assert!(merge_collection(&mut fresh, &d, &words, 6).is_err());
    assert_eq!(fresh.maps()[1].label(), 0);
    // A NaN in a newer tile is refused whole.
    let mut bad = words.clone();
    let first_value = map_words(9) + 1 + 9;
    for w in bad.iter_mut().skip(first_value).take(64 * 9) {
        *w = f32::NAN.to_bits();
    }
    let mut fresh = MapMemory::new(&d, 2, 0, LackSource::Memory);
    assert!(merge_collection(&mut fresh, &d, &bad, 7).is_err());
    assert_eq!(fresh.maps()[1].label(), 0, "nothing of it was taken");
}
