//! What the benchmark measures and reports.

use crate::Workload;
use serde::Serialize;

/// Figures of one transport. A tick is the whole team's exchange: for the processes the
/// lock-step tick's wall time (two phases: write, then read and merge), for memcpy the
/// time to make every reader's copies in one process.
#[derive(Clone, Debug, Serialize)]
pub struct TransportFigures {
    /// Wall time of a lock-step tick of the exchange: write, deliver, read and merge.
    pub tick_median_us: f64,
    pub tick_p99_us: f64,
    /// Full-map equivalents delivered per second to one reader: each peer's collection
    /// read counts as its `N` maps, as a whole-collection exchange would deliver them.
    pub maps_per_s_per_reader: f64,
    /// Maps whose copy actually became newer, per second per reader.
    pub maps_updated_per_s_per_reader: f64,
    /// Bytes that reached readers per tick (every reader's copy counted).
    pub bytes_per_tick: f64,
    /// CPU seconds per process over the run (user + system): mean and largest.
    pub cpu_s_per_process_mean: f64,
    pub cpu_s_per_process_max: f64,
    pub processes: usize,
}

/// The benchmark's result for one workload.
#[derive(Clone, Debug, Serialize)]
pub struct ExchangeResult {
    pub agents: usize,
    pub resolution: f64,
    pub cells: usize,
    pub ticks: u64,
    pub full_collection_bytes: usize,
    pub iceoryx2: TransportFigures,
    pub socket: TransportFigures,
    pub memcpy: TransportFigures,
    /// memcpy of every peer's whole collection (what the naive exchange moves).
    pub memcpy_full_collections: TransportFigures,
    pub ratio_vs_socket: f64,
    pub ratio_vs_memcpy: f64,
    pub ratio_vs_memcpy_full_collections: f64,
}

/// Per-tick records of a transport, turned into figures.
#[derive(Default)]
pub(crate) struct Timings {
    pub(crate) ticks_us: Vec<f64>,
    pub(crate) bytes: f64,
    pub(crate) updated: f64,
    pub(crate) cpu: Vec<f64>,
}

impl Timings {
    pub(crate) fn figures(mut self, w: &Workload) -> TransportFigures {
        self.ticks_us.sort_by(f64::total_cmp);
        let n = self.ticks_us.len().max(1);
        let at = |q: f64| self.ticks_us[((n - 1) as f64 * q).round() as usize];
        let median = at(0.5);
        let mean_tick_s = self.ticks_us.iter().sum::<f64>() / n as f64 / 1e6;
        let readers = w.agents as f64;
        let peers = (w.agents - 1) as f64;
        TransportFigures {
            tick_median_us: median,
            tick_p99_us: at(0.99),
            maps_per_s_per_reader: peers * w.agents as f64 / mean_tick_s,
            maps_updated_per_s_per_reader: self.updated / readers / n as f64 / mean_tick_s,
            bytes_per_tick: self.bytes / n as f64,
            cpu_s_per_process_mean: self.cpu.iter().sum::<f64>() / self.cpu.len().max(1) as f64,
            cpu_s_per_process_max: self.cpu.iter().copied().fold(0.0, f64::max),
            processes: self.cpu.len(),
        }
    }
}
