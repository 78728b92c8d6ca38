//! Every iceoryx2 service of a swarm, defined once, with QoS sized from the team: every
//! process opens its ports through [`Swarm`], so every opener asks for the same QoS.

use crate::SwarmService;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::delta::TILE_WORDS;
pub use crate::error::IpcError;
use crate::messages::{ClockHeader, Report, RobotPose, StateHeader};
use crate::namespace::SwarmId;

pub type ClockPublisher = Publisher<SwarmService, [RobotPose], ClockHeader>;
pub type ClockSubscriber = Subscriber<SwarmService, [RobotPose], ClockHeader>;
pub type ClockSample = iceoryx2::sample::Sample<SwarmService, [RobotPose], ClockHeader>;
pub type ReportPublisher = Publisher<SwarmService, Report, ()>;
pub type ReportSubscriber = Subscriber<SwarmService, Report, ()>;
pub type StatePublisher = Publisher<SwarmService, [u32], StateHeader>;
pub type StateSubscriber = Subscriber<SwarmService, [u32], StateHeader>;
pub type StateSample = iceoryx2::sample::Sample<SwarmService, [u32], StateHeader>;
/// A loaned state sample, before its payload is written.
pub type StateSampleUninit = iceoryx2::sample_mut_uninit::SampleMutUninit<
    SwarmService,
    [std::mem::MaybeUninit<u32>],
    StateHeader,
>;
pub type IpcNotifier = Notifier<SwarmService>;
pub type IpcListener = Listener<SwarmService>;

/// Processes other than the agents that may attach at once: world, referee monitor, extra
/// monitors, launchers.
const EXTRA_PROCESSES: usize = 8;

/// Ports for the world's side of its event services: the world, and room for one that
/// tries to start beside it (it is refused by name, not by a full service).
const WORLDS: usize = 2;

/// How often a process repeats its hello to the world until the world answers (a
/// report sent before the world subscribed is lost), and how long it waits for a word
/// from the world meanwhile. Short: start-up waits on it.
pub const HELLO_EVERY: std::time::Duration = std::time::Duration::from_millis(10);

/// A process's hello to the world, said again every [`HELLO_EVERY`] until the world
/// answers: for a monitor or launcher its first clock sample, for an agent a clock whose
/// poses carry this process's pid as its robot's (`RobotPose::pid`).
#[derive(Debug, Default)]
pub struct Hello {
    said: Option<std::time::Instant>,
}

impl Hello {
    /// Whether to say hello now (it then counts as said).
    pub fn due(&mut self) -> bool {
        let due = self.said.is_none_or(|t| t.elapsed() > HELLO_EVERY);
        if due {
            self.said = Some(std::time::Instant::now());
        }
        due
    }

    /// How long to wait for a word from the world: [`HELLO_EVERY`] until it answered (so
    /// that hellos go out on time), `then` after.
    pub fn wait(answered: bool, then: std::time::Duration) -> std::time::Duration {
        if answered { then } else { HELLO_EVERY }
    }
}

fn ipc_err(what: &str) -> impl FnOnce(&dyn std::fmt::Debug) -> IpcError + '_ {
    move |e| IpcError(format!("{what}: {e:?}"))
}

macro_rules! try_ipc {
    ($e:expr, $what:expr) => {
        $e.map_err(|e| ipc_err($what)(&e))?
    };
}

/// State samples in an agent's pool: in lock step at most the sample of this tick and of
/// the last are alive, with room for readers that hold them a little longer.
pub const STATE_POOL: usize = 6;

/// Reservations of state samples up to this many bytes in all are made up front by
/// [`StateMemory::Auto`]; larger ones grow with what is sent.
pub const RESERVE_LIMIT: u64 = 2 << 30;

/// Tiles a grown state sample has room for at first (with the labels and every map's
/// two words): a robot's own changes of a tick and a few relayed ones.
pub const GROWN_INITIAL_TILES: usize = 256;

/// Where an agent's state samples get their shared memory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StateMemory {
    /// `reserved` while the swarm's whole reservation stays within [`RESERVE_LIMIT`]
    /// (64 agents of the paper's square: 1.1 GB), else `grown`.
    #[default]
    Auto,
    /// Every sample of an agent's pool sized for the longest delta (every tile of every
    /// map), up front: nothing to map later, but the reservation grows as the team squared
    /// times the map.
    Reserved,
    /// Samples start with room for [`GROWN_INITIAL_TILES`] tiles and grow (iceoryx2's
    /// power-of-two reallocation) when a delta is longer: the reservation follows what is
    /// sent; a reader maps a publisher's new segment when it first meets it.
    Grown,
}

impl StateMemory {
    pub const NAMES: [&'static str; 3] = ["auto", "reserved", "grown"];

    pub fn name(self) -> &'static str {
        match self {
            StateMemory::Auto => "auto",
            StateMemory::Reserved => "reserved",
            StateMemory::Grown => "grown",
        }
    }

    /// `Reserved` or `Grown`: what `self` means for a team of `team` with `tiles` tiles
    /// per map.
    pub fn resolve(self, team: usize, tiles: usize) -> StateMemory {
        match self {
            StateMemory::Auto
                if Swarm::state_reservation_bytes(team, tiles, StateMemory::Reserved)
                    <= RESERVE_LIMIT =>
            {
                StateMemory::Reserved
            }
            StateMemory::Auto => StateMemory::Grown,
            chosen => chosen,
        }
    }
}

impl std::str::FromStr for StateMemory {
    type Err = String;

    fn from_str(s: &str) -> Result<StateMemory, String> {
        match s {
            "auto" => Ok(StateMemory::Auto),
            "reserved" => Ok(StateMemory::Reserved),
            "grown" => Ok(StateMemory::Grown),
            other => Err(format!(
                "unknown state memory {other:?}: one of {}",
                StateMemory::NAMES.join(", ")
            )),
        }
    }
}

impl std::fmt::Display for StateMemory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One process's connection to a swarm: its node, and builders for every port.
pub struct Swarm {
    node: Node<SwarmService>,
    team: usize,
    tiles: usize,
    /// iceoryx2 reports a signal once; it is remembered here.
    terminated: std::cell::Cell<bool>,
}

impl Swarm {
    /// Joins swarm `id` as node `name`, for a team of `team` robots whose maps have
    /// `tiles` tiles.
    pub fn join(id: &SwarmId, name: &str, team: usize, tiles: usize) -> Result<Swarm, IpcError> {
        // iceoryx2 warns about routine events of a swarm (nodes that look dead to each
        // other while starting); IOX2_LOG_LEVEL turns them back on.
        set_log_level_from_env_or(LogLevel::Error);
        let node_name = try_ipc!(NodeName::new(name), "node name");
        // iceoryx2 says only `InternalError` when it cannot write its files: look first.
        let root = id.create_root()?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&id.config()?)
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<SwarmService>()
            .map_err(|e| {
                // Nothing of a swarm that could not start stays behind.
                if !id.in_use() {
                    id.remove_leftovers();
                }
                IpcError(format!(
                    "creating the node {name} of swarm {} ({e:?}): its files go to {} and \
                     /dev/shm/{}*, which must be writable; files left by a crashed swarm of \
                     that id can be removed",
                    id.as_str(),
                    root.display(),
                    id.prefix()
                ))
            })?;
        Ok(Swarm {
            node,
            team,
            tiles,
            terminated: std::cell::Cell::new(false),
        })
    }

    pub fn node(&self) -> &Node<SwarmService> {
        &self.node
    }

    /// Whether SIGINT or SIGTERM was received (at any time so far).
    pub fn termination_requested(&self) -> bool {
        // Only SIGINT / SIGTERM count: another signal merely interrupts the zero sleep.
        if !self.terminated.get()
            && matches!(
                self.node.wait(std::time::Duration::ZERO),
                Err(iceoryx2::node::NodeWaitFailure::TerminationRequest)
            )
        {
            self.terminated.set(true);
        }
        self.terminated.get()
    }

    fn processes(&self) -> usize {
        self.team + EXTRA_PROCESSES
    }

    fn name(&self, service: &str) -> Result<ServiceName, IpcError> {
        Ok(try_ipc!(ServiceName::new(service), "service name"))
    }

    fn clock(
        &self,
    ) -> Result<
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<
            SwarmService,
            [RobotPose],
            ClockHeader,
        >,
        IpcError,
    > {
        Ok(try_ipc!(
            self.node
                .service_builder(&self.name("swarm/clock")?)
                .publish_subscribe::<[RobotPose]>()
                .user_header::<ClockHeader>()
                .max_publishers(2)
                .max_subscribers(self.processes())
                .max_nodes(self.processes() + 1)
                .history_size(1)
                .subscriber_max_buffer_size(4)
                .subscriber_max_borrowed_samples(2)
                .enable_safe_overflow(true)
                .open_or_create(),
            "opening the clock service"
        ))
    }

    /// The world's clock: poses and phase of every tick.
    pub fn clock_publisher(&self) -> Result<ClockPublisher, IpcError> {
        Ok(try_ipc!(
            self.clock()?
                .publisher_builder()
                .initial_max_slice_len(self.team)
                .override_sample_preallocation(|_| 16)
                .create(),
            "creating the clock publisher"
        ))
    }

    pub fn clock_subscriber(&self) -> Result<ClockSubscriber, IpcError> {
        Ok(try_ipc!(
            self.clock()?.subscriber_builder().create(),
            "creating the clock subscriber"
        ))
    }

    fn reports(
        &self,
    ) -> Result<
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<SwarmService, Report, ()>,
        IpcError,
    > {
        Ok(try_ipc!(
            self.node
                .service_builder(&self.name("swarm/report")?)
                .publish_subscribe::<Report>()
                .max_publishers(self.processes())
                .max_subscribers(2)
                .max_nodes(self.processes() + 1)
                .history_size(0)
                .subscriber_max_buffer_size(8)
                .subscriber_max_borrowed_samples(2)
                .enable_safe_overflow(true)
                .open_or_create(),
            "opening the report service"
        ))
    }

    /// Agents' and the monitor's reports to the world.
    pub fn report_publisher(&self) -> Result<ReportPublisher, IpcError> {
        Ok(try_ipc!(
            self.reports()?.publisher_builder().create(),
            "creating the report publisher"
        ))
    }

    pub fn report_subscriber(&self) -> Result<ReportSubscriber, IpcError> {
        Ok(try_ipc!(
            self.reports()?.subscriber_builder().create(),
            "creating the report subscriber"
        ))
    }

    /// Robot `owner`'s state service: every robot publishes on its own, so that a reader
    /// subscribes to (and drains) only the peers it follows ([`StateInbox`]). With one
    /// service for all, every reader was connected to every writer: N^2 deliveries a tick,
    /// and with grown samples about 290 KB of an iceoryx2 segment view per connection (256
    /// agents: 75 MB per agent before any map).
    fn states(
        &self,
        owner: usize,
    ) -> Result<
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<
            SwarmService,
            [u32],
            StateHeader,
        >,
        IpcError,
    > {
        Ok(try_ipc!(
            self.node
                .service_builder(&self.name(&format!("swarm/state/{owner}"))?)
                .publish_subscribe::<[u32]>()
                .user_header::<StateHeader>()
                // The owner, a restarted owner while the killed one's port lingers, and
                // others (a rogue process in the fault tests).
                .max_publishers(1 + EXTRA_PROCESSES)
                .max_subscribers(self.processes())
                .max_nodes(self.processes() + 1)
                .history_size(0)
                // Room for the sample of this tick and of the last: at the next tick
                // (`team.exchange = "next_tick"`) a peer may publish its sample of this
                // tick before this reader has read that of the last.
                .subscriber_max_buffer_size(2)
                // A reader holds a peer's sample of this tick until its meeting has read
                // it; at the next tick one more, early, for the next meeting, and while it
                // sorts them one more it receives (with a rogue publisher on the service
                // the buffer may hold two besides the early one).
                .subscriber_max_borrowed_samples(3)
                .enable_safe_overflow(true)
                .open_or_create(),
            "opening a state service"
        ))
    }

    /// The shared memory a swarm of `team` agents with `tiles` tiles per map reserves for
    /// state samples at the start: every agent's pool of [`STATE_POOL`] samples, each
    /// sized for the longest delta (`memory` reserved) or for [`GROWN_INITIAL_TILES`]
    /// tiles (grown; more as deltas need).
    pub fn state_reservation_bytes(team: usize, tiles: usize, memory: StateMemory) -> u64 {
        (team * STATE_POOL * 4 * Swarm::initial_state_words(team, tiles, memory)) as u64
    }

    /// The payload, in words, an agent's state samples have room for at the start.
    fn initial_state_words(team: usize, tiles: usize, memory: StateMemory) -> usize {
        let longest = crate::delta::max_words(team, tiles);
        match memory.resolve(team, tiles) {
            StateMemory::Grown => longest.min(team * 3 + GROWN_INITIAL_TILES * TILE_WORDS),
            _ => longest,
        }
    }

    /// The longest payload of a state sample, in words: a delta with every tile of every map
    /// (see [`crate::delta::max_words`]).
    pub fn max_state_words(&self) -> usize {
        crate::delta::max_words(self.team, self.tiles)
    }

    /// An agent's state: position, objective cell and its collection of maps as a delta.
    /// In lock step at most the sample of this tick and of the last are alive, so the pool
    /// is a few samples, not the worst case iceoryx2 would preallocate for every
    /// subscriber. Each slot is sized as `memory` says (the longest delta, or room to
    /// grow from); shared memory is touched (and becomes resident) only as far as a sample
    /// is written.
    pub fn state_publisher(
        &self,
        owner: usize,
        memory: StateMemory,
    ) -> Result<StatePublisher, IpcError> {
        let words = Swarm::initial_state_words(self.team, self.tiles, memory);
        let states = self.states(owner)?;
        let builder = states
            .publisher_builder()
            .initial_max_slice_len(words)
            .override_sample_preallocation(|_| STATE_POOL);
        let builder = match memory.resolve(self.team, self.tiles) {
            StateMemory::Grown => builder.allocation_strategy(AllocationStrategy::PowerOfTwo),
            _ => builder,
        };
        Ok(try_ipc!(builder.create(), "creating the state publisher"))
    }

    /// Robot `owner`'s [`StateOutbox`]: its state publisher (see
    /// [`Swarm::state_publisher`]), made again smaller when what it sends shrinks.
    pub fn state_outbox(&self, owner: usize, memory: StateMemory) -> Result<StateOutbox, IpcError> {
        let memory = memory.resolve(self.team, self.tiles);
        let initial = Swarm::initial_state_words(self.team, self.tiles, memory);
        Ok(StateOutbox {
            owner,
            memory,
            initial,
            publisher: self.state_publisher(owner, memory)?,
            longest: initial,
            recent: std::collections::VecDeque::with_capacity(SHRINK_WINDOW),
            remade: 0,
        })
    }

    /// A subscriber to robot `owner`'s states (see [`StateInbox`]).
    pub fn state_subscriber(&self, owner: usize) -> Result<StateSubscriber, IpcError> {
        Ok(try_ipc!(
            self.states(owner)?.subscriber_builder().create(),
            "creating a state subscriber"
        ))
    }

    /// An event service with room for `notifiers` and `listeners` ports. Only the world (or
    /// a coordinator in its place) listens to `swarm/to-world` and notifies on
    /// `swarm/from-world`: a notify visits every listener slot of its service, so room for
    /// the whole team on the one side made each of an agent's notifies O(team).
    fn event(
        &self,
        name: &str,
        notifiers: usize,
        listeners: usize,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<SwarmService>, IpcError> {
        Ok(try_ipc!(
            self.node
                .service_builder(&self.name(name)?)
                .event()
                .max_notifiers(notifiers)
                .max_listeners(listeners)
                .max_nodes(self.processes() + 1)
                .open_or_create(),
            "opening an event service"
        ))
    }

    /// Wakes the world (agents and monitor notify after a report).
    pub fn to_world_notifier(&self) -> Result<IpcNotifier, IpcError> {
        Ok(try_ipc!(
            self.event("swarm/to-world", self.processes(), WORLDS)?
                .notifier_builder()
                .create(),
            "creating a notifier"
        ))
    }

    pub fn to_world_listener(&self) -> Result<IpcListener, IpcError> {
        Ok(try_ipc!(
            self.event("swarm/to-world", self.processes(), WORLDS)?
                .listener_builder()
                .create(),
            "creating a listener"
        ))
    }

    /// Wakes agents and monitors (the world notifies after each clock sample).
    pub fn from_world_notifier(&self) -> Result<IpcNotifier, IpcError> {
        Ok(try_ipc!(
            self.event("swarm/from-world", WORLDS, self.processes())?
                .notifier_builder()
                .create(),
            "creating a notifier"
        ))
    }

    pub fn from_world_listener(&self) -> Result<IpcListener, IpcError> {
        Ok(try_ipc!(
            self.event("swarm/from-world", WORLDS, self.processes())?
                .listener_builder()
                .create(),
            "creating a listener"
        ))
    }

    /// Wakes the monitors (the world notifies after each clock sample). They have an event
    /// of their own so that a phase only they read (`STATES` when the agents meet the
    /// states at the next tick) does not wake every agent.
    pub fn to_monitors_notifier(&self) -> Result<IpcNotifier, IpcError> {
        Ok(try_ipc!(
            self.event("swarm/to-monitors", WORLDS, EXTRA_PROCESSES)?
                .notifier_builder()
                .create(),
            "creating a notifier"
        ))
    }

    pub fn to_monitors_listener(&self) -> Result<IpcListener, IpcError> {
        Ok(try_ipc!(
            self.event("swarm/to-monitors", WORLDS, EXTRA_PROCESSES)?
                .listener_builder()
                .create(),
            "creating a listener"
        ))
    }

    /// Waits up to `timeout` for an event on `listener` (draining it). A signal that
    /// interrupts the wait is no error: it is latched for [`Swarm::termination_requested`].
    pub fn wait(
        &self,
        listener: &IpcListener,
        timeout: std::time::Duration,
    ) -> Result<(), IpcError> {
        match listener.timed_wait(|_| {}, timeout) {
            Ok(_) => Ok(()),
            Err(_) if self.termination_requested() => Ok(()),
            // Another signal (a SIGCONT after a SIGSTOP, say) only cut the wait short:
            // callers wait in loops that look again.
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(()),
            Err(e) => Err(IpcError(format!("waiting for an event: {e:?}"))),
        }
    }

    /// Whether the node named `name` is surely gone: a complete listing of the swarm's
    /// nodes has no live one of that name (a listing that fails says nothing). Each call
    /// reads every node of the swarm: a check repeated in a loop wants a
    /// [`crate::NodeWatch`].
    pub fn node_gone(&self, name: &str) -> bool {
        crate::live_nodes::LiveNodes::of(self.node().config())
            .is_some_and(|live| live.process_of(name).is_none())
    }
}

/// An agent's state publisher, whose shared memory follows what it sends. A grown
/// publisher's samples keep the size of the longest delta it ever sent (iceoryx2 grows a
/// data segment, it never shrinks one), and one long delta (a first meeting late in a run
/// carries every map the reader lacks) would hold [`STATE_POOL`] samples of its size for
/// the rest of the run. So when the samples are more than [`SHRINK_RATIO`] times as long as
/// every delta of the last [`SHRINK_WINDOW`] ticks, the publisher is made again at its
/// initial size before the next loan (and grows again on demand). The samples readers
/// hold or have not read yet stay valid: iceoryx2 delivers a departed publisher's samples
/// and keeps its segment mapped in a reader until they are released.
pub struct StateOutbox {
    owner: usize,
    memory: StateMemory,
    /// The initial payload, in words, of the publisher's samples.
    initial: usize,
    publisher: StatePublisher,
    /// The longest payload loaned since the publisher was made (at least `initial`).
    longest: usize,
    /// The payloads of the last [`SHRINK_WINDOW`] loans.
    recent: std::collections::VecDeque<usize>,
    remade: u64,
}

/// See [`StateOutbox`]: how many loans a publisher's need is judged over.
pub const SHRINK_WINDOW: usize = 20;

/// See [`StateOutbox`]: how much longer than the recent deltas samples may be before their
/// publisher is made again.
pub const SHRINK_RATIO: usize = 4;

impl StateOutbox {
    /// A sample with room for `words` words of payload, from a publisher made again first
    /// if its samples have become much longer than what is sent (see [`StateOutbox`]).
    pub fn loan(&mut self, swarm: &Swarm, words: usize) -> Result<StateSampleUninit, IpcError> {
        if self.recent.len() == SHRINK_WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back(words);
        let need = self
            .recent
            .iter()
            .copied()
            .max()
            .unwrap_or(0)
            .max(self.initial);
        if self.memory == StateMemory::Grown
            && self.recent.len() == SHRINK_WINDOW
            && self.longest > SHRINK_RATIO * need
        {
            // The old publisher goes once the new one is made (if that fails, nothing changed).
            self.publisher = swarm
                .state_publisher(self.owner, StateMemory::Grown)
                .map_err(|e| IpcError(format!("making the state publisher again, smaller: {e}")))?;
            self.longest = self.initial;
            self.remade += 1;
        }
        self.longest = self.longest.max(words);
        Ok(try_ipc!(
            self.publisher.loan_slice_uninit(words),
            "loaning a state sample"
        ))
    }

    /// How many times the publisher was made again, smaller.
    pub fn remade(&self) -> u64 {
        self.remade
    }
}

/// The robots whose states a process follows: a subscriber to each one's state service. An
/// agent follows the peers near it (whose samples its meeting and its plan can use), a
/// monitor the whole team.
pub struct StateInbox {
    followed: Vec<Option<StateSubscriber>>,
    /// Samples of the tick after the one last drained for, held for the next drain (see
    /// [`StateInbox::drain_for`]).
    held: Vec<(usize, StateSample)>,
}

/// What [`StateInbox::drain_for`] gives a reader.
pub struct Drained {
    /// The samples to read, robot by robot, those held at the last drain first: of the
    /// tick drained for, and any the reader must judge itself (of another tick, malformed,
    /// or saying they are another robot's).
    pub samples: Vec<(usize, StateSample)>,
    /// Samples of the next tick refused because their labels do not hold.
    pub refused: u64,
}

impl StateInbox {
    /// Following nobody yet, in a team of `team`.
    pub fn new(team: usize) -> StateInbox {
        StateInbox {
            followed: (0..team).map(|_| None).collect(),
            held: Vec::new(),
        }
    }

    /// [`StateInbox::drain`] for a reader of the samples of tick `tick` (maps of `tiles`
    /// tiles), with the samples held at the last call. With `hold_next` (a peer may be a
    /// tick ahead: `team.exchange = "next_tick"`), a well-formed sample of tick `tick + 1`
    /// (its robot's own service, header and labels valid) is held for the next call
    /// instead, one per robot: a second is dropped, so that what is held stays bounded and
    /// a hostile one does not crowd out the real one; one whose labels do not hold is
    /// refused.
    pub fn drain_for(
        &mut self,
        tick: u64,
        hold_next: bool,
        tiles: usize,
    ) -> Result<Drained, IpcError> {
        let team = self.followed.len();
        let mut waiting = std::mem::take(&mut self.held);
        waiting.extend(self.drain()?);
        let mut drained = Drained {
            samples: Vec::with_capacity(waiting.len()),
            refused: 0,
        };
        for (owner, sample) in waiting {
            let h = *sample.user_header();
            let next = hold_next
                && h.tick == tick + 1
                && h.robot as usize == owner
                && crate::messages::check_state(&h, sample.payload().len(), team, tiles).is_ok();
            if !next {
                drained.samples.push((owner, sample));
            } else if crate::delta::labels(sample.payload(), team, h.tick).is_err() {
                drained.refused += 1;
            } else if self.held.iter().all(|(j, _)| *j != owner) {
                self.held.push((owner, sample));
            }
        }
        Ok(drained)
    }

    /// Follows exactly the robots `j` for which `keep(j, followed)` holds (`followed`:
    /// whether `j` is followed now), subscribing to the new ones and dropping the others.
    /// A new subscriber receives a robot's samples from its next one on.
    pub fn follow(
        &mut self,
        swarm: &Swarm,
        mut keep: impl FnMut(usize, bool) -> bool,
    ) -> Result<(), IpcError> {
        for (j, slot) in self.followed.iter_mut().enumerate() {
            match (keep(j, slot.is_some()), slot.is_some()) {
                (true, false) => *slot = Some(swarm.state_subscriber(j)?),
                (false, true) => *slot = None,
                _ => {}
            }
        }
        Ok(())
    }

    /// How many robots are followed.
    pub fn following(&self) -> usize {
        self.followed.iter().flatten().count()
    }

    /// Every sample waiting, robot by robot, with the robot whose service it came from (a
    /// sample that says it is another robot's is hostile or corrupt).
    pub fn drain(&self) -> Result<Vec<(usize, StateSample)>, IpcError> {
        let mut samples = Vec::new();
        for (j, subscriber) in self.followed.iter().enumerate() {
            let Some(subscriber) = subscriber else {
                continue;
            };
            while let Some(sample) = try_ipc!(subscriber.receive(), "reading states") {
                samples.push((j, sample));
            }
        }
        Ok(samples)
    }
}
