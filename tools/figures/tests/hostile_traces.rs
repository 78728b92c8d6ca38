//! Fuzzing of recordings: a real recording with bits flipped, bytes cut, and headers crafted
//! to overflow (`nx * ny` wrapping), read as `swarm plot` reads it and drawn if it reads.
//! Whatever the bytes: a trace or an error naming what is wrong, never a panic.

use std::sync::mpsc::RecvTimeoutError;
use std::time::Duration;

use outcome::{RecordOptions, Trace};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use simulator::Simulation;

/// A short recorded run of a small domain, as bytes.
fn trace_bytes() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(|| {
        let mut scenario = scenario::Scenario::default();
        scenario.domain.size = [24.0, 16.0];
        scenario.team.robots = 2;
        scenario.time.max_time = 20.0;
        let options = RecordOptions {
            every: 1,
            snapshot_times: vec![1.0, 10.0],
            frame_every: 5.0,
        };
        let mut sim = Simulation::new(&scenario, 3).unwrap().record(options);
        sim.run(|_| {});
        let trace = sim.take_trace().unwrap();
        let dir = std::env::temp_dir().join(format!("hostile-traces-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(recording::FILE_NAME);
        recording::write_trace(&path, &trace, &[]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        bytes
    })
}

/// How long reading and drawing one damaged trace may take (a few hundred milliseconds
/// here) before the test gives up on it as a hang.
const CASE_TIME: Duration = Duration::from_secs(60);

/// Reads `bytes` as a trace and, if it reads, draws every figure from it: errors are
/// fine, panics are not (proptest reports them), nor is drawing without end (a damaged
/// trace once sent a figure's axis to 1e300): the whole test binary then stops, naming
/// the case, rather than run until CI's own time limit.
fn read_and_draw(bytes: &[u8], tag: u64) {
    let (done, finished) = std::sync::mpsc::channel();
    let owned = bytes.to_vec();
    let drawing = std::thread::spawn(move || {
        draw(&owned, tag);
        let _ = done.send(());
    });
    match finished.recv_timeout(CASE_TIME) {
        // Sent, or the drawing thread panicked: join passes its panic on to proptest.
        Ok(()) | Err(RecvTimeoutError::Disconnected) => {
            if let Err(panic) = drawing.join() {
                std::panic::resume_unwind(panic);
            }
        }
        Err(RecvTimeoutError::Timeout) => {
            eprintln!(
                "reading and drawing a damaged trace took more than {CASE_TIME:?} (case {tag}); \
                 stopping the test binary"
            );
            std::process::exit(101);
        }
    }
}

fn draw(bytes: &[u8], tag: u64) {
    let Ok(trace) = recording::from_bytes(bytes) else {
        return;
    };
    figures::init_fonts().unwrap();
    let dir = std::env::temp_dir().join(format!("hostile-draw-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let _ = figures::timeseries::error_curve(&trace, &dir.join("f3.png"));
    let _ = figures::timeseries::actions(&trace, &dir.join("f4.png"));
    let _ = figures::maps::penalty_maps(&trace, &dir.join("f5.png"));
    let _ = figures::maps::global_maps(&trace, &dir.join("f6.png"));
    let options = figures::maps::AnimationOptions {
        fps: 10,
        max_frames: 2,
        size: figures::maps::MIN_ANIMATION_SIZE,
    };
    let _ = figures::maps::animation(&trace, &dir.join("a.gif"), options);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_unmodified_trace_reads() {
    let trace = recording::from_bytes(trace_bytes()).unwrap();
    assert_eq!((trace.nx, trace.ny), (24, 16));
}

/// Grids whose cell count wraps, or exceeds what a scenario may have, or disagrees with
/// the trace's own scenario, are refused by name.
#[test]
fn crafted_grids_are_refused() {
    let good = recording::from_bytes(trace_bytes()).unwrap();
    for (nx, ny) in [
        ((1usize << 63) + 100, 2),
        (usize::MAX, usize::MAX),
        (0, 16),
        (1 << 13, 1 << 13),
        (16, 24),
    ] {
        let mut t = good.clone();
        (t.nx, t.ny) = (nx, ny);
        let err = t.check().unwrap_err();
        assert!(err.contains("grid of"), "{nx} x {ny}: {err}");
    }
    let mut t = good.clone();
    t.ranges.push(10.0);
    assert!(t.check().unwrap_err().contains("actuator ranges"));
    let mut t = good.clone();
    t.snapshots[0].merged.pop();
    assert!(t.check().is_err());
    let mut t = good.clone();
    t.frames[0].positions[0][0] = f64::NAN;
    assert!(t.check().is_err());
}

/// Values a run of the trace's scenario never reaches are refused, each of them: figures
/// scale their axes and shapes to them.
#[test]
fn values_out_of_a_runs_reach_are_refused() {
    let good = recording::from_bytes(trace_bytes()).unwrap();
    good.check().unwrap();
    type Damage = fn(&mut Trace);
    let refused: [(&str, Damage); 10] = [
        ("a speed of 1e300", |t| {
            t.ticks[3].robots[1].velocity[0] = 1e300
        }),
        ("a global component of 1e300", |t| {
            t.ticks[3].robots[0].global[1] = -1e300
        }),
        ("a local component of 1e300", |t| {
            t.ticks[3].robots[0].local[0] = 1e300
        }),
        ("a time of 1e300", |t| t.ticks[5].time = 1e300),
        ("a negative time", |t| t.frames[0].time = -1.0),
        ("an error above 1", |t| t.ticks[2].error = 1.5),
        ("a position far off the domain", |t| {
            t.ticks[2].robots[0].position[1] = 1e9
        }),
        ("an objective far off the domain", |t| {
            t.frames[1].objectives[0] = Some([1e9, 0.0])
        }),
        ("a negative coverage", |t| t.snapshots[0].global[7] = -1.0),
        ("a range not the scenario's", |t| t.ranges[0] *= 1e12),
    ];
    for (what, damage) in refused {
        let mut t = good.clone();
        damage(&mut t);
        assert!(t.check().is_err(), "{what} was accepted");
    }
    let mut t = good.clone();
    t.dt *= 2.0;
    assert!(t.check().unwrap_err().contains("dt"));
}

proptest! {
    // A fixed seed: the same cases on every run, and no regression file left behind.
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_seed: RngSeed::Fixed(20261225),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Bits flipped anywhere.
    #[test]
    fn flipped_bits_never_panic(flips in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..8), 1..6)) {
        let mut bytes = trace_bytes().to_vec();
        for (at, bit) in &flips {
            let i = at.index(bytes.len());
            bytes[i] ^= 1 << bit;
        }
        read_and_draw(&bytes, flips[0].0.index(1 << 20) as u64);
    }

    /// The file cut short, or its first bytes (where the header's numbers are) replaced.
    #[test]
    fn cut_or_rewritten_headers_never_panic(cut in any::<prop::sample::Index>(), head in proptest::collection::vec(any::<u8>(), 0..24)) {
        let bytes = trace_bytes();
        let _ = recording::from_bytes(&bytes[..cut.index(bytes.len())]);
        let mut rewritten = bytes.to_vec();
        rewritten[..head.len()].copy_from_slice(&head);
        read_and_draw(&rewritten, head.len() as u64);
    }
}
