//! The lines a process keeps for its recording (`/log` of a run's MCAP): every event that
//! passes the log's filter, once asked for ([`crate::Logging::keep_lines`]), up to
//! [`KEPT_LINES`].

use std::sync::{Arc, Mutex, MutexGuard};

use tracing::field::{Field, Visit};
use tracing::{Event, Subscriber};
use tracing_subscriber::layer::{Context, Layer};

/// The most lines kept (the ones after are not).
pub const KEPT_LINES: usize = 10_000;

/// One line kept: its level, the module that wrote it, its message and the tick it names
/// (an event's `tick` field), if any.
#[derive(Clone, Debug, PartialEq)]
pub struct KeptLine {
    pub level: tracing::Level,
    pub target: String,
    pub message: String,
    pub tick: Option<u64>,
}

/// The kept lines, shared by the layer and the process's [`crate::Logging`]; `None` until
/// lines are asked for.
#[derive(Clone, Default)]
pub(crate) struct KeptLines(Arc<Mutex<Option<Vec<KeptLine>>>>);

impl KeptLines {
    fn lock(&self) -> MutexGuard<'_, Option<Vec<KeptLine>>> {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Lines are kept from now on.
    pub(crate) fn start(&self) {
        self.lock().get_or_insert_with(Vec::new);
    }

    /// The lines kept so far, taken: later lines are kept anew.
    pub(crate) fn take(&self) -> Vec<KeptLine> {
        self.lock().as_mut().map(std::mem::take).unwrap_or_default()
    }
}

/// The message and `tick` of an event.
#[derive(Default)]
struct Fields {
    message: String,
    tick: Option<u64>,
}

impl Visit for Fields {
    fn record_u64(&mut self, field: &Field, value: u64) {
        if field.name() == "tick" {
            self.tick = Some(value);
        }
    }

    fn record_i64(&mut self, field: &Field, value: i64) {
        if field.name() == "tick" {
            self.tick = u64::try_from(value).ok();
        }
    }

    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.message = value.to_owned();
        }
    }

    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.message = format!("{value:?}");
        }
    }
}

impl<S: Subscriber> Layer<S> for KeptLines {
    fn on_event(&self, event: &Event<'_>, _: Context<'_, S>) {
        let mut kept = self.lock();
        let Some(lines) = kept.as_mut().filter(|l| l.len() < KEPT_LINES) else {
            return;
        };
        let mut fields = Fields::default();
        event.record(&mut fields);
        lines.push(KeptLine {
            level: *event.metadata().level(),
            target: event.metadata().target().to_owned(),
            message: fields.message,
            tick: fields.tick,
        });
    }
}
