//! The `world` binary's command line and its refusals.
//!
//! (An integration test here also makes `cargo test --workspace` build `world` for the
//! process-level tests in the top-level `tests/` package.)

use std::process::Command;

fn world(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_world"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn help_lists_the_options() {
    let out = world(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for flag in ["--swarm", "--referee", "--realtime", "--deadline-ms"] {
        assert!(text.contains(flag), "{flag}: {text}");
    }
    // The seed is the scenario file's, as for every process of a swarm: no flag for it.
    assert!(!text.contains("--seed"), "{text}");
}

#[test]
fn bad_input_is_refused_with_a_message() {
    let out = world(&["--swarm", "a/b"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("swarm id"));
    // Float flags that would overflow a Duration are usage errors, never a panic.
    for bad in [
        "--realtime=-2",
        "--realtime=1e-30",
        "--realtime=nan",
        "--startup-s=0",
        "--deadline-ms=99999999999",
    ] {
        let out = world(&["--swarm", "ok1", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(bad.split('=').next().unwrap()) && !err.contains("panicked"),
            "{err}"
        );
    }
    let out = world(&["/nonexistent.toml", "--swarm", "ok2"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read scenario file"));
    assert_eq!(world(&[]).status.code(), Some(2), "--swarm is required");
}
