//! What a coverage run gives, the same whether the team ran in one process (the simulator)
//! or as a swarm of processes (the referee monitor): the run's [`Tally`] kept tick by tick,
//! its [`RunSummary`] (`summary.json`) and error series (`error.csv`), a recorded
//! [`Trace`] for the figures, and the files of many runs: an experiment's `runs.csv` and
//! `summary.json` ([`ExperimentFiles`], in shards and merged) and a study of readings
//! ([`study`]).
//!
//! No physics and no IPC: the simulator, the monitor and the figures all depend on it.

#![forbid(unsafe_code)]

mod experiment;
mod lock_step;
mod runs;
mod stats;
pub mod study;
mod summary;
mod tally;
pub mod trace;

pub use experiment::{ExperimentFiles, ExperimentSummary, Shard, run_seed};
pub use lock_step::LockStepStats;
pub use runs::{RUNS_CSV_HEADER, RunRow, read_runs_csv, sort_rows, write_runs_csv};
pub use stats::{Stats, StrategyStats};
pub use summary::{AgentStats, Ending, RunSummary, write_error_csv, write_json, write_whole};
pub use tally::{CoverageFigures, ERROR_LEVELS, Tally};
pub use trace::{RecordOptions, RecordSink, Recorder, Trace};
