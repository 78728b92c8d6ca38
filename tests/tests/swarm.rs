//! The swarm as processes: `swarm run` (one world, N agents, a monitor, over iceoryx2)
//! against `swarm simulate`, swarms side by side, hand-launched swarms, Ctrl-C, and what is
//! left in shared memory afterwards.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use integration_tests::{
    CONTRACT_KEYS, TempDir, binary, edited_default, ok, read_json, spawn, swarm, wait_all,
};
use serde_json::Value;

/// The keys that must agree between a process run and `simulate`: the output contract
/// and the figures of the run itself.
fn same_keys() -> impl Iterator<Item = &'static str> {
    CONTRACT_KEYS
        .into_iter()
        .chain(["final_error", "selections", "conflicts"])
}

fn run_args(dir: &Path, agents: usize, seed: u64, strategy: &str) -> Vec<String> {
    vec![
        "run".into(),
        "--agents".into(),
        agents.to_string(),
        "--seed".into(),
        seed.to_string(),
        "--strategy".into(),
        strategy.into(),
        "--out".into(),
        dir.to_string_lossy().into(),
    ]
}

/// `swarm simulate` of the scenario a run used, with the same seed and strategy.
fn simulate_like(run_dir: &Path, seed: u64, strategy: &str) -> Value {
    let toml = std::fs::read_to_string(run_dir.join("scenario.toml")).unwrap();
    assert!(
        toml.lines().any(|l| l.trim() == format!("seed = {seed}")),
        "scenario.toml records the seed that ran ({seed}): {toml}"
    );
    let dir = TempDir::new("sim-ref");
    let out = swarm(&[
        "simulate",
        run_dir.join("scenario.toml").to_str().unwrap(),
        "--seed",
        &seed.to_string(),
        "--strategy",
        strategy,
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    read_json(&dir.join("summary.json"))
}

/// Files of swarm `id` in /dev/shm and its root folder.
fn leftovers(id: &str) -> Vec<String> {
    let prefix = format!("sw{id}_");
    let mut files: Vec<String> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(&prefix))
        .collect();
    if Path::new(&format!("/tmp/swarm/{id}")).exists() {
        files.push(format!("/tmp/swarm/{id}"));
    }
    files
}

fn assert_same_run(run: &Value, sim: &Value, what: &str) {
    for key in same_keys() {
        assert_eq!(
            run[key], sim[key],
            "{what}: {key} differs between run and simulate"
        );
    }
}

fn check_run(dir: &TempDir, agents: usize, seed: u64, strategy: &str) {
    let args = run_args(dir.path(), agents, seed, strategy);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = swarm(&args);
    let what = format!("{agents} agents, seed {seed}, {strategy}");
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = read_json(&dir.join("summary.json"));
    assert_eq!(run["completed"], true, "{what}");
    assert_same_run(&run, &simulate_like(dir.path(), seed, strategy), &what);
    assert_eq!(
        std::fs::read_to_string(dir.join("error.csv"))
            .unwrap()
            .lines()
            .count() as u64,
        run["ticks"].as_u64().unwrap() + 1
    );
    let id = run["swarm"].as_str().unwrap();
    assert_eq!(
        leftovers(id),
        Vec::<String>::new(),
        "{what}: files left behind"
    );
}

#[test]
fn process_runs_equal_simulate_for_1_4_and_8_agents() {
    for (agents, seeds) in [(1, [5, 6]), (4, [1, 2]), (8, [3, 4])] {
        for seed in seeds {
            check_run(&TempDir::new("run"), agents, seed, "hierarchical");
        }
    }
    check_run(&TempDir::new("run-nearest"), 4, 7, "nearest");
    check_run(&TempDir::new("run-sweep"), 4, 8, "sweep");
    check_run(&TempDir::new("run-sweep"), 8, 9, "sweep");
}

/// Agents follow only the peers near them (within `2 r_c` and a few ticks of travel): in
/// a square four times the paper's with 16 robots most pairs are out of that reach at any
/// time and come into it and leave as they move. The run still equals `simulate`, and no
/// sample of a peer in range went missing (an agent says so when it ends). The samples
/// are grown (`--state-memory grown`): long deltas of first meetings grow them, and a few
/// agents' publishers, grown far beyond what they send after, are made again smaller
/// (`StateOutbox`; seven times in this run) with nothing lost.
#[test]
fn agents_that_follow_only_near_peers_still_equal_simulate() {
    let dir = TempDir::new("run-follow");
    let file = edited_default(
        &dir,
        "wide.toml",
        "size = [100.0, 100.0]",
        "size = [200.0, 200.0]",
    );
    let out = swarm(&[
        "run",
        file.to_str().unwrap(),
        "--agents",
        "16",
        "--seed",
        "2",
        "--state-memory",
        "grown",
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("did not arrive"), "{stderr}");
    let run = read_json(&dir.join("out/summary.json"));
    assert_eq!(run["completed"], true);
    assert_same_run(
        &run,
        &simulate_like(&dir.join("out"), 2, "hierarchical"),
        "16 agents in 200 x 200",
    );
    let id = run["swarm"].as_str().unwrap();
    assert_eq!(leftovers(id), Vec::<String>::new(), "files left behind");
}

/// With the states met one tick after they are sent (`team.exchange = "next_tick"`), a
/// swarm runs one lock-step phase a tick (the world waits for no states) and still equals
/// `simulate`: 4 agents; 8 with one killed mid-run; 16 in a square four times the paper's,
/// following only the peers near them, with no sample of a peer in range missing and no
/// newer map that could not be taken.
#[test]
fn at_the_next_tick_process_runs_equal_simulate_faults_included() {
    for (agents, seed, strategy, side, kill) in [
        (4, 1, "hierarchical", 100, None),
        (8, 3, "nearest", 100, Some("2@700")),
        (16, 2, "hierarchical", 200, None),
    ] {
        // The 4-agent run is recorded, maps every tick: the referee asks for whole states
        // ahead while the world already runs the next tick. The 8-agent run, with its kill,
        // is recorded too: the killed robot's records are the simulator's.
        let record = agents <= 8;
        let dir = TempDir::new("run-next-tick");
        let default = String::from_utf8(swarm(&["scenario"]).stdout).unwrap();
        let edited = default
            .replacen(
                "size = [100.0, 100.0]",
                &format!("size = [{side}.0, {side}.0]"),
                1,
            )
            .replacen(
                "# exchange = \"same_tick\"",
                "exchange = \"next_tick\" #",
                1,
            );
        assert!(edited.contains("\nexchange = \"next_tick\""));
        let file = dir.join("next_tick.toml");
        std::fs::write(&file, edited).unwrap();
        let out_dir = dir.join("out");
        let (agents_s, seed_s) = (agents.to_string(), seed.to_string());
        let mut args = vec![
            "run",
            file.to_str().unwrap(),
            "--agents",
            &agents_s,
            "--seed",
            &seed_s,
            "--strategy",
            strategy,
            "--out",
            out_dir.to_str().unwrap(),
        ];
        if let Some(kill) = kill {
            args.extend(["--kill", kill]);
        }
        if record {
            args.extend(["--record", "--frame-every", "0.2"]);
        }
        let out = swarm(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let what = format!("next tick, {agents} agents, seed {seed}, {strategy}");
        assert!(out.status.success(), "{what}: {stderr}");
        assert!(
            stderr.contains("mean wait per tick: 0 us for states"),
            "{what}: {stderr}"
        );
        assert!(!stderr.contains("did not arrive"), "{what}: {stderr}");
        assert!(!stderr.contains("could not be taken"), "{what}: {stderr}");
        let run = read_json(&out_dir.join("summary.json"));
        assert_eq!(run["completed"], true, "{what}");
        if kill.is_some() {
            assert_eq!(
                run["agents"][2]["alive"], false,
                "{what}: agent 2 was killed"
            );
        }
        // `simulate` of the scenario the run wrote (its team), the same flags.
        let sim_dir = TempDir::new("sim-next-tick");
        let scenario_file = out_dir.join("scenario.toml");
        args[1] = scenario_file.to_str().unwrap();
        args[0] = "simulate";
        args.drain(2..4); // --agents N
        let at = args.iter().position(|a| *a == "--out").unwrap();
        args[at + 1] = sim_dir.path().to_str().unwrap();
        let out = swarm(&args);
        assert!(
            out.status.success(),
            "{what}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let sim = read_json(&sim_dir.join("summary.json"));
        assert_same_run(&run, &sim, &what);
        assert_eq!(run["agents"], sim["agents"], "{what}");
        if record {
            let recorded = |d: &Path| std::fs::read(d.join(recording::FILE_NAME)).unwrap();
            assert!(
                recorded(&out_dir) == recorded(sim_dir.path()),
                "{what}: the recordings differ"
            );
            // It reads back whole (with a dead robot at the later snapshots).
            recording::read(&out_dir.join(recording::FILE_NAME)).unwrap();
        }
        let id = run["swarm"].as_str().unwrap();
        assert_eq!(
            leftovers(id),
            Vec::<String>::new(),
            "{what}: files left behind"
        );
    }
}

/// Every shipped scenario among walls (`scenarios/`, the benchmark's maps included) runs as
/// processes exactly as it simulates, with an agent killed mid-run, for every strategy,
/// and completes (every hierarchical run of room-32-32-4 once stalled at the time cap).
#[test]
fn every_shipped_scenario_runs_as_processes_as_it_simulates_faults_included() {
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    for (name, strategy) in [
        ("two_rooms", "hierarchical"),
        ("office", "nearest"),
        ("maze", "hierarchical"),
        ("two_rooms", "sweep"),
        ("maps/room-32-32-4", "hierarchical"),
        ("maps/maze-32-32-4", "nearest"),
        ("maps/random-32-32-20", "hierarchical"),
        ("maps/warehouse-10-20-10-2-1", "sweep"),
    ] {
        let file = scenarios.join(format!("{name}.toml"));
        let file = file.to_str().unwrap();
        let flags = ["--seed", "3", "--strategy", strategy, "--kill", "1@1500"];
        // `swarm <command> <file> --out <a new folder> <flags>`: its summary.
        let summary = |command: &str| {
            let dir = TempDir::new("walls");
            let mut args = vec![command, file, "--out", dir.path().to_str().unwrap()];
            args.extend(flags);
            let out = swarm(&args);
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{name}, {command}: {err}");
            read_json(&dir.join("summary.json"))
        };
        let (run, sim) = (summary("run"), summary("simulate"));
        assert_eq!(run["completed"], true, "{name}");
        assert_eq!(
            run["agents"][1]["alive"], false,
            "{name}: agent 1 was killed"
        );
        assert_same_run(&run, &sim, name);
        assert_eq!(run["agents"], sim["agents"], "{name}");
    }
}

#[test]
fn four_swarms_at_once_each_get_their_own_result() {
    let dirs: Vec<TempDir> = (0..4).map(|_| TempDir::new("parallel")).collect();
    let strategies = ["hierarchical", "nearest", "hierarchical", "nearest"];
    let children: Vec<Child> = dirs
        .iter()
        .enumerate()
        .map(|(i, d)| {
            Command::new(binary("swarm"))
                .args(run_args(d.path(), 4, 20 + i as u64, strategies[i]))
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for (i, child) in children.into_iter().enumerate() {
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "swarm {i}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let mut ids = Vec::new();
    for (i, d) in dirs.iter().enumerate() {
        let run = read_json(&d.join("summary.json"));
        assert_same_run(
            &run,
            &simulate_like(d.path(), 20 + i as u64, strategies[i]),
            &format!("swarm {i}"),
        );
        let id = run["swarm"].as_str().unwrap().to_string();
        assert_eq!(leftovers(&id), Vec::<String>::new());
        ids.push(id);
    }
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 4, "every swarm had its own namespace");
}

#[test]
fn a_hand_launched_swarm_runs_to_its_time_cap_with_its_monitor() {
    let dir = TempDir::new("by-hand");
    let scenario = edited_default(&dir, "short.toml", "max_time = 5000.0", "max_time = 30.0");
    // The seed in the file: every process of the swarm reads it there.
    let text = std::fs::read_to_string(&scenario).unwrap();
    std::fs::write(&scenario, text.replacen("seed = 0 ", "seed = 2 ", 1)).unwrap();
    let scenario = scenario.to_str().unwrap();
    let id = format!("hand{}", std::process::id());
    let out = dir.join("out");
    // As a user would, in separate terminals: the world, the agents, a monitor.
    let world = spawn("world", &[scenario, "--swarm", &id, "--referee"]);
    let agents: Vec<Child> = (0..4)
        .map(|i| spawn("agent", &[scenario, "--swarm", &id, "--id", &i.to_string()]))
        .collect();
    let monitor = spawn(
        "swarm",
        &[
            "monitor",
            scenario,
            "--swarm",
            &id,
            "--referee",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let mut children = vec![("world", world)];
    children.extend(agents.into_iter().map(|c| ("agent", c)));
    children.push(("monitor", monitor));
    wait_all(children);
    let observed = read_json(&out.join("summary.json"));
    let sim_dir = TempDir::new("by-hand-sim");
    let o = swarm(&[
        "simulate",
        scenario,
        "--seed",
        "2",
        "--out",
        sim_dir.path().to_str().unwrap(),
    ]);
    // 30 time units do not complete coverage: exit 1, as for `run`, with the summary written.
    assert_eq!(o.status.code(), Some(1));
    let sim = read_json(&sim_dir.join("summary.json"));
    assert_eq!(observed["ticks"], 150);
    assert_eq!(
        (&observed["ended"], &sim["ended"]),
        (&"time_cap".into(), &"time_cap".into())
    );
    assert_eq!(observed["completed"], false);
    assert_same_run(&observed, &sim, "hand-launched");
    assert_eq!(
        leftovers(&id),
        Vec::<String>::new(),
        "the last process out cleaned up"
    );
}

#[test]
fn ctrl_c_ends_every_process_and_leaves_nothing() {
    let dir = TempDir::new("interrupt");
    let mut args = run_args(dir.path(), 4, 1, "hierarchical");
    args.extend(["--realtime".to_string(), "40".to_string()]);
    let child = Command::new(binary("swarm"))
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let started = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "the swarm stopped promptly"
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("interrupted"), "{err}");
    let run = read_json(&dir.join("summary.json"));
    assert_eq!(run["completed"], false);
    assert!(run["ticks"].as_u64().unwrap() > 0);
    assert_eq!(
        leftovers(run["swarm"].as_str().unwrap()),
        Vec::<String>::new()
    );
}

#[test]
fn a_recorded_process_run_gives_the_same_trace_as_in_one_process() {
    let trace = recorded_run_equals_simulate(None, &[]);
    assert!(trace.t_complete.is_some() && trace.end_snapshot().is_none());
}

/// A run cut by its time cap keeps the maps of its last tick (Figs. 5 and 6 draw them with
/// the cells not covered marked), as processes exactly as in one process: the referee asks
/// every agent for its whole collection ahead of that tick as of any snapshot.
#[test]
fn a_recorded_run_cut_by_its_time_cap_keeps_its_last_maps_as_processes_as_in_one() {
    let dir = TempDir::new("rec-cut");
    let short = edited_default(&dir, "short.toml", "max_time = 5000.0", "max_time = 150.0");
    let trace = recorded_run_equals_simulate(Some(&short), &[]);
    assert_eq!(trace.t_complete, None);
    let end = trace.end_snapshot().expect("the maps of the last tick");
    assert_eq!(end.tick, 749, "the last tick of 150 time units of 0.2");
    assert!(end.merged.iter().all(|m| !m.is_empty()));
}

/// State samples that start small and grow (`--state-memory grown`) lose nothing when a
/// sample must be larger than its room: the recording's snapshots ask every agent for its
/// whole collection, four maps of 169 tiles, beyond the 256 tiles a grown sample starts
/// with (with fixed samples that size, the agents could not loan them and the run would
/// fail).
#[test]
fn grown_state_samples_carry_whole_collections_and_change_nothing() {
    let scenario = scenario::Scenario::load(None).unwrap();
    let tiles = scenario.build_domain().grid().tile_count();
    assert!(
        4 * tiles > protocol::services::GROWN_INITIAL_TILES,
        "{tiles}"
    );
    recorded_run_equals_simulate(None, &["--state-memory", "grown"]);
}

/// Records seed 3 of `scenario` (default: the paper's) as processes and in one process,
/// asserts the traces are the same bytes and returns it. A run cut by its time cap fails
/// (exit 1) but writes its outputs whole.
fn recorded_run_equals_simulate(scenario: Option<&Path>, extra: &[&str]) -> outcome::Trace {
    let (run, sim) = (TempDir::new("rec-run"), TempDir::new("rec-sim"));
    let mut args = run_args(run.path(), 4, 3, "hierarchical");
    args.extend(scenario.map(|s| s.to_string_lossy().into_owned()));
    args.extend(["--record", "--snapshots", "1,100,400"].map(String::from));
    args.extend(extra.iter().map(|a| a.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let ran = swarm(&args);
    let mut sim_args = vec![
        "simulate",
        "--seed",
        "3",
        "--record",
        "--snapshots",
        "1,100,400",
    ];
    let file = scenario.map(|s| s.to_str().unwrap());
    sim_args.extend(file);
    sim_args.extend(["--out", sim.path().to_str().unwrap()]);
    let simulated = swarm(&sim_args);
    let (a, b) = (
        std::fs::read(run.join(recording::FILE_NAME)).unwrap(),
        std::fs::read(sim.join(recording::FILE_NAME)).unwrap(),
    );
    assert!(a.len() > 100_000);
    assert!(
        a == b,
        "the recordings differ ({} vs {} bytes)",
        a.len(),
        b.len()
    );
    let trace = recording::from_bytes(&a).unwrap();
    for out in [ran, simulated] {
        assert_eq!(
            out.status.success(),
            trace.t_complete.is_some(),
            "a run succeeds if it completes: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    trace
}

/// `swarm bench exchange` runs the same workload over iceoryx2, Unix sockets and memcpy:
/// the deltas are the same bytes and bring the same maps up to date in every transport
/// (the workload is deterministic, in one process or many), and the JSON carries the
/// figures users compare.
#[test]
fn the_exchange_benchmark_moves_the_same_deltas_over_every_transport() {
    let dir = TempDir::new("bench-exchange");
    let json = dir.join("exchange.json");
    let out = swarm(&[
        "bench",
        "exchange",
        "--agents",
        "3",
        "--ticks",
        "30",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = read_json(&json);
    for t in ["iceoryx2", "socket", "memcpy"] {
        for key in ["maps_per_s_per_reader", "tick_median_us", "tick_p99_us"] {
            let v = r[t][key].as_f64().unwrap();
            assert!(v.is_finite() && v > 0.0, "{t}.{key} = {v}");
        }
    }
    let ice = &r["iceoryx2"];
    assert_eq!(ice["bytes_per_tick"], r["memcpy"]["bytes_per_tick"]);
    for t in ["socket", "memcpy"] {
        let a = ice["maps_updated_per_s_per_reader"].as_f64().unwrap()
            / ice["maps_per_s_per_reader"].as_f64().unwrap();
        let b = r[t]["maps_updated_per_s_per_reader"].as_f64().unwrap()
            / r[t]["maps_per_s_per_reader"].as_f64().unwrap();
        assert!(
            (a - b).abs() < 1e-9,
            "{t}: {a} vs {b} maps updated per map read"
        );
    }
    for key in ["ratio_vs_socket", "ratio_vs_memcpy"] {
        assert!(r[key].as_f64().unwrap() > 0.0);
    }
    assert_eq!(ice["processes"], 3);

    let bad = swarm(&["bench", "exchange", "--agents", "1"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("at least 2 agents"));
}

/// Waits for every child at most `secs` seconds (then kills it); returns each one's exit
/// code and stderr.
/// Waits for every child up to `secs` seconds, killing those still running then; the
/// files of swarm `id` (processes started by hand) go with them if any had to be killed (a
/// killed process cannot tidy, and a failed test leaves nothing behind either). A launcher
/// (`swarm run`) takes its swarm with it.
fn wait_bounded(id: Option<&str>, children: Vec<Child>, secs: u64) -> Vec<(Option<i32>, String)> {
    let until = Instant::now() + Duration::from_secs(secs);
    let mut killed = false;
    let ended = children
        .into_iter()
        .map(|mut c| {
            while c.try_wait().unwrap().is_none() && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(20));
            }
            if c.try_wait().unwrap().is_none() {
                let _ = c.kill();
                killed = true;
            }
            let out = c.wait_with_output().unwrap();
            (
                out.status.code(),
                String::from_utf8_lossy(&out.stderr).to_string(),
            )
        })
        .collect();
    if let (true, Some(id)) = (killed, id) {
        protocol::SwarmId::new(id).unwrap().remove_leftovers();
    }
    ended
}

/// Every process of a swarm proves it runs the world's scenario (a digest in its hello),
/// and one robot runs in one process: agents on another scenario, or a second agent with
/// an `--id` already running, are refused by name, each ends saying why, and the run goes
/// on without them (here: with no agent left for the first, to its end for the second);
/// nothing is left behind.
#[test]
fn another_scenario_or_a_second_process_for_one_robot_is_refused_by_name() {
    let dir = TempDir::new("refused");
    let small = edited_default(
        &dir,
        "small.toml",
        "size = [100.0, 100.0]",
        "size = [60.0, 60.0]",
    );
    let small = small.to_str().unwrap().to_string();
    // Without a referee the world runs to its time cap: 300 time units, 3 s at this pace.
    let short = edited_default(&dir, "short.toml", "max_time = 5000.0", "max_time = 300.0");
    let short = short.to_str().unwrap().to_string();
    for (case, agents) in [
        (
            "scen",
            vec![
                (small.as_str(), "0"),
                (&small, "1"),
                (&small, "2"),
                (&small, "3"),
            ],
        ),
        (
            "twice",
            vec![
                (short.as_str(), "0"),
                (&short, "1"),
                (&short, "0"),
                (&short, "2"),
                (&short, "3"),
            ],
        ),
    ] {
        let id = format!("{case}{}", std::process::id() % 100_000);
        // Paced so that the run outlasts the wait below: an unpaced world with clear ticks
        // reaches its time cap in seconds, and a duplicate agent started late on a loaded
        // machine could find the run already over (seen once in CI). The world waits 5 s
        // for agents that it refuses.
        let world = spawn(
            "world",
            &[
                &short,
                "--swarm",
                &id,
                "--startup-s",
                "5",
                "--realtime",
                "100",
            ],
        );
        let mut children = vec![world];
        for (scenario, robot) in agents {
            children.push(spawn(
                "agent",
                &[scenario, "--swarm", id.as_str(), "--id", robot],
            ));
        }
        let ended = wait_bounded(Some(&id), children, 40);
        let (code, err) = &ended[0];
        assert!(!err.contains("panicked"), "{err}");
        let (refused, agent_says) = match case {
            "scen" => (
                "runs another scenario than the world's",
                "runs another scenario than this process loaded",
            ),
            _ => (
                "refused a second agent process for robot 0",
                "is run by another agent process",
            ),
        };
        assert!(err.contains(refused), "{case}: {err}");
        match case {
            // Every agent refused: the run ends with none.
            "scen" => assert!(err.contains("every agent is dead"), "{err}"),
            // The run went on with the first agent 0 to its end.
            _ => assert_eq!(*code, Some(0), "{case}: {err}"),
        }
        let refused_agents: Vec<&(Option<i32>, String)> = ended[1..]
            .iter()
            .filter(|(_, e)| e.contains(agent_says))
            .collect();
        let expected = if case == "scen" { 4 } else { 1 };
        assert_eq!(refused_agents.len(), expected, "{case}: {ended:?}");
        for (code, err) in &ended[1..] {
            assert!(code.is_some(), "{case}: an agent had to be killed: {err}");
        }
        assert_eq!(leftovers(&id), Vec::<String>::new(), "{case}");
    }
}

/// A second process for a robot is refused even when its hellos were lost (said before
/// the world listened) and the run started on the first one's: an agent says hello until a
/// clock names its own pid, not merely until the run starts, and a clock that names
/// another process for its robot refuses it. The second process is frozen (SIGSTOP)
/// between its lost hellos and the start, then let go (seen once in CI as a race of 10 ms:
/// the world ran to its end with two processes for robot 0).
#[test]
fn a_second_process_for_a_robot_is_refused_even_if_its_hellos_were_lost() {
    let id = format!("lost{}", std::process::id() % 100_000);
    // Without a referee the world runs to its time cap: 500 time units, 5 s at this pace.
    let dir = TempDir::new("lost-hellos");
    let short = edited_default(&dir, "short.toml", "max_time = 5000.0", "max_time = 500.0");
    let short = short.to_str().unwrap();
    let mut agents = Vec::new();
    for robot in ["0", "1", "2", "3"] {
        agents.push(spawn("agent", &[short, "--swarm", &id, "--id", robot]));
    }
    let second = spawn("agent", &[short, "--swarm", &id, "--id", "0"]);
    let signal = |sig: &str| {
        let pid = second.id().to_string();
        assert!(
            Command::new("kill")
                .args([sig, &pid])
                .status()
                .unwrap()
                .success()
        );
    };
    // Its hellos go to a world that is not there yet.
    std::thread::sleep(Duration::from_millis(500));
    signal("-STOP");
    let world = spawn(
        "world",
        &[
            short,
            "--swarm",
            &id,
            "--startup-s",
            "20",
            "--realtime",
            "100",
        ],
    );
    // The world starts on the hellos of the four others (said every 10 ms).
    std::thread::sleep(Duration::from_secs(3));
    signal("-CONT");
    let mut children = vec![world, second];
    children.extend(agents);
    let ended = wait_bounded(Some(&id), children, 40);
    // Every process's end, for a failure to be read from the log alone (once in CI the
    // world was still running at the bound, its stderr empty).
    let ends = [
        "world",
        "second agent 0",
        "agent 0",
        "agent 1",
        "agent 2",
        "agent 3",
    ]
    .iter()
    .zip(&ended)
    .map(|(who, (code, err))| format!("{who}: {code:?} {err}"))
    .collect::<Vec<_>>()
    .join("\n");
    let (code, err) = &ended[0];
    assert_eq!(*code, Some(0), "the run goes on to its end:\n{ends}");
    assert!(
        err.contains("refused a second agent process for robot 0"),
        "{ends}"
    );
    let (code, err) = &ended[1];
    assert_eq!(*code, Some(1), "{ends}");
    assert!(err.contains("is run by another agent process"), "{ends}");
    for (code, err) in &ended[2..] {
        assert_eq!(*code, Some(0), "an agent of the run failed: {err}");
    }
    assert_eq!(leftovers(&id), Vec::<String>::new());
}

/// An output folder belongs to one run at a time: a second run into it is refused by name
/// while the first goes on; deleting the folder mid-run loses nothing (the children read
/// their scenario from the launcher's own copy, outputs are written whole, the folder
/// again if need be); and no lock is left behind.
#[test]
fn one_run_per_output_folder_and_a_deleted_folder_loses_nothing() {
    let dir = TempDir::new("out-lock");
    let short = edited_default(&dir, "short.toml", "max_time = 5000.0", "max_time = 60.0");
    let out = dir.join("shared");
    let (short, out_s) = (short.to_str().unwrap(), out.to_str().unwrap());
    let first = spawn(
        "swarm",
        &[
            "run",
            short,
            "--seed",
            "1",
            "--realtime",
            "30",
            "--out",
            out_s,
        ],
    );
    let until = Instant::now() + Duration::from_secs(20);
    while !out.join(".swarm-lock").exists() && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
    }
    for second in [
        vec![
            "run",
            "--seed",
            "2",
            "--strategy",
            "nearest",
            "--out",
            out_s,
        ],
        vec!["simulate", "--out", out_s],
    ] {
        let o = swarm(&second);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{second:?}: {err}");
        assert!(err.contains("output folder of another run"), "{err}");
    }
    std::fs::remove_dir_all(&out).unwrap();
    let ended = wait_bounded(None, vec![first], 60);
    assert_eq!(
        ended[0].0,
        Some(1),
        "60 time units do not cover: {}",
        ended[0].1
    );
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(
        (summary["seed"].as_u64(), summary["ended"].as_str()),
        (Some(1), Some("time_cap"))
    );
    assert_eq!(summary["strategy"], "hierarchical");
    assert!(
        !out.join(".swarm-lock").exists(),
        "the lock is gone with the run"
    );
}

/// `swarm bench run --weak` scales the domain with the team (the scenario's density) and
/// reports, also as JSON, the lock step's rate, the world's waits, CPU, shared memory and
/// agents' RSS.
#[test]
fn the_run_benchmark_scales_the_domain_and_reports_the_swarms_footprint() {
    let dir = TempDir::new("bench-run");
    let json = dir.join("bench.json");
    ok(&swarm(&[
        "bench",
        "run",
        "--weak",
        "--agents",
        "4,8",
        "--ticks",
        "600",
        "--json",
        json.to_str().unwrap(),
    ]));
    let rows = read_json(&json);
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let side = |r: &Value| r["domain"][0].as_f64().unwrap();
    assert_eq!(side(&rows[0]), 100.0);
    assert!((side(&rows[1]) - 100.0 * 2f64.sqrt()).abs() < 1e-9);
    for r in rows {
        let n = r["agents"].as_f64().unwrap();
        let rate = r["lockstep_ticks_per_second"].as_f64().unwrap();
        assert!(rate > 0.0);
        assert!((r["agent_ticks_per_second"].as_f64().unwrap() - rate * n).abs() < 1e-6);
        assert_eq!(r["ticks"], 600);
        for key in [
            "mean_wait_states_us",
            "mean_wait_commands_us",
            "cpu_seconds_all_processes",
            "cpu_seconds_per_agent",
            "shm_reserved_bytes",
            "agent_rss_bytes",
        ] {
            assert!(r[key].as_f64().unwrap() > 0.0, "{key}: {r}");
        }
        // Every agent process maps its binary and the swarm's memory: more than a megabyte.
        assert!(r["agent_rss_bytes"].as_f64().unwrap() > 1e6, "{r}");
        // Beside it, the same run in one process: its rate, and the swarm's result is its.
        assert!(
            r["in_process_ticks_per_second"].as_f64().unwrap() > 0.0,
            "{r}"
        );
        assert_eq!(r["same_result_in_process"], true, "{r}");
    }
}
