//! Fault injection with real processes and real SIGKILL: agents killed at given ticks, at
//! random ticks, at random moments and while starting; the world and the launcher killed;
//! restarts. Every run must leave nothing of its swarm behind.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use integration_tests::{TempDir, binary, edited_default, read_json, spawn, swarm, wait_all};
use serde_json::Value;

fn leftovers(id: &str) -> usize {
    let prefix = format!("sw{id}_");
    let shm = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .count();
    shm + usize::from(Path::new(&format!("/tmp/swarm/{id}")).exists())
}

fn run(dir: &TempDir, args: &[&str]) -> (std::process::Output, Value) {
    let mut all = vec!["run", "--out", dir.path().to_str().unwrap()];
    all.extend_from_slice(args);
    let out = swarm(&all);
    let summary = if dir.join("summary.json").exists() {
        read_json(&dir.join("summary.json"))
    } else {
        Value::Null
    };
    (out, summary)
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

#[test]
fn kills_at_given_ticks_give_exactly_the_in_process_result() {
    let dir = TempDir::new("kill-at");
    let kills = ["--kill", "2@500", "--kill", "0@1200", "--seed", "4"];
    let (out, run) = run(&dir, &kills);
    assert!(out.status.success(), "{}", stderr(&out));
    let sim_dir = TempDir::new("kill-at-sim");
    let mut args = vec!["simulate", "--out", sim_dir.path().to_str().unwrap()];
    args.extend_from_slice(&kills);
    assert!(swarm(&args).status.success());
    let sim = read_json(&sim_dir.join("summary.json"));
    for key in [
        "completed",
        "t_complete",
        "path_total",
        "ticks",
        "agents",
        "deaths",
        "conflicts",
    ] {
        assert_eq!(run[key], sim[key], "{key}");
    }
    assert_eq!(run["deaths"][0]["agent"], 2);
    assert_eq!(run["deaths"][1]["tick"], 1200);
    assert_eq!(run["agents"][2]["alive"], false);
    assert_eq!(run["agents"][2]["ticks_alive"], 500);
    assert_eq!(leftovers(run["swarm"].as_str().unwrap()), 0);
}

/// With every agent killed the run stops there, as processes and in one process alike,
/// says so in `ended`, and exits 1 (coverage did not complete).
#[test]
fn a_team_killed_whole_ends_the_run_the_same_way_in_one_process_or_many() {
    let dir = TempDir::new("kill-all");
    let kills = [
        "--kill", "0@10", "--kill", "1@10", "--kill", "2@12", "--kill", "3@15", "--seed", "2",
    ];
    let (out, run) = run(&dir, &kills);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let sim_dir = TempDir::new("kill-all-sim");
    let mut args = vec!["simulate", "--out", sim_dir.path().to_str().unwrap()];
    args.extend_from_slice(&kills);
    let sim_out = swarm(&args);
    assert_eq!(sim_out.status.code(), Some(1), "{}", stderr(&sim_out));
    let sim = read_json(&sim_dir.join("summary.json"));
    assert_eq!(run["ended"], "all_agents_dead");
    for key in [
        "ended",
        "completed",
        "ticks",
        "path_total",
        "agents",
        "deaths",
    ] {
        assert_eq!(run[key], sim[key], "{key}");
    }
    assert_eq!(sim["ticks"], 15, "the run stops when the last agent dies");
    assert_eq!(leftovers(run["swarm"].as_str().unwrap()), 0);
}

#[test]
fn one_two_or_three_of_six_agents_killed_at_random_ticks_twenty_trials() {
    let mut completed = 0;
    for trial in 0..20u64 {
        let k = (1 + trial % 3).to_string();
        let seed = (100 + trial).to_string();
        let dir = TempDir::new("random-kills");
        let (out, summary) = run(
            &dir,
            &[
                "--agents",
                "6",
                "--seed",
                &seed,
                "--kill-random",
                &k,
                "--kill-before",
                "1500",
            ],
        );
        assert!(out.status.success(), "trial {trial}: {}", stderr(&out));
        assert_eq!(summary["completed"], true, "trial {trial}");
        assert_eq!(
            summary["deaths"].as_array().unwrap().len().to_string(),
            k,
            "trial {trial}"
        );
        assert_eq!(
            leftovers(summary["swarm"].as_str().unwrap()),
            0,
            "trial {trial}: files left"
        );
        completed += 1;
    }
    assert_eq!(completed, 20);
}

/// Every process: its pid, parent pid and arguments.
fn processes() -> Vec<(u32, u32, Vec<String>)> {
    let mut all = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let (Ok(cmdline), Ok(stat)) = (
            std::fs::read(entry.path().join("cmdline")),
            std::fs::read_to_string(entry.path().join("stat")),
        ) else {
            continue;
        };
        // `pid (comm) state ppid ...`; comm may hold spaces, so split after its `)`.
        let Some(ppid) = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse().ok())
        else {
            continue;
        };
        let args = cmdline
            .split(|b| *b == 0)
            .map(|a| String::from_utf8_lossy(a).to_string())
            .collect();
        all.push((pid, ppid, args));
    }
    all
}

fn value_of<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    let i = args.iter().position(|a| a == flag)?;
    args.get(i + 1).map(String::as_str)
}

/// The swarm id of the `swarm run` whose launcher is `launcher`, once its children exist.
fn swarm_of_run(launcher: u32) -> String {
    let started = Instant::now();
    loop {
        if let Some(id) = processes()
            .into_iter()
            .filter(|(_, ppid, _)| *ppid == launcher)
            .find_map(|(_, _, args)| value_of(&args, "--swarm").map(str::to_string))
        {
            return id;
        }
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "the run started no process"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// The processes of `program` (`world`, `agent`) in swarm `id`: (robot id or 0, pid).
fn pids_of(program: &str, id: &str) -> Vec<(usize, u32)> {
    processes()
        .into_iter()
        .filter(|(_, _, args)| {
            args.first()
                .is_some_and(|a| a.ends_with(&format!("/{program}")))
                && value_of(args, "--swarm") == Some(id)
        })
        .map(|(pid, _, args)| {
            (
                value_of(&args, "--id").map_or(0, |i| i.parse().unwrap()),
                pid,
            )
        })
        .collect()
}

fn agent_pids(id: &str) -> Vec<(usize, u32)> {
    pids_of("agent", id)
}

fn start_run(dir: &TempDir, args: &[&str]) -> Child {
    Command::new(binary("swarm"))
        .args(["run", "--out", dir.path().to_str().unwrap()])
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn sigkill(pid: u32) {
    let _ = Command::new("kill")
        .args(["-KILL", &pid.to_string()])
        .status();
}

/// The agents start once the referee follows every robot's states: when the first agent
/// process exists, every robot's state service is there already (the referee opens them
/// all before it says hello, and the launcher waits for that hello). Started beside the
/// agents, the referee of 256 got too small a share of the cores to subscribe within the
/// world's start-up wait.
#[test]
fn the_agents_start_once_the_referee_follows_every_robot() {
    let team = 32;
    let dir = TempDir::new("referee-first");
    let child = start_run(&dir, &["--agents", &team.to_string(), "--realtime", "2000"]);
    let id = swarm_of_run(child.id());
    let started = Instant::now();
    while agent_pids(&id).is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "no agent started"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    let services = std::fs::read_dir(format!("/tmp/swarm/{id}/services")).map_or(0, |d| {
        d.flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".service"))
            .count()
    });
    let out = child.wait_with_output().unwrap();
    assert!(
        services >= team,
        "{services} services when the first agent started, fewer than the {team} robots' states"
    );
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary["completed"], true, "{}", stderr(&out));
}

#[test]
fn agents_killed_at_arbitrary_moments_and_while_starting() {
    // At random moments of the run (mid-exchange, holding samples, ...).
    for (trial, delay_ms) in [150u64, 420, 700, 930, 1200].into_iter().enumerate() {
        let dir = TempDir::new("raw-kill");
        let child = start_run(
            &dir,
            &[
                "--agents",
                "6",
                "--seed",
                &trial.to_string(),
                "--realtime",
                "1500",
            ],
        );
        let id = swarm_of_run(child.id());
        std::thread::sleep(Duration::from_millis(delay_ms));
        let pids = agent_pids(&id);
        if let Some((_, pid)) = pids.get(trial % pids.len().max(1)) {
            sigkill(*pid);
        }
        let out = child.wait_with_output().unwrap();
        let summary = read_json(&dir.join("summary.json"));
        assert_eq!(
            summary["completed"],
            true,
            "trial {trial}: {}",
            stderr(&out)
        );
        assert_eq!(
            leftovers(summary["swarm"].as_str().unwrap()),
            0,
            "trial {trial}"
        );
    }
    // Within the first milliseconds of an agent's life.
    let dir = TempDir::new("startup-kill");
    let child = start_run(&dir, &["--agents", "4", "--seed", "9"]);
    let started = Instant::now();
    let id = swarm_of_run(child.id());
    let victim = loop {
        if let Some(p) = agent_pids(&id).into_iter().find(|(i, _)| *i == 1) {
            break p.1;
        }
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "agent 1 never started"
        );
    };
    sigkill(victim);
    let out = child.wait_with_output().unwrap();
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary["completed"], true, "{}", stderr(&out));
    assert_eq!(summary["agents"][1]["alive"], false);
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "no start-up timeout was waited out"
    );
    assert_eq!(leftovers(summary["swarm"].as_str().unwrap()), 0);
}

/// The world process killed mid-run: every agent stops, the referee writes what it saw
/// until then (`"ended": "world_died"`, the ticks done, the error then), the launcher says
/// so and fails, and nothing of the swarm is left behind.
#[test]
fn a_killed_world_stops_every_agent_and_leaves_the_summary_until_then() {
    let dir = TempDir::new("kill-world");
    let child = start_run(&dir, &["--agents", "4", "--realtime", "300"]);
    let id = swarm_of_run(child.id());
    std::thread::sleep(Duration::from_millis(1200));
    let (_, world) = *pids_of("world", &id).first().expect("the world process");
    let killed_at = Instant::now();
    sigkill(world);
    let out = child.wait_with_output().unwrap();
    assert!(
        killed_at.elapsed() < Duration::from_secs(5),
        "agents noticed within seconds"
    );
    assert_ne!(out.status.code(), Some(0));
    let err = stderr(&out);
    assert!(err.contains("world ended with signal: 9"), "{err}");
    assert!(
        err.contains("world process is gone"),
        "agents say why they stop: {err}"
    );
    assert!(agent_pids(&id).is_empty(), "no agent of swarm {id} left");
    assert!(err.contains("the world process died at tick"), "{err}");
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary["ended"], "world_died", "{summary}");
    assert_eq!(summary["completed"], false);
    let ticks = summary["ticks"].as_u64().unwrap();
    let error = summary["final_error"].as_f64().unwrap();
    assert!(ticks > 20, "it ran for a while before: {ticks} ticks");
    assert!(error > 0.0 && error < 1.0, "the error then: {error}");
    assert_eq!(leftovers(&id), 0);
    assert!(!dir.join(".swarm-lock").exists());
}

/// Every process of swarm `id`: the world, the agents and the referees (`swarm monitor`).
fn swarm_pids(id: &str) -> Vec<u32> {
    ["world", "agent", "swarm"]
        .iter()
        .flat_map(|p| pids_of(p, id))
        .map(|(_, pid)| pid)
        .collect()
}

/// The launcher's death, by SIGKILL, ends its swarm: every process within 2 s, every file
/// within 10 s (the last one out removes them), and the output folder is free again. (That
/// the referees hold the folder's lock while they live is a unit test of the launcher's.)
#[test]
fn a_killed_launcher_takes_its_whole_swarm_with_it() {
    let dir = TempDir::new("kill-launcher");
    // 838 time units at 100 times real time: about 8 s, far longer than the test's waits.
    let child = start_run(&dir, &["--agents", "4", "--realtime", "100"]);
    let id = swarm_of_run(child.id());
    let started = Instant::now();
    while agent_pids(&id).len() < 4 || pids_of("swarm", &id).len() < 2 {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the swarm did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    sigkill(child.id());
    let _ = child.wait_with_output();
    let killed = Instant::now();
    while !swarm_pids(&id).is_empty() {
        assert!(
            killed.elapsed() < Duration::from_secs(2),
            "processes of the swarm outlived their launcher by 2 s: {:?}",
            swarm_pids(&id)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    while leftovers(&id) > 0 {
        assert!(
            killed.elapsed() < Duration::from_secs(10),
            "{} files of the swarm are left",
            leftovers(&id)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // The referee wrote what it saw: the run until then, interrupted.
    let summary = read_json(&dir.join("summary.json"));
    assert_eq!(summary["ended"], "interrupted");
    assert_eq!(summary["completed"], false);
    let again = swarm(&["run", "--out", dir.path().to_str().unwrap()]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
}

#[test]
fn a_restarted_agent_rejoins_and_the_run_completes() {
    let dir = TempDir::new("restart");
    let (out, summary) = run(&dir, &["--kill", "1@400", "--restart", "--seed", "2"]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert_eq!(summary["completed"], true);
    assert_eq!(summary["agents"][1]["restarts"], 1);
    assert_eq!(summary["agents"][1]["alive"], true, "it is back");
    assert!(err.contains("agent 1 rejoined"), "{err}");
    assert!(err.contains("agent 1: recovered its map"), "{err}");
    assert_eq!(leftovers(summary["swarm"].as_str().unwrap()), 0);
}

/// A rogue process floods a running swarm with malformed messages on every service: NaN
/// poses and positions, unknown robot ids and kinds, wrong payload lengths, map labels
/// from the future, well-formed headers of the next ticks over garbage. The swarm drops
/// and counts them, and its result does not change: under either exchange (at the next
/// tick an agent holds a sample of the coming tick; the rogue's must not crowd out the
/// real one).
#[test]
fn hostile_messages_are_dropped_and_counted_and_change_nothing() {
    hostile_run("same_tick");
    hostile_run("next_tick");
}

fn hostile_run(exchange: &str) {
    use protocol::{ClockHeader, Report, RobotPose, StateHeader, Swarm, SwarmId};
    let dir = TempDir::new("hostile");
    let file = edited_default(&dir, "short.toml", "max_time = 5000.0", "max_time = 60.0");
    // The seed in the file: every process of a hand-launched swarm reads it there.
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replacen(
            "meeting = \"while_in_range\"",
            &format!("exchange = \"{exchange}\"\nmeeting = \"while_in_range\""),
            1,
        )
        .replacen("seed = 0 ", "seed = 3 ", 1);
    std::fs::write(&file, text).unwrap();
    let file = file.to_str().unwrap().to_string();
    let id = format!("r{}{}", &exchange[..1], std::process::id() % 1_000_000);
    let out = dir.join("out");
    let world = spawn(
        "world",
        &[&file, "--swarm", &id, "--referee", "--realtime", "150"],
    );
    let agents: Vec<Child> = (0..4)
        .map(|i| spawn("agent", &[&file, "--swarm", &id, "--id", &i.to_string()]))
        .collect();
    let monitor = spawn(
        "swarm",
        &[
            "monitor",
            &file,
            "--swarm",
            &id,
            "--referee",
            "--out",
            out.to_str().unwrap(),
        ],
    );

    let scenario = scenario::Scenario::from_toml(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let tiles = scenario.build_domain().grid().tile_count();
    // Like every process of a swarm, the rogue cleans up if it is the last one out.
    let last_one_out = protocol::LastOneOut(SwarmId::new(&id).unwrap());
    let rogue = Swarm::join(&SwarmId::new(&id).unwrap(), "rogue", 4, tiles).unwrap();
    let reports = rogue.report_publisher().unwrap();
    let states = rogue
        .state_publisher(1, protocol::StateMemory::Reserved)
        .unwrap();
    let clock = rogue.clock_publisher().unwrap();
    let ticks = rogue.clock_subscriber().unwrap();
    let mut now = 0;
    let words = rogue.max_state_words();
    let started = Instant::now();
    let mut sent = 0;
    while started.elapsed() < Duration::from_millis(1500) {
        let _ = reports.send_copy(Report {
            tick: 3,
            robot: 999,
            kind: 2,
            ..Report::default()
        });
        let _ = reports.send_copy(Report {
            tick: 3,
            robot: 1,
            kind: 77,
            ..Report::default()
        });
        let _ = reports.send_copy(Report {
            tick: 3,
            robot: 1,
            kind: 2,
            velocity: [f64::NAN, 0.0],
            ..Report::default()
        });
        while let Ok(Some(c)) = ticks.receive() {
            now = now.max(c.user_header().tick);
        }
        for (len, x, team, tick) in [
            (words, f64::NAN, 4, 1),
            (10, 1.0, 4, 1),
            (words, 1.0, 9, 1),
            (words, 1.0, 4, now + 1),
            (words, 1.0, 4, now + 2),
        ] {
            if let Ok(mut s) = states.loan_slice_uninit(len) {
                *s.user_header_mut() = StateHeader {
                    tick,
                    robot: 1,
                    team,
                    x,
                    y: 1.0,
                    tiles_per_map: tiles as u32,
                    ..StateHeader::default()
                };
                let _ = s.write_from_fn(|_| u32::MAX).send();
            }
        }
        if let Ok(mut c) = clock.loan_slice_uninit(4) {
            *c.user_header_mut() = ClockHeader {
                tick: 5,
                phase: 2,
                robots: 4,
                ..ClockHeader::default()
            };
            let _ = c
                .write_from_fn(|_| RobotPose {
                    x: f64::NAN,
                    y: 0.0,
                    alive: 1,
                    pid: 0,
                })
                .send();
        }
        sent += 1;
        std::thread::sleep(Duration::from_millis(5));
    }
    drop((reports, states, clock, ticks, rogue));
    let mut children = vec![("world", world)];
    children.extend(agents.into_iter().map(|c| ("agent", c)));
    children.push(("monitor", monitor));
    let stderr_all = wait_all(children);
    drop(last_one_out);
    assert!(sent > 10);
    assert!(stderr_all.contains("world: dropped"), "{stderr_all}");
    assert!(stderr_all.contains("invalid messages"), "{stderr_all}");
    let observed = read_json(&out.join("summary.json"));
    assert!(observed["invalid_messages_dropped"].as_u64().unwrap() > 0);
    let sim_dir = TempDir::new("hostile-sim");
    let sim_out = swarm(&[
        "simulate",
        &file,
        "--seed",
        "3",
        "--out",
        sim_dir.path().to_str().unwrap(),
    ]);
    // 60 time units do not complete coverage: exit 1, as for `run`, with the summary written.
    assert_eq!(sim_out.status.code(), Some(1), "{}", stderr(&sim_out));
    let sim = read_json(&sim_dir.join("summary.json"));
    for key in ["ticks", "path_total", "final_error", "conflicts", "agents"] {
        assert_eq!(
            observed[key], sim[key],
            "{exchange}: {key} changed under attack"
        );
    }
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(leftovers(&id), 0);
}

/// The pid of the referee monitor (or, with `standby`, of its standby) that launcher
/// `launcher` started for swarm `id`.
fn referee_of(launcher: u32, id: &str, standby: bool) -> u32 {
    processes()
        .into_iter()
        .find(|(_, ppid, args)| {
            *ppid == launcher
                && args.iter().any(|a| a == "monitor")
                && args.iter().any(|a| a == "--standby") == standby
                && value_of(args, "--swarm") == Some(id)
        })
        .map(|(pid, _, _)| pid)
        .expect("the referee monitor")
}

/// A referee monitor frozen for seconds (SIGSTOP, then SIGCONT) is waited for: the run
/// goes on when it resumes and gives exactly the in-process result.
#[test]
fn a_referee_stopped_for_seconds_is_waited_for_and_the_run_completes() {
    let dir = TempDir::new("stop-monitor");
    let child = start_run(&dir, &["--agents", "4", "--seed", "3", "--realtime", "400"]);
    let id = swarm_of_run(child.id());
    std::thread::sleep(Duration::from_millis(800));
    let monitor = referee_of(child.id(), &id, false);
    let signal = |name: &str| {
        let _ = Command::new("kill")
            .args([name, &monitor.to_string()])
            .status();
    };
    signal("-STOP");
    std::thread::sleep(Duration::from_secs(3));
    signal("-CONT");
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let run = read_json(&dir.join("summary.json"));
    let sim_dir = TempDir::new("stop-monitor-sim");
    let sim = swarm(&[
        "simulate",
        "--seed",
        "3",
        "--out",
        sim_dir.path().to_str().unwrap(),
    ]);
    assert!(sim.status.success());
    let sim = read_json(&sim_dir.join("summary.json"));
    for key in ["completed", "ended", "t_complete", "ticks", "path_total"] {
        assert_eq!(run[key], sim[key], "{key}");
    }
    assert_eq!(leftovers(&id), 0);
}

/// The referee monitor killed mid-run: its standby, which followed the run beside it and
/// gave the same verdicts, carries it on to the end and writes its outputs; the run gives
/// exactly the in-process result and succeeds. The same with the standby killed instead.
/// With a recording asked for (which only the referee writes), the same run fails, saying the
/// recording was lost, its summary still the standby's.
#[test]
fn a_killed_referee_is_replaced_by_its_standby_and_the_run_is_exact() {
    let sim_dir = TempDir::new("kill-referee-sim");
    assert!(
        swarm(&[
            "simulate",
            "--seed",
            "3",
            "--out",
            sim_dir.path().to_str().unwrap()
        ])
        .status
        .success()
    );
    let sim = read_json(&sim_dir.join("summary.json"));
    for (standby, record) in [(false, false), (true, false), (false, true)] {
        let dir = TempDir::new("kill-referee");
        let mut flags = vec!["--agents", "4", "--seed", "3", "--realtime", "400"];
        if record {
            flags.push("--record");
        }
        let child = start_run(&dir, &flags);
        let id = swarm_of_run(child.id());
        std::thread::sleep(Duration::from_millis(1500));
        sigkill(referee_of(child.id(), &id, standby));
        let out = child.wait_with_output().unwrap();
        let err = stderr(&out);
        assert_eq!(
            out.status.success(),
            !record,
            "standby killed: {standby}: {err}"
        );
        if !standby {
            assert!(err.contains("its standby wrote the run's outputs"), "{err}");
        }
        if record {
            assert!(
                err.contains("the recording asked for (--record) was not written")
                    && err.contains("signal: 9"),
                "{err}"
            );
            assert!(!dir.join("run.mcap").exists());
        }
        let run = read_json(&dir.join("summary.json"));
        for key in [
            "completed",
            "ended",
            "t_complete",
            "ticks",
            "path_total",
            "agents",
        ] {
            assert_eq!(run[key], sim[key], "standby killed: {standby}: {key}");
        }
        let rows = |d: &Path| std::fs::read_to_string(d.join("error.csv")).unwrap();
        assert_eq!(rows(dir.path()), rows(sim_dir.path()), "error.csv");
        std::thread::sleep(Duration::from_millis(200));
        assert_eq!(leftovers(&id), 0);
    }
}

/// Both referees killed mid-run end the run (nothing judges completion without them), but
/// the run until the referee's last checkpoint, about a second before, is kept:
/// `summary.json` says `referee_lost`, with the ticks, paths and `error.csv` rows until
/// then; the launcher says what happened and fails; nothing is left behind.
#[test]
fn killed_referees_leave_the_run_until_the_last_checkpoint() {
    let dir = TempDir::new("kill-monitor");
    let child = start_run(&dir, &["--agents", "4", "--seed", "3", "--realtime", "200"]);
    let id = swarm_of_run(child.id());
    // Past the first checkpoints (one a second).
    std::thread::sleep(Duration::from_millis(2500));
    // The standby first, so that it never stands in for the referee.
    sigkill(referee_of(child.id(), &id, true));
    sigkill(referee_of(child.id(), &id, false));
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("the referee monitor ended with signal: 9") && err.contains("referee_lost"),
        "{err}"
    );
    let run = read_json(&dir.join("summary.json"));
    assert_eq!(run["ended"], "referee_lost");
    assert_eq!(run["completed"], false);
    let ticks = run["ticks"].as_u64().unwrap();
    assert!(
        ticks > 0 && run["path_total"].as_f64().unwrap() > 0.0,
        "{run}"
    );
    let rows = std::fs::read_to_string(dir.join("error.csv"))
        .unwrap()
        .lines()
        .count() as u64;
    assert_eq!(rows, ticks + 1, "error.csv holds the same ticks");
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(leftovers(&id), 0);
}

/// A swarm killed whole leaves its files; `swarm clean` lists it dead and removes them, and
/// leaves a live swarm's files alone (named, it says the swarm is live and exits 1). The
/// swarms here are worlds started by hand, waiting for agents that never come.
#[test]
fn clean_removes_a_dead_swarms_files_and_never_a_live_ones() {
    let (dead, live) = (protocol_id("cleandead"), protocol_id("cleanlive"));
    // Should the test fail, neither world nor file is left behind.
    struct Tidy([String; 2]);
    impl Drop for Tidy {
        fn drop(&mut self) {
            for id in &self.0 {
                for (_, pid) in pids_of("world", id) {
                    sigkill(pid);
                }
                let _ = protocol::SwarmId::new(id).map(|i| i.remove_leftovers());
            }
        }
    }
    let _tidy = Tidy([dead.clone(), live.clone()]);
    let start = |id: &str| spawn("world", &["--swarm", id, "--startup-s", "60"]);
    let mut killed = start(&dead);
    let mut running = start(&live);
    let started = Instant::now();
    while leftovers(&dead) < 3 || leftovers(&live) < 3 {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the worlds did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    killed.kill().unwrap();
    killed.wait().unwrap();
    let left = leftovers(&dead);
    assert!(left > 0, "a SIGKILLed world leaves files");
    let listed = swarm(&["clean", "--list"]);
    let text = String::from_utf8_lossy(&listed.stdout).to_string();
    assert!(listed.status.success());
    assert!(text.contains(&format!("swarm {dead} (dead)")), "{text}");
    assert!(text.contains(&format!("swarm {live} (live)")), "{text}");
    assert_eq!(leftovers(&dead), left, "--list removes nothing");
    let cleaned = swarm(&["clean", &dead, &live]);
    let (out, err) = (
        String::from_utf8_lossy(&cleaned.stdout).to_string(),
        String::from_utf8_lossy(&cleaned.stderr).to_string(),
    );
    assert_eq!(cleaned.status.code(), Some(1), "{out}{err}");
    assert!(
        out.contains(&format!("swarm {dead} (dead)")) && out.contains("removed"),
        "{out}"
    );
    assert!(err.contains(&format!("swarm {live} is live")), "{err}");
    assert_eq!(leftovers(&dead), 0, "the dead swarm's files are gone");
    assert!(leftovers(&live) > 0, "the live swarm's files are left");
    let unknown = swarm(&["clean", &dead]);
    assert!(
        String::from_utf8_lossy(&unknown.stderr).contains("has no files on this machine"),
        "{}",
        String::from_utf8_lossy(&unknown.stderr)
    );
    // The live world still runs, and ends as usual, taking its files with it.
    assert!(
        running.try_wait().unwrap().is_none(),
        "clean left the live world running"
    );
    signal_term(running.id());
    running.wait().unwrap();
    assert_eq!(leftovers(&live), 0);
}

/// A swarm id of this test process: `tag` and the pid, cut to the longest id.
fn protocol_id(tag: &str) -> String {
    let id = format!("{tag}{}", std::process::id());
    id[id.len().saturating_sub(12)..].to_string()
}

fn signal_term(pid: u32) {
    let _ = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status();
}

/// Processes that do not belong to a run never end it nor change it: a second referee, a
/// second standby, a monitor and an agent of another scenario, and a second agent for a
/// robot are each refused by name (the world says so, and each ends saying why), and the
/// run gives the result it gives alone. A follower attached late says its figures are
/// partial.
#[test]
fn foreign_processes_are_refused_by_name_and_change_nothing() {
    let dir = TempDir::new("foreign");
    let other = edited_default(&dir, "other.toml", "target = 100.0", "target = 90.0");
    // 838 time units at 100 times real time: about 8 s, time for every stranger to come.
    let run = Command::new(binary("swarm"))
        .args(["run", "--out", dir.join("run").to_str().unwrap()])
        .args(["--realtime", "100"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let id = swarm_of_run(run.id());
    let scenario = dir.join("run").join("scenario.toml");
    let started = Instant::now();
    while agent_pids(&id).len() < 4 || !scenario.exists() {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the swarm did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    let file = scenario.to_str().unwrap();
    let (other, late) = (other.to_str().unwrap(), dir.join("late"));
    let strangers: Vec<(&str, Vec<&str>, &str)> = vec![
        (
            "swarm",
            vec!["monitor", file, "--swarm", &id, "--referee"],
            "has its referee already",
        ),
        (
            "swarm",
            vec!["monitor", file, "--swarm", &id, "--referee", "--standby"],
            "has its standby referee already",
        ),
        (
            "swarm",
            vec!["monitor", other, "--swarm", &id],
            "runs another scenario",
        ),
        (
            "agent",
            vec![other, "--swarm", &id, "--id", "2"],
            "runs another scenario",
        ),
        (
            "agent",
            vec![file, "--swarm", &id, "--id", "1"],
            "is run by another agent process",
        ),
    ];
    let follower = spawn(
        "swarm",
        &[
            "monitor",
            file,
            "--swarm",
            &id,
            "--out",
            late.to_str().unwrap(),
        ],
    );
    for (program, args, why) in &strangers {
        let out = Command::new(binary(program)).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{program} {args:?}: {err}");
        assert!(err.contains(why), "{program} {args:?}: {err}");
    }
    let out = run.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    for refused in [
        "refused a second monitor",
        "refused a second standby monitor",
        "runs another scenario",
        "refused a second agent process for robot 1",
    ] {
        assert!(
            err.contains(refused),
            "the world did not say {refused:?}: {err}"
        );
    }
    let alone = TempDir::new("foreign-alone");
    assert!(
        swarm(&["simulate", "--out", alone.path().to_str().unwrap()])
            .status
            .success()
    );
    let (with, without) = (
        read_json(&dir.join("run").join("summary.json")),
        read_json(&alone.join("summary.json")),
    );
    for key in ["t_complete", "path_total", "ticks", "agents", "conflicts"] {
        assert_eq!(with[key], without[key], "{key}");
    }
    let follower = follower.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&follower.stderr);
    assert!(follower.status.success(), "{said}");
    assert!(
        said.contains("the figures below cover the run from there on only"),
        "{said}"
    );
    let late = read_json(&late.join("summary.json"));
    assert_eq!(late["partial"], true);
    assert!(late["first_tick"].as_u64().unwrap() > 0);
    assert_eq!(leftovers(&id), 0);
}

/// A swarm that grows past its memory limit is stopped cleanly: the launcher says why and
/// at which tick, the summary holds the run until then, and nothing of the swarm is left.
/// (16 agents of the square peak at about 170 MB together; the limit here is 60 MB.)
#[test]
fn a_swarm_past_its_memory_limit_is_stopped_and_leaves_nothing() {
    let dir = TempDir::new("memory-limit");
    let (out, summary) = run(&dir, &["--agents", "16", "--memory-limit", "0.06"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("more than --memory-limit 0.06 GB"),
        "said up front: {err}"
    );
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.contains("past the limit of 0.06 GB") && last.contains("stopped at tick"),
        "{err}"
    );
    assert_eq!(summary["ended"], "interrupted");
    let id = summary["swarm"].as_str().unwrap();
    assert!(swarm_pids(id).is_empty());
    assert_eq!(leftovers(id), 0);
}
