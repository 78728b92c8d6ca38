//! `swarm experiment` and `swarm study` run in shards on "many machines" (here: one after
//! the other) and merged: the merged folder holds the same bytes as the whole run.

use std::path::Path;

use integration_tests::{TempDir, ok, read_json, spawn, swarm};

fn refused(out: &std::process::Output) -> String {
    assert!(!out.status.success(), "must fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn same_files(a: &Path, b: &Path, names: &[&str]) {
    for name in names {
        let (x, y) = (std::fs::read(a.join(name)), std::fs::read(b.join(name)));
        assert!(x.is_ok(), "{} missing", a.join(name).display());
        assert!(
            x.unwrap() == y.unwrap(),
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn an_experiment_in_shards_merges_to_the_bytes_of_the_whole() {
    let dir = TempDir::new("exp-shards");
    let whole = dir.join("whole");
    let args = ["experiment", "--runs", "5", "--seed", "7", "--jobs", "2"];
    ok(&swarm(&[&args[..], &["--out", path(&whole)]].concat()));
    let mut shards = Vec::new();
    for k in ["2/3", "1/3", "3/3"] {
        let d = dir.join(&format!("shard-{}", &k[..1]));
        ok(&swarm(
            &[&args[..], &["--shard", k, "--out", path(&d)]].concat(),
        ));
        shards.push(d);
    }
    let s1 = read_json(&shards[1].join("summary.json"));
    assert_eq!(s1["shard"]["index"], 1);
    assert_eq!(s1["strategies"]["nearest"]["runs"], 1, "runs 0..floor(5/3)");
    let merged = dir.join("merged");
    let mut merge = vec!["experiment", "merge"];
    merge.extend(shards.iter().map(|s| path(s)));
    merge.extend(["--out", path(&merged)]);
    ok(&swarm(&merge));
    same_files(&whole, &merged, &["runs.csv", "summary.json"]);
    let summary = read_json(&merged.join("summary.json"));
    assert!(summary.get("shard").is_none());
    let se = summary["strategies"]["hierarchical"]["path"]["std_error"]
        .as_f64()
        .unwrap();
    assert!(se > 0.0, "the standard error of the mean is given");

    // A shard missing, or given twice, is refused by name.
    let e = refused(&swarm(&[
        "experiment",
        "merge",
        path(&shards[0]),
        path(&shards[1]),
        "--out",
        path(&dir.join("m2")),
    ]));
    assert!(e.contains("shards missing: 3/3"), "{e}");
    let e = refused(&swarm(&[
        "experiment",
        "merge",
        path(&shards[0]),
        path(&shards[0]),
        path(&shards[2]),
        "--out",
        path(&dir.join("m2")),
    ]));
    assert!(e.contains("both shard 2/3"), "{e}");
    // A shard of another experiment is refused.
    let other = dir.join("other");
    ok(&swarm(&[
        "experiment",
        "--runs",
        "5",
        "--seed",
        "8",
        "--shard",
        "3/3",
        "--out",
        path(&other),
    ]));
    let e = refused(&swarm(&[
        "experiment",
        "merge",
        path(&shards[0]),
        path(&shards[1]),
        path(&other),
        "--out",
        path(&dir.join("m2")),
    ]));
    assert!(e.contains("seeds differ"), "{e}");
    assert!(
        !dir.join("m2").exists(),
        "nothing written when the merge is refused"
    );
    // A merge into one of its own inputs (under another spelling) is refused, for the
    // experiment and the study alike, and the shard is left as it was.
    let before = std::fs::read(shards[0].join("runs.csv")).unwrap();
    let same = format!(
        "{}/../{}",
        path(&shards[0]),
        shards[0].file_name().unwrap().to_str().unwrap()
    );
    for command in ["experiment", "study"] {
        let mut merge = vec![command, "merge"];
        merge.extend(shards.iter().map(|s| path(s)));
        merge.extend(["--out", &same]);
        let e = refused(&swarm(&merge));
        assert!(e.contains("is one of the folders merged"), "{command}: {e}");
    }
    assert_eq!(std::fs::read(shards[0].join("runs.csv")).unwrap(), before);
}

/// A re-run into a folder that holds an earlier run's results, stopped before it has
/// results of its own, leaves the earlier ones as they were and says so.
#[test]
fn an_interrupted_rerun_keeps_the_earlier_results() {
    use std::time::{Duration, Instant};
    let dir = TempDir::new("rerun");
    let out = dir.join("exp");
    ok(&swarm(&["experiment", "--runs", "2", "--out", path(&out)]));
    let earlier = std::fs::read(out.join("runs.csv")).unwrap();
    let child = spawn(
        "swarm",
        &["experiment", "--runs", "2000", "--out", path(&out)],
    );
    let until = Instant::now() + Duration::from_secs(60);
    while !out.join(".swarm-lock").exists() && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("is kept as it was"), "{err}");
    assert_eq!(std::fs::read(out.join("runs.csv")).unwrap(), earlier);
    assert!(out.join("summary.json").exists());
    let mut left = walk(&out);
    left.sort();
    assert_eq!(left, ["runs.csv", "summary.json"], "nothing else is left");
}

const READINGS: &str = r#"
[[reading]]
name = "as-is"
about = "the scenario as given"

[[reading]]
name = "own"
about = "every term from the robot's own map"
set = { coverage.lack_source = "own" }
"#;

#[test]
fn a_study_in_shards_merges_to_the_bytes_of_the_whole_and_reports_each_reading() {
    let dir = TempDir::new("study-shards");
    let readings = dir.join("readings.toml");
    std::fs::write(&readings, READINGS).unwrap();
    let whole = dir.join("whole");
    let args = ["study", path(&readings), "--runs", "3", "--seed", "11"];
    let printed = ok(&swarm(&[&args[..], &["--out", path(&whole)]].concat()));
    assert!(printed.contains("| `own` |"), "{printed}");
    let (a, b) = (dir.join("a"), dir.join("b"));
    ok(&swarm(
        &[&args[..], &["--shard", "1/2", "--out", path(&a)]].concat(),
    ));
    ok(&swarm(
        &[&args[..], &["--shard", "2/2", "--out", path(&b)]].concat(),
    ));
    let merged = dir.join("merged");
    ok(&swarm(&[
        "study",
        "merge",
        path(&b),
        path(&a),
        "--out",
        path(&merged),
    ]));
    same_files(
        &whole,
        &merged,
        &["readings.toml", "study.json", "study.md"],
    );
    for name in ["as-is", "own"] {
        same_files(
            &whole.join(name),
            &merged.join(name),
            &["runs.csv", "summary.json"],
        );
    }

    let study = read_json(&whole.join("study.json"));
    let r = &study["readings"];
    assert_eq!(r[0]["name"], "as-is");
    assert_eq!(r[1]["name"], "own");
    assert_eq!(
        read_json(&whole.join("own/summary.json"))["scenario"]["coverage"]["lack_source"],
        "own",
        "the reading's keys are put into the scenario that ran"
    );
    for reading in r.as_array().unwrap() {
        let h = reading["hierarchical"]["time"]["mean"].as_f64().unwrap();
        let np = reading["nearest"]["path"]["mean"].as_f64().unwrap();
        let hp = reading["hierarchical"]["path"]["mean"].as_f64().unwrap();
        let d = &reading["relative_to_paper"];
        assert!((d["hierarchical_time"].as_f64().unwrap() - (h / 989.0 - 1.0)).abs() < 1e-12);
        assert!((d["nearest_path"].as_f64().unwrap() - (np / 2838.0 - 1.0)).abs() < 1e-12);
        assert!((reading["path_ratio"].as_f64().unwrap() - np / hp).abs() < 1e-12);
        assert_eq!(reading["paired"]["pairs"], 3);
        let lower = reading["paired"]["hierarchical_path_lower"]
            .as_f64()
            .unwrap();
        assert!((0.0..=1.0).contains(&lower) && (lower * 3.0).fract() == 0.0);
    }
    assert_ne!(
        r[0]["hierarchical"]["path"]["mean"], r[1]["hierarchical"]["path"]["mean"],
        "the readings ran differently"
    );
    let closest = study["closest"].as_str().unwrap();
    assert!(closest == "as-is" || closest == "own");

    // A reading that sets a key no scenario has is refused, naming the reading and key.
    std::fs::write(
        &readings,
        "[[reading]]\nname = \"typo\"\nset = { strategy.rmax = 3.0 }\n",
    )
    .unwrap();
    let e = refused(&swarm(
        &[&args[..], &["--out", path(&dir.join("bad"))]].concat(),
    ));
    assert!(e.contains("reading \"typo\"") && e.contains("rmax"), "{e}");
    std::fs::write(&readings, "[[reading]]\nname = \"a/b\"\n").unwrap();
    let e = refused(&swarm(
        &[&args[..], &["--out", path(&dir.join("bad"))]].concat(),
    ));
    assert!(e.contains("\"a/b\""), "{e}");
}

/// `--strategy all` runs the sweep strategy beside the paper's two from the same seeds:
/// the experiment's summary lists all three with `T / T_LB` and the over-coverage factor
/// (read back from `runs.csv`), and a study gives the sweep's table per reading.
#[test]
fn every_strategy_runs_from_the_same_seeds_in_an_experiment_and_a_study() {
    let dir = TempDir::new("all-strategies");
    let exp = dir.join("exp");
    let printed = ok(&swarm(&[
        "experiment",
        "--runs",
        "2",
        "--seed",
        "3",
        "--strategy",
        "all",
        "--out",
        path(&exp),
    ]));
    assert!(
        printed.contains("sweep") && printed.contains("T/T_LB"),
        "{printed}"
    );
    let summary = read_json(&exp.join("summary.json"));
    let runs = std::fs::read_to_string(exp.join("runs.csv")).unwrap();
    for name in ["hierarchical", "nearest", "sweep"] {
        let s = &summary["strategies"][name];
        assert_eq!(s["runs"], 2, "{name}");
        let t = s["time"]["mean"].as_f64().unwrap();
        let ratio = s["time_over_lower_bound"]["mean"].as_f64().unwrap();
        // T_LB of the paper's square: 10^6 / (4 x 903.2).
        assert!((t / ratio - 276.79).abs() < 0.01, "{name}: {t} / {ratio}");
        assert!(s["over_coverage"]["mean"].as_f64().unwrap() > 1.0, "{name}");
        let seeds: Vec<&str> = runs
            .lines()
            .filter(|l| l.starts_with(&format!("{name},")))
            .map(|l| l.split(',').nth(2).unwrap())
            .collect();
        assert_eq!(seeds, ["3", "4"], "{name}: the same seeds");
    }
    let sweep = summary["strategies"]["sweep"]["time"]["mean"]
        .as_f64()
        .unwrap();
    let paper = summary["strategies"]["hierarchical"]["time"]["mean"]
        .as_f64()
        .unwrap();
    assert!(sweep < paper, "{sweep} against {paper}");

    let readings = dir.join("readings.toml");
    std::fs::write(&readings, READINGS).unwrap();
    let study = dir.join("study");
    ok(&swarm(&[
        "study",
        path(&readings),
        "--runs",
        "2",
        "--strategy",
        "all",
        "--out",
        path(&study),
    ]));
    let json = read_json(&study.join("study.json"));
    assert_eq!(json["readings"][1]["sweep"]["runs"], 2);
    let md = std::fs::read_to_string(study.join("study.md")).unwrap();
    assert!(md.contains("| reading | sweep time |"), "{md}");
}

/// SIGTERM (or SIGINT) stops an experiment and a study at the next tick: the command says
/// so and fails, writes nothing half-done (a study keeps the readings it finished), and
/// leaves no lock in its output folder.
#[test]
fn a_signalled_experiment_or_study_stops_at_once_and_leaves_nothing_half_done() {
    use std::process::Command;
    use std::time::{Duration, Instant};
    let dir = TempDir::new("signalled");
    let readings = dir.join("readings.toml");
    std::fs::write(
        &readings,
        "[[reading]]\nname = \"quick\"\nabout = \"ten ticks\"\nset = { time.max_time = 2.0 }\n\n\
         [[reading]]\nname = \"long\"\nabout = \"the scenario\"\n",
    )
    .unwrap();
    let out_e = dir.join("experiment");
    let out_s = dir.join("study");
    for (args, out, kept) in [
        (
            vec!["experiment", "--runs", "2000", "--out", path(&out_e)],
            &out_e,
            vec![],
        ),
        (
            vec![
                "study",
                path(&readings),
                "--runs",
                "300",
                "--out",
                path(&out_s),
            ],
            &out_s,
            vec!["quick/runs.csv", "quick/summary.json"],
        ),
    ] {
        let child = spawn("swarm", &args);
        // Under way once it holds its folder (and, for the study, once the quick reading is
        // written).
        let until = Instant::now() + Duration::from_secs(60);
        let started =
            || out.join(".swarm-lock").exists() && kept.iter().all(|k| out.join(k).exists());
        while !started() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(300));
        Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap();
        let sent = Instant::now();
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            sent.elapsed() < Duration::from_secs(20),
            "{args:?}: {:?}",
            sent.elapsed()
        );
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("interrupted"), "{err}");
        assert!(
            !out.join(".swarm-lock").exists(),
            "{args:?}: the lock is gone"
        );
        let mut left: Vec<String> = walk(out);
        left.sort();
        assert_eq!(left, kept, "{args:?}: {err}");
    }
}

/// SIGTERM stops `swarm simulate` at the next tick as it stops `swarm run`: the summary of
/// the run until then (`ended`: `interrupted`) and its `error.csv` are written whole, the
/// command says so and fails, and no lock is left.
#[test]
fn a_signalled_simulate_writes_the_summary_until_then() {
    use std::process::Command;
    use std::time::{Duration, Instant};
    let dir = TempDir::new("signalled-simulate");
    // The paper's team in a square 9 times as large: far from done within a second.
    let text = ok(&swarm(&["scenario"])).replace("size = [100.0, 100.0]", "size = [300.0, 300.0]");
    let file = dir.join("big.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let child = spawn("swarm", &["simulate", path(&file), "--out", path(&out)]);
    let until = Instant::now() + Duration::from_secs(60);
    while !out.join(".swarm-lock").exists() && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["ended"], "interrupted");
    assert_eq!(summary["completed"], false);
    let ticks = summary["ticks"].as_u64().unwrap();
    let rows = std::fs::read_to_string(out.join("error.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(
        ticks > 0 && rows as u64 == ticks + 1,
        "{ticks} ticks, {rows} lines"
    );
    assert!(!out.join(".swarm-lock").exists());
}

/// The files under `dir`, relative to it.
fn walk(dir: &Path) -> Vec<String> {
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            files.extend(walk(&p).into_iter().map(|f| format!("{name}/{f}")));
        } else {
            files.push(p.file_name().unwrap().to_string_lossy().to_string());
        }
    }
    files
}
