//! One module per command; each has a `run` (or, under `bench`, one function per
//! benchmark) taking its arguments from [`crate::flags`].

pub mod bench;
pub mod clean;
pub mod experiment;
pub mod monitor;
pub mod plot;
pub mod run;
pub mod scenario;
pub mod simulate;
pub mod study;

use indicatif::{ProgressBar, ProgressStyle};

pub(crate) fn progress_bar(len: u64) -> ProgressBar {
    ProgressBar::new(len).with_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} runs, eta {eta}")
            .expect("a valid template")
            .progress_chars("=> "),
    )
}

/// Dispatches a parsed command line.
pub fn dispatch(command: &crate::flags::Command, log: &logs::Logging) -> anyhow::Result<()> {
    use crate::flags::{BenchCommand, Command};
    match command {
        Command::Simulate(args) => simulate::run(args, log),
        Command::Run(args) => run::run(args, log),
        Command::Monitor(args) => monitor::run(args, log),
        Command::Experiment(args) => experiment::run(args),
        Command::Study(args) => study::run(args),
        Command::Bench { bench } => match bench {
            BenchCommand::Run(args) => bench::run(args),
            BenchCommand::Exchange(args) => bench::exchange(args),
            BenchCommand::Experiment(args) => bench::experiment(args),
        },
        Command::Plot(args) => plot::run(args),
        Command::Scenario(args) => scenario::run(args),
        Command::Clean(args) => clean::run(args),
    }
}
