//! Every process's log through `tracing` (the `logs` crate): `swarm run` gives each of its
//! processes `OUT/logs/<role>.log`, `--log-format json` lines parse and say which process
//! of which swarm wrote them, `RUST_LOG` filters every process, and a filter that does not
//! parse is refused by name.

use std::process::Command;

use integration_tests::{TempDir, binary, ok, read_json, swarm};
use serde_json::Value;

/// The run's log files, by process, with their lines.
fn logs(dir: &TempDir) -> Vec<(String, Vec<String>)> {
    let mut files: Vec<(String, Vec<String>)> = std::fs::read_dir(dir.join("logs"))
        .expect("swarm run writes OUT/logs")
        .map(|e| {
            let path = e.unwrap().path();
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(&path).unwrap();
            (name, text.lines().map(str::to_string).collect())
        })
        .collect();
    files.sort();
    files
}

#[test]
fn json_lines_of_every_process_parse_and_say_who_wrote_them() {
    let dir = TempDir::new("logs-json");
    let out = swarm(&[
        "run",
        "--agents",
        "3",
        "--kill",
        "1@50",
        "--log-format",
        "json",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    ok(&out);
    let id = read_json(&dir.join("summary.json"))["swarm"].clone();
    let files = logs(&dir);
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "agent-0",
            "agent-1",
            "agent-2",
            "referee",
            "standby-referee",
            "swarm",
            "world"
        ]
    );
    let mut world_events = Vec::new();
    let mut launcher_events = Vec::new();
    for (name, lines) in &files {
        let (role, robot) = match name.split_once('-') {
            Some(("agent", i)) => ("agent", Some(i.parse::<u64>().unwrap())),
            _ => (name.as_str(), None),
        };
        let role = role.replace("standby-referee", "standby referee");
        for line in lines {
            let event: Value =
                serde_json::from_str(line).unwrap_or_else(|e| panic!("{name}.log: {e}: {line}"));
            assert_eq!(event["span"]["role"], role.as_str(), "{line}");
            // The launcher's too: it names its swarm before it logs to OUT/logs.
            assert_eq!(&event["span"]["swarm"], &id, "{line}");
            assert_eq!(event["span"]["robot"].as_u64(), robot, "{line}");
            assert!(event["timestamp"].is_string() && event["level"].is_string());
            match name.as_str() {
                "world" => world_events.push(event),
                "swarm" => launcher_events.push(event),
                _ => {}
            }
        }
    }
    // The kill, with its tick and agent as fields, and the run's end.
    let kill = world_events
        .iter()
        .find(|e| e["fields"]["message"].as_str().unwrap().contains("killed"))
        .expect("the world logs the kill");
    assert_eq!(kill["fields"]["tick"], 50);
    assert_eq!(kill["fields"]["agent"], 1);
    assert_eq!(kill["level"], "INFO");
    assert!(world_events.iter().any(|e| {
        e["fields"]["message"]
            .as_str()
            .unwrap()
            .starts_with("run over")
    }));
    // The launcher's own lines: the kill it made, as it says it on the terminal.
    let said = launcher_events
        .iter()
        .find(|e| e["fields"]["message"] == "killed agent 1 at tick 50")
        .expect("the launcher logs the kill");
    assert_eq!(said["fields"]["tick"], 50);
}

#[test]
fn text_lines_are_the_terminals_own_and_rust_log_filters_every_process() {
    let dir = TempDir::new("logs-text");
    let args = [
        "run",
        "--agents",
        "3",
        "--kill",
        "1@50",
        "--out",
        dir.path().to_str().unwrap(),
    ];
    let out = swarm(&args);
    ok(&out);
    let terminal = String::from_utf8_lossy(&out.stderr).into_owned();
    let line = "world: agent 1 killed at tick 50 (fault injection)";
    assert!(terminal.contains(line), "{terminal}");
    // The file has the same line, after its time.
    let world = std::fs::read_to_string(dir.join("logs/world.log")).unwrap();
    let logged = world.lines().find(|l| l.ends_with(line)).expect(line);
    assert!(logged.starts_with("20") && logged.contains('T'), "{logged}");

    // At `warn` the kill (info) is not said, by the world nor by the launcher.
    let quiet = Command::new(binary("swarm"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    ok(&quiet);
    let terminal = String::from_utf8_lossy(&quiet.stderr).into_owned();
    assert!(!terminal.contains("killed"), "{terminal}");
    assert!(
        !std::fs::read_to_string(dir.join("logs/world.log"))
            .unwrap()
            .contains("killed")
    );
}

#[test]
fn a_rust_log_that_does_not_parse_is_refused_by_name() {
    for (program, args) in [
        ("swarm", vec!["scenario"]),
        ("world", vec!["--swarm", "logtest"]),
        ("agent", vec!["--swarm", "logtest", "--id", "0"]),
    ] {
        let out = Command::new(binary(program))
            .args(&args)
            .env("RUST_LOG", "world=loud")
            .output()
            .unwrap();
        assert!(!out.status.success(), "{program}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("RUST_LOG=\"world=loud\""), "{program}: {err}");
        assert!(!err.contains("panicked"), "{program}: {err}");
    }
    assert!(!std::path::Path::new("/tmp/swarm/logtest").exists());
}

#[test]
fn iceoryx2s_own_log_comes_through_the_same_filter() {
    let world = |rust_log: &str| {
        let out = Command::new(binary("world"))
            .args(["--swarm", "logice", "--startup-s", "1"])
            .env("IOX2_LOG_LEVEL", "Debug")
            .env("RUST_LOG", rust_log)
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let debug = world("debug");
    assert!(debug.contains("world: debug: iceoryx2: "), "{debug}");
    let info = world("info");
    assert!(!info.contains("iceoryx2: "), "{info}");
    assert!(!std::path::Path::new("/tmp/swarm/logice").exists());
}
