//! A live view: the recording's channels served over the Foxglove WebSocket protocol while
//! the run goes, for Foxglove or Lichtblick to connect to.

use std::net::SocketAddr;
use std::time::Duration;

use foxglove::WebSocketServerHandle;
use foxglove::websocket::Capability;
use outcome::trace::{Frame, Snapshot, TickRecord};
use outcome::{RecordOptions, RecordSink, Recorder};
use scenario::Scenario;

use crate::RecordingError;
use crate::publisher::Publisher;

/// The address a live view listens on unless told otherwise: Foxglove's default port, on
/// this machine only.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:8765";

/// How many messages a viewer may have waiting before the oldest are dropped (a slow or
/// stalled viewer loses messages; the run never waits for it).
const BACKLOG: usize = 1024;

/// The most robot updates (`/team`, `/robots`) a viewer is sent per second of wall-clock:
/// what a screen shows. A recording keeps every tick; a live view of a swarm making
/// hundreds of ticks a second shows the latest at this rate (frames and snapshots: all).
pub const UPDATES_PER_SECOND: f64 = 30.0;

/// How long stopping the server may take.
const STOP_TIME: Duration = Duration::from_secs(2);

/// A live view being served. Dropped, it stops its server (its viewers are disconnected).
pub struct Live {
    publisher: Publisher,
    server: Option<WebSocketServerHandle>,
    runtime: Option<tokio::runtime::Runtime>,
    address: SocketAddr,
    /// When robots were last sent.
    last_update: std::cell::Cell<Option<std::time::Instant>>,
}

impl Live {
    /// Serves the live view of a run of `scenario` from `seed` on `address` (port 0: any
    /// free port; [`Live::address`] says which).
    pub fn start(
        address: SocketAddr,
        scenario: &Scenario,
        seed: u64,
    ) -> Result<Live, RecordingError> {
        let publisher = Publisher::new(scenario, seed)?;
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("live-view")
            .enable_io()
            .enable_time()
            .build()
            .map_err(|e| RecordingError(format!("the live view's runtime: {e}")))?;
        let server = publisher
            .context
            .websocket_server()
            .name("coverage swarm")
            .bind(address.ip().to_string(), address.port())
            .capabilities([Capability::Time])
            .message_backlog_size(BACKLOG)
            .tokio_runtime(runtime.handle())
            .start_blocking()
            .map_err(|e| RecordingError(format!("the live view on {address}: {e}")))?;
        let address = SocketAddr::new(address.ip(), server.port());
        Ok(Live {
            publisher,
            server: Some(server),
            runtime: Some(runtime),
            address,
            last_update: std::cell::Cell::new(None),
        })
    }

    /// Where the view is served.
    pub fn address(&self) -> SocketAddr {
        self.address
    }
}

/// The recorder of a run of `scenario` from `seed`: recording with `options` if given, serving
/// the live view on `live` if given (its address logged), both, or neither (`None`). A live
/// view alone keeps no trace ([`outcome::Recorder::only_to`]).
pub fn recorder(
    scenario: &Scenario,
    seed: u64,
    options: Option<RecordOptions>,
    live: Option<SocketAddr>,
) -> Result<Option<Recorder>, RecordingError> {
    let Some(address) = live else {
        return Ok(options.map(|o| Recorder::new(scenario, seed, o)));
    };
    let live = Live::start(address, scenario, seed)?;
    tracing::info!(
        "live view on ws://{}: in Foxglove or Lichtblick, open a connection (Foxglove \
         WebSocket) to it",
        live.address()
    );
    let recorded = options.is_some();
    let recorder = Recorder::new(scenario, seed, options.unwrap_or_default());
    Ok(Some(match recorded {
        true => recorder.with_sink(Box::new(live)),
        false => recorder.only_to(Box::new(live)),
    }))
}

impl RecordSink for Live {
    fn tick(&self, tick: &TickRecord) {
        let now = std::time::Instant::now();
        let due = self
            .last_update
            .get()
            .is_none_or(|t| now.duration_since(t).as_secs_f64() >= 1.0 / UPDATES_PER_SECOND);
        if !due {
            return;
        }
        self.last_update.set(Some(now));
        self.publisher.tick(tick);
        if let Some(server) = &self.server {
            server.broadcast_time(crate::messages::nanos(tick.time));
        }
    }

    fn frame(&self, frame: &Frame) {
        self.publisher.frame(frame);
    }

    fn snapshot(&self, snapshot: &Snapshot) {
        self.publisher.snapshot(snapshot);
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        // The server's tasks aborted, then its runtime given a bounded time to end.
        if let Some(server) = self.server.take() {
            drop(server.stop());
        }
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_timeout(STOP_TIME);
        }
    }
}
