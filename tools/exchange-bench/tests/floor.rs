//! The floor of a lock step (`exchange_bench::floor`): real processes through a futex
//! barrier, ending whole and leaving no shared file behind.

fn floor_files() -> Vec<String> {
    let prefix = format!("swarm-floor-{}-", std::process::id());
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|n| n.starts_with(&prefix))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_bare_lock_step_of_processes_runs_every_tick_and_leaves_nothing() {
    for agents in [1, 3] {
        let rate = exchange_bench::floor::ticks_per_second(agents, 300).unwrap();
        // Each tick is two futex round trips between processes: far below a second, far
        // above a nanosecond.
        assert!(
            rate.is_finite() && rate > 10.0 && rate < 1e8,
            "{agents} processes: {rate}"
        );
    }
    assert_eq!(floor_files(), Vec::<String>::new());
    assert!(exchange_bench::floor::ticks_per_second(0, 10).is_err());
}
