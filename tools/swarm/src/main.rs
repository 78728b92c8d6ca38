//! `swarm`: the command line of the dynamic-coverage swarm.
//!
//! `swarm run` launches the swarm as processes (a `world`, one `agent` per robot and a
//! referee monitor: [`launch`]), `swarm monitor` attaches to a running one (the `referee`
//! crate),
//! `swarm simulate` runs the same team in one process, `swarm experiment` the Monte-Carlo
//! study of the paper's Section IV, `swarm bench` measures (the map exchange over
//! iceoryx2, Unix sockets and memcpy is the `exchange-bench` crate), `swarm plot` draws the
//! paper's figures, and `swarm scenario` prints or checks scenario files.
//!
//! Every flag is defined once, in [`flags`]; each command is a module of [`cmd`].

use clap::Parser;

mod capacity;
mod cmd;
mod flags;
mod interrupt;
mod launch;
mod out_dir;

/// `println!` that reports a closed stdout as an error instead of panicking.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        writeln!(std::io::stdout(), $($arg)*)?
    };
}

fn main() {
    if let Err(e) = cmd::dispatch(&flags::Cli::parse().command) {
        // A reader that went away (`swarm ... | head`) is no failure of ours.
        let broken_pipe = e
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe);
        if broken_pipe {
            std::process::exit(0);
        }
        eprintln!("swarm: error: {e:#}");
        std::process::exit(1);
    }
}
