//! Writing a recording to a file: [`Recording`], record by record, and [`write_trace`], a
//! whole trace.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use foxglove::messages::log::Level;
use foxglove::{McapAttachment, McapWriterHandle};
use outcome::Trace;
use outcome::trace::{Frame, Snapshot, TickRecord};
use scenario::Scenario;

use crate::RecordingError;
use crate::publisher::Publisher;
use crate::topics::{METADATA, SCENARIO_ATTACHMENT};

/// A recording being written: every record goes to the recording's channels as it comes, and
/// the file appears at its path whole when [`Recording::finish`] returns (until then it is
/// written beside it, and removed if the recording is dropped unfinished).
pub struct Recording {
    mcap: Option<McapWriterHandle<BufWriter<File>>>,
    path: PathBuf,
    partial: PathBuf,
    seed: u64,
    publisher: Publisher,
}

fn failed(what: &str, path: &Path) -> impl Fn(foxglove::FoxgloveError) -> RecordingError {
    let at = format!("{what} {}", path.display());
    move |e| RecordingError(format!("{at}: {e}"))
}

impl Recording {
    /// Starts the recording of a run of `scenario` from `seed` at `path`.
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        seed: u64,
    ) -> Result<Recording, RecordingError> {
        let mut partial = path.as_os_str().to_owned();
        partial.push(format!(".partial-{}", std::process::id()));
        let partial = PathBuf::from(partial);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| RecordingError(format!("{}: {e}", dir.display())))?;
        }
        let publisher = Publisher::new(scenario, seed)?;
        let file = File::create(&partial)
            .map_err(|e| RecordingError(format!("{}: {e}", partial.display())))?;
        let mcap = match publisher.context.mcap_writer().create(BufWriter::new(file)) {
            Ok(mcap) => mcap,
            Err(e) => {
                let _ = std::fs::remove_file(&partial);
                return Err(failed("cannot start", path)(e));
            }
        };
        let recording = Recording {
            mcap: Some(mcap),
            path: path.to_owned(),
            partial,
            seed,
            publisher,
        };
        recording.attach(
            SCENARIO_ATTACHMENT,
            "application/toml",
            scenario.to_toml().as_bytes(),
        )?;
        Ok(recording)
    }

    fn attach(&self, name: &str, media_type: &str, data: &[u8]) -> Result<(), RecordingError> {
        let mcap = self
            .mcap
            .as_ref()
            .expect("a recording's file is open until it finishes");
        mcap.attach(&McapAttachment {
            log_time: 0,
            create_time: 0,
            name: name.into(),
            media_type: media_type.into(),
            data: std::borrow::Cow::Borrowed(data),
        })
        .map_err(failed("cannot write to", &self.path))
    }

    /// The robots of a recorded tick: `/team` and `/robots`.
    pub fn tick(&self, tick: &TickRecord) {
        self.publisher.tick(tick);
    }

    /// A frame of the team's coverage: `/coverage` and `/coverage/robots`.
    pub fn frame(&self, frame: &Frame) {
        self.publisher.frame(frame);
    }

    /// The full maps of a snapshot: `/snapshot/team`, `/snapshot/robot/<i>`, `/snapshot/robots`.
    pub fn snapshot(&self, snapshot: &Snapshot) {
        self.publisher.snapshot(snapshot);
    }

    /// A log line at time `time` of the run: `/log`.
    pub fn log(&self, time: f64, level: Level, name: &str, message: &str) {
        self.publisher.log(time, level, name, message);
    }

    /// Ends the recording: the metadata record `run` (seed, completion time), the file
    /// closed, synced and moved to its path.
    pub fn finish(mut self, t_complete: Option<f64>) -> Result<(), RecordingError> {
        let mcap = self.mcap.take().expect("a recording finishes once");
        let metadata = BTreeMap::from([
            ("seed".to_owned(), self.seed.to_string()),
            (
                "t_complete".to_owned(),
                t_complete.map_or("none".to_owned(), |t| t.to_string()),
            ),
            (
                "trace_version".to_owned(),
                outcome::trace::TRACE_VERSION.to_string(),
            ),
        ]);
        let written = mcap
            .write_metadata(METADATA, metadata)
            .and_then(|()| mcap.close())
            .map_err(failed("cannot write", &self.path))
            .and_then(|file| {
                file.into_inner()
                    .map_err(|e| e.into_error())
                    .and_then(|f| f.sync_all())
                    .and_then(|()| std::fs::rename(&self.partial, &self.path))
                    .map_err(|e| {
                        RecordingError(format!("cannot write {}: {e}", self.path.display()))
                    })
            });
        if written.is_err() {
            let _ = std::fs::remove_file(&self.partial);
        }
        written
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        if let Some(mcap) = self.mcap.take() {
            drop(mcap);
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// Writes a whole trace as a recording at `path`, its records in the order of their ticks
/// (so that the same run gives the same bytes, whichever process recorded it), and `log`,
/// the recording process's lines, on `/log`: each at the time of the tick it names, or of
/// the line before it.
pub fn write_trace(
    path: &Path,
    trace: &Trace,
    log: &[logs::KeptLine],
) -> Result<(), RecordingError> {
    let scenario = Scenario::from_toml(&trace.scenario)
        .map_err(|e| RecordingError(format!("the trace's scenario: {e}")))?;
    let recording = Recording::create(path, &scenario, trace.seed)?;
    enum Record<'a> {
        Tick(&'a TickRecord),
        Frame(&'a Frame),
        Snapshot(&'a Snapshot),
    }
    let mut records: Vec<(u64, Record)> = trace
        .ticks
        .iter()
        .map(|t| (t.tick, Record::Tick(t)))
        .chain(trace.frames.iter().map(|f| (f.tick, Record::Frame(f))))
        .chain(
            trace
                .snapshots
                .iter()
                .map(|s| (s.tick, Record::Snapshot(s))),
        )
        .collect();
    records.sort_by_key(|(tick, _)| *tick);
    for (_, record) in &records {
        match record {
            Record::Tick(t) => recording.tick(t),
            Record::Frame(f) => recording.frame(f),
            Record::Snapshot(s) => recording.snapshot(s),
        }
    }
    let mut time = 0.0;
    for line in log {
        if let Some(tick) = line.tick {
            time = tick as f64 * trace.dt;
        }
        let level = match line.level {
            tracing::Level::ERROR => Level::Error,
            tracing::Level::WARN => Level::Warning,
            tracing::Level::INFO => Level::Info,
            _ => Level::Debug,
        };
        recording.log(time, level, &line.target, &line.message);
    }
    recording.finish(trace.t_complete)
}
