//! Following the world's clock: the loop every process but the world runs (an agent, a
//! referee, a monitor), written once. [`ClockFollower::next`] says hello until the world
//! answers, waits for the clock's wake-ups, and hands out each clock sample of this
//! process's run once checked (its form, its scenario, its team, this process's standing
//! in it: [`Admission`]); a sample that fails is dropped and counted. Between samples it
//! watches the world: silent for a while, the world's process is looked for, and its end
//! (or its absence) is what the follower hands out instead.

use std::time::{Duration, Instant};

use crate::messages::{
    Admission, ClockHeader, Phase, RobotPose, Standing, check_clock, check_clock_form,
    scenario_standing,
};
use crate::services::{ClockSample, ClockSubscriber, Hello, IpcListener};
use crate::{NodeWatch, Swarm, SwarmId};

/// What a process is to the run it follows, from one clock sample of its run: its part
/// taken, not named yet, or refused (a follower that takes no part is always taken).
pub type StandingOf = Box<dyn Fn(&ClockHeader, &[RobotPose], Phase) -> Standing>;

/// What [`ClockFollower::next`] hands out.
pub enum Followed {
    /// A clock sample of this process's run, checked whole, and its phase.
    Clock(Phase, ClockSample),
    /// The world's process ended after this process saw its run's clock.
    WorldGone,
    /// The world's process was seen, and ended before any clock of its run reached this
    /// process (a world waits a while for its launcher, agents and referees, then ends).
    WorldEndedBeforeStart,
    /// No world process appeared within the follower's `world_wait`.
    NoWorld,
    /// This process was asked to end (a signal: its launcher died, or a user's).
    Terminated,
}

/// How long to wait, and for what.
#[derive(Clone, Copy, Debug)]
pub struct Patience {
    /// How long the world may be silent before its process is looked for.
    pub silence: Duration,
    /// How long a world not seen yet (still starting) may take to appear.
    pub world_wait: Duration,
    /// The longest wait for a wake-up once the world has answered.
    pub wake_wait: Duration,
}

/// A process's follower of its swarm's clock (see the module's doc).
pub struct ClockFollower {
    clock: ClockSubscriber,
    listener: IpcListener,
    team: usize,
    digest: u64,
    swarm: SwarmId,
    standing_of: StandingOf,
    patience: Patience,
    admission: Admission,
    hello: Hello,
    /// A clock of the run has named this process in its part: no more hellos.
    answered: bool,
    /// A clock of the run has been taken.
    seen: bool,
    /// Draining the clock after a wake-up.
    draining: bool,
    /// Whether anything was received in this drain.
    any: bool,
    joined: Instant,
    heard: Instant,
    world: NodeWatch,
    dropped: u64,
}

impl ClockFollower {
    /// A follower of `swarm`'s clock, woken on `listener` (the agents' wake-ups or the
    /// monitors'), for a process of a team of `team` that loaded a scenario of `digest`.
    pub fn new(
        (clock, listener): (ClockSubscriber, IpcListener),
        (team, digest, swarm): (usize, u64, &SwarmId),
        standing_of: StandingOf,
        patience: Patience,
    ) -> ClockFollower {
        ClockFollower {
            clock,
            listener,
            team,
            digest,
            swarm: swarm.clone(),
            standing_of,
            patience,
            admission: Admission::default(),
            hello: Hello::default(),
            answered: false,
            seen: false,
            draining: false,
            any: false,
            joined: Instant::now(),
            heard: Instant::now(),
            world: NodeWatch::new("world"),
            dropped: 0,
        }
    }

    /// Clock samples dropped: malformed, of another run, or not naming this process.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Whether a clock of this process's run has been taken.
    pub fn seen(&self) -> bool {
        self.seen
    }

    /// The next thing to act on. `say_hello` is called, until a clock names this process,
    /// at [`Hello`]'s pace (a report sent before the world subscribed is lost; `None`: this
    /// process says no hello). An error: this process is refused by its run.
    pub fn next(
        &mut self,
        swarm: &Swarm,
        say_hello: Option<&dyn Fn() -> Result<(), String>>,
    ) -> Result<Followed, String> {
        loop {
            if self.draining {
                let received = self
                    .clock
                    .receive()
                    .map_err(|e| format!("reading the clock: {e:?}"))?;
                if let Some(sample) = received {
                    self.any = true;
                    if let Some(phase) = self.take(&sample)? {
                        return Ok(Followed::Clock(phase, sample));
                    }
                    continue;
                }
                self.draining = false;
                if let Some(ended) = self.after_drain(swarm) {
                    return Ok(ended);
                }
            }
            if let Some(hello) = say_hello
                && !self.answered
                && self.hello.due()
            {
                hello()?;
            }
            let wait = Hello::wait(
                self.answered || say_hello.is_none(),
                self.patience.wake_wait,
            );
            swarm
                .wait(&self.listener, wait)
                .map_err(|e| e.to_string())?;
            self.draining = true;
            self.any = false;
        }
    }

    /// A sample's phase if this process acts on it, `None` if it is dropped.
    fn take(&mut self, sample: &ClockSample) -> Result<Option<Phase>, String> {
        let header = sample.user_header();
        // Another scenario's clock has a shape of its own: looked at before the team's.
        let Ok(phase) = check_clock_form(header, sample.payload()) else {
            self.dropped += 1;
            return Ok(None);
        };
        if let Some(refused) = scenario_standing(header, self.digest, self.swarm.as_str()) {
            self.admission.note_phase(refused, phase)?;
            self.dropped += 1;
            return Ok(None);
        }
        if check_clock(header, sample.payload(), self.team).is_err() {
            self.dropped += 1;
            return Ok(None);
        }
        let standing = (self.standing_of)(header, sample.payload(), phase);
        let named = standing == Standing::Taken;
        if !self.admission.note_phase(standing, phase)? {
            self.dropped += 1;
            return Ok(None);
        }
        self.answered |= named;
        self.seen = true;
        Ok(Some(phase))
    }

    /// After a drain: the world's silence looked into, and a termination request.
    fn after_drain(&mut self, swarm: &Swarm) -> Option<Followed> {
        if self.any {
            self.heard = Instant::now();
        } else if self.heard.elapsed() > self.patience.silence {
            self.heard = Instant::now();
            if self.world.gone(swarm) {
                if self.seen {
                    return Some(Followed::WorldGone);
                }
                if self.world.watching() {
                    return Some(Followed::WorldEndedBeforeStart);
                }
                if self.joined.elapsed() >= self.patience.world_wait {
                    return Some(Followed::NoWorld);
                }
            }
        }
        swarm
            .termination_requested()
            .then_some(Followed::Terminated)
    }
}
