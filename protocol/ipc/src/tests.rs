//! Everything read from shared memory is checked: arbitrary headers and payloads are
//! accepted or refused, never a panic, and a refused sample changes nothing. And the delta
//! exchange gives exactly what the whole-collection exchange of the paper gives.

use coverage::{
    Agent, CoverageMap, Domain, Grid, HeldMaps, LackSource, MapMemory, Meeting, PeerState, Taken,
};
use nalgebra::Vector2;
use proptest::prelude::*;

use crate::delta::{self, Delta, PeerDeltas};
use crate::messages::*;

/// A fresh swarm id whose files are removed however the test ends (a failed assertion
/// included).
struct Cleanup(crate::SwarmId);

impl Cleanup {
    fn fresh() -> Cleanup {
        Cleanup(crate::SwarmId::fresh())
    }
}

impl Drop for Cleanup {
    fn drop(&mut self) {
        self.0.remove_leftovers();
    }
}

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
    fn clock_checks_never_panic(tick in any::<u64>(), phase in 0u32..6, robots in 0u32..10,
                                subject in 0u32..8, flags in 0u32..4,
                                xs in proptest::collection::vec(any_f64(), 0..10)) {
        let h = ClockHeader { tick, phase, robots, subject, flags, ..ClockHeader::default() };
        let poses: Vec<RobotPose> = xs.iter().map(|x| RobotPose { x: *x, y: 1.0, alive: 1, pid: 0 }).collect();
        if let Ok(decoded) = check_clock(&h, &poses, 4) {
            prop_assert_eq!(poses.len(), 4);
            prop_assert!(poses.iter().all(|p| p.x.is_finite()));
            // The phase decoded carries the header's own data.
            let expected = match phase {
                phase::POSES => Phase::Poses { full_states: flags & FULL_STATES != 0 },
                phase::STATES => Phase::States,
                phase::OVER => Phase::Over,
                _ => Phase::Kill { agent: subject as usize },
            };
            prop_assert_eq!(decoded, expected);
            prop_assert!(phase != phase::KILL || subject < 4, "a kill names a robot of the team");
        } else if poses.len() == 4 && robots == 4 && poses.iter().all(|p| p.x.is_finite()) {
            prop_assert!(!(1..=3).contains(&phase) && (phase != phase::KILL || subject >= 4));
        }
    }

    #[test]
    fn report_checks_never_panic(robot in any::<u32>(), kind in any::<u32>(), vx in any_f64(), vy in any_f64(),
                                 error in any_f64(), agent in any::<u32>(), amount in any_f64()) {
        let r = Report { tick: 1, robot, kind, velocity: [vx, vy], error, complete: 0, agent, amount, ..Report::default() };
        if check_report(&r, 4).is_ok() {
            prop_assert!(robot < 4 || robot == MONITOR || robot == STANDBY || robot == LAUNCHER);
            prop_assert!(vx.is_finite() && vy.is_finite() && error.is_finite() && amount.is_finite());
            prop_assert!(robot != LAUNCHER || !matches!(kind, report::KILLED | report::GONE) || agent < 4);
        }
    }

    #[test]
    fn state_checks_never_panic(robot in any::<u32>(), team in any::<u32>(), tiles in any::<u32>(),
                                words in 0usize..100_000, x in any_f64()) {
        let h = StateHeader { robot, team, tiles_per_map: tiles, x, y: 0.0, ..StateHeader::default() };
        if check_state(&h, words, 2, 9).is_ok() {
            prop_assert!(robot < 2 && team == 2 && tiles == 9 && x.is_finite());
            prop_assert!((2..=delta::max_words(2, 9)).contains(&words));
        }
    }

    /// Arbitrary words: parsing and merging never panic, and a map is taken only if it is
    /// consistent (label within the tick, versions within the label, values finite and
    /// non-negative); a refused sample changes nothing.
    #[test]
    fn merging_arbitrary_payloads_never_panics(words in proptest::collection::vec(any::<u32>(), 0..400),
                                               tick in 0u64..1_000_000) {
        let d = domain();
        let mut memory = MapMemory::new(&d, 2, 0, LackSource::Memory);
        let before = memory.maps().to_vec();
        if let Ok(delta) = Delta::parse(&words, 2, 9, tick) {
            let merged = merge(&mut memory, vec![(1, delta)]);
            prop_assert!(merged.maps <= 2);
            if merged.refused > 0 {
                prop_assert_eq!(memory.maps(), &before[..], "a refused sample changes nothing");
            }
            for (now, then) in memory.maps().iter().zip(&before) {
                if now != then {
                    prop_assert!(now.label() <= tick);
                }
            }
            let delta = Delta::parse(&words, 2, 9, tick).unwrap();
            let mut own = CoverageMap::new(d.grid());
            let _ = delta::own_map_into(&mut own, &delta, 1);
            let _ = delta::whole_collection(&delta, d.grid());
        }
    }

    /// A valid payload with one word changed is refused or still consistent: never a panic.
    #[test]
    fn corrupting_one_word_never_panics(at in any::<prop::sample::Index>(), word in any::<u32>()) {
        let d = domain();
        let writer = walked(&d, 7);
        let mut words = delta::payload(writer.maps(), &[0, 3]);
        let i = at.index(words.len());
        words[i] = word;
        let mut memory = MapMemory::new(&d, 2, 0, LackSource::Memory);
        if let Ok(delta) = Delta::parse(&words, 2, 9, 7) {
            let _ = merge(&mut memory, vec![(1, delta)]);
        }
    }
}

/// The sharing rule against the parsed samples `(peer id, sample)`, as an agent applies it.
fn merge(memory: &mut MapMemory, samples: Vec<(usize, Delta<'_>)>) -> Taken {
    let met: Vec<usize> = samples.iter().map(|(j, _)| *j).collect();
    memory.take_newest(&samples.into_iter().collect::<PeerDeltas>(), &met)
}

/// Robot 1 of a team of 2 after `ticks` ticks: resting at (4, 4) until tick 3, then at
/// (16, 16) (so some tiles last changed at 3 and others later).
fn walked(d: &Domain, ticks: u64) -> MapMemory {
    let act = coverage::PolynomialActuator {
        max_action: 5.0,
        full_action_fraction: 0.5,
        range: 5.0,
    };
    let mut writer = MapMemory::new(d, 2, 1, LackSource::Memory);
    for k in 1..=ticks {
        let p = if k <= 3 {
            Vector2::new(4.0, 4.0)
        } else {
            Vector2::new(16.0, 16.0)
        };
        writer.integrate_own(d, &act, p, p, 1.0, 1, k);
    }
    writer
}

#[test]
fn a_written_delta_merges_back_exactly_and_bad_ones_change_nothing() {
    let d = domain();
    let writer = walked(&d, 7);
    // The reader holds robot 1's map of label 3: a delta from 3 brings it up exactly.
    let mut reader = MapMemory::new(&d, 2, 0, LackSource::Memory);
    let old = walked(&d, 3);
    reader.merge(old.maps());
    let words = delta::payload(writer.maps(), &[0, 3]);
    let full = delta::payload(writer.maps(), &[0, 0]);
    assert!(
        words.len() < full.len(),
        "tiles unchanged since 3 stay home"
    );
    let delta = Delta::parse(&words, 2, 9, 7).unwrap();
    let merged = merge(
        &mut reader,
        vec![(1, Delta::parse(&words, 2, 9, 7).unwrap())],
    );
    assert_eq!((merged.maps, merged.unreachable), (1, 0));
    assert_eq!(reader.maps()[1], writer.maps()[1]);

    // A reader that holds nothing is not completed by a delta from 3: nothing is taken.
    let mut fresh = MapMemory::new(&d, 2, 0, LackSource::Memory);
    let merged = merge(
        &mut fresh,
        vec![(1, Delta::parse(&words, 2, 9, 7).unwrap())],
    );
    assert_eq!((merged.maps, merged.unreachable), (0, 1));
    // ... but a whole sample of the same copy alongside it is taken.
    let both = vec![
        (1, Delta::parse(&words, 2, 9, 7).unwrap()),
        (5, Delta::parse(&full, 2, 9, 7).unwrap()),
    ];
    let merged = merge(&mut fresh, both);
    assert_eq!((merged.maps, merged.unreachable), (1, 0));
    assert_eq!(fresh.maps()[1], writer.maps()[1]);
    let mut own = CoverageMap::new(d.grid());
    assert!(matches!(
        delta::own_map_into(&mut own, &delta, 1),
        Err(Invalid::Gap { held: 0, from: 3 })
    ));

    // Labels beyond the sample's tick, a NaN, trailing words, disordered tiles: refused.
    assert!(Delta::parse(&words, 2, 9, 6).is_err());
    let first_value = 2 + 2 + 2 + 2;
    let mut nan = full.clone();
    nan[first_value] = f32::NAN.to_bits();
    let mut fresh = MapMemory::new(&d, 2, 0, LackSource::Memory);
    let parsed = Delta::parse(&nan, 2, 9, 7).unwrap();
    let merged = merge(&mut fresh, vec![(1, parsed)]);
    assert_eq!((merged.maps, merged.refused), (0, 1));
    assert_eq!(fresh.maps()[1].label(), 0, "nothing of it was taken");
    // A refused sample gives way to a sound one of the same copy.
    let pair = vec![
        (1, Delta::parse(&nan, 2, 9, 7).unwrap()),
        (2, Delta::parse(&full, 2, 9, 7).unwrap()),
    ];
    let merged = merge(&mut fresh, pair);
    assert_eq!((merged.maps, merged.refused), (1, 1));
    assert_eq!(fresh.maps()[1], writer.maps()[1]);
    let mut long = full.clone();
    long.push(0);
    assert!(Delta::parse(&long, 2, 9, 7).is_err());
    let tiles = full[2 + 2 + 1] as usize;
    assert!(tiles >= 2);
    let mut swapped = full.clone();
    let second = 2 + 2 + 2 + delta::TILE_WORDS;
    swapped.swap(2 + 2 + 2, second);
    assert!(Delta::parse(&swapped, 2, 9, 7).is_err());
    // The whole collection gives the merged map a robot acts on.
    let whole = Delta::parse(&full, 2, 9, 7).unwrap();
    let maps = delta::whole_collection(&whole, d.grid()).unwrap();
    let merged = coverage::map_memory::acted_on_row_major(d.grid(), &maps, LackSource::Memory, 0);
    let grid = d.grid();
    for (n, (ix, iy)) in grid.all().cells().enumerate() {
        assert_eq!(merged[n], writer.coverage(grid.index(ix, iy)));
    }
    assert!(delta::whole_collection(&delta, d.grid()).is_err());
}

/// Maps of a team of `labels.len()` robots, labelled `labels`, all tiles zero.
fn labelled(d: &Domain, labels: &[u64]) -> Vec<CoverageMap> {
    labels
        .iter()
        .map(|l| {
            let mut m = CoverageMap::new(d.grid());
            m.set_label(*l);
            m
        })
        .collect()
}

/// Robots 0, 1 and 2 close together, robot 3 far away. At tick 10, robot 2 holds robot 3's
/// map at label 2; robots 0 and 1 hold it at label 5. Robot 2 takes it from robot 0 (ties
/// go to the smaller id), so robot 0 must send it from label 2 and robot 1 need not; of
/// robot 1's own map, which robot 1 labels 10 this tick, robot 0 sends nothing.
#[test]
fn a_writer_leaves_out_what_its_readers_take_from_another_peer() {
    let d = domain();
    let tick = 10;
    let near = |x: f64| Some(Vector2::new(x, 50.0));
    let positions = [
        near(40.0),
        near(45.0),
        near(50.0),
        Some(Vector2::new(95.0, 95.0)),
    ];
    let meetings = delta::Meetings {
        positions: &positions,
        comm_radius: 20.0,
        certain: true,
    };
    // What each robot's sample of tick 9 said: robot 1 had its own map at 9.
    let heard = [[9, 8, 2, 5], [8, 9, 2, 5], [8, 8, 9, 2], [1, 1, 1, 9]];
    let writers: Vec<delta::Writer> = (0..2)
        .map(|w| {
            let mut writer = delta::Writer::new(4, w);
            for (j, labels) in heard.iter().enumerate().filter(|(j, _)| *j != w) {
                writer.heard(j, tick - 1, labels);
            }
            writer
        })
        .collect();
    let maps0 = labelled(&d, &[10, 9, 8, 5]);
    let from0 = writers[0].plan(&maps0, tick, &meetings, false);
    assert_eq!(from0[3], 2, "robot 2 takes robot 3's map from robot 0");
    assert_eq!(from0[1], 9, "robot 1's own map comes from robot 1");
    assert_eq!(from0[2], 8, "robot 2 holds its own map");
    let maps1 = labelled(&d, &[9, 10, 8, 5]);
    let from1 = writers[1].plan(&maps1, tick, &meetings, false);
    assert_eq!(
        from1[3], 5,
        "robot 0 wins the tie: robot 1 sends none of map 3"
    );
    assert_eq!(from1[0], 9, "robot 0's own map comes from robot 0");
    // Meeting on entry promises nothing: robot 2 may meet robot 0 alone, or robot 1 alone.
    let on_entry = delta::Meetings {
        certain: false,
        ..meetings
    };
    assert_eq!(writers[1].plan(&maps1, tick, &on_entry, false)[3], 2);
    assert_eq!(writers[0].plan(&maps0, tick, &on_entry, false)[1], 8);
    // A reader not heard at tick 9 may hold nothing: what no other peer surely has, from 0.
    let late = writers[0].plan(&maps0, tick + 1, &meetings, false);
    assert_eq!(late, vec![0; 4]);
    assert_eq!(writers[0].plan(&maps0, tick, &meetings, true), vec![0; 4]);
}

/// A team of robots that move by their own commands (no physics) for `ticks` ticks, two
/// ways side by side: the paper's exchange (every robot meets the peers in range with a
/// snapshot of their whole collections) and the delta exchange (each robot writes one
/// sample per tick reaching back to what its readers held at the last tick; readers merge
/// those samples). Every robot's collection must be the same in both, at every tick, and
/// the deltas must be far smaller than the collections.
#[test]
fn the_delta_exchange_gives_exactly_the_whole_collection_exchange() {
    for (seed, robots, comm_radius, meeting) in [
        (1, 6, 30.0, Meeting::WhileInRange),
        (2, 8, 60.0, Meeting::WhileInRange),
        (3, 5, 200.0, Meeting::WhileInRange),
        (4, 8, 40.0, Meeting::OnEntry),
    ] {
        let mut s = scenario::Scenario::default();
        s.team.robots = robots;
        s.team.comm_radius = comm_radius;
        s.team.meeting = meeting;
        let d = s.build_domain();
        let dt = s.time.dt;
        let starts = s.start_positions(seed).unwrap();
        let team = starts.len();
        let new_team = || -> Vec<Agent> {
            (0..team)
                .map(|i| Agent::new(&d, team, i, starts[i], s.agent_params(i, &d)))
                .collect()
        };
        let (mut whole, mut deltas) = (new_team(), new_team());
        let mut writers: Vec<delta::Writer> =
            (0..team).map(|i| delta::Writer::new(team, i)).collect();
        let (mut delta_words, mut whole_words, mut merges) = (0usize, 0usize, 0usize);
        for tick in 1..=600u64 {
            for team in [&mut whole, &mut deltas] {
                for a in team.iter_mut() {
                    let v = a.act(&d).velocity;
                    let to = (a.position() + v * dt).map(|c| c.clamp(0.5, 99.5));
                    a.advance(&d, to, dt, s.time.coverage_samples, tick);
                }
            }
            // The paper's exchange.
            let snapshot: Vec<Agent> = whole.clone();
            let peers: Vec<PeerState> = snapshot.iter().map(Agent::peer_state).collect();
            let held = HeldMaps(snapshot.iter().map(|a| Some(a.memory().maps())).collect());
            for a in whole.iter_mut() {
                a.meet(&d, &peers, &held);
            }
            // The delta exchange: write every sample, then read.
            let positions: Vec<_> = deltas.iter().map(|a| Some(a.position())).collect();
            let samples: Vec<Vec<u32>> = deltas
                .iter()
                .zip(writers.iter_mut())
                .map(|(a, writer)| {
                    let meetings = delta::Meetings {
                        positions: &positions,
                        comm_radius,
                        certain: meeting == Meeting::WhileInRange,
                    };
                    let maps = a.memory().maps();
                    let from = writer.plan(maps, tick, &meetings, false);
                    writer.published(maps);
                    delta::payload(maps, &from)
                })
                .collect();
            let states: Vec<PeerState> = deltas.iter().map(Agent::peer_state).collect();
            for a in deltas.iter_mut() {
                // Every sample in range is parsed, as an agent process does.
                let parsed: PeerDeltas = (0..team)
                    .filter(|&j| {
                        j != a.id()
                            && coverage::within_range(a.position(), states[j].position, comm_radius)
                    })
                    .map(|j| {
                        let p = Delta::parse(&samples[j], team, d.grid().tile_count(), tick);
                        (j, p.expect("a written sample parses"))
                    })
                    .collect();
                let m = a.meet(&d, &states, &parsed).taken;
                assert_eq!(m.unreachable, 0, "tick {tick}: a delta fell short");
                merges += m.maps;
            }
            for (j, sample) in samples.iter().enumerate() {
                // Every agent reads every sample's labels, as an agent process does.
                let labels = delta::labels(sample, team, tick).unwrap();
                for (i, w) in writers.iter_mut().enumerate() {
                    if i != j {
                        w.heard(j, tick, labels);
                    }
                }
                delta_words += sample.len();
                whole_words += delta::max_words(team, d.grid().tile_count());
            }
            for (a, b) in whole.iter().zip(&deltas) {
                assert_eq!(a.position(), b.position(), "seed {seed} tick {tick}");
                assert!(
                    a.memory().maps() == b.memory().maps(),
                    "seed {seed} tick {tick}: robot {}'s collections differ",
                    a.id()
                );
            }
        }
        // Robots that stay in range meet only once when meeting on entry.
        let enough = if meeting == Meeting::OnEntry { 10 } else { 100 };
        assert!(
            merges > enough,
            "seed {seed}: the robots did exchange ({merges})"
        );
        eprintln!(
            "seed {seed}, {robots} robots, r_c {comm_radius}: deltas {delta_words} words, whole collections {whole_words}"
        );
        assert!(
            delta_words * 8 < whole_words,
            "seed {seed}: deltas {delta_words} words vs whole {whole_words}"
        );
    }
}

/// `auto` reserves what fits in 2 GiB and grows the rest: 64 agents of the paper's square
/// (169 tiles per map) reserve their 1.1 GB up front, 64 and 256 agents of the weak-scaled
/// square (2500 and 10000 tiles) start from a few hundred tiles per sample, 256 within
/// 2 GB at the start.
#[test]
fn auto_state_memory_reserves_what_fits_and_grows_the_rest() {
    use crate::Swarm;
    use crate::services::{RESERVE_LIMIT, StateMemory};
    let auto = StateMemory::Auto;
    assert_eq!(auto.resolve(64, 169), StateMemory::Reserved);
    let reserved = Swarm::state_reservation_bytes(64, 169, auto);
    assert!(
        (1.0e9..RESERVE_LIMIT as f64).contains(&(reserved as f64)),
        "{reserved}"
    );
    for (team, tiles) in [(64, 2500), (256, 10000)] {
        assert_eq!(auto.resolve(team, tiles), StateMemory::Grown);
        let grown = Swarm::state_reservation_bytes(team, tiles, auto);
        let whole = Swarm::state_reservation_bytes(team, tiles, StateMemory::Reserved);
        assert!(
            grown < 2_000_000_000 && grown * 100 < whole,
            "{grown} vs {whole}"
        );
    }
    // An explicit choice is kept; a tiny team's whole collection is its grown room too.
    assert_eq!(StateMemory::Grown.resolve(4, 169), StateMemory::Grown);
    assert_eq!(
        StateMemory::Reserved.resolve(256, 10000),
        StateMemory::Reserved
    );
    assert_eq!(
        Swarm::state_reservation_bytes(1, 4, StateMemory::Grown),
        Swarm::state_reservation_bytes(1, 4, StateMemory::Reserved)
    );
    for name in StateMemory::NAMES {
        assert_eq!(name.parse::<StateMemory>().unwrap().name(), name);
    }
    let err = "big".parse::<StateMemory>().unwrap_err();
    assert!(
        err.contains("\"big\"") && err.contains("auto, reserved, grown"),
        "{err}"
    );
}

/// A reader's inbox holds a well-formed sample of the next tick for its next read (one
/// per robot, a duplicate dropped, one with labels beyond its tick refused), and holds
/// nothing when not asked to; nothing is left of the swarm after.
#[test]
fn the_inbox_holds_one_good_sample_of_the_next_tick_per_robot() {
    use crate::services::{StateInbox, StateMemory, Swarm};
    let (team, tiles) = (2, domain().grid().tile_count());
    let cleanup = Cleanup::fresh();
    let id = &cleanup.0;
    {
        let swarm = Swarm::join(id, "inbox_test", team, tiles).unwrap();
        let publisher = swarm.state_publisher(1, StateMemory::Grown).unwrap();
        let mut inbox = StateInbox::new(team);
        inbox.follow(&swarm, |j, _| j == 1).unwrap();
        let maps = vec![CoverageMap::new(domain().grid()); team];
        let payload = delta::payload(&maps, &[0; 2]);
        let send = |tick: u64, bad_labels: bool| {
            let mut sample = publisher.loan_slice(payload.len()).unwrap();
            *sample.user_header_mut() = StateHeader {
                tick,
                robot: 1,
                team: team as u32,
                tiles_per_map: tiles as u32,
                ..StateHeader::default()
            };
            sample.payload_mut().copy_from_slice(&payload);
            if bad_labels {
                sample.payload_mut()[0] = tick as u32 + 5;
            }
            sample.send().unwrap();
        };
        let ticks = |d: &crate::services::Drained| -> Vec<u64> {
            d.samples
                .iter()
                .map(|(_, s)| s.user_header().tick)
                .collect()
        };
        send(5, false);
        send(6, false);
        let d = inbox.drain_for(5, true, tiles).unwrap();
        assert_eq!((ticks(&d), d.refused), (vec![5], 0), "6 is held");
        drop(d);
        send(6, false);
        send(6, true);
        let d = inbox.drain_for(5, true, tiles).unwrap();
        assert_eq!(
            (ticks(&d), d.refused),
            (vec![], 1),
            "a duplicate dropped, a bad one refused"
        );
        let d = inbox.drain_for(6, true, tiles).unwrap();
        assert_eq!((ticks(&d), d.refused), (vec![6], 0), "the held one, once");
        drop(d);
        send(7, false);
        let d = inbox.drain_for(6, false, tiles).unwrap();
        assert_eq!(ticks(&d), vec![7], "not held unless asked");
    }
    id.remove_leftovers();
    assert!(id.leftovers().is_empty(), "{:?}", id.leftovers());
}

/// A grown outbox whose samples became much longer than what it sends is made again at its
/// initial size: the shared memory reserved falls back, a sample a reader holds across the
/// remaking stays intact, and no sample is lost on either side of it; a long delta after
/// it grows the new publisher as before.
#[test]
fn a_grown_outbox_is_made_again_smaller_and_loses_no_sample() {
    use crate::services::{SHRINK_WINDOW, StateInbox, StateMemory, Swarm};
    use std::os::unix::fs::MetadataExt;
    // Maps of many tiles, so that a delta may be far longer than a grown sample at first.
    let (team, tiles) = (2, 20_000);
    let cleanup = Cleanup::fresh();
    let id = &cleanup.0;
    let reserved = || -> u64 {
        id.leftovers()
            .iter()
            .filter(|p| p.starts_with("/dev/shm"))
            .filter_map(|p| std::fs::metadata(p).ok())
            .map(|m| m.size())
            .sum()
    };
    {
        let swarm = Swarm::join(id, "outbox_test", team, tiles).unwrap();
        let mut outbox = swarm.state_outbox(1, StateMemory::Grown).unwrap();
        let mut inbox = StateInbox::new(team);
        inbox.follow(&swarm, |j, _| j == 1).unwrap();
        let at_first = reserved();
        let initial = (Swarm::state_reservation_bytes(team, tiles, StateMemory::Grown)
            / (team as u64 * crate::services::STATE_POOL as u64 * 4))
            as usize;
        let long = 16 * initial;
        let send = |outbox: &mut crate::StateOutbox, tick: u64, words: usize| {
            let sample = outbox.loan(&swarm, words).unwrap();
            let mut sample = sample.write_from_fn(|i| (tick as u32) ^ (i as u32));
            sample.user_header_mut().tick = tick;
            sample.send().unwrap();
        };
        let intact = |s: &crate::services::StateSample, words: usize| {
            let tick = s.user_header().tick;
            s.payload().len() == words
                && s.payload()
                    .iter()
                    .enumerate()
                    .all(|(i, w)| *w == (tick as u32) ^ (i as u32))
        };
        send(&mut outbox, 0, long);
        let held = inbox.drain().unwrap();
        assert_eq!(held.len(), 1);
        let grown = reserved();
        assert!(
            grown > at_first + 4 * long as u64 * 4,
            "{at_first} -> {grown}"
        );
        for tick in 1..=SHRINK_WINDOW as u64 {
            send(&mut outbox, tick, 10);
            let d = inbox.drain().unwrap();
            assert_eq!(d.len(), 1, "tick {tick}");
            assert!(intact(&d[0].1, 10), "tick {tick}");
            let remade = u64::from(tick == SHRINK_WINDOW as u64);
            assert_eq!(outbox.remade(), remade, "tick {tick}");
        }
        assert!(intact(&held[0].1, long), "held across the remaking");
        drop(held);
        let shrunk = reserved();
        assert!(shrunk < grown / 4, "{grown} -> {shrunk}");
        send(&mut outbox, 99, long);
        let d = inbox.drain().unwrap();
        assert!(d.len() == 1 && intact(&d[0].1, long));
        assert_eq!(outbox.remade(), 1);
    }
    id.remove_leftovers();
    assert!(id.leftovers().is_empty(), "{:?}", id.leftovers());
}

/// The swarm's events: a notify made before the listener waits is kept for it (the world
/// wakes agents that are still busy with the last tick), one wait takes every notify made
/// so far, and a wait with nothing to take ends at its timeout.
#[test]
fn an_event_notified_before_the_wait_is_not_lost() {
    use crate::services::Swarm;
    use std::time::{Duration, Instant};
    let cleanup = Cleanup::fresh();
    let id = &cleanup.0;
    {
        let world = Swarm::join(id, "world", 2, 4).unwrap();
        let agent = Swarm::join(id, "agent-0", 2, 4).unwrap();
        let listener = agent.from_world_listener().unwrap();
        let notifier = world.from_world_notifier().unwrap();
        notifier.notify().unwrap();
        notifier.notify().unwrap();
        let started = Instant::now();
        agent.wait(&listener, Duration::from_secs(20)).unwrap();
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{:?}",
            started.elapsed()
        );
        let started = Instant::now();
        agent.wait(&listener, Duration::from_millis(300)).unwrap();
        assert!(
            started.elapsed() >= Duration::from_millis(250),
            "both notifies were taken by the first wait: {:?}",
            started.elapsed()
        );
    }
    id.remove_leftovers();
    assert!(id.leftovers().is_empty(), "{:?}", id.leftovers());
}

/// The futex that wakes a listener loses no wake-up ([`crate::futex_event`]): two threads
/// bounce a notification between two events thousands of times, each waking the other
/// while it is about to sleep, asleep or still busy; every wait must end on the other's
/// notification, not at its timeout (each side stops at its first timeout).
#[test]
fn a_ping_pong_of_events_loses_no_wake_up() {
    use crate::services::Swarm;
    use std::time::Duration;
    const ROUNDS: usize = 3000;
    let cleanup = Cleanup::fresh();
    let id = cleanup.0.clone();
    let timeout = Duration::from_secs(5);
    // Each wait's count of notifications taken: 0 is a wait that timed out.
    let wait = move |listener: &crate::services::IpcListener| {
        let mut taken = 0;
        listener.timed_wait(|_| taken += 1, timeout).unwrap();
        taken
    };
    {
        let world = Swarm::join(&id, "world", 2, 4).unwrap();
        let to_agent = world.from_world_notifier().unwrap();
        let from_agent = world.to_world_listener().unwrap();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let agent_id = id.clone();
        let agent = std::thread::spawn(move || {
            let agent = Swarm::join(&agent_id, "agent-0", 2, 4).unwrap();
            let listener = agent.from_world_listener().unwrap();
            let to_world = agent.to_world_notifier().unwrap();
            ready_tx.send(()).unwrap();
            let mut timed_out = 0;
            for round in 0..ROUNDS {
                if wait(&listener) == 0 {
                    timed_out += 1;
                    break;
                }
                // Now and then busy while the world notifies and waits.
                if round % 7 == 0 {
                    std::hint::black_box((0..2000).sum::<u64>());
                }
                to_world.notify().unwrap();
            }
            timed_out
        });
        ready_rx.recv().unwrap();
        let mut timed_out = 0;
        for round in 0..ROUNDS {
            to_agent.notify().unwrap();
            if round % 5 == 0 {
                std::thread::yield_now();
            }
            if wait(&from_agent) == 0 {
                timed_out += 1;
                break;
            }
        }
        assert_eq!(timed_out, 0, "the world's waits that timed out");
        assert_eq!(agent.join().unwrap(), 0, "the agent's waits that timed out");
    }
    id.remove_leftovers();
    assert!(id.leftovers().is_empty(), "{:?}", id.leftovers());
}

/// A process is taken for gone only on a complete listing of the swarm's nodes: when
/// iceoryx2 cannot list them (here its node folder replaced by a file; in a run, a signal
/// that interrupts the listing) the listing says nothing, nobody is gone and the swarm is
/// in use (its files stay).
#[test]
fn a_node_listing_that_fails_takes_nobody_for_gone() {
    use crate::services::Swarm;
    let cleanup = Cleanup::fresh();
    let id = &cleanup.0;
    {
        let swarm = Swarm::join(id, "lister", 1, 4).unwrap();
        assert!(swarm.node_gone("world"));
        assert!(!swarm.node_gone("lister"));
        let (nodes, away) = (id.root().join("nodes"), id.root().join("nodes-away"));
        std::fs::rename(&nodes, &away).unwrap();
        std::fs::write(&nodes, b"").unwrap();
        let (names, gone, in_use) = (
            crate::node_watch::LiveNodes::list(&swarm),
            swarm.node_gone("world"),
            id.in_use(),
        );
        std::fs::remove_file(&nodes).unwrap();
        std::fs::rename(&away, &nodes).unwrap();
        assert!(names.is_none(), "{names:?}");
        assert!(!gone && in_use);
        assert!(swarm.node_gone("world"));
    }
    id.remove_leftovers();
    assert!(id.leftovers().is_empty(), "{:?}", id.leftovers());
}

/// The environment variable that makes [`a_watched_node`] join a swarm (its id) and wait.
const WATCHED_SWARM: &str = "PROTOCOL_TEST_WATCHED_SWARM";

/// Not a test of its own: the process that
/// [`a_watched_node_is_gone_once_its_process_ends_without_a_listing`] watches (a node named
/// "watched" in the swarm named by [`WATCHED_SWARM`], alive for at most 30 s).
#[test]
#[ignore = "a helper process of another test"]
fn a_watched_node() {
    use std::time::Duration;
    let Ok(id) = std::env::var(WATCHED_SWARM) else {
        return;
    };
    let id = crate::SwarmId::new(&id).unwrap();
    let _swarm = crate::Swarm::join(&id, "watched", 1, 4).unwrap();
    std::thread::sleep(Duration::from_secs(30));
}

/// A watch lists the nodes until it finds its node alive, then watches its process: the
/// node is gone once the process ends, told without a listing (here the node folder is
/// replaced by a file, so that every listing fails and says nothing), and not before.
#[test]
fn a_watched_node_is_gone_once_its_process_ends_without_a_listing() {
    use crate::{NodeWatch, Swarm};
    use std::time::{Duration, Instant};
    let cleanup = Cleanup::fresh();
    let id = &cleanup.0;
    {
        let swarm = Swarm::join(id, "watcher", 1, 4).unwrap();
        let mut watch = NodeWatch::new("watched");
        assert!(watch.gone(&swarm), "not started yet");
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "tests::a_watched_node", "--ignored", "--quiet"])
            .env(WATCHED_SWARM, id.as_str())
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let started = Instant::now();
        while watch.gone(&swarm) {
            assert!(
                started.elapsed() < Duration::from_secs(20),
                "never seen alive"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(watch.watching());
        let (nodes, away) = (id.root().join("nodes"), id.root().join("nodes-away"));
        std::fs::rename(&nodes, &away).unwrap();
        std::fs::write(&nodes, b"").unwrap();
        let alive = !watch.gone(&swarm);
        child.kill().unwrap();
        let _ = child.wait();
        let gone = watch.gone(&swarm);
        let unlisted = NodeWatch::new("watched").gone(&swarm);
        std::fs::remove_file(&nodes).unwrap();
        std::fs::rename(&away, &nodes).unwrap();
        assert!(alive, "taken for gone while its process lived");
        assert!(gone, "its process ended, which the watch did not see");
        assert!(
            !unlisted,
            "a watch that has to list says nothing when listing fails"
        );
    }
    id.remove_leftovers();
}

/// The last process out removes a swarm's files once no live node is left, and never
/// while one is, also when more dead nodes kept their folders than `LastOneOut` lists at
/// each look (processes killed with SIGKILL leave theirs behind).
#[test]
fn the_last_one_out_sees_past_many_dead_nodes() {
    use std::time::{Duration, Instant};
    let cleanup = Cleanup::fresh();
    let id = &cleanup.0;
    id.create_root().unwrap();
    let mut children: Vec<std::process::Child> = (0..10)
        .map(|_| {
            std::process::Command::new(std::env::current_exe().unwrap())
                .args(["--exact", "tests::a_watched_node", "--ignored", "--quiet"])
                .env(WATCHED_SWARM, id.as_str())
                .stdout(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    let started = Instant::now();
    while crate::node_watch::LiveNodes::of(&id.config().unwrap())
        .is_none_or(|live| live.names().count() < children.len())
    {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "not all started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Nine dead, one alive: the swarm is in use, its files stay.
    for child in &mut children[1..] {
        child.kill().unwrap();
        child.wait().unwrap();
    }
    drop(crate::LastOneOut(id.clone()));
    let kept = !id.leftovers().is_empty();
    // All dead: the files go, though nine dead nodes' folders were left.
    children[0].kill().unwrap();
    children[0].wait().unwrap();
    drop(crate::LastOneOut(id.clone()));
    assert!(kept, "a live node's swarm was removed");
    assert!(id.leftovers().is_empty(), "{:?}", id.leftovers());
}

/// A process is refused only by a run of clocks that refuse it with none that took it
/// before: a stray hostile sample does not end it, and once taken, nothing refuses it.
#[test]
fn admission_is_refused_only_by_a_run_of_refusing_clocks() {
    use crate::messages::{Admission, REFUSED_AFTER, Standing};
    let refused = || Standing::Refused("another scenario".into());
    let mut fresh = Admission::default();
    for _ in 1..REFUSED_AFTER {
        assert_eq!(fresh.note(refused()), Ok(false), "dropped, not yet refused");
        assert_eq!(fresh.note(Standing::Unnamed), Ok(true));
    }
    assert_eq!(fresh.note(refused()), Err("another scenario".to_string()));
    let mut taken = Admission::default();
    assert_eq!(taken.note(Standing::Taken), Ok(true));
    for _ in 0..2 * REFUSED_AFTER {
        assert_eq!(
            taken.note(refused()),
            Ok(false),
            "a taken process is never refused"
        );
    }
}
