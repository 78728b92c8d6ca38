//! Recording a run as a trace (`outcome::Trace`): the maps of the start of a tick, the
//! robots and their actions after they act, as the swarm's referee monitor records them.

use coverage::Action;
use outcome::trace::robot_record;
use outcome::{RecordOptions, Recorder, Trace};

use super::Simulation;

impl Simulation {
    /// Records the maps of the start of this tick, if a recorder wants them.
    pub(super) fn record_maps(&mut self) {
        if !self
            .recorder
            .as_ref()
            .is_some_and(|r| r.wants_maps(self.tick))
        {
            return;
        }
        // What each robot acts on, everywhere (it is brought up to date where read).
        for a in &mut self.agents {
            a.memory_mut().flush(&self.domain);
        }
        let positions = self.body_positions();
        let grid = self.domain.grid();
        // A dead robot has no objective, and its memory is not recorded (zeros): the
        // referee of a swarm has neither (its process is gone).
        let objectives: Vec<Option<[f64; 2]>> = self
            .agents
            .iter()
            .zip(&self.alive)
            .map(|(a, alive)| {
                a.objective()
                    .filter(|_| *alive)
                    .map(|o| [o.point.x, o.point.y])
            })
            .collect();
        let (agents, alive) = (&self.agents, &self.alive);
        let merged = |r: usize| -> Vec<f32> {
            grid.all()
                .cells()
                .map(|(ix, iy)| match alive[r] {
                    true => agents[r].memory().coverage(grid.index(ix, iy)),
                    false => 0.0,
                })
                .collect()
        };
        let team = &self.team;
        let Some(recorder) = self.recorder.as_mut() else {
            return;
        };
        recorder.maps(
            &self.domain,
            self.tick,
            &|i| team.coverage(i),
            &merged,
            &positions,
            &objectives,
        );
    }

    /// Where the robots are as a swarm's referee sees them: their bodies in the world (a
    /// dead robot's agent no longer follows its body).
    fn body_positions(&self) -> Vec<[f64; 2]> {
        self.world.positions().iter().map(|p| [p.x, p.y]).collect()
    }

    /// Records the robots and the actions of this tick. A robot that dies at the next tick
    /// is recorded without its action, as a swarm's referee records it: the state that would
    /// carry that action is never published (its process is gone).
    pub(super) fn record_robots(&mut self, actions: &[Action]) {
        if self.recorder.is_none() {
            return;
        }
        let error = self.team.error(&self.domain);
        let positions = self.body_positions();
        let dies_next = |i: usize| {
            self.kills
                .iter()
                .any(|k| k.agent == i && k.tick == self.tick + 1)
        };
        let records = self
            .agents
            .iter()
            .zip(actions)
            .zip(&self.alive)
            .enumerate()
            .map(|(i, ((a, action), alive))| {
                if !alive || dies_next(i) {
                    robot_record(a, positions[i], &Action::still()).without_objective()
                } else {
                    robot_record(a, positions[i], action)
                }
            })
            .collect();
        if let Some(recorder) = self.recorder.as_mut() {
            recorder.robots(self.tick, error, records);
        }
    }

    /// Record a trace of the run (see [`Simulation::take_trace`]).
    pub fn record(mut self, options: RecordOptions) -> Simulation {
        self.recorder = Some(Recorder::new(&self.scenario, self.seed, options));
        self
    }

    /// Record the run with `recorder` (one made for this run's scenario and seed, given a
    /// sink: a live view).
    pub fn record_with(mut self, recorder: Recorder) -> Simulation {
        self.recorder = Some(recorder);
        self
    }

    /// The trace recorded so far, if recording (ends the recording).
    pub fn take_trace(&mut self) -> Option<Trace> {
        let done = self.tally.completed_at();
        self.recorder.take().and_then(|r| r.finish(done))
    }
}
