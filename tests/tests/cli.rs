//! `swarm simulate`, `swarm experiment` and `swarm scenario` as a user runs them: real
//! processes, real files.

use integration_tests::{CONTRACT_KEYS, TempDir, edited, edited_default, ok, read_json, swarm};
use serde_json::Value;

fn simulate(dir: &TempDir, extra: &[&str]) -> Value {
    let out_dir = dir.path().to_str().unwrap().to_string();
    let mut args = vec!["simulate", "--out", &out_dir];
    args.extend_from_slice(extra);
    ok(&swarm(&args));
    read_json(&dir.join("summary.json"))
}

#[test]
fn simulate_writes_the_summary_contract_and_the_error_curve() {
    let dir = TempDir::new("simulate");
    let summary = simulate(&dir, &["--seed", "3"]);
    for key in CONTRACT_KEYS.iter().chain(&["scenario"]) {
        assert!(
            summary.get(key).is_some(),
            "summary.json lacks {key}: {summary}"
        );
    }
    assert_eq!(summary["completed"], true);
    assert_eq!(summary["seed"], 3);
    assert_eq!(
        summary["scenario"]["team"]["seed"], 3,
        "the scenario recorded is the one that ran"
    );
    assert_eq!(summary["strategy"], "hierarchical");
    let per_robot: f64 = summary["path_per_robot"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .sum();
    assert!((per_robot - summary["path_total"].as_f64().unwrap()).abs() < 1e-6);
    assert_eq!(summary["path_per_robot"].as_array().unwrap().len(), 4);

    let csv = std::fs::read_to_string(dir.join("error.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,e_Dx"));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let (t, e) = l.split_once(',').unwrap();
            (t.parse().unwrap(), e.parse().unwrap())
        })
        .collect();
    assert_eq!(rows.len() as u64, summary["ticks"].as_u64().unwrap());
    assert!(
        rows.windows(2).all(|w| w[1].1 <= w[0].1),
        "e_Dx never increases"
    );
    let (t_last, e_last) = *rows.last().unwrap();
    assert_eq!(e_last, 0.0);
    assert!((t_last - summary["t_complete"].as_f64().unwrap()).abs() < 1e-9);
    let t2 = summary["t_e1e-2"].as_f64().unwrap();
    let first_below = rows.iter().find(|(_, e)| *e < 1e-2).unwrap().0;
    assert!(
        (first_below - t2).abs() < 1e-9,
        "t_e1e-2 is the first time below 1e-2"
    );
}

#[test]
fn the_same_seed_reproduces_a_run_across_processes() {
    let (a, b, c) = (
        TempDir::new("seed-a"),
        TempDir::new("seed-b"),
        TempDir::new("seed-c"),
    );
    let mut x = simulate(&a, &["--seed", "8", "--strategy", "nearest"]);
    let mut y = simulate(&b, &["--seed", "8", "--strategy", "nearest"]);
    let z = simulate(&c, &["--seed", "9", "--strategy", "nearest"]);
    x.as_object_mut().unwrap().remove("wall_seconds");
    y.as_object_mut().unwrap().remove("wall_seconds");
    assert_eq!(x, y);
    assert_eq!(x["strategy"], "nearest");
    assert_ne!(x["path_total"], z["path_total"]);
    assert_eq!(
        std::fs::read(a.join("error.csv")).unwrap(),
        std::fs::read(b.join("error.csv")).unwrap()
    );
}

fn experiment(dir: &TempDir, jobs: &str) -> (Value, String) {
    let out = dir.path().to_str().unwrap();
    ok(&swarm(&[
        "experiment",
        "--runs",
        "3",
        "--seed",
        "40",
        "--jobs",
        jobs,
        "--out",
        out,
    ]));
    (
        read_json(&dir.join("summary.json")),
        std::fs::read_to_string(dir.join("runs.csv")).unwrap(),
    )
}

#[test]
fn experiments_do_not_depend_on_the_number_of_jobs_and_replay_with_simulate() {
    let (one, two) = (TempDir::new("exp-1"), TempDir::new("exp-2"));
    let (s1, runs1) = experiment(&one, "1");
    let (s2, runs2) = experiment(&two, "2");
    assert_eq!(runs1, runs2);
    assert_eq!(s1["strategies"], s2["strategies"]);
    for strategy in ["hierarchical", "nearest"] {
        let s = &s1["strategies"][strategy];
        assert_eq!(s["runs"], 3);
        assert_eq!(s["incomplete"], 0);
        for stat in ["time", "path"] {
            for key in ["mean", "median", "p25", "p75"] {
                assert!(s[stat][key].is_number(), "{strategy}.{stat}.{key}: {s}");
            }
            assert!(s[stat]["p25"].as_f64() <= s[stat]["median"].as_f64());
            assert!(s[stat]["median"].as_f64() <= s[stat]["p75"].as_f64());
        }
    }
    let rows: Vec<&str> = runs1.lines().collect();
    assert_eq!(rows.len(), 7, "a header and one row per run: {runs1}");
    assert!(rows[0].starts_with("strategy,run,seed,completed,t_complete"));

    // Run 2 of the nearest strategy has seed 40 + 2: `simulate` replays it.
    let row: Vec<&str> = rows
        .iter()
        .find(|r| r.starts_with("nearest,2,"))
        .unwrap()
        .split(',')
        .collect();
    assert_eq!(row[2], "42");
    let dir = TempDir::new("replay");
    let replay = simulate(&dir, &["--seed", "42", "--strategy", "nearest"]);
    assert_eq!(row[7], replay["path_total"].as_f64().unwrap().to_string());
}

#[test]
fn bad_scenarios_are_rejected_naming_the_file_and_field() {
    let dir = TempDir::new("bad");
    let default = String::from_utf8(swarm(&["scenario"]).stdout).unwrap();
    let cases = [
        (
            edited(&default, "range = 10.0", "range = nan"),
            "actuator.range",
        ),
        (edited(&default, "robots = 4", "robots = 0"), "team.robots"),
        (
            edited(
                &default,
                "comm_radius = 20.0",
                "comm_radius = 20.0\nspeed = 3",
            ),
            "unknown field `speed`",
        ),
        (
            edited(&default, "size = [100.0, 100.0]", "size = [100.0, -1.0]"),
            "domain.size[1]",
        ),
        ("not toml at all [".to_string(), "line 1"),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let file = dir.join(&format!("bad{i}.toml"));
        std::fs::write(&file, text).unwrap();
        let out_dir = dir.join("out");
        for args in [
            vec![
                "simulate",
                file.to_str().unwrap(),
                "--out",
                out_dir.to_str().unwrap(),
            ],
            vec!["scenario", file.to_str().unwrap()],
        ] {
            let out = swarm(&args);
            assert_eq!(out.status.code(), Some(1), "{args:?}");
            let err = String::from_utf8(out.stderr).unwrap();
            assert!(err.contains(expected), "expected {expected:?} in: {err}");
            assert!(
                err.contains(&format!("bad{i}.toml")),
                "the file is named: {err}"
            );
            assert!(!err.contains("panicked"), "{err}");
        }
        assert!(
            !out_dir.join("summary.json").exists(),
            "nothing written for a bad scenario"
        );
    }
    // An output folder that cannot be written is named.
    let out = swarm(&["simulate", "--out", "/sys/kernel"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot write into /sys/kernel"));
    // A file no scenario is as large as is refused, not read without end.
    let out = swarm(&["scenario", "/dev/zero"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("larger than 16 MiB"));
    let out = swarm(&["simulate", "/nonexistent/scenario.toml"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("cannot read scenario file")
    );
}

#[test]
fn the_printed_default_scenario_is_a_valid_scenario_file() {
    let dir = TempDir::new("default");
    let out = swarm(&["scenario"]);
    ok(&out);
    let file = dir.join("default.toml");
    std::fs::write(&file, &out.stdout).unwrap();
    let checked = swarm(&["scenario", file.to_str().unwrap()]);
    ok(&checked);
    assert!(String::from_utf8(checked.stderr).unwrap().contains("valid"));
    // And a file run gives the same result as the embedded default.
    let (a, b) = (TempDir::new("file-run"), TempDir::new("embedded-run"));
    let from_file = simulate(&a, &[file.to_str().unwrap(), "--seed", "1"]);
    let embedded = simulate(&b, &["--seed", "1"]);
    assert_eq!(from_file["path_total"], embedded["path_total"]);
}

#[test]
fn a_closed_stdout_is_no_crash() {
    use std::process::{Command, Stdio};
    let mut child = Command::new(integration_tests::binary("swarm"))
        .arg("scenario")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success() || out.status.code() == Some(0));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
}

#[test]
fn plot_draws_every_figure_from_a_trace_and_fig7_from_an_experiment() {
    let dir = TempDir::new("plot");
    let d = dir.path().to_str().unwrap();
    ok(&swarm(&["simulate", "--seed", "1", "--record", "--out", d]));
    ok(&swarm(&["plot", d, "--frames", "20"]));
    for f in [
        "fig3_error.png",
        "fig4_actions.png",
        "fig5_penalty.png",
        "fig6_global.png",
    ] {
        let bytes = std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(&bytes[1..4], b"PNG", "{f}");
    }
    assert_eq!(
        &std::fs::read(dir.join("animation.gif")).unwrap()[..3],
        b"GIF"
    );

    let exp = TempDir::new("plot-exp");
    let e = exp.path().to_str().unwrap();
    ok(&swarm(&["experiment", "--runs", "3", "--out", e]));
    ok(&swarm(&["plot", e]));
    for f in ["fig7_path.png", "fig7_time.png"] {
        assert!(exp.join(f).exists(), "{f}");
    }

    let empty = TempDir::new("plot-empty");
    let out = swarm(&["plot", empty.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no run.mcap or runs.csv"));
    // A trace of an earlier version, and a file that is no recording, named as such.
    let old = empty.join("trace.postcard");
    std::fs::write(&old, b"\x01\x02").unwrap();
    let out = swarm(&["plot", old.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("an earlier version"));
    let junk = empty.join("run.mcap");
    std::fs::write(&junk, b"not a recording").unwrap();
    let out = swarm(&["plot", junk.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not an MCAP file"));
    // Refused as the command line is parsed, a usage error.
    let out = swarm(&["simulate", "--record", "--record-every", "0", "--out", d]);
    assert_eq!(out.status.code(), Some(2));
}

/// A team this machine cannot start is refused at once, naming the limit (here the memory
/// 1000 agents need at the least in a domain of 4096 x 4096 cells, about 280 GB, or the
/// shared memory they reserve, or the processes or files they need), before anything is
/// started or written.
#[test]
fn a_team_the_machine_cannot_start_is_refused_up_front() {
    let dir = TempDir::new("too-big");
    let out = dir.join("out");
    let big = edited_default(
        &dir,
        "big.toml",
        "size = [100.0, 100.0]",
        "size = [4096.0, 4096.0]",
    );
    let started = std::time::Instant::now();
    let o = swarm(&[
        "run",
        big.to_str().unwrap(),
        "--agents",
        "1000",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        [
            "GB of memory",
            "shared memory",
            "(ulimit -u)",
            "(ulimit -n)"
        ]
        .iter()
        .any(|limit| err.contains(limit)),
        "{err}"
    );
    assert!(err.contains("--agents 1000"), "{err}");
    assert!(started.elapsed() < std::time::Duration::from_secs(10));
    assert!(!out.exists(), "nothing was written");
}

/// A monitor of a swarm that is not running says so (it once reported "the world process
/// died at tick 0" of a swarm that never was), within seconds, and leaves nothing.
#[test]
fn a_monitor_of_no_swarm_says_no_world_is_running() {
    let started = std::time::Instant::now();
    let out = swarm(&["monitor", "--swarm", "nosuch7"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("no world process of swarm nosuch7 is running"),
        "{err}"
    );
    assert!(started.elapsed() < std::time::Duration::from_secs(20));
    assert!(!std::path::Path::new("/tmp/swarm/nosuch7").exists());
}

/// An output folder whose name is not UTF-8 is used as the path it is: every file of the
/// run lands in it, none in a folder named otherwise.
#[test]
fn an_output_folder_named_in_any_bytes_gets_every_file() {
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;
    let dir = TempDir::new("non-utf8");
    let out = dir.path().join(OsStr::from_bytes(b"out-\xff\xfe"));
    for command in ["run", "simulate"] {
        let o = std::process::Command::new(integration_tests::binary("swarm"))
            .arg(command)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{command}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        for file in ["summary.json", "error.csv"] {
            assert!(
                out.join(file).is_file(),
                "{command}: {file} is in the folder asked for"
            );
        }
        let folders = std::fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(folders, 1, "{command}: no other folder was made");
    }
}

/// A disk that fills during a run is named as the cause in the last line, and what was
/// written whole before stays: a tmpfs of 64 KiB (mounted here, as root; unmounted
/// whatever happens) as the output folder.
#[test]
fn a_full_disk_is_named_last_and_the_last_whole_outputs_stay() {
    let dir = TempDir::new("full-disk");
    let mount = dir.join("small");
    std::fs::create_dir(&mount).unwrap();
    struct Unmount(std::path::PathBuf);
    impl Drop for Unmount {
        fn drop(&mut self) {
            let _ = std::process::Command::new("umount").arg(&self.0).status();
        }
    }
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&mount)
        .status()
        .unwrap();
    assert!(
        mounted.success(),
        "mounting a tmpfs needs root (CI and sessions are)"
    );
    let _unmount = Unmount(mount.clone());
    let o = swarm(&["run", "--out", mount.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.contains("No space left on device"),
        "the last line names the cause: {err}"
    );
    assert!(last.contains("the referee monitor failed"), "{err}");
    // The summary is one written whole (a checkpoint), and so is its error curve.
    let summary = read_json(&mount.join("summary.json"));
    assert_eq!(summary["ended"], "referee_lost");
    let rows = std::fs::read_to_string(mount.join("error.csv")).unwrap();
    assert!(rows.starts_with("t,e_Dx\n"));
    assert!(
        rows.lines().count() as u64 > summary["ticks"].as_u64().unwrap(),
        "the curve reaches the summary's tick"
    );
}

/// `swarm scenario` calls valid only what can start: a team with no room to start is
/// refused with the reason `run` would give.
#[test]
fn a_scenario_that_cannot_start_is_not_called_valid() {
    let dir = TempDir::new("crowded");
    // 1000 robots of radius 1.5 have no room in the 100 x 100 square.
    let crowded = edited_default(&dir, "crowded.toml", "robots = 4", "robots = 1000");
    let crowded_text = std::fs::read_to_string(&crowded).unwrap();
    std::fs::write(
        &crowded,
        edited(&crowded_text, "radius = 0.5", "radius = 1.5"),
    )
    .unwrap();
    let o = swarm(&["scenario", crowded.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot start") && err.contains("no free start position"),
        "{err}"
    );
    assert!(!err.contains("valid"), "{err}");
}

/// A benchmark map as a new user loads one: `swarm scenario --from-map` writes a scenario
/// to edit (a grid that tiles the map's cells), which checks as valid and says what the
/// import made; a scenario whose map is missing or malformed is refused naming the file
/// and, for a bad map, its line and column.
#[test]
fn a_benchmark_map_becomes_a_scenario_to_edit() {
    let dir = TempDir::new("from-map");
    let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/maps");
    std::fs::copy(shipped.join("room-32-32-4.map"), dir.join("room.map")).unwrap();
    let written = std::process::Command::new(integration_tests::binary("swarm"))
        .args([
            "scenario",
            "--from-map",
            "room.map",
            "--cell",
            "1.5",
            "--robots",
            "6",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let text = ok(&written);
    assert!(
        text.contains("map = { file = \"room.map\", cell = 1.5 }"),
        "{text}"
    );
    assert!(
        text.contains("resolution = 0.5"),
        "3 grid cells to a map cell: {text}"
    );
    assert!(text.contains("robots = 6"), "{text}");
    let file = dir.join("room.toml");
    std::fs::write(&file, &text).unwrap();
    let checked = swarm(&["scenario", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&checked.stderr);
    assert!(checked.status.success(), "{err}");
    assert!(
        err.contains("valid; walls from room.map: 32 x 32 cells of 1.5, 682 free"),
        "{err}"
    );
    let full = String::from_utf8_lossy(&checked.stdout);
    assert!(
        full.contains("[[walls]]") && !full.contains("map = {"),
        "the walls themselves"
    );
    // A bad map: its line and column; no map: the file named.
    std::fs::write(
        dir.join("room.map"),
        "type octile\nheight 1\nwidth 2\nmap\n.#\n",
    )
    .unwrap();
    let bad = swarm(&["scenario", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(1));
    assert!(
        err.contains("line 5, column 2: '#' is no map character"),
        "{err}"
    );
    std::fs::remove_file(dir.join("room.map")).unwrap();
    let missing = swarm(&["scenario", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(
        err.contains("domain.map.file: cannot read") && err.contains("room.map"),
        "{err}"
    );
}

/// A monitor of a world that is there but ends before its run starts (waiting for a
/// launcher that never comes) says so, not that no world is running.
#[test]
fn a_monitor_of_a_world_that_never_starts_its_run_says_so() {
    let id = format!("nostart{}", std::process::id() % 10_000);
    let world =
        integration_tests::spawn("world", &["--swarm", &id, "--launcher", "--startup-s", "2"]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    let out = swarm(&["monitor", "--swarm", &id]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("ended before it started the run"), "{err}");
    assert!(!err.contains("no world process"), "{err}");
    let world = world.wait_with_output().unwrap();
    assert!(
        String::from_utf8_lossy(&world.stderr).contains("the launcher (swarm run) did not connect")
    );
    assert!(!std::path::Path::new(&format!("/tmp/swarm/{id}")).exists());
}
