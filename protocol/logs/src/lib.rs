//! The log of every process of a swarm (the launcher `swarm`, `world`, each `agent`, the
//! referees), through `tracing`:
//!
//! * `RUST_LOG` filters, with `tracing-subscriber`'s directives (`warn`,
//!   `info,world_process=debug`, ...); without it, `info` (the Foxglove SDK: `warn`). A `RUST_LOG` that does not parse
//!   is refused at start, naming it.
//! * `--log-format text` (the default) writes lines for people, as the processes always have:
//!   `world: agent 3 killed at tick 300 (fault injection)`; the message only, an `error: `
//!   before errors and `debug: ` / `trace: ` before what is below `info`. `--log-format
//!   json` writes one JSON object a line (`tracing-subscriber`'s JSON: `timestamp`, `level`,
//!   `target`, the event's fields such as `tick` and `agent`, and `span` with the process's
//!   `swarm`, `role` and `robot`).
//! * `--log-file FILE` writes the same lines to FILE as well (appended, made with its folder
//!   if missing; text lines there start with their time). `swarm run` gives each of its
//!   processes `OUT/logs/<role>.log`, and its own lines go to `OUT/logs/swarm.log` from
//!   when it knows `OUT` ([`Logging::also_to`]).
//! * iceoryx2's own log comes in as events of target `iceoryx2_bb_loggers::tracing`
//!   (iceoryx2 built with its `tracing` logger), its lines prefixed `iceoryx2: `.
//!
//! [`LogArgs`] are the flags, flattened into each process's own; [`init`] sets the log up
//! and [`Logging`] keeps the process's span entered while the process runs.

#![forbid(unsafe_code)]

use std::ffi::OsString;
use std::fmt;
use std::fs::OpenOptions;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

use tracing::{Event, Level, Subscriber};
use tracing_subscriber::EnvFilter;

mod kept;
pub use kept::{KEPT_LINES, KeptLine};

/// The filter without `RUST_LOG`: `info`, but only warnings from the Foxglove SDK (the
/// live view: its server's start and every viewer's coming and going are not the run's).
pub const DEFAULT_FILTER: &str = "info,foxglove=warn";
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::time::{FormatTime, SystemTime};
use tracing_subscriber::fmt::{FmtContext, FormatEvent, FormatFields};
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::registry::LookupSpan;
use tracing_subscriber::{Layer, Registry};

/// How log lines are written.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LogFormat {
    /// One line an event, for people: `role: message`.
    #[default]
    Text,
    /// One JSON object a line, for machines.
    Json,
}

impl LogFormat {
    /// The flag's value.
    pub fn name(self) -> &'static str {
        match self {
            LogFormat::Text => "text",
            LogFormat::Json => "json",
        }
    }
}

/// The log flags every process of the swarm takes.
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct LogArgs {
    /// How log lines are written: `text` (for people) or `json` (one object a line). What
    /// is written is filtered by RUST_LOG (default: info).
    #[arg(long, global = true, value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
    /// Write the log to this file too (appended; made, with its folder, if missing).
    #[arg(long, global = true, value_name = "FILE")]
    pub log_file: Option<PathBuf>,
}

impl LogArgs {
    /// The argv words that parse back into these flags (`--flag=value`: a file whose name
    /// starts with a dash is still the value).
    pub fn to_argv(&self) -> Vec<OsString> {
        let mut argv = vec![OsString::from(format!(
            "--log-format={}",
            self.log_format.name()
        ))];
        if let Some(file) = &self.log_file {
            let mut word = OsString::from("--log-file=");
            word.push(file);
            argv.push(word);
        }
        argv
    }
}

/// Which process logs: its role, and its robot and swarm where it has them.
#[derive(Clone, Debug)]
pub struct Who {
    pub role: &'static str,
    pub robot: Option<usize>,
    pub swarm: Option<String>,
}

impl Who {
    pub fn new(role: &'static str) -> Who {
        Who {
            role,
            robot: None,
            swarm: None,
        }
    }

    pub fn robot(self, robot: usize) -> Who {
        Who {
            robot: Some(robot),
            ..self
        }
    }

    pub fn swarm(self, swarm: &str) -> Who {
        Who {
            swarm: Some(swarm.to_string()),
            ..self
        }
    }

    /// The span every line of this process is written in (its fields are the JSON lines'
    /// `span`).
    fn span(&self) -> tracing::Span {
        tracing::info_span!(
            "process",
            swarm = self.swarm.as_deref(),
            role = self.role,
            robot = self.robot
        )
    }

    /// How a text line starts: `world`, `agent 3`.
    fn prefix(&self) -> String {
        match self.robot {
            Some(r) => format!("{} {r}", self.role),
            None => self.role.to_string(),
        }
    }
}

/// A log that could not be set up.
#[derive(Debug)]
pub struct LogError(pub String);

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for LogError {}

/// The process's log while it is set up: keeps the process's span (`swarm`, `role`,
/// `robot`) entered on the thread that called [`init`].
pub struct Logging {
    _span: tracing::span::EnteredSpan,
    file: LogFile,
    kept: kept::KeptLines,
    format: LogFormat,
}

impl Logging {
    /// The format of this process's lines (for the children it starts).
    pub fn format(&self) -> LogFormat {
        self.format
    }

    /// The swarm this process's lines belong to, named once the process knows it (the
    /// launcher makes the swarm's id): the span's `swarm` from now on.
    pub fn name_swarm(&self, swarm: &str) {
        self._span.record("swarm", swarm);
    }

    /// From now on, the lines that pass the filter are also kept (for a recording's `/log`),
    /// up to [`KEPT_LINES`].
    pub fn keep_lines(&self) {
        self.kept.start();
    }

    /// The lines kept since [`Logging::keep_lines`] or the last call.
    pub fn kept_lines(&self) -> Vec<KeptLine> {
        self.kept.take()
    }

    /// From now on, the log goes to `path` too, unless it already goes to a file
    /// (`--log-file`): for a process that knows where its log belongs only once started
    /// (`swarm run`'s launcher, `OUT/logs/swarm.log`). Whether it was taken.
    pub fn also_to(&self, path: &std::path::Path) -> Result<bool, LogError> {
        let mut file = self.file.lock();
        if file.is_some() {
            return Ok(false);
        }
        *file = Some(open_log_file(path)?);
        Ok(true)
    }
}

/// The file a log is written to, if any yet: writes before one is set go nowhere.
#[derive(Clone, Default)]
struct LogFile(Arc<Mutex<Option<std::fs::File>>>);

impl LogFile {
    fn lock(&self) -> MutexGuard<'_, Option<std::fs::File>> {
        // A thread that panicked while writing a line leaves the file as it is.
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// One line's writer into a [`LogFile`].
struct LogFileWriter<'a>(MutexGuard<'a, Option<std::fs::File>>);

impl std::io::Write for LogFileWriter<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.0.as_mut() {
            Some(f) => f.write(buf),
            None => Ok(buf.len()),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.as_mut().map_or(Ok(()), std::io::Write::flush)
    }
}

impl<'a> tracing_subscriber::fmt::MakeWriter<'a> for LogFile {
    type Writer = LogFileWriter<'a>;

    fn make_writer(&'a self) -> LogFileWriter<'a> {
        LogFileWriter(self.lock())
    }
}

/// Sets up this process's log: stderr, and `args.log_file` if given, in `args.log_format`,
/// filtered by `RUST_LOG` ([`DEFAULT_FILTER`] without it). Call it once, first thing; a second call is refused.
pub fn init(who: &Who, args: &LogArgs) -> Result<Logging, LogError> {
    let filter = match std::env::var("RUST_LOG") {
        Ok(v) if !v.trim().is_empty() => EnvFilter::try_new(&v)
            .map_err(|e| LogError(format!("RUST_LOG={v:?} is not a filter: {e}")))?,
        _ => EnvFilter::new(DEFAULT_FILTER),
    };
    let file = LogFile::default();
    if let Some(path) = &args.log_file {
        *file.lock() = Some(open_log_file(path)?);
    }
    // One filter for the terminal and the file: they write the same events.
    let kept = kept::KeptLines::default();
    let layers = vec![
        layer(who, args.log_format, std::io::stderr, false),
        layer(who, args.log_format, file.clone(), true),
        kept.clone().boxed(),
    ];
    let subscriber = Registry::default().with(layers.with_filter(filter));
    tracing::subscriber::set_global_default(subscriber)
        .map_err(|e| LogError(format!("the log is already set up: {e}")))?;
    Ok(Logging {
        _span: who.span().entered(),
        file,
        kept,
        format: args.log_format,
    })
}

/// `path`, opened to append, made with its folder if missing (a `swarm run` whose output
/// folder was deleted while it started its processes still starts every one of them).
fn open_log_file(path: &std::path::Path) -> Result<std::fs::File, LogError> {
    let open = || OpenOptions::new().create(true).append(true).open(path);
    open()
        .or_else(|e| match path.parent() {
            Some(dir) if e.kind() == std::io::ErrorKind::NotFound => {
                std::fs::create_dir_all(dir).and_then(|()| open())
            }
            _ => Err(e),
        })
        .map_err(|e| LogError(format!("cannot open log file {}: {e}", path.display())))
}

/// A layer writing to `writer` in `format`; text lines start with their time if `timed`.
fn layer<W>(
    who: &Who,
    format: LogFormat,
    writer: W,
    timed: bool,
) -> Box<dyn Layer<Registry> + Send + Sync>
where
    W: for<'w> tracing_subscriber::fmt::MakeWriter<'w> + Send + Sync + 'static,
{
    let base = tracing_subscriber::fmt::layer()
        .with_writer(writer)
        .with_ansi(false);
    match format {
        LogFormat::Text => base
            .event_format(Plain {
                prefix: who.prefix(),
                timed,
            })
            .boxed(),
        LogFormat::Json => base
            .json()
            .with_current_span(true)
            .with_span_list(false)
            .boxed(),
    }
}

/// The text line: `[time ]prefix: [level: ][iceoryx2: ]message`.
struct Plain {
    prefix: String,
    timed: bool,
}

impl<S, N> FormatEvent<S, N> for Plain
where
    S: Subscriber + for<'a> LookupSpan<'a>,
    N: for<'a> FormatFields<'a> + 'static,
{
    fn format_event(
        &self,
        _: &FmtContext<'_, S, N>,
        mut w: Writer<'_>,
        event: &Event<'_>,
    ) -> fmt::Result {
        if self.timed {
            SystemTime.format_time(&mut w)?;
            w.write_char(' ')?;
        }
        write!(w, "{}: ", self.prefix)?;
        match *event.metadata().level() {
            Level::ERROR => w.write_str("error: ")?,
            Level::DEBUG => w.write_str("debug: ")?,
            Level::TRACE => w.write_str("trace: ")?,
            _ => {}
        }
        if event.metadata().target().starts_with("iceoryx2") {
            w.write_str("iceoryx2: ")?;
        }
        let mut message = Message(String::new());
        event.record(&mut message);
        writeln!(w, "{}", message.0)
    }
}

/// An event's message, its other fields left to the JSON lines.
struct Message(String);

impl tracing::field::Visit for Message {
    fn record_str(&mut self, field: &tracing::field::Field, value: &str) {
        if field.name() == "message" {
            self.0.push_str(value);
        }
    }

    fn record_debug(&mut self, field: &tracing::field::Field, value: &dyn fmt::Debug) {
        if field.name() == "message" {
            use std::fmt::Write;
            let _ = write!(self.0, "{value:?}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        log: LogArgs,
    }

    #[test]
    fn flags_round_trip_through_argv() {
        for args in [
            LogArgs::default(),
            LogArgs {
                log_format: LogFormat::Json,
                log_file: Some("-logs/x y.log".into()),
            },
        ] {
            let argv = std::iter::once(OsString::from("p")).chain(args.to_argv());
            assert_eq!(Flags::parse_from(argv).log, args);
        }
    }

    #[test]
    fn text_lines_say_who_and_what_and_json_lines_parse() {
        let dir = std::env::temp_dir().join(format!("logs-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = dir.join("text.log");
        let json = dir.join("json.log");
        let who = Who::new("agent").robot(3).swarm("s1");
        // Each subscriber scoped to this thread, as `init` sets one for the process.
        for (format, file) in [(LogFormat::Text, &text), (LogFormat::Json, &json)] {
            let f = OpenOptions::new()
                .create(true)
                .append(true)
                .open(file)
                .unwrap();
            let subscriber = Registry::default().with(layer(&who, format, Mutex::new(f), true));
            tracing::subscriber::with_default(subscriber, || {
                let _span = who.span().entered();
                tracing::warn!(tick = 300u64, "peer lost at tick 300");
                tracing::error!("cannot go on");
            });
        }
        let lines = std::fs::read_to_string(&text).unwrap();
        let lines: Vec<&str> = lines.lines().collect();
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(
            lines[0].ends_with(" agent 3: peer lost at tick 300"),
            "{}",
            lines[0]
        );
        assert!(
            lines[1].ends_with(" agent 3: error: cannot go on"),
            "{}",
            lines[1]
        );
        let lines = std::fs::read_to_string(&json).unwrap();
        let events: Vec<serde_json::Value> = lines
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(events.len(), 2);
        assert_eq!(events[0]["level"], "WARN");
        assert_eq!(events[0]["fields"]["tick"], 300);
        assert_eq!(events[0]["span"]["role"], "agent");
        assert_eq!(events[0]["span"]["robot"], 3);
        assert_eq!(events[0]["span"]["swarm"], "s1");
        assert_eq!(events[1]["fields"]["message"], "cannot go on");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
