//! A run's recording (`run.mcap`) read by readers nobody here wrote: the MCAP project's
//! Python reader with Foxglove's protobuf decoder (`tests/python/read_recording.py`).

use integration_tests::{TempDir, ok, python_json, read_json, swarm};

/// A swarm's recording as the Python `mcap` reader sees it: the channels with Foxglove's
/// schemas, a message per tick on `/team` and `/robots`, the grid of the scenario's cells,
/// `e_dx` at every tick equal to `error.csv`'s, the robots' poses decoded from the
/// `SceneUpdate` giving each robot's path of `summary.json` (to within the last tick's move,
/// which no tick records), the scenario attached and the completion time in the metadata.
#[test]
fn a_swarms_recording_reads_in_the_python_mcap_reader_as_its_summary_says() {
    let dir = TempDir::new("recording-python");
    let out = dir.join("run");
    ok(&swarm(&[
        "run",
        "--agents",
        "4",
        "--record",
        "--out",
        out.to_str().unwrap(),
    ]));
    let summary = read_json(&out.join("summary.json"));
    let read = python_json(
        "read_recording.py",
        &[out.join("run.mcap").to_str().unwrap()],
        120,
    );

    let ticks = summary["ticks"].as_u64().unwrap();
    let channels = &read["channels"];
    for (topic, schema, encoding, count) in [
        ("/team", "coverage.Team", "json", Some(ticks)),
        ("/robots", "foxglove.SceneUpdate", "protobuf", Some(ticks)),
        ("/coverage", "foxglove.Grid", "protobuf", None),
        ("/snapshot/team", "foxglove.Grid", "protobuf", Some(3)),
        ("/snapshot/robot/3", "foxglove.Grid", "protobuf", Some(3)),
    ] {
        let channel = &channels[topic];
        assert_eq!(channel["schema"], schema, "{topic}: {channel}");
        assert_eq!(channel["message_encoding"], encoding, "{topic}");
        if let Some(count) = count {
            assert_eq!(channel["count"].as_u64(), Some(count), "{topic}");
        }
    }
    let t_complete = summary["t_complete"].as_f64().unwrap();
    // A frame every 10 time units from t = 0 until the run ends.
    let frames = (t_complete / 10.0).ceil() as u64;
    assert_eq!(channels["/coverage"]["count"].as_u64(), Some(frames));

    let grid = &read["grid"];
    assert_eq!(
        (grid["column_count"].as_u64(), grid["rows"].as_u64()),
        (Some(100), Some(100))
    );
    assert_eq!(grid["cell_size"], serde_json::json!([1.0, 1.0]));
    assert_eq!(grid["fields"], serde_json::json!(["coverage", "wall"]));

    // e_dx at tick k is error.csv's row of t = k dt (the error after tick k - 1).
    let csv = std::fs::read_to_string(out.join("error.csv")).unwrap();
    let rows = e_dx_rows(&csv);
    let e_dx = read["e_dx"].as_array().unwrap();
    assert_eq!(e_dx.len() as u64, ticks);
    for row in e_dx {
        let tick = row[0].as_u64().unwrap() as usize;
        let e = row[2].as_f64().unwrap();
        if tick == 0 {
            assert_eq!(e, 1.0);
        } else {
            assert_eq!(e, rows[tick - 1], "e_dx at tick {tick}");
        }
        assert_eq!(
            row[3].as_u64().unwrap(),
            (row[1].as_f64().unwrap() * 1e9).round() as u64
        );
    }

    // Each robot's path along its decoded poses.
    let poses = read["poses"].as_array().unwrap();
    let path_per_robot = summary["path_per_robot"].as_array().unwrap();
    let dt = summary["scenario"]["time"]["dt"].as_f64().unwrap();
    let max_speed = summary["scenario"]["team"]["max_speed"].as_f64().unwrap();
    for (i, path) in path_per_robot.iter().enumerate() {
        let id = format!("robot {i}");
        let at = |k: usize| {
            let p = &poses[k][1][&id];
            (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())
        };
        let walked: f64 = (1..poses.len())
            .map(|k| {
                let ((x0, y0), (x1, y1)) = (at(k - 1), at(k));
                (x1 - x0).hypot(y1 - y0)
            })
            .sum();
        let path = path.as_f64().unwrap();
        // A tick's move, pushed by a collision at most as far again.
        let last_move = 2.0 * max_speed * dt;
        assert!(
            walked <= path + 1e-6 && path - walked <= last_move,
            "robot {i}: {walked} along its recorded poses, {path} in summary.json"
        );
    }

    assert_eq!(read["attachments"], serde_json::json!(["scenario.toml"]));
    let metadata = &read["metadata"]["run"];
    assert_eq!(
        metadata["t_complete"]
            .as_str()
            .unwrap()
            .parse::<f64>()
            .unwrap(),
        t_complete
    );
    assert_eq!(metadata["seed"], summary["seed"].to_string());
}

/// A child process killed if the test ends before it does.
struct KillOnDrop(Option<std::process::Child>);

impl KillOnDrop {
    fn wait(mut self) -> std::process::Output {
        let child = self.0.take().expect("waited for once");
        child.wait_with_output().expect("waiting for a child")
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if let Some(child) = self.0.as_mut() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Waits up to `seconds` for `file` to hold a line with `needle`, and returns that line.
fn wait_for_line(file: &std::path::Path, needle: &str, seconds: u64) -> String {
    let until = std::time::Instant::now() + std::time::Duration::from_secs(seconds);
    loop {
        let text = std::fs::read_to_string(file).unwrap_or_default();
        if let Some(line) = text.lines().find(|l| l.contains(needle)) {
            return line.to_owned();
        }
        assert!(
            std::time::Instant::now() < until,
            "{} had no line with {needle:?} after {seconds} s: {text}",
            file.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// The `e_Dx` column of an `error.csv`: row `k` is the error after tick `k`.
fn e_dx_rows(csv: &str) -> Vec<f64> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

/// The live view's address as its server's process logs it (`live view on ws://...:`), waited
/// for up to a minute in `log`.
fn live_url(log: &std::path::Path) -> String {
    let line = wait_for_line(log, "live view on ws://", 60);
    line.split_whitespace()
        .find(|w| w.starts_with("ws://"))
        .unwrap()
        .trim_end_matches(':')
        .to_owned()
}

/// A swarm's live view, watched during the run by three WebSocket clients speaking the
/// Foxglove protocol (`tests/python/watch_live.py`): both see the recording's channels
/// advertised, decode a `/coverage` grid of the scenario's cells and get `/team`'s `e_dx`
/// as `error.csv` has it; one leaves early; a third subscribes and then reads nothing. The
/// run still ends and gives, to the bit, the result of the same run in one process: a
/// viewer, one that vanishes or one that hangs, changes nothing.
#[test]
fn a_live_swarm_is_watched_by_three_foxglove_clients_and_its_result_is_unchanged() {
    let dir = TempDir::new("live");
    let out = dir.join("run");
    // The viewers' Python made first (once per build folder): the run does not wait for it.
    integration_tests::python_readers();
    let run = KillOnDrop(Some(
        std::process::Command::new(integration_tests::binary("swarm"))
            .args([
                "run",
                "--agents",
                "4",
                "--live",
                "127.0.0.1:0",
                "--realtime",
                "100",
                "--out",
            ])
            .arg(&out)
            .env_remove("RUST_LOG")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap(),
    ));
    let url = live_url(&out.join("logs").join("referee.log"));
    let watch = |team: u32, stall: bool| {
        let url = url.clone();
        std::thread::spawn(move || {
            // A stalled viewer hangs for a little longer than the run (about 9 s).
            let (team, seconds, stalled) = match stall {
                true => (team.to_string(), "12", "--stall"),
                false => (team.to_string(), "30", ""),
            };
            python_json("watch_live.py", &[&url, &team, seconds, stalled], 90)
        })
    };
    // A third viewer subscribes and then reads nothing, longer than the run lasts.
    let (long, short, stalled) = (watch(40, false), watch(1, false), watch(0, true));
    let (long, short) = (long.join().unwrap(), short.join().unwrap());
    let finished = run.wait();
    assert_eq!(stalled.join().unwrap()["stalled"], true);
    assert!(
        finished.status.success(),
        "{}",
        String::from_utf8_lossy(&finished.stderr)
    );

    let csv = std::fs::read_to_string(out.join("error.csv")).unwrap();
    let rows = e_dx_rows(&csv);
    for seen in [&long, &short] {
        assert_eq!(seen["server"], "coverage swarm");
        for (topic, schema) in [
            ("/coverage", "foxglove.Grid"),
            ("/robots", "foxglove.SceneUpdate"),
            ("/team", "coverage.Team"),
            ("/log", "foxglove.Log"),
        ] {
            assert_eq!(seen["channels"][topic], schema, "{topic}: {seen}");
        }
        let grid = &seen["grid"];
        assert_eq!(
            (grid["column_count"].as_u64(), grid["rows"].as_u64()),
            (Some(100), Some(100))
        );
        assert_eq!(grid["fields"], serde_json::json!(["coverage", "wall"]));
        for row in seen["team"].as_array().unwrap() {
            let tick = row[0].as_u64().unwrap() as usize;
            if tick > 0 {
                assert_eq!(
                    row[1].as_f64().unwrap(),
                    rows[tick - 1],
                    "e_dx at tick {tick}"
                );
            }
        }
    }
    assert!(long["team"].as_array().unwrap().len() >= 40);

    let sim = dir.join("sim");
    ok(&swarm(&["simulate", "--out", sim.to_str().unwrap()]));
    assert_eq!(csv, std::fs::read_to_string(sim.join("error.csv")).unwrap());
    let (a, b) = (
        read_json(&out.join("summary.json")),
        read_json(&sim.join("summary.json")),
    );
    for key in integration_tests::CONTRACT_KEYS {
        assert_eq!(a[key], b[key], "{key}");
    }
}

/// `swarm monitor --live`: a swarm started by hand (a world paced at ten times wall-clock,
/// two agents) and its referee serving the live view, watched by a Foxglove-protocol client
/// that decodes a grid and follows `/team`; the referee's summary is the run's.
#[test]
fn a_monitor_serves_the_live_view_of_a_swarm_started_by_hand() {
    integration_tests::python_readers();
    let dir = TempDir::new("monitor-live");
    let scenario = integration_tests::edited_default(
        &dir,
        "short.toml",
        "max_time = 5000.0",
        "max_time = 40.0",
    );
    let scenario = integration_tests::edited(
        &std::fs::read_to_string(&scenario).unwrap(),
        "\nrobots = 4\n",
        "\nrobots = 2\n",
    );
    let file = dir.join("two.toml");
    std::fs::write(&file, scenario).unwrap();
    let file = file.to_str().unwrap();
    let id = format!("live{}", std::process::id());
    let out = dir.join("out");
    let log = dir.join("monitor.log");
    let world = integration_tests::spawn(
        "world",
        &[file, "--swarm", &id, "--referee", "--realtime", "10"],
    );
    let agents: Vec<_> = (0..2)
        .map(|i| integration_tests::spawn("agent", &[file, "--swarm", &id, "--id", &i.to_string()]))
        .collect();
    let log_flag = format!("--log-file={}", log.display());
    let monitor = integration_tests::spawn(
        "swarm",
        &[
            "monitor",
            file,
            "--swarm",
            &id,
            "--referee",
            "--live",
            "127.0.0.1:0",
            "--out",
            out.to_str().unwrap(),
            &log_flag,
        ],
    );
    let mut children = vec![("world", world)];
    children.extend(agents.into_iter().map(|c| ("agent", c)));
    children.push(("monitor", monitor));
    // Killed if the test fails before they end.
    let children: Vec<(&str, KillOnDrop)> = children
        .into_iter()
        .map(|(r, c)| (r, KillOnDrop(Some(c))))
        .collect();
    let url = live_url(&log);
    let seen = python_json("watch_live.py", &[&url, "5", "30"], 60);
    for (role, child) in children {
        let finished = child.wait();
        assert!(
            finished.status.success(),
            "{role}: {}",
            String::from_utf8_lossy(&finished.stderr)
        );
    }
    assert_eq!(seen["grid"]["column_count"].as_u64(), Some(100));
    assert!(seen["team"].as_array().unwrap().len() >= 5, "{seen}");
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["ticks"], 200);
    assert_eq!(summary["ended"], "time_cap");
}
