//! The workload: a team on the default domain, and the agent every transport runs.

use anyhow::{Result, anyhow, bail};
use coverage::{ActuatorModel, Domain, MapMemory};
use nalgebra::Vector2;
use protocol::delta::{self, Delta, PeerDeltas};
use scenario::Scenario;

/// What is exchanged: a team of `agents` on the default domain at grid `resolution`.
#[derive(Clone, Copy, Debug)]
pub struct Workload {
    pub agents: usize,
    pub resolution: f64,
    pub ticks: u64,
}

impl Workload {
    pub(crate) fn scenario(&self) -> Result<Scenario> {
        let mut s = Scenario::default();
        s.team.robots = self.agents;
        s.team.starts = None;
        s.domain.resolution = self.resolution;
        s.validate().map_err(|e| anyhow!("{e}"))?;
        Ok(s)
    }
}

/// One robot of the benchmark: its memory, and what its peers held at the last tick.
pub struct ExchangeAgent {
    pub(crate) me: usize,
    pub(crate) team: usize,
    pub(crate) domain: Domain,
    pub(crate) actuator: ActuatorModel,
    pub(crate) dt: f64,
    pub(crate) samples: u32,
    pub(crate) memory: MapMemory,
    pub(crate) writer: delta::Writer,
    pub(crate) position: Vector2<f64>,
}

impl ExchangeAgent {
    pub fn new(workload: &Workload, me: usize) -> Result<ExchangeAgent> {
        let s = workload.scenario()?;
        let domain = s.build_domain();
        let params = s.agent_params(me, &domain);
        Ok(ExchangeAgent {
            me,
            team: workload.agents,
            memory: MapMemory::new(&domain, workload.agents, me, params.lack_source),
            domain,
            actuator: params.actuator,
            dt: s.time.dt,
            samples: s.time.coverage_samples,
            writer: delta::Writer::new(workload.agents, me),
            position: Self::path(me, workload.agents, 0),
        })
    }

    /// Where robot `me` is at `tick`: on a circle of its own around the domain's centre,
    /// at unit speed.
    pub(crate) fn path(me: usize, team: usize, tick: u64) -> Vector2<f64> {
        let phase = std::f64::consts::TAU * me as f64 / team as f64;
        let radius = 10.0 + 30.0 * (me % 4) as f64 / 3.0;
        let angle = phase + tick as f64 * 0.2 / radius;
        Vector2::new(50.0 + radius * angle.cos(), 50.0 + radius * angle.sin())
    }

    pub(crate) fn tiles(&self) -> usize {
        self.domain.grid().tile_count()
    }

    /// Covers the way to this tick's position, eq. (1).
    pub fn advance(&mut self, tick: u64) {
        let to = Self::path(self.me, self.team, tick);
        self.memory.integrate_own(
            &self.domain,
            &self.actuator,
            self.position,
            to,
            self.dt,
            self.samples,
            tick,
        );
        self.position = to;
    }

    /// The delta plan of this tick's sample: every peer reads it, and meets every other.
    pub(crate) fn plan(&self, tick: u64) -> Vec<u64> {
        let positions: Vec<_> = (0..self.team)
            .map(|j| Some(Self::path(j, self.team, tick)))
            .collect();
        let meetings = delta::Meetings {
            positions: &positions,
            comm_radius: f64::INFINITY,
            certain: true,
        };
        self.writer.plan(self.memory.maps(), tick, &meetings, false)
    }

    pub(crate) fn maps(&self) -> &[coverage::CoverageMap] {
        self.memory.maps()
    }

    /// The sample planned was written.
    pub(crate) fn published(&mut self) {
        self.writer.published(self.memory.maps());
    }

    /// This tick's sample, as words.
    pub fn sample(&mut self, tick: u64) -> Vec<u32> {
        let from = self.plan(tick);
        let words = delta::payload(self.maps(), &from);
        self.published();
        words
    }

    /// Merges the peers' samples of `tick`; returns the maps brought up to date.
    pub fn take(&mut self, tick: u64, peers: &[(usize, &[u32])]) -> Result<usize> {
        let mut deltas = PeerDeltas::new(self.team);
        for (j, words) in peers {
            let d = Delta::parse(words, self.team, self.tiles(), tick)
                .map_err(|e| anyhow!("agent {j}'s sample of tick {tick}: {e}"))?;
            self.writer.heard(*j, tick, &words[..self.team]);
            deltas.insert(*j, d);
        }
        let met: Vec<usize> = peers.iter().map(|(j, _)| *j).collect();
        let merged = self.memory.take_newest(&deltas, &met);
        self.memory.flush(&self.domain);
        if merged.unreachable > 0 || merged.refused > 0 {
            bail!("agent {}: {merged:?} at tick {tick}", self.me);
        }
        Ok(merged.maps)
    }

    pub fn memory(&self) -> &MapMemory {
        &self.memory
    }
}
