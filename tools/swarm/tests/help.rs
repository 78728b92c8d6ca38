//! The command line's own contract: help for every command, usage errors.
//!
//! (Having an integration test here also makes `cargo test --workspace` build the `swarm`
//! binary that the process-level tests in the top-level `tests/` package launch.)

use std::process::Command;

fn swarm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn every_command_has_help() {
    let top = String::from_utf8(swarm(&["--help"]).stdout).unwrap();
    for command in ["simulate", "experiment", "bench", "scenario"] {
        assert!(top.contains(command), "{command} missing from:\n{top}");
    }
    for (command, flags) in [
        (
            vec!["simulate"],
            vec!["--seed", "--strategy", "--out", "[SCENARIO]"],
        ),
        (
            vec!["experiment"],
            vec!["--runs", "--seed", "--strategy", "--out", "--jobs"],
        ),
        (
            vec!["bench", "experiment"],
            vec!["--runs", "--jobs", "--json"],
        ),
    ] {
        let mut args = command.clone();
        args.push("--help");
        let out = swarm(&args);
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        for flag in flags {
            assert!(
                text.contains(flag),
                "{command:?}: {flag} missing from:\n{text}"
            );
        }
    }
}

#[test]
fn bad_flags_are_usage_errors() {
    let out = swarm(&["simulate", "--strategy", "random"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("random") && err.contains("hierarchical"),
        "{err}"
    );
    let out = swarm(&["experiment"]);
    assert_eq!(out.status.code(), Some(2), "--runs is required");
    let out = swarm(&["simulate", "--seed", "-3"]);
    assert_eq!(out.status.code(), Some(2));
}
