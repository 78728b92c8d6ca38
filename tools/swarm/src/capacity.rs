//! What a swarm needs of the machine: refused up front when it cannot have it, and watched
//! while it runs so that it is stopped, cleanly and by name, before it takes the machine
//! down.
//!
//! The memory model ([`MemoryModel::of`]) gives what a run's processes hold together at
//! their largest (the sum of their proportional set sizes, shared memory counted once), from
//! the scenario alone: each agent holds its program and ports, a subscription per peer it
//! follows (those within [`Scenario::follow_radius`]), its per-cell state and, by the end,
//! a copy of every robot's map (the paper's sharing rule spreads them all), each map the
//! tiles its robot's actuator swept; each referee follows every robot. It is fitted to, and
//! at or above, the runs measured (docs/processes.md, "Capacity"): peak total 35, 173 and 1,974 MB at
//! 4, 16 and 64 agents of the paper's square, 10.6 GB at the weak-scaled 256; the model
//! gives 52, 228, 2,060 MB and 14.3 GB.

use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use coverage::grid::TILE_CELLS;
use protocol::{StateMemory, Swarm};
use scenario::Scenario;

/// An agent process without peers or maps: its program, libraries and own ports
/// (measured: 3.3 MB private at 4 agents of the paper's square).
const AGENT_BASE_BYTES: f64 = 3.5e6;

/// What following one peer's states costs a process: iceoryx2's port and its share of the
/// peer's sample segment (fitted: 0.57 MB per peer at 64 agents of the paper's square with
/// reserved samples, 0.97 MB with grown ones; the referee of the weak-scaled 256, 1.36 MB
/// per robot with larger maps).
const PER_PEER_BYTES: f64 = 1.0e6;

/// What a referee (`swarm monitor --referee`) pays per robot it follows: more than an
/// agent per peer (it reads every sample whole).
const REFEREE_PER_ROBOT_BYTES: f64 = 1.4e6;

/// The world process and a referee without robots.
const PROCESS_BASE_BYTES: f64 = 8.0e6;

/// Per storage slot of the grid: merged coverage, "covered" flags, free space, hierarchy.
const BYTES_PER_SLOT: f64 = 12.0;

/// A stored tile of a map: its values, its version, its pointer and the allocation.
const BYTES_PER_TILE: f64 = (TILE_CELLS * 4 + 8 + 8 + 16) as f64;

/// How long a run is taken to last, in units of its lower bound `T_LB` (the measured runs
/// of the square took 3.0, 3.5, 4.0 and 4.85 T_LB at 4, 16, 64 and weak 256 agents).
const RUN_OVER_LOWER_BOUND: f64 = 5.0;

/// The share of the memory available at the start that a swarm may use at most, unless
/// `--memory-limit` says otherwise: the rest is left to the machine.
const AVAILABLE_SHARE: f64 = 0.9;

/// What a swarm's processes hold at their largest, in bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryModel {
    /// One agent process.
    pub agent: f64,
    /// One referee (the run has two: the referee and its standby).
    pub referee: f64,
    /// The world.
    pub world: f64,
    /// The peers an agent follows, on average.
    pub peers: f64,
    /// The tiles each map holds by the end.
    pub tiles_per_map: f64,
    pub team: usize,
    pub referees: usize,
}

impl MemoryModel {
    /// The model of a run of `scenario` with `referees` referees.
    pub fn of(scenario: &Scenario, referees: usize) -> MemoryModel {
        let team = scenario.team.robots;
        let grid = scenario.grid();
        let [lx, ly] = scenario.domain.size;
        let peers =
            (team.saturating_sub(1)) as f64 * mean_share_within(scenario.follow_radius(), lx, ly);
        // The tiles one robot's actuator sweeps over the run, at most every tile: its disc,
        // and the swath its path draws (the path as long as the fastest robot goes over the
        // run's length, a multiple of T_LB computed over the whole domain at the highest
        // target: walls and lower targets only shorten it).
        let tile_edge = grid.cell_size().x.max(grid.cell_size().y) * coverage::grid::TILE as f64;
        let range = (0..team)
            .map(|i| coverage::Actuator::range(&scenario.actuator_of(i)))
            .fold(0.0, f64::max);
        let target = scenario
            .coverage
            .target_regions
            .iter()
            .map(|r| r.value)
            .fold(scenario.coverage.target, f64::max);
        let rate: f64 = (0..team)
            .map(|i| coverage::Actuator::disc_rate(&scenario.actuator_of(i)))
            .sum();
        let lower_bound = target * lx * ly / rate.max(f64::MIN_POSITIVE);
        let run = (RUN_OVER_LOWER_BOUND * lower_bound).min(scenario.time.max_time);
        let path = scenario.fastest_speed() * run;
        let swath = (path * (2.0 * range + tile_edge) + (2.0 * range + tile_edge).powi(2))
            / (tile_edge * tile_edge);
        let tiles_per_map = swath.min(grid.tile_count() as f64);
        let slots = grid.storage_len() as f64 * BYTES_PER_SLOT;
        let maps = team as f64 * tiles_per_map * BYTES_PER_TILE;
        MemoryModel {
            agent: AGENT_BASE_BYTES + peers * PER_PEER_BYTES + slots + maps,
            referee: PROCESS_BASE_BYTES + team as f64 * REFEREE_PER_ROBOT_BYTES + slots + maps,
            world: PROCESS_BASE_BYTES + slots,
            peers,
            tiles_per_map,
            team,
            referees,
        }
    }

    /// The whole swarm.
    pub fn total(&self) -> f64 {
        self.team as f64 * self.agent + self.referees as f64 * self.referee + self.world
    }

    /// The figure in words: the total and what makes it.
    pub fn describe(&self) -> String {
        format!(
            "{:.1} GB: {} agents of {:.0} MB (each following {:.0} peers and holding {} maps \
             of about {:.0} tiles by the end), {} referees of {:.0} MB",
            self.total() / 1e9,
            self.team,
            self.agent / 1e6,
            self.peers,
            self.team,
            self.tiles_per_map,
            self.referees,
            self.referee / 1e6
        )
    }
}

/// The mean share of a rectangle `a` x `b` within distance `r` of a point drawn uniformly
/// in it: the disc's expected area inside, `π r² − 4 r³ (a + b) / (3 a b) + r⁴ / (2 a b)`
/// over the area, exact for `r` up to half the shorter side; beyond, the disc's area over
/// the rectangle's (a bound from above), at most 1.
fn mean_share_within(r: f64, a: f64, b: f64) -> f64 {
    let area = a * b;
    let share = if r <= 0.5 * a.min(b) {
        (std::f64::consts::PI * r * r - 4.0 * r.powi(3) * (a + b) / (3.0 * area)
            + r.powi(4) / (2.0 * area))
            / area
    } else {
        std::f64::consts::PI * r * r / area
    };
    share.clamp(0.0, 1.0)
}

/// The memory a swarm may use: `--memory-limit`, or most of what the machine has available
/// now.
pub fn memory_limit(asked: Option<f64>) -> Option<(f64, &'static str)> {
    match asked {
        Some(gb) => Some((gb * 1e9, "--memory-limit")),
        None => meminfo("MemAvailable:").map(|b| {
            (
                b as f64 * AVAILABLE_SHARE,
                "90 % of the memory available at the start",
            )
        }),
    }
}

/// Refuses up front a team this machine cannot start, naming the figure and the limit: the
/// processes the user may run, the files the world may open (measured: about 47 + 5 per
/// agent), the memory the run needs ([`MemoryModel`]) against most of what the machine has
/// available, and the shared memory reserved at the start against `/dev/shm`. A
/// `--memory-limit` below the model is said, not refused: the run is then watched against
/// it ([`MemoryWatch`]).
pub fn check(scenario: &Scenario, memory: StateMemory, limit: Option<f64>) -> Result<()> {
    let team = scenario.team.robots;
    let processes = team as u64 + 3;
    if let Some(n) = rlimit(libc::RLIMIT_NPROC)
        && n < processes + 64
    {
        bail!(
            "a team of {team} needs {processes} processes; this user may run {n} in all \
             (ulimit -u)"
        );
    }
    let files = 64 + 6 * team as u64;
    if let Some(n) = rlimit(libc::RLIMIT_NOFILE)
        && n < files
    {
        bail!(
            "a team of {team} needs about {files} open files in the world process; the limit \
             is {n} (ulimit -n)"
        );
    }
    let model = MemoryModel::of(scenario, 2);
    if let Some((available, what)) = memory_limit(None)
        && model.total() > available
    {
        bail!(
            "a run of {team} agents needs about {} (docs/processes.md, \"Capacity\"); this machine has \
             {:.1} GB of memory for it ({what})",
            model.describe(),
            available / 1e9
        );
    }
    if let Some(gb) = limit
        && model.total() > gb * 1e9
    {
        tracing::warn!(
            "a run of {team} agents needs about {}, more than --memory-limit {gb} GB: \
             it will be stopped if it grows past the limit",
            model.describe()
        );
    }
    let tiles = scenario.grid().tile_count();
    let reserved = Swarm::state_reservation_bytes(team, tiles, memory);
    if let Some(size) = shm_size()
        && reserved > size
    {
        let how = match memory.resolve(team, tiles) {
            StateMemory::Grown => "each agent's state samples have room for a few hundred \
                                   tiles to start with"
                .to_string(),
            _ => format!(
                "each agent's state samples are sized for the whole collection of {team} \
                 maps of {tiles} tiles; `--state-memory grown` sizes them by what is sent"
            ),
        };
        bail!(
            "a team of {team} reserves about {:.1} GB of shared memory ({how}); /dev/shm \
             holds {:.1} GB",
            reserved as f64 / 1e9,
            size as f64 / 1e9
        );
    }
    Ok(())
}

/// Watches a running swarm's memory: the processes' private pages plus the shared memory
/// in use, and what the machine has left.
pub struct MemoryWatch {
    limit: Option<(f64, &'static str)>,
    floor: Option<f64>,
    page: f64,
    next: Instant,
}

/// How often the watch looks (a look reads one small file per process).
const WATCH_EVERY: Duration = Duration::from_millis(250);

/// What the machine keeps for itself whatever the limit: the swarm is stopped once the
/// memory available falls below this share of the total.
const MACHINE_RESERVE: f64 = 0.03;

impl MemoryWatch {
    pub fn new(limit: Option<f64>) -> MemoryWatch {
        MemoryWatch {
            limit: memory_limit(limit),
            floor: meminfo("MemTotal:").map(|t| t as f64 * MACHINE_RESERVE),
            // SAFETY: sysconf only reads a value.
            #[allow(unsafe_code)]
            page: unsafe { libc::sysconf(libc::_SC_PAGESIZE) }.max(4096) as f64,
            next: Instant::now(),
        }
    }

    /// Why the swarm of processes `pids` must stop now, if it must: its memory past the
    /// limit, or the machine's available memory below its reserve. Looks at most every
    /// [`WATCH_EVERY`].
    pub fn over(&mut self, pids: impl Iterator<Item = u32>) -> Option<String> {
        if Instant::now() < self.next {
            return None;
        }
        self.next = Instant::now() + WATCH_EVERY;
        let private: f64 = pids
            .filter_map(|pid| std::fs::read_to_string(format!("/proc/{pid}/statm")).ok())
            .filter_map(|statm| {
                let mut fields = statm.split_whitespace().skip(1);
                let resident: f64 = fields.next()?.parse().ok()?;
                let shared: f64 = fields.next()?.parse().ok()?;
                Some((resident - shared).max(0.0))
            })
            .sum::<f64>()
            * self.page;
        let used = private + shm_used().unwrap_or(0) as f64;
        if let Some((limit, what)) = self.limit
            && used > limit
        {
            return Some(format!(
                "the swarm used {:.2} GB of memory, past the limit of {:.2} GB ({what})",
                used / 1e9,
                limit / 1e9
            ));
        }
        if let (Some(floor), Some(available)) = (self.floor, meminfo("MemAvailable:"))
            && (available as f64) < floor
        {
            return Some(format!(
                "the machine had {:.2} GB of memory left (the swarm used {:.2} GB)",
                available as f64 / 1e9,
                used / 1e9
            ));
        }
        None
    }
}

/// A resource limit of this process, if it has one.
fn rlimit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    let mut l = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit only writes the struct it is given.
    #[allow(unsafe_code)]
    let ok = unsafe { libc::getrlimit(resource, &mut l) } == 0;
    (ok && l.rlim_cur != libc::RLIM_INFINITY).then_some(l.rlim_cur)
}

/// A line of /proc/meminfo, in bytes.
fn meminfo(key: &str) -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// `/dev/shm`'s size and what is in use there, in bytes.
fn shm_stat() -> Option<(u64, u64)> {
    let c = std::ffi::CString::new("/dev/shm").ok()?;
    // SAFETY: statvfs only writes the struct it is given; the path is NUL-terminated.
    #[allow(unsafe_code)]
    unsafe {
        let mut s: libc::statvfs = std::mem::zeroed();
        (libc::statvfs(c.as_ptr(), &mut s) == 0).then(|| {
            let size = s.f_blocks as u64 * s.f_frsize as u64;
            let free = s.f_bfree as u64 * s.f_frsize as u64;
            (size, size.saturating_sub(free))
        })
    }
}

fn shm_size() -> Option<u64> {
    shm_stat().map(|(size, _)| size)
}

fn shm_used() -> Option<u64> {
    shm_stat().map(|(_, used)| used)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The model is at or above every run measured (peak total of the processes'
    /// proportional set sizes; docs/processes.md, "Capacity"), and within twice of it.
    #[test]
    fn the_model_covers_the_runs_measured() {
        let square = |robots: usize| {
            let mut s = Scenario::default();
            s.team.robots = robots;
            s
        };
        let mut weak = square(256);
        weak.domain.size = [800.0, 800.0];
        for (scenario, measured_mb) in [
            (square(4), 35.3),
            (square(16), 173.5),
            (square(64), 1974.1),
            (weak, 10610.9),
        ] {
            let model = MemoryModel::of(&scenario, 2).total() / 1e6;
            assert!(
                model >= measured_mb && model <= 2.0 * measured_mb,
                "{} agents: model {model:.0} MB, measured {measured_mb} MB",
                scenario.team.robots
            );
        }
    }

    /// The run that took a 24 GB machine down (1000 agents of the paper's square) needs far
    /// more than any such machine has.
    #[test]
    fn a_thousand_agents_of_the_square_need_hundreds_of_gigabytes() {
        let mut s = Scenario::default();
        s.team.robots = 1000;
        let model = MemoryModel::of(&s, 2);
        assert!(model.total() > 100e9, "{}", model.describe());
        assert!(model.peers > 300.0);
        assert!(
            check(&s, StateMemory::Auto, None).is_err(),
            "on any machine of today"
        );
    }

    /// The watch measures: this process alone is past a limit of a kilobyte.
    #[test]
    fn the_watch_stops_a_swarm_past_its_limit() {
        let mut watch = MemoryWatch::new(Some(1e-6));
        let why = watch.over(std::iter::once(std::process::id()));
        assert!(
            why.as_ref().is_some_and(|w| w.contains("past the limit")),
            "{why:?}"
        );
        let mut roomy = MemoryWatch::new(Some(1e6));
        assert_eq!(roomy.over(std::iter::once(std::process::id())), None);
    }

    #[test]
    fn the_share_within_a_radius_is_a_share() {
        assert_eq!(mean_share_within(1e6, 100.0, 100.0), 1.0);
        let small = mean_share_within(1.0, 100.0, 100.0);
        assert!((small - std::f64::consts::PI / 1e4).abs() < 1e-5, "{small}");
        let edge = mean_share_within(50.0, 100.0, 100.0);
        assert!(edge > 0.4 && edge < std::f64::consts::PI / 4.0, "{edge}");
    }
}
