//! A swarm's own iceoryx2 namespace: a file prefix and a root folder derived from a short
//! swarm id, so that swarms on one machine (parallel tests, several users) never see each
//! other, and so that everything a swarm leaves can be found and removed.

use std::path::PathBuf;

use iceoryx2::prelude::*;

use crate::error::IpcError;
use crate::live_nodes::LiveNodes;

/// Longest swarm id: short enough for every path iceoryx2 builds from it. (iceoryx2's own
/// event concept put sockets at `<root>/<prefix><u128>.event`, within the 108 bytes of a
/// Unix socket path; the swarm's futex events, [`crate::futex_event`], make no socket.)
pub const MAX_ID_LEN: usize = 12;

/// A validated swarm id: 1 to 12 ASCII letters or digits.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SwarmId(String);

impl SwarmId {
    pub fn new(id: &str) -> Result<SwarmId, String> {
        if id.is_empty() || id.len() > MAX_ID_LEN || !id.bytes().all(|b| b.is_ascii_alphanumeric())
        {
            return Err(format!(
                "swarm id {id:?}: must be 1 to {MAX_ID_LEN} ASCII letters or digits"
            ));
        }
        Ok(SwarmId(id.to_string()))
    }

    /// A fresh id for a new swarm: from the process id and the clock.
    pub fn fresh() -> SwarmId {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let mut v = nanos ^ (u64::from(std::process::id()) << 40);
        let mut s = String::new();
        for _ in 0..8 {
            s.push(char::from(
                b"abcdefghijklmnopqrstuvwxyz0123456789"[(v % 36) as usize],
            ));
            v /= 36;
        }
        SwarmId(s)
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The file prefix of every iceoryx2 resource of this swarm (in `/dev/shm` and the root
    /// folder).
    pub fn prefix(&self) -> String {
        format!("sw{}_", self.0)
    }

    /// The swarm's root folder.
    pub fn root(&self) -> PathBuf {
        PathBuf::from(format!("{SWARMS_ROOT}/{}/", self.0))
    }

    /// Creates the swarm's root folder if needed; the error names the folder and the
    /// remedy (iceoryx2 itself says only `InternalError` when it cannot write there).
    pub fn create_root(&self) -> Result<PathBuf, IpcError> {
        let root = self.root();
        std::fs::create_dir_all(&root).map_err(|e| {
            IpcError(format!(
                "cannot create the swarm's folder {} ({e}): /tmp/swarm must be a folder this \
                 user can write (remove or fix it)",
                root.display()
            ))
        })?;
        Ok(root)
    }

    /// The iceoryx2 configuration of this swarm.
    pub fn config(&self) -> Result<Config, IpcError> {
        let mut config = Config::default();
        config.global.prefix = FileName::new(self.prefix().as_bytes())
            .map_err(|e| IpcError(format!("swarm prefix: {e:?}")))?;
        let root = self.root();
        config.global.set_root_path(
            &Path::new(root.to_string_lossy().as_bytes())
                .map_err(|e| IpcError(format!("swarm root: {e:?}")))?,
        );
        // iceoryx2 looks for dead nodes (to reclaim their ports) whenever a service is
        // opened, reading the state of every node on it, whenever a node ends, and whenever
        // a node is made, reading every node of the swarm: with hundreds of processes
        // opening the shared services at the start and ending together at the end, each
        // reads hundreds of nodes, which took both cores for seconds (docs/benchmarks/history.md,
        // "Start-up and shutdown of 256 agents"; at the making of a node, about half a
        // million instructions per node read). The swarm reclaims a dead process's ports
        // where one dies instead: the launcher after it kills or sees a child killed by a
        // signal, the world when it finds an agent's process gone, and a restarted agent
        // (`--rejoin`) before it opens its ports.
        config.global.service.cleanup_dead_nodes_on_open = false;
        config.global.node.cleanup_dead_nodes_on_destruction = false;
        config.global.node.cleanup_dead_nodes_on_creation = false;
        Ok(config)
    }

    /// Every file this swarm has in `/dev/shm` and under its root folder.
    pub fn leftovers(&self) -> Vec<PathBuf> {
        let mut files = self.shm_files();
        fn walk(dir: &std::path::Path, out: &mut Vec<PathBuf>) {
            if let Ok(entries) = std::fs::read_dir(dir) {
                for e in entries.flatten() {
                    let p = e.path();
                    if p.is_dir() {
                        walk(&p, out);
                    } else {
                        out.push(p);
                    }
                }
            }
        }
        walk(&self.root(), &mut files);
        files
    }

    /// The swarm's files in /dev/shm (its shared memory segments), the first part of
    /// [`SwarmId::leftovers`].
    pub fn shm_files(&self) -> Vec<PathBuf> {
        let prefix = self.prefix();
        let Ok(entries) = std::fs::read_dir("/dev/shm") else {
            return Vec::new();
        };
        entries
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
            .map(|e| e.path())
            .collect()
    }

    /// Whether any process of the swarm still has a live node, or may have: a listing that
    /// fails (see [`LiveNodes::of`]) counts as in use, so that nothing of a live swarm is
    /// removed.
    pub fn in_use(&self) -> bool {
        let Ok(config) = self.config() else {
            return false;
        };
        LiveNodes::of(&config).is_none_or(|live| live.names().next().is_some())
    }

    /// How many node folders the swarm has (live nodes, and dead ones not yet cleaned up);
    /// `None` when there is no folder of nodes to read.
    fn node_folders(&self) -> Option<usize> {
        let entries = std::fs::read_dir(self.root().join("nodes")).ok()?;
        Some(
            entries
                .flatten()
                .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
                .count(),
        )
    }

    /// Removes everything the swarm left (call once all its processes have exited).
    pub fn remove_leftovers(&self) {
        for f in self.leftovers() {
            let _ = std::fs::remove_file(f);
        }
        let _ = std::fs::remove_dir_all(self.root());
    }
}

/// The folder under which every swarm has its root ([`SwarmId::root`]).
pub const SWARMS_ROOT: &str = "/tmp/swarm";

/// A swarm whose files are on this machine, as `swarm clean` lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SwarmFiles {
    pub id: SwarmId,
    /// Its files in `/dev/shm` and under its root folder, and their size in bytes.
    pub files: usize,
    pub bytes: u64,
    /// Whether a process of it is alive, or may be (see [`SwarmId::in_use`]).
    pub live: bool,
    /// Whether it has nodes, alive or dead: a swarm with nodes of which none is alive is
    /// dead; one without any may be starting (a swarm writes its folder before its first
    /// process has a node), for which `quiet_for` tells.
    pub has_nodes: bool,
    /// How long ago its root folder, or its folder of nodes, last changed (`None`: no
    /// folder, or it cannot be read).
    pub quiet_for: Option<std::time::Duration>,
}

impl SwarmFiles {
    /// Every swarm with files on this machine, by id: a folder under [`SWARMS_ROOT`] named as
    /// an id, or a file in `/dev/shm` named as iceoryx2 names a swarm's files.
    pub fn on_this_machine() -> Vec<SwarmFiles> {
        let mut ids = std::collections::BTreeSet::new();
        if let Ok(entries) = std::fs::read_dir(SWARMS_ROOT) {
            for e in entries.flatten() {
                if let Some(id) = e.file_name().to_str().and_then(|n| SwarmId::new(n).ok()) {
                    ids.insert(id.0);
                }
            }
        }
        if let Ok(entries) = std::fs::read_dir("/dev/shm") {
            for e in entries.flatten() {
                if let Some(id) = e.file_name().to_str().and_then(swarm_of_shm_file) {
                    ids.insert(id.0);
                }
            }
        }
        ids.into_iter()
            .map(|id| {
                let id = SwarmId(id);
                let files = id.leftovers();
                let bytes = files
                    .iter()
                    .filter_map(|f| std::fs::symlink_metadata(f).ok())
                    .map(|m| m.len())
                    .sum();
                let changed = |p: PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
                let last = [changed(id.root()), changed(id.root().join("nodes"))]
                    .into_iter()
                    .flatten()
                    .max();
                SwarmFiles {
                    files: files.len(),
                    bytes,
                    live: id.in_use(),
                    has_nodes: id.node_folders().is_some_and(|n| n > 0),
                    quiet_for: last.map(|t| t.elapsed().unwrap_or_default()),
                    id,
                }
            })
            .collect()
    }
}

/// The swarm a file of `/dev/shm` belongs to, from its name: the swarm's prefix
/// (`sw<id>_`) followed by iceoryx2's own form of name (a hash, then the resource's
/// name), so that a file of another program named `sw..._...` is not taken for one.
fn swarm_of_shm_file(name: &str) -> Option<SwarmId> {
    let rest = name.strip_prefix("sw")?;
    let (id, tail) = rest.split_once('_')?;
    let id = SwarmId::new(id).ok()?;
    // iceoryx2 names a file `<prefix><40 hex digits of a hash>_<...>`.
    let iceoryx_like = tail.len() > 41
        && tail.as_bytes()[..40].iter().all(u8::is_ascii_hexdigit)
        && tail.as_bytes()[40] == b'_';
    iceoryx_like.then_some(id)
}

/// Removes a swarm's leftovers when dropped, if no live process of the swarm remains: the
/// last process to leave cleans up. Declare it before the ports so that it drops after them.
pub struct LastOneOut(pub SwarmId);

/// How many node folders may be left for [`LastOneOut`] to look at their nodes' states
/// (a listing reads every node's details and monitor).
const FEW_NODES: usize = 8;

impl Drop for LastOneOut {
    fn drop(&mut self) {
        // Processes of a swarm often end together: each looks for up to half a second, so
        // the last to go sees the others gone. While many nodes are left it only counts
        // their folders (each process removes its own as it ends): 256 agents ending
        // together, each listing every node 50 times, took seconds of both cores. A node
        // of a process killed before it could remove it stays a folder, so the last look
        // lists whatever is left. No folder to count (another process removed it all, or
        // it cannot be read) leaves the answer to the listing.
        const LOOKS: usize = 50;
        for look in 0..LOOKS {
            let left = self.0.node_folders();
            if (left.is_none_or(|n| n <= FEW_NODES) || look + 1 == LOOKS) && !self.0.in_use() {
                self.0.remove_leftovers();
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_short_and_plain() {
        assert!(SwarmId::new("abc123").is_ok());
        assert!(SwarmId::new("").is_err());
        assert!(SwarmId::new("a/b").is_err());
        assert!(SwarmId::new("waytoolongforasocket").is_err());
        let a = SwarmId::fresh();
        assert!(SwarmId::new(a.as_str()).is_ok());
        assert!(a.config().is_ok());
    }

    #[test]
    fn only_iceoryx_names_with_a_swarm_prefix_are_a_swarms_files() {
        let hash = "0354a209029e7d094a819e2d4030ea331e6caaf0";
        let ours = format!("swx3urak70_{hash}_158456485998666529904586129793.data");
        assert_eq!(
            swarm_of_shm_file(&ours),
            Some(SwarmId::new("x3urak70").unwrap())
        );
        // Another program's files: no hash, another prefix, an id no swarm could have.
        assert_eq!(swarm_of_shm_file("swap_file.data"), None);
        assert_eq!(swarm_of_shm_file(&format!("xx{}", &ours[2..])), None);
        assert_eq!(
            swarm_of_shm_file(&format!("swtoolongforaswarmid_{hash}_1.data")),
            None
        );
        assert_eq!(
            swarm_of_shm_file(&format!("swab_{}_1.data", &hash[..39])),
            None
        );
    }
}
