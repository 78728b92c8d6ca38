//! Micro-benchmarks of an agent process's share of the map exchange, `protocol::delta`,
//! on the paper's setup with every robot in range of every other (the worst case): writing
//! its state sample (plan, size, write), and taking its peers' samples then acting on them
//! (parse each, merge, control law and objective over what changed). Run with
//! `cargo bench -p protocol`; figures are per call.

use std::hint::black_box;

use coverage::{Agent, Domain};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;
use protocol::delta::{self, Delta, Meetings, PeerDeltas, Writer};

/// A team of `robots` driving themselves, exchanging deltas every tick, all in range.
#[derive(Clone)]
struct Team {
    domain: Domain,
    agents: Vec<Agent>,
    writers: Vec<Writer>,
    samples: Vec<Vec<u32>>,
    tick: u64,
}

fn sample(
    writer: &mut Writer,
    agent: &Agent,
    tick: u64,
    positions: &[Option<Vector2<f64>>],
) -> Vec<u32> {
    let meetings = Meetings {
        positions,
        comm_radius: f64::INFINITY,
        certain: true,
    };
    let maps = agent.memory().maps();
    let from = writer.plan(maps, tick, &meetings, false);
    writer.published(maps);
    delta::payload(maps, &from)
}

impl Team {
    fn new(robots: usize) -> Team {
        let mut s = scenario::Scenario::default();
        s.team.robots = robots;
        s.team.comm_radius = 200.0;
        let domain = s.build_domain();
        let starts = s.start_positions(1).expect("the default domain has room");
        let agents = (0..robots)
            .map(|i| Agent::new(&domain, robots, i, starts[i], s.agent_params(i, &domain)))
            .collect();
        Team {
            domain,
            agents,
            writers: (0..robots).map(|i| Writer::new(robots, i)).collect(),
            samples: Vec::new(),
            tick: 0,
        }
    }

    fn positions(&self) -> Vec<Option<Vector2<f64>>> {
        self.agents.iter().map(|a| Some(a.position())).collect()
    }

    /// One tick: move, write every sample, every agent takes every peer's.
    fn tick(&mut self) {
        self.tick += 1;
        let (d, tick) = (&self.domain, self.tick);
        for a in &mut self.agents {
            let v = a.act(d).velocity;
            let to = (a.position() + v * 0.2).map(|c| c.clamp(0.5, 99.5));
            a.advance(d, to, 0.2, 1, tick);
        }
        let positions = self.positions();
        self.samples = self
            .agents
            .iter()
            .zip(&mut self.writers)
            .map(|(a, w)| sample(w, a, tick, &positions))
            .collect();
        let tiles = d.grid().tile_count();
        let team = self.agents.len();
        for (i, a) in self.agents.iter_mut().enumerate() {
            let peers: PeerDeltas = (0..team)
                .filter(|j| *j != i)
                .map(|j| {
                    (
                        j,
                        Delta::parse(&self.samples[j], team, tiles, tick).unwrap(),
                    )
                })
                .collect();
            let met: Vec<usize> = (0..team).filter(|j| *j != i).collect();
            a.memory_mut().take_newest(&peers, &met);
        }
        for (j, s) in self.samples.iter().enumerate() {
            let labels = delta::labels(s, team, tick).unwrap();
            for (i, w) in self.writers.iter_mut().enumerate() {
                if i != j {
                    w.heard(j, tick, labels);
                }
            }
        }
    }
}

fn exchange(c: &mut Criterion) {
    for robots in [16, 64] {
        let mut team = Team::new(robots);
        for _ in 0..200 {
            team.tick();
        }
        // Agent 0 at the next tick: it has moved and covered; its peers' samples are written.
        let next = team.tick + 1;
        let mut moved = team.clone();
        moved.tick();
        let positions = moved.positions();
        let (d, tiles) = (&team.domain, team.domain.grid().tile_count());
        let bytes: usize = moved.samples.iter().map(|s| 4 * s.len()).sum::<usize>() / robots;
        eprintln!("{robots} robots: a sample is {bytes} bytes on average");

        c.bench_function(
            &format!("write a state sample, {robots} robots in range"),
            |b| {
                let mut a = team.agents[0].clone();
                let to = moved.agents[0].position();
                a.advance(d, to, 0.2, 1, next);
                b.iter_batched(
                    || team.writers[0].clone(),
                    |mut w| black_box(sample(&mut w, &a, next, &positions)),
                    BatchSize::SmallInput,
                )
            },
        );
        c.bench_function(
            &format!(
                "take {} peers' samples and act (parse, merge, control law, objective), {robots} robots",
                robots - 1
            ),
            |b| {
                let mut a = team.agents[0].clone();
                let to = moved.agents[0].position();
                a.advance(d, to, 0.2, 1, next);
                b.iter_batched(
                    || {
                        // A clone shares its tiles with `a`; an agent process owns its own:
                        // make the tiles the merge writes this agent's alone, untimed.
                        let mut own = a.clone();
                        *own.memory_mut() = a.memory().detached();
                        own.memory_mut().flush(d);
                        own
                    },
                    |mut a| {
                        let peers: PeerDeltas = (1..robots)
                            .map(|j| {
                                (
                                    j,
                                    Delta::parse(&moved.samples[j], robots, tiles, next).unwrap(),
                                )
                            })
                            .collect();
                        let met: Vec<usize> = (1..robots).collect();
                        let merged = a.memory_mut().take_newest(&peers, &met);
                        black_box(merged);
                        black_box(a.act(d));
                        a // dropped after the timing
                    },
                    BatchSize::SmallInput,
                )
            },
        );
    }
}

criterion_group!(benches, exchange);
criterion_main!(benches);
