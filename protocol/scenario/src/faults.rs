//! Fault plans: which agents die when, the same for `swarm simulate` (the robot stops
//! acting and sharing) and `swarm run` (the launcher SIGKILLs the agent's process).

use serde::{Deserialize, Serialize};

/// Fault injection: agent `agent` dies (is killed) at tick `tick`, before it integrates
/// its coverage up to that tick. Written `AGENT@TICK` on command lines.
///
/// ```
/// use scenario::Death;
/// assert_eq!("2@500".parse::<Death>(), Ok(Death { agent: 2, tick: 500 }));
/// assert!("2-500".parse::<Death>().unwrap_err().contains("expected AGENT@TICK"));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Death {
    pub agent: usize,
    pub tick: u64,
}

impl std::fmt::Display for Death {
    /// `AGENT@TICK`, as parsed.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}@{}", self.agent, self.tick)
    }
}

impl std::str::FromStr for Death {
    type Err = String;

    /// `AGENT@TICK`, e.g. `2@500`.
    fn from_str(s: &str) -> Result<Death, String> {
        let (a, t) = s
            .split_once('@')
            .ok_or_else(|| format!("{s:?}: expected AGENT@TICK, e.g. 2@500"))?;
        Ok(Death {
            agent: a
                .trim()
                .parse()
                .map_err(|_| format!("{s:?}: AGENT must be a robot id"))?,
            tick: t
                .trim()
                .parse()
                .map_err(|_| format!("{s:?}: TICK must be a tick number"))?,
        })
    }
}

/// Refuses a kill that names an agent outside a team of `team`.
pub fn check_kills(kills: &[Death], team: usize) -> Result<(), String> {
    match kills.iter().find(|k| k.agent >= team) {
        Some(k) => Err(format!(
            "--kill {}@{}: no agent {} in a team of {team} (agents 0..{})",
            k.agent,
            k.tick,
            k.agent,
            team.saturating_sub(1)
        )),
        None => Ok(()),
    }
}

/// `count` distinct agents of a team of `team`, each killed at a tick drawn uniformly from
/// `1..=before`, from `seed`: the same plan for `swarm simulate` and `swarm run`.
pub fn random_kills(
    team: usize,
    count: usize,
    before: u64,
    seed: u64,
) -> Result<Vec<Death>, String> {
    use rand::seq::SliceRandom;
    use rand::{RngExt, SeedableRng};
    if count > team {
        return Err(format!(
            "--kill-random {count}: the team has only {team} agents"
        ));
    }
    if before == 0 {
        return Err("--kill-before must be at least 1".into());
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x6b69_6c6c_7365_6564);
    let mut agents: Vec<usize> = (0..team).collect();
    agents.shuffle(&mut rng);
    let mut kills: Vec<Death> = agents[..count]
        .iter()
        .map(|&agent| Death {
            agent,
            tick: rng.random_range(1..=before),
        })
        .collect();
    kills.sort_by_key(|k| (k.tick, k.agent));
    Ok(kills)
}

/// The kills of a run of `team` agents with seed `seed`, in tick order: `explicit` ones
/// (checked), and `random` more drawn by [`random_kills`] among the agents not named.
pub fn plan(
    explicit: &[Death],
    random: usize,
    before: u64,
    team: usize,
    seed: u64,
) -> Result<Vec<Death>, String> {
    check_kills(explicit, team)?;
    let mut kills = explicit.to_vec();
    if random > 0 {
        let drawn = random_kills(team, random, before, seed)?;
        kills.extend(
            drawn
                .into_iter()
                .filter(|r| !explicit.iter().any(|k| k.agent == r.agent)),
        );
    }
    kills.sort_by_key(|k| (k.tick, k.agent));
    Ok(kills)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plans_are_seeded_checked_and_ordered() {
        let a = plan(&[Death { agent: 3, tick: 9 }], 2, 50, 6, 7).unwrap();
        assert_eq!(
            a,
            plan(&[Death { agent: 3, tick: 9 }], 2, 50, 6, 7).unwrap()
        );
        assert!(
            a.windows(2)
                .all(|w| (w[0].tick, w[0].agent) <= (w[1].tick, w[1].agent))
        );
        assert!(
            a.iter()
                .all(|k| k.agent < 6 && (1..=50).contains(&k.tick) || k.tick == 9)
        );
        assert!(a.iter().filter(|k| k.agent == 3).count() == 1, "{a:?}");
        let err = plan(&[Death { agent: 6, tick: 1 }], 0, 50, 6, 7).unwrap_err();
        assert!(err.contains("no agent 6 in a team of 6"), "{err}");
        assert!(random_kills(4, 5, 10, 1).is_err());
        assert!(random_kills(4, 1, 0, 1).is_err());
    }
}
