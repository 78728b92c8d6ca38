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
    let cli = flags::Cli::parse();
    let log = match logs::init(&who(&cli.command), &cli.log) {
        Ok(log) => log,
        Err(e) => {
            eprintln!("swarm: error: {e}");
            std::process::exit(2);
        }
    };
    if let Err(e) = cmd::dispatch(&cli.command, &log) {
        // A reader that went away (`swarm ... | head`) is no failure of ours.
        let broken_pipe = e
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe);
        if broken_pipe {
            std::process::exit(0);
        }
        tracing::error!("{e:#}");
        std::process::exit(1);
    }
}

/// Who this `swarm` process is in its log lines: a referee of a swarm (`swarm monitor
/// --referee`, as `swarm run` starts them), a monitor, or the command line itself (the
/// launcher of `swarm run` among its commands).
fn who(command: &flags::Command) -> logs::Who {
    match command {
        flags::Command::Monitor(m) => {
            let role = match (m.referee, m.standby) {
                (true, false) => "referee",
                (true, true) => "standby referee",
                (false, _) => "monitor",
            };
            logs::Who::new(role).swarm(&m.swarm)
        }
        _ => logs::Who::new("swarm"),
    }
}
