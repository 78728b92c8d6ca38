//! Flags turned back into an argv: how whoever starts a process of the swarm (`swarm run`)
//! writes the command line that the process's own flag struct parses (`WorldArgs`,
//! `AgentArgs`, `swarm monitor`'s), so that each flag is spelt in one place.

use std::ffi::OsString;
use std::path::Path;

/// An argv being written, flag by flag.
#[derive(Debug, Default)]
pub struct Argv(Vec<OsString>);

impl Argv {
    pub fn new() -> Argv {
        Argv::default()
    }

    /// `--name`, if `on`.
    pub fn switch(&mut self, name: &str, on: bool) -> &mut Argv {
        if on {
            self.0.push(name.into());
        }
        self
    }

    /// `--name VALUE` (two words, as people write them and as `/proc/<pid>/cmdline` is read
    /// by the tools that look for a swarm's processes).
    pub fn value(&mut self, name: &str, value: impl Into<OsString>) -> &mut Argv {
        self.0.push(name.into());
        self.0.push(value.into());
        self
    }

    /// `--name=PATH`, if there is a path: one word, so that a path that starts with a dash
    /// (`-runs/a`) is still the flag's value.
    pub fn path(&mut self, name: &str, path: Option<&Path>) -> &mut Argv {
        if let Some(p) = path {
            let mut word = OsString::from(name);
            word.push("=");
            word.push(p);
            self.0.push(word);
        }
        self
    }

    /// `--name VALUE`, if there is a value.
    pub fn maybe(&mut self, name: &str, value: Option<impl Into<OsString>>) -> &mut Argv {
        if let Some(v) = value {
            self.value(name, v);
        }
        self
    }

    /// Words as they are (flags another struct spelt: `logs::LogArgs::to_argv`).
    pub fn words(&mut self, words: impl IntoIterator<Item = OsString>) -> &mut Argv {
        self.0.extend(words);
        self
    }

    /// The argv, ending with the scenario file, if any, after `--` (so that a path that
    /// starts with a dash is still the scenario).
    pub fn with_scenario(mut self, scenario: Option<&Path>) -> Vec<OsString> {
        if let Some(file) = scenario {
            self.0.push("--".into());
            self.0.push(file.into());
        }
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_come_in_order_and_the_scenario_last() {
        let mut a = Argv::new();
        a.value("--swarm", "s1")
            .switch("--referee", true)
            .switch("--standby", false);
        a.maybe("--stats", None::<&str>)
            .maybe("--kill", Some("2@5"))
            .path("--out", Some(Path::new("-runs/a")))
            .path("--error-file", None);
        let argv = a.with_scenario(Some(Path::new("-odd.toml")));
        let words: Vec<&str> = argv.iter().map(|w| w.to_str().unwrap()).collect();
        assert_eq!(
            words,
            [
                "--swarm",
                "s1",
                "--referee",
                "--kill",
                "2@5",
                "--out=-runs/a",
                "--",
                "-odd.toml"
            ]
        );
    }
}
