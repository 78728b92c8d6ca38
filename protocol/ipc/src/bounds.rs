//! Bounds of the swarm processes' numeric flags, shared by `world`, `agent` and `swarm` as
//! clap value parsers: a value outside is refused by name before anything starts (a float
//! that overflows a `Duration` would otherwise panic deep inside a run).

/// `--realtime X`: simulated time runs at X times wall-clock, from a thousandth (a tick of
/// 0.2 takes 200 s) to a million.
pub const REALTIME: std::ops::RangeInclusive<f64> = 1e-3..=1e6;

/// The pace of `--realtime X`: simulated time `t` is due `t / X` seconds after the pace
/// began (no pace: always due). Used by the world and by `swarm simulate`.
pub struct Pace {
    realtime: Option<f64>,
    started: std::time::Instant,
}

impl Pace {
    /// A pace of `realtime` times wall-clock, from now.
    pub fn new(realtime: Option<f64>) -> Pace {
        Pace {
            realtime,
            started: std::time::Instant::now(),
        }
    }

    /// Sleeps until simulated time `time` is due (at most an hour).
    pub fn wait_for(&self, time: f64) {
        let Some(x) = self.realtime else {
            return;
        };
        // Bounded flags keep this finite; a time beyond what an Instant holds is never due.
        let due = std::time::Duration::try_from_secs_f64(time / x)
            .ok()
            .and_then(|d| self.started.checked_add(d));
        let now = std::time::Instant::now();
        if let Some(wait) = due.and_then(|due| due.checked_duration_since(now)) {
            std::thread::sleep(wait.min(std::time::Duration::from_secs(3600)));
        }
    }
}

/// Waits given in seconds: more than zero, at most an hour.
pub const SECONDS: std::ops::RangeInclusive<f64> = f64::MIN_POSITIVE..=3600.0;

fn within(s: &str, range: &std::ops::RangeInclusive<f64>, what: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if x.is_finite() && range.contains(&x) {
        Ok(x)
    } else {
        Err(format!("{what}, got {s}"))
    }
}

/// Parses `--realtime`.
pub fn realtime(s: &str) -> Result<f64, String> {
    within(
        s,
        &REALTIME,
        &format!(
            "must be between {:e} and {:e}",
            REALTIME.start(),
            REALTIME.end()
        ),
    )
}

/// Parses a wait in seconds.
pub fn seconds(s: &str) -> Result<f64, String> {
    within(s, &SECONDS, "must be more than 0 and at most 3600 seconds")
}

#[cfg(test)]
mod tests {
    #[test]
    fn only_values_within_the_bounds_parse() {
        assert_eq!(super::realtime("2"), Ok(2.0));
        for bad in ["1e-30", "0", "-2", "inf", "NaN", "2e6", "x"] {
            assert!(super::realtime(bad).is_err(), "{bad}");
        }
        assert_eq!(super::seconds("1.5"), Ok(1.5));
        for bad in ["0", "-1", "1e300", "nan"] {
            assert!(super::seconds(bad).is_err(), "{bad}");
        }
    }
}
