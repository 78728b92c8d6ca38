//! The worker binary's refusals (this test also makes `cargo test --workspace` build the
//! binary that `swarm bench exchange` starts).

use std::process::Command;

fn worker(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_exchange-worker"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_worker_refuses_what_the_benchmark_never_asks() {
    let base = [
        "--rendezvous",
        "x",
        "--agents",
        "4",
        "--resolution",
        "1",
        "--ticks",
        "3",
    ];
    let out = worker(&[&["--transport", "pigeon", "--id", "0"][..], &base].concat());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown transport \"pigeon\""));
    let out = worker(&[&["--transport", "socket", "--id", "4"][..], &base].concat());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--id 4 does not exist in a team of 4"));
    let out = worker(&["--transport", "socket"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "missing flags are a usage error"
    );
}
