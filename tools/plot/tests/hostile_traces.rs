//! Fuzzing of trace files: a real trace with bits flipped, bytes cut, and headers crafted
//! to overflow (`nx * ny` wrapping), read as `swarm plot` reads it and drawn if it reads.
//! Whatever the bytes: a trace or an error naming what is wrong, never a panic.

use outcome::{RecordOptions, Trace};
use proptest::prelude::*;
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
        let path = dir.join("trace.postcard");
        trace.save(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        bytes
    })
}

/// Reads `bytes` as a trace and, if it reads, draws every figure from it: errors are
/// fine, panics are not (proptest reports them).
fn read_and_draw(bytes: &[u8], tag: u64) {
    let Ok(trace) = Trace::from_bytes(bytes) else {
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
    let trace = Trace::from_bytes(trace_bytes()).unwrap();
    assert_eq!((trace.nx, trace.ny), (24, 16));
}

/// Grids whose cell count wraps, or exceeds what a scenario may have, or disagrees with
/// the trace's own scenario, are refused by name.
#[test]
fn crafted_grids_are_refused() {
    let good = Trace::from_bytes(trace_bytes()).unwrap();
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
    let mut t = good;
    t.frames[0].positions[0][0] = f64::NAN;
    assert!(t.check().is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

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
        let _ = Trace::from_bytes(&bytes[..cut.index(bytes.len())]);
        let mut rewritten = bytes.to_vec();
        rewritten[..head.len()].copy_from_slice(&head);
        read_and_draw(&rewritten, head.len() as u64);
    }
}
