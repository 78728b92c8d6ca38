//! A study of readings (`swarm study`): the Fig. 7 experiment, both strategies from the
//! same seeds, under each named reading of the paper, a reading being a set of dotted
//! scenario keys put over one scenario. Its files: `readings.toml` (the readings, as
//! given), one experiment folder per reading (`runs.csv`, `summary.json`), and `study.json`
//! and `study.md`, computed from those folders alone, so that shards merged give the same
//! bytes as the study run in one go.

use std::collections::BTreeSet;
use std::path::Path;

use coverage::StrategyKind;
use scenario::Scenario;
use serde::{Deserialize, Serialize};

use crate::experiment::ExperimentFiles;
use crate::runs::RunRow;
use crate::stats::StrategyStats;
use crate::summary::{write_json, write_whole};

/// The largest readings file read.
const MAX_READINGS_BYTES: usize = 1 << 20;

/// The paper's Section IV means (2000 runs per strategy).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperMeans {
    pub hierarchical_time: f64,
    pub hierarchical_path: f64,
    pub nearest_time: f64,
    pub nearest_path: f64,
}

/// 989, 1730, 1278 and 2838 (Section IV).
pub const PAPER: PaperMeans = PaperMeans {
    hierarchical_time: 989.0,
    hierarchical_path: 1730.0,
    nearest_time: 1278.0,
    nearest_path: 2838.0,
};

/// The goal a reading is measured against: each of the paper's four means within this
/// fraction, and nearest's mean path at least [`GOAL_PATH_RATIO`] times hierarchical's.
pub const GOAL_DISTANCE: f64 = 0.10;
pub const GOAL_PATH_RATIO: f64 = 1.45;

/// One named reading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reading {
    /// A name made of letters, digits, `-` and `_` (it names the reading's folder).
    pub name: String,
    /// What the reading is, in a sentence.
    #[serde(default)]
    pub about: String,
    /// The dotted scenario keys it sets ([`Scenario::with_settings`]); empty: the scenario
    /// as it is.
    #[serde(default)]
    pub set: toml::Table,
}

/// A readings file: `[[reading]]` tables, in the order the study reports them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Readings {
    pub reading: Vec<Reading>,
}

impl Readings {
    /// Parses a readings file: its tables and the readings' names (each unique, fit to
    /// name a folder). [`Readings::scenarios`] checks what they set.
    pub fn parse(text: &str) -> Result<Readings, String> {
        if text.len() > MAX_READINGS_BYTES {
            return Err("larger than 1 MiB, which no readings file is".into());
        }
        let readings: Readings = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| format!("line {}: ", 1 + text[..s.start].matches('\n').count()))
                .unwrap_or_default();
            format!("{line}{}", e.message())
        })?;
        if readings.reading.is_empty() {
            return Err("no [[reading]]: a study needs at least one".into());
        }
        let mut names = BTreeSet::new();
        for (i, r) in readings.reading.iter().enumerate() {
            let ok = |c: char| c.is_ascii_alphanumeric() || c == '-' || c == '_';
            if r.name.is_empty() || r.name.len() > 64 || !r.name.chars().all(ok) {
                return Err(format!(
                    "reading[{i}]: name {:?} must be 1 to 64 letters, digits, '-' or '_'",
                    r.name
                ));
            }
            if !names.insert(r.name.as_str()) {
                return Err(format!("reading[{i}]: the name {:?} is used twice", r.name));
            }
        }
        Ok(readings)
    }

    /// Reads a readings file ([`Readings::parse`]) and gives its text too; errors name the
    /// file.
    pub fn load(path: &Path) -> Result<(Readings, String), String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read readings file {}: {e}", path.display()))?;
        let readings = Readings::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok((readings, text))
    }

    /// The scenario of each reading over `base`; the error names the reading and the key.
    pub fn scenarios(&self, base: &Scenario) -> Result<Vec<Scenario>, String> {
        self.reading
            .iter()
            .map(|r| {
                base.with_settings(&r.set)
                    .map_err(|e| format!("reading {:?}: {e}", r.name))
            })
            .collect()
    }
}

/// `(ours − paper) / paper` for each of the four means.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperDistance {
    pub hierarchical_time: f64,
    pub hierarchical_path: f64,
    pub nearest_time: f64,
    pub nearest_path: f64,
}

impl PaperDistance {
    /// The largest of the four, in absolute value.
    pub fn worst(&self) -> f64 {
        [
            self.hierarchical_time,
            self.hierarchical_path,
            self.nearest_time,
            self.nearest_path,
        ]
        .iter()
        .fold(0.0, |w, d| w.max(d.abs()))
    }
}

/// Per seed, hierarchical against nearest: the fraction of seeds, among those both
/// completed, where hierarchical's total path (time) is the lower.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Paired {
    pub pairs: usize,
    pub hierarchical_path_lower: f64,
    pub hierarchical_time_lower: f64,
}

impl Paired {
    fn of(rows: &[RunRow]) -> Paired {
        let of = |s: StrategyKind| {
            rows.iter()
                .filter(move |r| r.strategy == s && r.completed)
                .map(|r| (r.run, r))
                .collect::<std::collections::BTreeMap<u64, &RunRow>>()
        };
        let (h, n) = (of(StrategyKind::Hierarchical), of(StrategyKind::Nearest));
        let pairs: Vec<(&RunRow, &RunRow)> = h
            .iter()
            .filter_map(|(run, a)| n.get(run).map(|b| (*a, *b)))
            .collect();
        let fraction = |lower: &dyn Fn(&RunRow, &RunRow) -> bool| {
            if pairs.is_empty() {
                0.0
            } else {
                pairs.iter().filter(|(a, b)| lower(a, b)).count() as f64 / pairs.len() as f64
            }
        };
        Paired {
            pairs: pairs.len(),
            hierarchical_path_lower: fraction(&|a, b| a.path_total < b.path_total),
            hierarchical_time_lower: fraction(&|a, b| a.t_complete < b.t_complete),
        }
    }
}

/// One reading's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReadingResult {
    pub name: String,
    pub about: String,
    pub set: toml::Table,
    pub hierarchical: StrategyStats,
    pub nearest: StrategyStats,
    /// The sweep strategy's, in a study run with it (`--strategy all`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<StrategyStats>,
    /// Nearest's mean over hierarchical's (`None` without completed runs of both).
    pub path_ratio: Option<f64>,
    pub time_ratio: Option<f64>,
    pub relative_to_paper: Option<PaperDistance>,
    pub paired: Paired,
    /// Every mean within [`GOAL_DISTANCE`] of the paper's and the path ratio at least
    /// [`GOAL_PATH_RATIO`], with every run complete.
    pub meets_goal: bool,
}

/// `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Study {
    pub runs_per_strategy: u64,
    pub seed: u64,
    /// Which share of the runs the study holds; absent: all of them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<crate::Shard>,
    pub paper: PaperMeans,
    pub goal: String,
    /// The reading whose worst distance to the paper's four means is smallest.
    pub closest: Option<String>,
    pub readings: Vec<ReadingResult>,
}

impl Study {
    /// The study of `readings`, reading `i` run as experiment `experiments[i]` (both
    /// strategies).
    pub fn of(readings: &Readings, experiments: &[ExperimentFiles]) -> Result<Study, String> {
        let first = experiments.first().ok_or("a study without readings")?;
        let mut results = Vec::new();
        for (r, e) in readings.reading.iter().zip(experiments) {
            let stats = |s: StrategyKind| {
                e.summary.strategies.get(&s).cloned().ok_or_else(|| {
                    format!(
                        "reading {:?}: no {s} runs: a study runs both strategies",
                        r.name
                    )
                })
            };
            let (h, n) = (
                stats(StrategyKind::Hierarchical)?,
                stats(StrategyKind::Nearest)?,
            );
            let means = |s: &StrategyStats| Some((s.time?.mean, s.path?.mean));
            let both = means(&h).zip(means(&n));
            let relative_to_paper = both.map(|((ht, hp), (nt, np))| PaperDistance {
                hierarchical_time: ht / PAPER.hierarchical_time - 1.0,
                hierarchical_path: hp / PAPER.hierarchical_path - 1.0,
                nearest_time: nt / PAPER.nearest_time - 1.0,
                nearest_path: np / PAPER.nearest_path - 1.0,
            });
            let path_ratio = both.map(|((_, hp), (_, np))| np / hp);
            let meets_goal = h.incomplete == 0
                && n.incomplete == 0
                && relative_to_paper.is_some_and(|d| d.worst() <= GOAL_DISTANCE)
                && path_ratio.is_some_and(|p| p >= GOAL_PATH_RATIO);
            results.push(ReadingResult {
                name: r.name.clone(),
                about: r.about.clone(),
                set: r.set.clone(),
                path_ratio,
                time_ratio: both.map(|((ht, _), (nt, _))| nt / ht),
                relative_to_paper,
                paired: Paired::of(&e.rows),
                meets_goal,
                hierarchical: h,
                nearest: n,
                sweep: e.summary.strategies.get(&StrategyKind::Sweep).cloned(),
            });
        }
        let closest = results
            .iter()
            .filter_map(|r| Some((r.relative_to_paper?.worst(), &r.name)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, n)| n.clone());
        Ok(Study {
            runs_per_strategy: first.summary.runs_per_strategy,
            seed: first.summary.seed,
            shard: first.summary.shard,
            paper: PAPER,
            goal: format!(
                "each of the paper's four means within {:.0} % and nearest's mean path at \
                 least {GOAL_PATH_RATIO} times hierarchical's, every run complete",
                GOAL_DISTANCE * 100.0
            ),
            closest,
            readings: results,
        })
    }

    /// `study.md`: the table of every reading, and which comes closest to the paper.
    pub fn markdown(&self) -> String {
        let mut md = String::new();
        self.md_heading(&mut md);
        self.md_paper_strategies(&mut md);
        self.md_sweep(&mut md);
        self.md_verdict(&mut md);
        self.md_what_each_sets(&mut md);
        md
    }

    /// The title, the paper's figures and the goal.
    fn md_heading(&self, md: &mut String) {
        md.push_str(&format!(
            "# Readings study: {} runs per strategy and reading, seeds {} to {}\n\n",
            self.runs_per_strategy,
            self.seed,
            self.seed
                .wrapping_add(self.runs_per_strategy.saturating_sub(1))
        ));
        md.push_str(&format!(
            "Paper (2000 runs per strategy): hierarchical {} / {} (time / path), nearest {} / {}; \
             nearest / hierarchical path {:.2}, time {:.2}.\n\nGoal: {}.\n\n",
            PAPER.hierarchical_time,
            PAPER.hierarchical_path,
            PAPER.nearest_time,
            PAPER.nearest_path,
            PAPER.nearest_path / PAPER.hierarchical_path,
            PAPER.nearest_time / PAPER.hierarchical_time,
            self.goal
        ));
    }

    /// The table of the paper's two strategies under every reading.
    fn md_paper_strategies(&self, md: &mut String) {
        let pct = |v: f64| format!("{:+.1} %", v * 100.0);
        md.push_str(
            "| reading | hierarchical time | hierarchical path | nearest time | nearest path \
             | path ratio | time ratio | vs paper (h time, h path, n time, n path) | worst \
             | h path lower | h time lower | incomplete |\n",
        );
        md.push_str("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|\n");
        for r in &self.readings {
            let (vs, worst) = r.relative_to_paper.map_or(("-".into(), "-".into()), |d| {
                (
                    format!(
                        "{}, {}, {}, {}",
                        pct(d.hierarchical_time),
                        pct(d.hierarchical_path),
                        pct(d.nearest_time),
                        pct(d.nearest_path)
                    ),
                    format!("{:.1} %", d.worst() * 100.0),
                )
            });
            md.push_str(&format!(
                "| `{}`{} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {} / {} |\n",
                r.name,
                if r.meets_goal { " (goal met)" } else { "" },
                mean_pm(r.hierarchical.time),
                mean_pm(r.hierarchical.path),
                mean_pm(r.nearest.time),
                mean_pm(r.nearest.path),
                ratio(r.path_ratio),
                ratio(r.time_ratio),
                vs,
                worst,
                r.paired.hierarchical_path_lower,
                r.paired.hierarchical_time_lower,
                r.hierarchical.incomplete + r.nearest.incomplete,
                r.hierarchical.runs + r.nearest.runs,
            ));
        }
        md.push_str(
            "\nMeans ± their standard errors over the completed runs. Ratios: nearest's mean \
             over hierarchical's. \"h path lower\": the fraction of seeds, of those both \
             strategies completed, where hierarchical's total path was the lower (the same \
             for time).\n\n",
        );
    }

    /// The sweep under every reading, if it was run.
    fn md_sweep(&self, md: &mut String) {
        if self.readings.iter().all(|r| r.sweep.is_none()) {
            return;
        }
        md.push_str(
            "The sweep strategy (not the paper's) under each reading, from the same \
             seeds:\n\n| reading | sweep time | sweep path | T / T_LB | over-coverage \
             | incomplete |\n|---|---:|---:|---:|---:|---:|\n",
        );
        for r in &self.readings {
            let Some(sw) = &r.sweep else { continue };
            let mean = |s: Option<crate::Stats>| s.map_or("-".into(), |s| format!("{:.2}", s.mean));
            md.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} / {} |\n",
                r.name,
                mean_pm(sw.time),
                mean_pm(sw.path),
                mean(sw.time_over_lower_bound),
                mean(sw.over_coverage),
                sw.incomplete,
                sw.runs
            ));
        }
        md.push('\n');
    }

    /// Which reading comes closest to the paper, and which meet the goal.
    fn md_verdict(&self, md: &mut String) {
        if let Some(c) = self
            .readings
            .iter()
            .find(|r| Some(&r.name) == self.closest.as_ref())
        {
            let d = c.relative_to_paper.map_or(0.0, |d| d.worst());
            md.push_str(&format!(
                "Closest to the paper: `{}`, its worst mean {:.1} % from the paper's, path \
                 ratio {}.\n",
                c.name,
                d * 100.0,
                ratio(c.path_ratio)
            ));
        }
        let met: Vec<&str> = self
            .readings
            .iter()
            .filter(|r| r.meets_goal)
            .map(|r| r.name.as_str())
            .collect();
        if met.is_empty() {
            md.push_str("No reading meets the goal.\n");
        } else {
            md.push_str(&format!(
                "Readings that meet the goal: `{}`.\n",
                met.join("`, `")
            ));
        }
    }

    /// Every reading's description and the scenario keys it sets.
    fn md_what_each_sets(&self, md: &mut String) {
        md.push_str("\nWhat each reading sets:\n\n");
        for r in &self.readings {
            let set = if r.set.is_empty() {
                "nothing (the scenario as given)".to_string()
            } else {
                let pairs: Vec<String> = dotted_pairs(&r.set)
                    .iter()
                    .map(|(k, v)| format!("`{k} = {v}`"))
                    .collect();
                pairs.join(", ")
            };
            md.push_str(&format!(
                "* `{}`: {}. Sets {set}.\n",
                r.name,
                r.about.trim_end_matches('.')
            ));
        }
    }

    /// Writes `study.json` and `study.md` into `dir`, each whole or not at all.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        write_json(&dir.join("study.json"), self)?;
        write_whole(&dir.join("study.md"), self.markdown().as_bytes())
    }
}

/// Every leaf of `table` as a dotted key and its value in TOML.
fn dotted_pairs(table: &toml::Table) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (k, v) in table {
        match v {
            toml::Value::Table(t) => out.extend(
                dotted_pairs(t)
                    .into_iter()
                    .map(|(k2, v)| (format!("{k}.{k2}"), v)),
            ),
            _ => out.push((k.clone(), v.to_string())),
        }
    }
    out
}

/// A study's files: the readings file as given, one experiment per reading, and the study
/// computed from them.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyFiles {
    pub readings_text: String,
    pub readings: Readings,
    pub experiments: Vec<ExperimentFiles>,
}

impl StudyFiles {
    /// The names of the files a study writes into its folder (the readings' folders
    /// besides).
    pub const FILES: [&'static str; 3] = ["readings.toml", "study.json", "study.md"];

    /// Writes each reading's experiment into the folder named after it, then
    /// [`StudyFiles::write_study`].
    pub fn write(&self, dir: &Path) -> Result<Study, String> {
        for (r, e) in self.readings.reading.iter().zip(&self.experiments) {
            e.write(&dir.join(&r.name)).map_err(|e| e.to_string())?;
        }
        self.write_study(dir)
    }

    /// Writes `readings.toml`, `study.json` and `study.md` (each whole or not at all); the
    /// readings' folders are written as each reading completes.
    pub fn write_study(&self, dir: &Path) -> Result<Study, String> {
        let io = |e: std::io::Error| e.to_string();
        write_whole(&dir.join("readings.toml"), self.readings_text.as_bytes()).map_err(io)?;
        let study = Study::of(&self.readings, &self.experiments)?;
        study.write(dir).map_err(io)?;
        Ok(study)
    }

    /// The whole study from the folders of its shards (`swarm study --shard K/N`): the
    /// same readings file in each, every reading's experiment merged
    /// ([`ExperimentFiles::merge`]).
    pub fn merge(dirs: &[std::path::PathBuf]) -> Result<StudyFiles, String> {
        let Some(first) = dirs.first() else {
            return Err("no study folders to merge".into());
        };
        let (readings, readings_text) = Readings::load(&first.join("readings.toml"))?;
        for d in &dirs[1..] {
            let (other, _) = Readings::load(&d.join("readings.toml"))?;
            if other != readings {
                return Err(format!(
                    "{} and {} are not shards of one study: their readings.toml differ",
                    first.display(),
                    d.display()
                ));
            }
        }
        let experiments = readings
            .reading
            .iter()
            .map(|r| {
                let parts: Vec<_> = dirs.iter().map(|d| d.join(&r.name)).collect();
                ExperimentFiles::merge(&parts).map_err(|e| format!("reading {:?}: {e}", r.name))
            })
            .collect::<Result<Vec<_>, String>>()?;
        Ok(StudyFiles {
            readings_text,
            readings,
            experiments,
        })
    }
}

/// A mean ± its standard error, to the unit ("-" if no run completed).
fn mean_pm(stats: Option<crate::Stats>) -> String {
    stats.map_or("-".to_string(), |st| {
        format!("{:.0} ± {:.0}", st.mean, st.std_error)
    })
}

/// A ratio to two decimals ("-" if there is none).
fn ratio(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.2}"))
}
