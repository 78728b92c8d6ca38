//! The ceiling: the same bytes copied in one process.

use std::time::Instant;

use crate::{ExchangeAgent, Timings, WARM_UP, Workload, cpu_seconds};
use anyhow::Result;
use protocol::delta;

/// The ceiling, in one process on one core: the team steps as in the process runs; per
/// tick every reader's buffer receives a copy of every peer's delta. For the naive
/// exchange one reader copies every peer's whole collection, and the tick counts that
/// time once per reader (every reader copies as much).
pub(crate) fn bench_memcpy(w: &Workload) -> Result<(Timings, Timings)> {
    let mut team: Vec<ExchangeAgent> = (0..w.agents)
        .map(|i| ExchangeAgent::new(w, i))
        .collect::<Result<_>>()?;
    let full_words = delta::max_words(w.agents, team[0].tiles());
    // Whole collections to copy from: one per peer, or as many as exceed any cache within
    // 512 MB (copies from a cached source would be faster than any real exchange).
    let sources = (w.agents - 1).min((512 << 20) / (4 * full_words)).max(2);
    let whole: Vec<Vec<u32>> = (0..sources).map(|i| vec![i as u32; full_words]).collect();
    let mut inbox: Vec<Vec<u32>> = vec![Vec::new(); w.agents];
    let mut full_inbox = vec![0u32; full_words];
    let started = cpu_seconds();
    let mut same = Timings::default();
    let mut full = Timings::default();
    for tick in 1..=WARM_UP + w.ticks {
        let samples: Vec<Vec<u32>> = team
            .iter_mut()
            .map(|a| {
                a.advance(tick);
                a.sample(tick)
            })
            .collect();
        let t = Instant::now();
        let mut bytes = 0;
        for (r, buf) in inbox.iter_mut().enumerate() {
            for (j, s) in samples.iter().enumerate().filter(|(j, _)| *j != r) {
                buf.clear();
                buf.extend_from_slice(s);
                bytes += 4 * s.len();
                std::hint::black_box((j, &buf));
            }
        }
        let same_us = t.elapsed().as_secs_f64() * 1e6;
        let t = Instant::now();
        for j in 0..w.agents - 1 {
            full_inbox.copy_from_slice(&whole[j % sources]);
            std::hint::black_box(&full_inbox);
        }
        let full_us = t.elapsed().as_secs_f64() * 1e6;
        // The team still merges (untimed), so the deltas stay those of a real exchange.
        let mut updated = 0;
        for (r, agent) in team.iter_mut().enumerate() {
            let peers: Vec<(usize, &[u32])> = (0..w.agents)
                .filter(|j| *j != r)
                .map(|j| (j, &samples[j][..]))
                .collect();
            updated += agent.take(tick, &peers)?;
        }
        if tick > WARM_UP {
            same.ticks_us.push(same_us);
            same.bytes += bytes as f64;
            same.updated += updated as f64;
            // One reader was timed; every reader copies as much.
            full.ticks_us.push(full_us * w.agents as f64);
            full.bytes += (4 * full_words * (w.agents - 1) * w.agents) as f64;
            full.updated += updated as f64;
        }
    }
    let cpu = cpu_seconds() - started;
    same.cpu = vec![cpu];
    full.cpu = vec![cpu];
    Ok((same, full))
}
