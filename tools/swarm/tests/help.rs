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
    // The `Commands:` section lists one command a line, each of which has its own help.
    let listed: Vec<&str> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    for command in [
        "simulate",
        "run",
        "monitor",
        "experiment",
        "bench",
        "plot",
        "scenario",
    ] {
        assert!(listed.contains(&command), "{command} missing from:\n{top}");
    }
    for command in listed {
        let out = swarm(&[command, "--help"]);
        assert!(out.status.success(), "swarm {command} --help failed");
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.contains(&format!("Usage: swarm {command}")), "{text}");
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
    // The error names the possible values, not just the value given.
    assert!(
        err.contains("hierarchical") && err.contains("nearest"),
        "{err}"
    );
    let out = swarm(&["experiment"]);
    assert_eq!(out.status.code(), Some(2), "--runs is required");
    let out = swarm(&["simulate", "--seed", "-3"]);
    assert_eq!(out.status.code(), Some(2));
}

/// Values without bound (a pace that overflows a Duration, a 4 GB animation, thousands of
/// threads, frames finer than a tick) are refused by name before anything runs.
#[test]
fn unbounded_values_are_refused_before_anything_runs() {
    for (args, code, named) in [
        (vec!["run", "--realtime", "1e-30"], 2, "--realtime"),
        (vec!["run", "--realtime", "nan"], 2, "--realtime"),
        (vec!["plot", "x", "--gif-size", "100000"], 2, "--gif-size"),
        // The help's own lower bound: a size that passed the parse once failed late.
        (vec!["plot", "x", "--gif-size", "16"], 2, "100..=4096"),
        (vec!["run", "--agents", "0"], 2, "--agents"),
        (vec!["run", "--agents", "5000"], 2, "from 1 to 1024"),
        (vec!["bench", "run", "--agents", "4,0"], 2, "--agents"),
        (vec!["bench", "run", "--ticks", "0"], 2, "--ticks"),
        (vec!["bench", "exchange", "--ticks", "0"], 2, "--ticks"),
        (vec!["simulate", "--record-every", "0"], 2, "--record-every"),
        (vec!["simulate", "--snapshots", "1,-5"], 2, "--snapshots"),
        (vec!["simulate", "--frame-every", "inf"], 2, "--frame-every"),
        (vec!["run", "--kill-before", "0"], 2, "--kill-before"),
        (vec!["plot", "x", "--frames", "0"], 2, "--frames"),
        (
            vec!["experiment", "--runs", "6", "--jobs", "5000"],
            2,
            "--jobs",
        ),
        (
            vec!["experiment", "--runs", "18446744073709551615"],
            2,
            "--runs",
        ),
        (vec!["bench", "experiment", "--runs", "0"], 2, "--runs"),
        (
            vec!["simulate", "--kill", "0@25001", "--out", "/nonexistent/x"],
            1,
            "the run's last tick is 25000",
        ),
        (
            vec![
                "simulate",
                "--record",
                "--frame-every",
                "1e-9",
                "--out",
                "/nonexistent/x",
            ],
            1,
            "--frame-every must be at least one tick",
        ),
    ] {
        let out = swarm(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(
            err.contains(named) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}
