//! Recording a run as a trace (`outcome::Trace`): the maps of the start of a tick, the
//! robots and their actions after they act, as the swarm's referee monitor records them.

use coverage::Action;
use outcome::trace::robot_record;
use outcome::{RecordOptions, Recorder, Trace};

use super::Simulation;

impl Simulation {
    /// Records the maps of the start of this tick, if a recorder wants them.
    pub(super) fn record_maps(&mut self) {
        let Some(recorder) = self.recorder.as_mut() else {
            return;
        };
        if !recorder.wants_maps(self.tick) {
            return;
        }
        // What each robot acts on, everywhere (it is brought up to date where read).
        for a in &mut self.agents {
            a.memory_mut().flush(&self.domain);
        }
        let grid = self.domain.grid();
        let positions: Vec<[f64; 2]> = self
            .agents
            .iter()
            .map(|a| [a.position().x, a.position().y])
            .collect();
        let objectives: Vec<Option<[f64; 2]>> = self
            .agents
            .iter()
            .map(|a| a.objective().map(|o| [o.point.x, o.point.y]))
            .collect();
        let agents = &self.agents;
        let merged = |r: usize| -> Vec<f32> {
            grid.all()
                .cells()
                .map(|(ix, iy)| agents[r].memory().coverage(grid.index(ix, iy)))
                .collect()
        };
        let team = &self.team;
        recorder.maps(
            &self.domain,
            self.tick,
            &|i| team.coverage(i),
            &merged,
            &positions,
            &objectives,
        );
    }

    /// Records the robots and the actions of this tick.
    pub(super) fn record_robots(&mut self, actions: &[Action]) {
        if self.recorder.is_none() {
            return;
        }
        let error = self.team.error(&self.domain);
        let records = self
            .agents
            .iter()
            .zip(actions)
            .zip(&self.alive)
            .map(|((a, action), alive)| {
                let p = [a.position().x, a.position().y];
                let mut r = robot_record(a, p, action);
                if !alive {
                    (r.objective, r.cell) = (None, None);
                }
                r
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
        self.recorder.take().map(|r| r.finish(done))
    }
}
