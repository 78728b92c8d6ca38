//! Helpers for the integration tests in `tests/tests/`: they run the workspace's real
//! binaries (`swarm`, `world` and `agent`) as child processes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The keys of `summary.json` that other tools read (the output contract of `simulate`
/// and `run`).
pub const CONTRACT_KEYS: [&str; 9] = [
    "completed",
    "t_complete",
    "t_e1e-2",
    "t_e1e-3",
    "path_total",
    "path_per_robot",
    "ticks",
    "seed",
    "strategy",
];

/// `text` with `from` replaced by `to`; panics if `from` is not in it (an edit of a
/// scenario that silently did nothing would leave a test testing something else).
pub fn edited(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} is not in:\n{text}");
    text.replace(from, to)
}

/// Writes `dir/name`: the default scenario (as `swarm scenario` prints it) with `from`
/// replaced by `to` ([`edited`]). Returns the file's path.
pub fn edited_default(dir: &TempDir, name: &str, from: &str, to: &str) -> PathBuf {
    let default = String::from_utf8(swarm(&["scenario"]).stdout).expect("UTF-8 TOML");
    let file = dir.join(name);
    std::fs::write(&file, edited(&default, from, to)).expect("writing a scenario file");
    file
}

/// The directory the workspace's binaries are built into, next to this test executable
/// (`target/<profile>/deps/<test>` → `target/<profile>`).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable has a path");
    exe.parent()
        .and_then(Path::parent)
        .expect("test executables live in target/<profile>/deps")
        .to_path_buf()
}

/// Path of a workspace binary; panics with the command to build it if it is missing.
pub fn binary(name: &str) -> PathBuf {
    let path = bin_dir().join(name);
    assert!(
        path.exists(),
        "{} is not built: run `cargo build --release --workspace` (or the README's test command) first",
        path.display()
    );
    path
}

/// Runs `swarm` with `args` and returns its output.
pub fn swarm(args: &[&str]) -> Output {
    Command::new(binary("swarm"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        // The log's filter is the test's to set (tests read what is logged at `info`).
        .env_remove("RUST_LOG")
        .output()
        .expect("swarm runs")
}

/// Asserts that a command succeeded (showing its output if not) and returns its stdout.
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Starts a workspace binary with `args`, stdout discarded, stderr captured.
pub fn spawn(program: &str, args: &[&str]) -> std::process::Child {
    Command::new(binary(program))
        .args(args)
        .env_remove("RUST_LOG")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {program}: {e}"))
}

/// Waits for every `(role, child)`, asserts each exited with 0, returns their stderr.
pub fn wait_all(children: Vec<(&str, std::process::Child)>) -> String {
    let mut all = String::new();
    for (role, child) in children {
        let out = child.wait_with_output().expect("waiting for a child");
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{role}: {err}");
        all.push_str(&err);
    }
    all
}

/// A fresh, empty temporary directory removed when dropped.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        use std::sync::atomic::{AtomicU32, Ordering};
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let dir = std::env::temp_dir().join(format!(
            "swarm-test-{tag}-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        TempDir(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    pub fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Reads a JSON file.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The readers nobody here wrote, from PyPI, pinned: the MCAP project's reader, Foxglove's
/// protobuf decoder for it, and a WebSocket client.
pub const PYTHON_READERS: [&str; 3] = [
    "mcap==1.6.0",
    "mcap-protobuf-support==0.6.0",
    "websocket-client==1.9.2",
];

/// A Python with [`PYTHON_READERS`] installed: a virtual environment made once under the
/// build's target folder (`python3 -m venv`, then pip from PyPI, bounded to five minutes),
/// reused by later runs. Panics naming what failed (no Python 3, no PyPI).
pub fn python_readers() -> PathBuf {
    static MADE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = MADE.lock().unwrap_or_else(|e| e.into_inner());
    let venv = bin_dir().join("python-readers");
    let python = venv.join("bin").join("python");
    let ready = venv.join("installed");
    if std::fs::read_to_string(&ready).ok().as_deref() == Some(&PYTHON_READERS.join("\n")) {
        return python;
    }
    let _ = std::fs::remove_dir_all(&venv);
    let run = |program: &Path, args: &[&str]| {
        let out = Command::new("timeout")
            .arg("300")
            .arg(program)
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("{}: {e}", program.display()));
        assert!(
            out.status.success(),
            "{} {}: {}{}",
            program.display(),
            args.join(" "),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(
        Path::new("python3"),
        &["-m", "venv", venv.to_str().unwrap()],
    );
    let mut install = vec![
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
    ];
    install.extend(PYTHON_READERS);
    run(&python, &install);
    std::fs::write(&ready, PYTHON_READERS.join("\n")).unwrap();
    python
}

/// Runs `script` (a file of `tests/python/`) under [`python_readers`] with `args`, bounded
/// to `seconds`, and parses what it prints as JSON.
pub fn python_json(script: &str, args: &[&str], seconds: u32) -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("python")
        .join(script);
    let out = Command::new("timeout")
        .arg(seconds.to_string())
        .arg(python_readers())
        .arg(&path)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{script}: {e}"));
    assert!(
        out.status.success(),
        "{script} {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{script}: not JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}
