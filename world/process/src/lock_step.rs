//! The world's run: start-up ([`LockStep::start`]), one tick at a time
//! ([`LockStep::tick`], its phases named functions) and the end ([`LockStep::finish`]).

use std::time::{Duration, Instant};

use coverage::Exchange;
use nalgebra::Vector2;
use protocol::bounds::Pace;
use protocol::messages::FULL_STATES;
use protocol::{SwarmId, phase};
use scenario::Scenario;
use world_physics::{World, WorldConfig};

use crate::args::WorldArgs;
use crate::ports::Ports;
use crate::referees::{self, Referees};
use crate::roll::Roll;
use crate::waiting::{close_phase, wait_until};

/// How long the world waits for the launcher to report a kill it asked for.
const KILL_PATIENCE: Duration = Duration::from_secs(10);

/// A world's run in lock step with its agents and referees.
pub struct LockStep {
    scenario: Scenario,
    world: World,
    roll: Roll,
    referees: Referees,
    kills: Vec<scenario::Death>,
    stats: Option<std::path::PathBuf>,
    deadline: Duration,
    /// The tick being run.
    tick: u64,
    /// Under [`Exchange::NextTick`], the tick whose verdict comes during this one.
    pending_verdict: Option<u64>,
    /// `--realtime`'s pace, from tick 0.
    pace: Pace,
    ports: Ports,
    /// Last: the swarm's files go after the ports, if this is the last process out.
    _cleanup: protocol::LastOneOut,
}

/// Why a run ended without error.
pub type Ending = &'static str;

impl LockStep {
    /// Builds the world of `args`' scenario, opens its ports and waits for every process
    /// (each agent, the referees, the launcher) to say hello; the agents that did not are
    /// dead from the start, a missing referee or launcher is an error.
    pub fn start(args: &WorldArgs) -> Result<LockStep, String> {
        let scenario = Scenario::load(args.scenario.as_deref())?;
        let id = SwarmId::new(&args.swarm)?;
        let starts = scenario
            .start_positions(scenario.team.seed)
            .map_err(|e| e.to_string())?;
        let world = World::new(&WorldConfig::of(&scenario, starts)).map_err(|e| e.to_string())?;
        let team = world.len();
        let tiles = scenario.build_domain().grid().tile_count();
        let cleanup = protocol::LastOneOut(id.clone());
        let ports =
            Ports::open(&id, team, tiles, scenario.team.exchange).map_err(|e| e.to_string())?;
        scenario::faults::check_kills(&args.kills, team)?;
        let mut lock_step = LockStep {
            roll: Roll::new(team, scenario.digest()),
            scenario,
            world,
            referees: Referees {
                referee: args.referee,
                standby: args.standby,
            },
            kills: args.kills.clone(),
            stats: args.stats.clone(),
            deadline: Duration::from_millis(args.deadline_ms),
            tick: 0,
            pending_verdict: None,
            pace: Pace::new(args.realtime),
            ports,
            _cleanup: cleanup,
        };
        lock_step.greet(args.startup_s, args.launcher || !args.kills.is_empty())?;
        lock_step.pace = Pace::new(args.realtime);
        Ok(lock_step)
    }

    /// Start-up: every agent (and the referees, and the launcher if one takes part) says
    /// hello within `startup_s`; the agents that do not are dead.
    fn greet(&mut self, startup_s: u64, launcher: bool) -> Result<(), String> {
        let Referees { referee, standby } = self.referees;
        let until = Instant::now() + Duration::from_secs(startup_s);
        wait_until(&self.ports, &mut self.roll, until, |r| {
            r.hello.iter().all(|h| *h)
                && (!referee || r.referee_pid[0].is_some())
                && (!standby || r.referee_pid[1].is_some())
                && (!launcher || r.launcher_pid.is_some())
        })?;
        let roll = &mut self.roll;
        let team = roll.team();
        roll.alive = (0..team).map(|i| roll.hello[i] && !roll.gone[i]).collect();
        roll.started = true;
        let unheard = roll.hello.iter().filter(|h| !**h).count();
        if launcher && roll.launcher_pid.is_none() {
            return Err(format!(
                "the launcher (swarm run) did not connect within {startup_s} s{}",
                if unheard > 0 {
                    format!(", nor did {unheard} of {team} agents")
                } else {
                    String::new()
                }
            ));
        }
        roll.referee_live = [
            referee && roll.referee_pid[0].is_some(),
            standby && roll.referee_pid[1].is_some(),
        ];
        if (referee && roll.referee_pid[0].is_none()) || (standby && roll.referee_pid[1].is_none())
        {
            return Err(format!(
                "the referee monitor{} did not connect within {startup_s} s{}",
                if standby { " or its standby" } else { "" },
                if self.ports.swarm.termination_requested() {
                    " (terminated by signal)"
                } else {
                    ""
                }
            ));
        }
        let missing: Vec<usize> = (0..team).filter(|i| !roll.alive[*i]).collect();
        if !missing.is_empty() {
            tracing::warn!("agents {missing:?} did not connect; their robots stay still");
        }
        Ok(())
    }

    /// One tick of the lock step, top to bottom: `Ok(None)` when the run goes on to the
    /// next, `Ok(Some(why))` when it ended, an error when it cannot go on.
    pub fn tick(&mut self) -> Result<Option<Ending>, String> {
        let tick = self.tick;
        self.roll.last_tick = tick;
        self.admit_rejoined();
        self.inject_kills()?;
        self.publish_poses()?;
        // At the same tick, every state is out before anybody meets them: a phase of its
        // own. At the next tick an agent meets the states of the last at the poses, and
        // its state of this tick is out once it has commanded.
        if self.exchange() == Exchange::SameTick && !self.collect_states()? {
            return Ok(Some("terminated by signal"));
        }
        if !self.collect_commands()? {
            return Ok(Some("terminated by signal"));
        }
        // The verdict of the last tick, when it was left to come during this one.
        if let Some(last) = self.pending_verdict.take()
            && self.verdict(last)?
        {
            self.tick = last; // this tick's work is dropped: the run ended at the last
            return Ok(Some("coverage complete"));
        }
        if self.verdict_on_this_tick()? {
            return Ok(Some("coverage complete"));
        }
        if tick >= self.scenario.max_ticks() {
            return Ok(Some("time cap reached"));
        }
        if !self.roll.alive.iter().any(|a| *a) {
            return Err("every agent is dead".to_string());
        }
        self.step();
        self.pace.wait_for(self.tick as f64 * self.scenario.time.dt);
        Ok(None)
    }

    fn exchange(&self) -> Exchange {
        self.scenario.team.exchange
    }

    /// Agents started again since the last tick take part from this one.
    fn admit_rejoined(&mut self) {
        for i in 0..self.roll.team() {
            if std::mem::take(&mut self.roll.rejoining[i]) && !self.roll.alive[i] {
                self.roll.alive[i] = true;
                tracing::info!(
                    tick = self.tick,
                    agent = i,
                    "agent {i} rejoined at tick {}",
                    self.tick
                );
            }
        }
    }

    /// Fault injection: the launcher kills the agents planned for this tick, the world
    /// waits until it says so, then goes on without them.
    fn inject_kills(&mut self) -> Result<(), String> {
        let tick = self.tick;
        let due: Vec<usize> = self
            .kills
            .iter()
            .filter(|k| k.tick == tick)
            .map(|k| k.agent)
            .collect();
        for victim in due {
            if !self.roll.alive[victim] {
                continue;
            }
            let kill = (tick, phase::KILL);
            self.ports
                .publish_subject(&self.world, &self.roll, kill, victim as u32, 0)?;
            let until = Instant::now() + KILL_PATIENCE;
            wait_until(&self.ports, &mut self.roll, until, |r| {
                r.killed.contains(&(tick, victim))
            })?;
            if self.roll.killed.contains(&(tick, victim)) {
                self.roll.alive[victim] = false;
                self.roll.rejoining[victim] = false;
                tracing::info!(
                    tick,
                    agent = victim,
                    "agent {victim} killed at tick {tick} (fault injection)"
                );
            }
        }
        let roll = &self.roll;
        if self.kills.iter().any(|k| {
            k.tick == tick && !roll.killed.contains(&(tick, k.agent)) && roll.alive[k.agent]
        }) {
            return Err(format!(
                "the launcher did not carry out the kills of tick {tick}"
            ));
        }
        Ok(())
    }

    /// The poses of this tick, asking for whole collections in its states if a monitor
    /// asked for them by now.
    fn publish_poses(&mut self) -> Result<(), String> {
        let later = self.roll.sync.split_off(&(self.tick + 1));
        let asked = std::mem::replace(&mut self.roll.sync, later);
        let flags = if asked.is_empty() { 0 } else { FULL_STATES };
        let poses = (self.tick, phase::POSES);
        self.ports
            .publish_subject(&self.world, &self.roll, poses, 0, flags)
    }

    /// Same tick only: every live agent's state of this tick, then `STATES`. `false` when
    /// a termination was requested.
    fn collect_states(&mut self) -> Result<bool, String> {
        let tick = self.tick;
        let entered = Instant::now();
        wait_until(&self.ports, &mut self.roll, entered + self.deadline, |r| {
            (0..r.team()).all(|i| !r.alive[i] || r.state_tick[i] == Some(tick))
        })?;
        self.roll.phase_wait[0] += entered.elapsed();
        let missed = |r: &Roll, i: usize| r.state_tick[i] != Some(tick);
        if !close_phase(&self.ports, &mut self.roll, tick, missed, "state") {
            return Ok(false);
        }
        self.ports
            .publish(&self.world, &self.roll, tick, phase::STATES)?;
        Ok(true)
    }

    /// Every live agent's command of this tick (and the verdict due by then). `false` when
    /// a termination was requested.
    fn collect_commands(&mut self) -> Result<bool, String> {
        let (tick, exchange, pending) = (self.tick, self.exchange(), self.pending_verdict);
        let entered = Instant::now();
        wait_until(&self.ports, &mut self.roll, entered + self.deadline, |r| {
            (0..r.team()).all(|i| !r.alive[i] || r.command[i].is_some_and(|c| c.0 == tick))
                && match exchange {
                    Exchange::SameTick => r.verdicts_in(tick),
                    Exchange::NextTick => pending.is_none_or(|v| r.verdicts_in(v)),
                }
        })?;
        self.roll.phase_wait[1] += entered.elapsed();
        let missed = |r: &Roll, i: usize| r.command[i].is_none_or(|c| c.0 != tick);
        Ok(close_phase(
            &self.ports,
            &mut self.roll,
            tick,
            missed,
            "command",
        ))
    }

    /// The referees' verdict on `tick`: whether coverage is complete.
    fn verdict(&mut self, tick: u64) -> Result<bool, String> {
        referees::verdict(&self.ports, &mut self.roll, tick, self.referees)
    }

    /// The verdict on this tick, now; or, at the next tick, left to come during the next
    /// one (the monitor's work beside the agents'), once the referees are told the states
    /// are out. Not left at the first tick (a monitor recording maps asks for whole states
    /// of the next), at the time cap, before kills, nor when no agent is left.
    fn verdict_on_this_tick(&mut self) -> Result<bool, String> {
        let tick = self.tick;
        let next_tick = self.exchange() == Exchange::NextTick;
        let refereed = self.roll.referee_live.iter().any(|l| *l);
        // At the next tick the referees read the states of this tick once every agent has
        // commanded (and so published); the agents ignore this phase.
        if next_tick && refereed {
            self.ports
                .publish(&self.world, &self.roll, tick, phase::STATES)?;
        }
        let pipelined = next_tick
            && tick >= 1
            && tick < self.scenario.max_ticks()
            && self.roll.alive.iter().any(|a| *a)
            && !self.kills.iter().any(|k| k.tick == tick + 1);
        if pipelined && refereed {
            self.pending_verdict = Some(tick);
            return Ok(false);
        }
        self.verdict(tick)
    }

    /// Moves the robots by the live agents' commands of this tick (the dead stand still).
    fn step(&mut self) {
        let (tick, roll) = (self.tick, &self.roll);
        let commands: Vec<Vector2<f64>> = (0..roll.team())
            .map(|i| match roll.command[i] {
                Some((k, v)) if k == tick && roll.alive[i] => v,
                _ => Vector2::zeros(),
            })
            .collect();
        self.world.step(&commands);
        self.tick += 1;
    }

    /// The end, whatever ended the run: `OVER` said to everybody, the lock step's figures
    /// said (and written to `--stats`).
    pub fn finish(self, outcome: Result<Ending, String>) -> Result<(), String> {
        let tick = self.tick;
        let roll = &self.roll;
        let _ = self.ports.publish(&self.world, roll, tick, phase::OVER);
        if roll.dropped > 0 {
            tracing::warn!(
                dropped = roll.dropped,
                "dropped {} invalid reports",
                roll.dropped
            );
        }
        let why = outcome?;
        let per_tick = |d: Duration| d.as_secs_f64() * 1e6 / (tick + 1) as f64;
        let stats = outcome::LockStepStats {
            ticks: tick,
            mean_wait_states_us: per_tick(roll.phase_wait[0]),
            mean_wait_commands_us: per_tick(roll.phase_wait[1]),
            mean_wait_verdicts_us: per_tick(roll.phase_wait[2]),
            longest_wait_ms: roll.longest_wait.0.as_secs_f64() * 1e3,
            longest_wait_tick: roll.longest_wait.1,
        };
        tracing::info!(
            tick,
            "run over at tick {tick}: {why} (mean wait per tick: {:.0} us for states, \
             {:.0} us for commands, {:.0} us for verdicts after them; longest wait of a \
             phase: {:.0} ms, at tick {})",
            stats.mean_wait_states_us,
            stats.mean_wait_commands_us,
            stats.mean_wait_verdicts_us,
            stats.longest_wait_ms,
            stats.longest_wait_tick
        );
        if let Some(path) = &self.stats {
            stats.save(path).map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}
