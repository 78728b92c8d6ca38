//! Micro-benchmarks of one agent's per-tick hot path on the paper's setup: integrating its
//! coverage (1), the control law (5)-(11), objective selection (22), and merging a peer's
//! newer map. Run with `cargo bench -p coverage`; figures are per call.

use std::hint::black_box;

use coverage::{Agent, AgentParams, Domain, Grid};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;

fn domain() -> Domain {
    Domain::new(
        Grid::new(Vector2::new(100.0, 100.0), 1.0),
        3,
        |_| 100.0,
        |_| 1.0,
        0.0,
    )
}

fn params() -> AgentParams {
    AgentParams::paper(Vector2::new(100.0, 100.0))
}

/// An agent that has driven itself for `ticks` ticks of 0.2 (a realistic, half-covered map).
fn warmed(d: &Domain, id: usize, start: Vector2<f64>, ticks: u64) -> Agent {
    let mut a = Agent::new(d, 2, id, start, params());
    for k in 1..=ticks {
        let u = a.act(d).velocity;
        let to = a.position() + u * 0.2;
        a.advance(d, to, 0.2, 1, k);
    }
    a
}

fn hot_path(c: &mut Criterion) {
    let d = domain();
    let agent = warmed(&d, 0, Vector2::new(30.0, 30.0), 1500);
    let peer = warmed(&d, 1, Vector2::new(40.0, 35.0), 1500);

    c.bench_function("integrate one tick of coverage (1)", |b| {
        let mut a = agent.clone();
        let mut k = 1500;
        b.iter(|| {
            k += 1;
            // Back and forth, so the robot stays where the map is half covered.
            let step = if k % 2 == 0 { 0.1 } else { -0.1 };
            let to = a.position() + Vector2::new(step, step / 2.0);
            black_box(a.advance(&d, to, 0.2, 1, k));
        })
    });
    c.bench_function("control law (5)-(11) and objective (22)", |b| {
        let mut a = agent.clone();
        b.iter(|| black_box(a.act(&d)))
    });
    c.bench_function(
        "select objectives from level 1 after a conflict (22)",
        |b| {
            let mut a = agent.clone();
            b.iter(|| {
                a.act(&d);
                let me = a.peer_state();
                // A rival met on the way to the objective, heading for the same cell.
                let towards = a
                    .objective()
                    .map_or(Vector2::zeros(), |o| o.point - me.position);
                let reach = towards.norm().min(a.params().comm_radius);
                let rival = coverage::PeerState {
                    id: 1,
                    position: me.position + towards.try_normalize(0.0).unwrap_or_default() * reach,
                    objective_cell: me.objective_cell,
                };
                a.meet(&d, &[rival], &coverage::HeldMaps(Vec::new()));
                black_box(a.act(&d))
            })
        },
    );
    c.bench_function(
        "merge a peer's map, first meeting (1500 ticks of news)",
        |b| {
            b.iter_batched(
                || agent.clone(),
                |mut a| black_box(a.memory_mut().merge(peer.memory().maps())),
                BatchSize::SmallInput,
            )
        },
    );
    c.bench_function(
        "merge a peer's map, one tick newer (an exchange in range)",
        |b| {
            let mut a = agent.clone();
            a.memory_mut().merge(peer.memory().maps());
            let mut newer = peer.clone();
            let to = newer.position() + Vector2::new(0.2, 0.0);
            newer.advance(&d, to, 0.2, 1, 1501);
            b.iter_batched(
                || a.clone(),
                |mut a| black_box(a.memory_mut().merge(newer.memory().maps())),
                BatchSize::SmallInput,
            )
        },
    );
}

criterion_group!(benches, hot_path);
criterion_main!(benches);
