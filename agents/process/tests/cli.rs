//! The `agent` binary's command line, and what it does without a world.
//!
//! (An integration test here also makes `cargo test --workspace` build `agent` for the
//! process-level tests in the top-level `tests/` package.)

use std::process::Command;
use std::time::Instant;

fn agent(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_agent"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn bad_input_is_refused_with_a_message() {
    let out = agent(&["--swarm", "x1", "--id", "7"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist in a team of 4"));
    let out = agent(&["--swarm", "", "--id", "0"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        agent(&["--id", "0"]).status.code(),
        Some(2),
        "--swarm is required"
    );
}

#[test]
fn without_a_world_an_agent_stops_with_a_clear_message() {
    let id = format!("lone{}", std::process::id());
    let started = Instant::now();
    let out = agent(&["--swarm", &id, "--id", "0", "--world-timeout-s", "0.3"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    // It waits 20 checks for a world that may still be starting (6 s here), then says so.
    assert!(
        err.contains(&format!(
            "no world process of swarm {id} appeared within 6.0 s"
        )),
        "{err}"
    );
    assert!(started.elapsed().as_secs_f64() < 10.0);
    // It cleaned up after itself.
    let leftovers = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(&format!("sw{id}_"))
        })
        .count();
    assert_eq!(leftovers, 0);
    let _ = std::fs::remove_dir_all(format!("/tmp/swarm/{id}"));
}
