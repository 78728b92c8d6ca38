//! `swarm clean`: the files of swarms that are gone, listed and removed.

use std::io::Write;
use std::time::Duration;

use anyhow::{Result, bail};
use protocol::SwarmId;
use protocol::namespace::SwarmFiles;

use crate::flags::CleanArgs;
use crate::say;

/// How long a swarm without any node must have been quiet before a sweep of every swarm
/// takes it for dead: a swarm being started writes its folder before its first process
/// has a node.
pub const STARTING_GRACE: Duration = Duration::from_secs(10);

/// Whether a swarm is dead: no live node, and nodes that are all dead or, with none yet,
/// quiet for a while (else it may be starting).
fn dead(s: &SwarmFiles) -> bool {
    !s.live && (s.has_nodes || s.quiet_for.is_none_or(|q| q >= STARTING_GRACE))
}

fn state(s: &SwarmFiles) -> &'static str {
    match (s.live, dead(s)) {
        (true, _) => "live",
        (false, true) => "dead",
        (false, false) => "no process yet: starting?",
    }
}

/// `swarm clean`.
pub fn run(args: &CleanArgs) -> Result<()> {
    let mut swarms = SwarmFiles::on_this_machine();
    if !args.ids.is_empty() {
        let ids: Vec<SwarmId> = args
            .ids
            .iter()
            .map(|i| SwarmId::new(i).map_err(anyhow::Error::msg))
            .collect::<Result<_>>()?;
        if let Some(missing) = ids.iter().find(|i| !swarms.iter().any(|s| &s.id == *i)) {
            bail!("swarm {} has no files on this machine", missing.as_str());
        }
        swarms.retain(|s| ids.contains(&s.id));
    }
    if swarms.is_empty() {
        say!("no swarm has files on this machine");
        return Ok(());
    }
    let (mut removed, mut freed, mut live) = (0usize, 0u64, Vec::new());
    for s in &swarms {
        let what = format!(
            "swarm {} ({}): {} files, {}",
            s.id.as_str(),
            state(s),
            s.files,
            size(s.bytes)
        );
        // Named, a swarm without a live process is removed at once; in a sweep, only once
        // it has been quiet a while.
        let removable = !s.live && (!args.ids.is_empty() || dead(s));
        // Looked at again just before: a swarm that started since the listing is left.
        if args.list || !removable || s.id.in_use() {
            say!("{what}");
            if s.live {
                live.push(s.id.as_str().to_string());
            }
            continue;
        }
        s.id.remove_leftovers();
        match s.id.leftovers().len() {
            0 => say!("{what}: removed"),
            left => say!("{what}: removed, but {left} could not be (whose are they?)"),
        }
        removed += 1;
        freed += s.bytes;
    }
    if args.list {
        return Ok(());
    }
    say!(
        "removed the files of {removed} swarm{} ({})",
        if removed == 1 { "" } else { "s" },
        size(freed)
    );
    if !args.ids.is_empty() && !live.is_empty() {
        bail!(
            "swarm {} is live (a process of it is running): its files are left",
            live.join(", ")
        );
    }
    Ok(())
}

/// Bytes in words.
pub fn size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 => format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64),
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64),
        b => format!("{:.1} KiB", b as f64 / 1024.0),
    }
}

/// What `swarm run` says at its start when dead swarms' files are on this machine.
pub fn warn_of_dead_swarms() {
    let dead: Vec<SwarmFiles> = SwarmFiles::on_this_machine()
        .into_iter()
        .filter(dead)
        .collect();
    if dead.is_empty() {
        return;
    }
    let files: usize = dead.iter().map(|s| s.files).sum();
    let bytes: u64 = dead.iter().map(|s| s.bytes).sum();
    tracing::warn!(
        "{} dead swarm{} left {files} files ({}) in /dev/shm and {}; `swarm clean` \
         removes them",
        dead.len(),
        if dead.len() == 1 { "" } else { "s" },
        size(bytes),
        protocol::namespace::SWARMS_ROOT
    );
}
