use std::path::PathBuf;

use foxglove::Decode;
use foxglove::messages::Grid;
use outcome::{RecordOptions, Trace};
use simulator::Simulation;

use crate::messages::GridShape;
use crate::topics::Topic;
use crate::{Recording, read, write_trace};

fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("recording-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A short recorded run of `scenario`: every record kind, robots every other tick.
fn trace_of(scenario: &scenario::Scenario, max_time: f64) -> Trace {
    let mut scenario = scenario.clone();
    scenario.time.max_time = max_time;
    let options = RecordOptions {
        every: 2,
        snapshot_times: vec![1.0, max_time / 2.0],
        frame_every: 10.0,
    };
    let mut sim = Simulation::new(&scenario, 5).unwrap().record(options);
    sim.run(|_| {});
    sim.take_trace().unwrap()
}

fn office() -> scenario::Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/office.toml");
    scenario::Scenario::load(Some(std::path::Path::new(path))).unwrap()
}

#[test]
fn a_trace_read_back_from_its_recording_is_the_same_trace() {
    let dir = out_dir("round-trip");
    for (name, trace) in [
        ("square", trace_of(&scenario::Scenario::default(), 120.0)),
        ("office", trace_of(&office(), 60.0)),
    ] {
        assert!(!trace.ticks.is_empty() && !trace.frames.is_empty() && trace.snapshots.len() >= 2);
        let path = dir.join(format!("{name}.mcap"));
        write_trace(&path, &trace, &[]).unwrap();
        assert_eq!(read(&path).unwrap(), trace, "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_coverage_grid_marks_the_walls_of_the_scenario() {
    let dir = out_dir("walls");
    let scenario = office();
    let trace = trace_of(&scenario, 30.0);
    let path = dir.join("run.mcap");
    write_trace(&path, &trace, &[]).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let shape = GridShape {
        nx: trace.nx,
        ny: trace.ny,
        size: trace.size,
    };
    let domain = scenario.build_domain();
    let grid = domain.grid();
    let blocked: Vec<bool> = grid
        .all()
        .cells()
        .map(|(ix, iy)| !domain.free_space().is_free(grid.index(ix, iy)))
        .collect();
    assert!(blocked.iter().any(|b| *b) && blocked.iter().any(|b| !b));
    let mut grids = 0;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic == Topic::Coverage.name() {
            let g = Grid::decode(&message.data[..]).unwrap();
            shape.coverage_of(&g).unwrap();
            let walls: Vec<bool> = g.data.chunks_exact(2).map(|c| c[1] == 255).collect();
            assert_eq!(walls, blocked);
            grids += 1;
        }
    }
    assert_eq!(grids, trace.frames.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_dropped_unfinished_leaves_no_file() {
    let dir = out_dir("unfinished");
    let trace = trace_of(&scenario::Scenario::default(), 20.0);
    let scenario = scenario::Scenario::from_toml(&trace.scenario).unwrap();
    let recording = Recording::create(&dir.join("run.mcap"), &scenario, 5).unwrap();
    recording.tick(&trace.ticks[0]);
    drop(recording);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn damaged_recordings_are_refused_by_name_never_with_a_panic() {
    let dir = out_dir("damaged");
    let trace = trace_of(&scenario::Scenario::default(), 30.0);
    let path = dir.join("run.mcap");
    write_trace(&path, &trace, &[]).unwrap();
    let good = std::fs::read(&path).unwrap();
    let damaged = dir.join("damaged.mcap");
    let mut refused = 0;
    // Fixed cases: truncations and flipped bytes over the whole file.
    let mut x: u64 = 20261225;
    for case in 0..300 {
        let mut bytes = good.clone();
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let at = (x >> 33) as usize % bytes.len();
        if case % 3 == 0 {
            bytes.truncate(at);
        } else {
            bytes[at] ^= 1 << (x % 8);
        }
        std::fs::write(&damaged, &bytes).unwrap();
        match read(&damaged) {
            Ok(t) => t.check().unwrap(),
            Err(e) => {
                assert!(e.to_string().contains("damaged.mcap"), "{e}");
                refused += 1;
            }
        }
    }
    assert!(refused > 100, "{refused} of 300 damaged files refused");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn log_lines_go_to_the_log_topic_at_the_time_of_the_tick_they_name() {
    let dir = out_dir("log");
    let trace = trace_of(&scenario::Scenario::default(), 20.0);
    let line = |level, message: &str, tick| logs::KeptLine {
        level,
        target: "swarm_cli".into(),
        message: message.into(),
        tick,
    };
    let lines = [
        line(tracing::Level::INFO, "starting", None),
        line(tracing::Level::WARN, "agent 2 gone", Some(40)),
        line(tracing::Level::ERROR, "after it", None),
    ];
    let path = dir.join("run.mcap");
    write_trace(&path, &trace, &lines).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut seen = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic == Topic::Log.name() {
            let log = foxglove::messages::Log::decode(&message.data[..]).unwrap();
            seen.push((log.level, log.message, log.name, message.log_time));
        }
    }
    use foxglove::messages::log::Level;
    let at = |tick: u64| (tick as f64 * trace.dt * 1e9).round() as u64;
    assert_eq!(
        seen,
        vec![
            (Level::Info as i32, "starting".into(), "swarm_cli".into(), 0),
            (
                Level::Warning as i32,
                "agent 2 gone".into(),
                "swarm_cli".into(),
                at(40)
            ),
            (
                Level::Error as i32,
                "after it".into(),
                "swarm_cli".into(),
                at(40)
            ),
        ]
    );
    // The trace reads back the same: the log is beside it.
    assert_eq!(read(&path).unwrap(), trace);
    let _ = std::fs::remove_dir_all(&dir);
}
