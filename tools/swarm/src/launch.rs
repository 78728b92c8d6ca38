//! `swarm run`: launches a whole swarm as processes (one `world`, N `agent`s and the
//! referee `swarm monitor`), waits for all of them, and removes the swarm's namespace.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use protocol::SwarmId;
use scenario::Scenario;

/// A binary of this workspace, next to the running `swarm`.
pub fn sibling_binary(name: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the swarm binary")?;
    let path = exe.with_file_name(name);
    if !path.exists() {
        bail!(
            "{} not found next to {} (build the workspace: cargo build --release)",
            name,
            exe.display()
        );
    }
    Ok(path)
}

/// One child process of the swarm.
struct Member {
    role: String,
    child: Child,
    status: Option<ExitStatus>,
}

/// What the swarm's processes did.
pub struct Outcome {
    /// `(role, exit status)` of every process that did not exit with 0.
    pub failures: Vec<(String, String)>,
    pub interrupted: bool,
}

/// Launches the swarm for `scenario` (written to `dir/scenario.toml` for the children) and
/// waits for every process. The namespace is removed once all have exited.
pub fn launch(
    scenario: &Scenario,
    id: &SwarmId,
    seed: u64,
    realtime: Option<f64>,
    out: &Path,
    monitor_args: &[String],
) -> Result<Outcome> {
    let file = out.join("scenario.toml");
    std::fs::write(&file, scenario.to_toml())
        .with_context(|| format!("writing {}", file.display()))?;
    let file = file.to_string_lossy().to_string();
    let swarm_exe = std::env::current_exe()?;
    let world = sibling_binary("world")?;
    let agent = sibling_binary("agent")?;
    let strategy = scenario.strategy.kind.name();

    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        // A second handler cannot be installed in one process; ignore that case.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }

    let mut members: Vec<Member> = Vec::new();
    let mut spawn = |role: String, cmd: &mut Command| -> Result<()> {
        // Its own process group: a terminal's Ctrl-C reaches the launcher only, which asks
        // the world to end the run, so every process ends in order.
        let child = cmd
            .process_group(0)
            .spawn()
            .with_context(|| format!("starting {role}"))?;
        members.push(Member {
            role,
            child,
            status: None,
        });
        Ok(())
    };
    let seed_s = seed.to_string();
    let mut world_cmd = Command::new(&world);
    world_cmd.args([
        &file,
        "--swarm",
        id.as_str(),
        "--seed",
        &seed_s,
        "--referee",
    ]);
    if let Some(x) = realtime {
        world_cmd.args(["--realtime", &x.to_string()]);
    }
    let started = spawn("world".into(), &mut world_cmd);
    let mut result = started;
    if result.is_ok() {
        result = spawn(
            "monitor".into(),
            Command::new(&swarm_exe)
                .args([
                    "monitor",
                    &file,
                    "--swarm",
                    id.as_str(),
                    "--referee",
                    "--seed",
                    &seed_s,
                    "--out",
                    &out.to_string_lossy(),
                ])
                .args(monitor_args),
        );
    }
    for i in 0..scenario.team.robots {
        if result.is_err() {
            break;
        }
        result = spawn(
            format!("agent {i}"),
            Command::new(&agent).args([
                &file,
                "--swarm",
                id.as_str(),
                "--id",
                &i.to_string(),
                "--strategy",
                strategy,
            ]),
        );
    }
    if result.is_err() {
        for m in &mut members {
            let _ = m.child.kill();
        }
    }

    // Reap every child; after an interrupt, give them a moment, then kill the rest.
    let mut interrupted_at: Option<Instant> = None;
    loop {
        for m in members.iter_mut().filter(|m| m.status.is_none()) {
            if let Ok(Some(status)) = m.child.try_wait() {
                m.status = Some(status);
            }
        }
        if members.iter().all(|m| m.status.is_some()) {
            break;
        }
        if interrupted.load(Ordering::SeqCst) {
            let at = *interrupted_at.get_or_insert_with(|| {
                if let Some(world) = members
                    .iter()
                    .find(|m| m.role == "world" && m.status.is_none())
                {
                    // SAFETY: kill(2) on the pid of a child we have not reaped yet.
                    unsafe { libc::kill(world.child.id() as libc::pid_t, libc::SIGINT) };
                }
                Instant::now()
            });
            if at.elapsed() > Duration::from_secs(5) {
                for m in members.iter_mut().filter(|m| m.status.is_none()) {
                    let _ = m.child.kill();
                }
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    id.remove_leftovers();
    result?;
    let failures = members
        .iter()
        .filter_map(|m| {
            let s = m.status.expect("reaped");
            (!s.success()).then(|| (m.role.clone(), s.to_string()))
        })
        .collect();
    Ok(Outcome {
        failures,
        interrupted: interrupted.load(Ordering::SeqCst),
    })
}
