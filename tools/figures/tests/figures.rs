//! Every figure is drawn, decodes as an image of the expected size and is not blank; the
//! animation has the requested number of frames; traces round-trip.

use std::path::{Path, PathBuf};

use image::AnimationDecoder;
use outcome::{RecordOptions, Trace};
use simulator::Simulation;

fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("figures-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A short recorded run of the default scenario.
fn trace() -> Trace {
    let mut scenario = scenario::Scenario::default();
    scenario.time.max_time = 260.0;
    let options = RecordOptions {
        every: 1,
        snapshot_times: vec![1.0, 100.0, 250.0],
        frame_every: 10.0,
    };
    let mut sim = Simulation::new(&scenario, 1).unwrap().record(options);
    sim.run(|_| {});
    sim.take_trace().unwrap()
}

/// Decodes a PNG and checks its size and that it is not blank: many distinct colours and
/// a spread of brightness.
fn check_png(path: &Path, width: u32, height: u32) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), (width, height), "{}", path.display());
    let mut colours = std::collections::HashSet::new();
    let (mut sum, mut sum2, n) = (0f64, 0f64, (width * height) as f64);
    for p in img.pixels() {
        colours.insert(p.0);
        let v = f64::from(p.0[0]) + f64::from(p.0[1]) + f64::from(p.0[2]);
        sum += v;
        sum2 += v * v;
    }
    let sd = (sum2 / n - (sum / n).powi(2)).sqrt();
    assert!(
        colours.len() > 20,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    assert!(sd > 20.0, "{}: nearly uniform (sd {sd})", path.display());
}

#[test]
fn traces_round_trip_and_bad_files_are_refused() {
    let t = trace();
    // The three asked for and, the run ending at its cap without completing, its last tick.
    assert_eq!(t.snapshots.len(), 4);
    assert_eq!(t.end_snapshot().map(|s| s.tick), Some(1299));
    assert_eq!(t.ticks.len(), 1300, "every tick up to the cap");
    assert_eq!(t.frames.len(), 26, "a frame every 10 time units from t = 0");
    let dir = out_dir("roundtrip");
    let path = dir.join(recording::FILE_NAME);
    recording::write_trace(&path, &t, &[]).unwrap();
    assert_eq!(recording::read(&path).unwrap(), t);
    std::fs::write(&path, b"not a recording").unwrap();
    let refused = recording::read(&path).unwrap_err().to_string();
    assert!(refused.contains("not an MCAP file"), "{refused}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn every_figure_is_drawn_at_its_size_and_is_not_blank() {
    figures::init_fonts().unwrap();
    let t = trace();
    let dir = out_dir("figs");
    figures::timeseries::error_curve(&t, &dir.join("f3.png")).unwrap();
    check_png(&dir.join("f3.png"), 900, 560);
    figures::timeseries::actions(&t, &dir.join("f4.png")).unwrap();
    check_png(&dir.join("f4.png"), 900, 100 + 230 * 4);
    figures::maps::penalty_maps(&t, &dir.join("f5.png")).unwrap();
    check_png(&dir.join("f5.png"), 300 * 4 + 110, 60 + 300 * 4);
    figures::maps::global_maps(&t, &dir.join("f6.png")).unwrap();
    check_png(&dir.join("f6.png"), 420 * 4 + 110, 420 + 60);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_animation_has_the_requested_frames() {
    figures::init_fonts().unwrap();
    let t = trace();
    let dir = out_dir("gif");
    let gif = dir.join("a.gif");
    let options = figures::maps::AnimationOptions {
        fps: 5,
        max_frames: 12,
        size: 200,
    };
    assert_eq!(figures::maps::animation(&t, &gif, options).unwrap(), 12);
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    let frames = decoder.into_frames().collect_frames().unwrap();
    assert_eq!(frames.len(), 12);
    let (first, last) = (frames[0].buffer(), frames[11].buffer());
    assert_eq!(first.dimensions(), (200, 230));
    assert_ne!(
        first.as_raw(),
        last.as_raw(),
        "the coverage changes over the run"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn frame_selection_spans_the_run() {
    use figures::maps::frame_selection;
    assert_eq!(frame_selection(5, 10), vec![0, 1, 2, 3, 4]);
    let s = frame_selection(100, 10);
    assert_eq!(s.len(), 10);
    assert_eq!((s[0], s[9]), (0, 99));
    assert!(s.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn fig7_from_an_experiment() {
    figures::init_fonts().unwrap();
    let dir = out_dir("fig7");
    let exp = simulator::Experiment {
        scenario: scenario::Scenario::default(),
        runs: 6,
        seed: 0,
        strategies: vec![
            coverage::StrategyKind::Hierarchical,
            coverage::StrategyKind::Nearest,
        ],
        shard: outcome::Shard::WHOLE,
        jobs: 2,
    };
    exp.run(&|_| {}).unwrap().write(&dir).unwrap();
    let files = figures::experiment::path_and_time(&dir.join("runs.csv"), &dir).unwrap();
    assert_eq!(files.len(), 2, "Fig. 7's path and time: {files:?}");
    for f in files {
        check_png(&f, 1000, 720);
    }
    std::fs::write(dir.join("bad.csv"), "strategy,completed\nx").unwrap();
    assert!(figures::experiment::read_runs(&dir.join("bad.csv")).is_err());
    let _ = std::fs::remove_dir_all(dir);
}

/// Pixels of exactly `colour` in a PNG.
fn pixels_of(path: &Path, colour: [u8; 3]) -> usize {
    let img = image::open(path).unwrap().to_rgb8();
    img.pixels().filter(|p| p.0 == colour).count()
}

/// Pixels of the walls' grey in a PNG.
fn grey_pixels(path: &Path) -> usize {
    pixels_of(path, [110, 110, 110])
}

#[test]
fn the_map_figures_draw_the_walls() {
    figures::init_fonts().unwrap();
    let mut scenario = scenario::Scenario::default();
    scenario.time.max_time = 30.0;
    scenario.walls.push(scenario::Box2 {
        min: [40.0, 0.0],
        max: [60.0, 30.0],
    });
    let options = RecordOptions {
        every: 1,
        snapshot_times: vec![1.0, 20.0],
        frame_every: 10.0,
    };
    let mut sim = Simulation::new(&scenario, 1).unwrap().record(options);
    sim.run(|_| {});
    let walled = sim.take_trace().unwrap();
    let dir = out_dir("walls");
    figures::maps::global_maps(&walled, &dir.join("walled.png")).unwrap();
    figures::maps::penalty_maps(&walled, &dir.join("walled5.png")).unwrap();
    figures::maps::global_maps(&trace(), &dir.join("open.png")).unwrap();
    assert!(
        grey_pixels(&dir.join("walled.png")) > 1000,
        "Fig. 6 draws the wall"
    );
    assert!(
        grey_pixels(&dir.join("walled5.png")) > 1000,
        "Fig. 5 draws the wall"
    );
    // (a few pixels of text or frame may share the grey)
    assert!(grey_pixels(&dir.join("open.png")) < 100, "no wall, no grey");
    let _ = std::fs::remove_dir_all(dir);
}

/// Pixels of the pure red that marks cells not covered at the end of a run.
fn red_pixels(path: &Path) -> usize {
    pixels_of(path, [255, 0, 0])
}

/// A run that reaches its time cap is drawn at its last tick with its cells not covered
/// marked in Figs. 5 and 6 (so that a stall can be seen); a run that completes has no such
/// panel and nothing marked.
#[test]
fn the_end_of_a_run_that_did_not_complete_is_drawn_with_its_cells_not_covered() {
    figures::init_fonts().unwrap();
    let dir = out_dir("end");
    let cut = trace();
    assert_eq!(cut.t_complete, None);
    figures::maps::global_maps(&cut, &dir.join("cut6.png")).unwrap();
    figures::maps::penalty_maps(&cut, &dir.join("cut5.png")).unwrap();
    assert!(
        red_pixels(&dir.join("cut6.png")) > 1000,
        "Fig. 6 marks them"
    );
    assert!(
        red_pixels(&dir.join("cut5.png")) > 1000,
        "Fig. 5 marks them"
    );

    let options = RecordOptions {
        every: 10,
        snapshot_times: vec![1.0, 100.0, 250.0],
        frame_every: 50.0,
    };
    let mut sim = Simulation::new(&scenario::Scenario::default(), 1)
        .unwrap()
        .record(options);
    sim.run(|_| {});
    let whole = sim.take_trace().unwrap();
    assert!(whole.t_complete.is_some());
    assert_eq!(whole.end_snapshot(), None);
    assert_eq!(
        whole.snapshots.len(),
        3,
        "no snapshot of a cap never reached"
    );
    figures::maps::global_maps(&whole, &dir.join("whole6.png")).unwrap();
    figures::maps::penalty_maps(&whole, &dir.join("whole5.png")).unwrap();
    assert_eq!(red_pixels(&dir.join("whole6.png")), 0);
    assert_eq!(red_pixels(&dir.join("whole5.png")), 0);
    let _ = std::fs::remove_dir_all(dir);
}
