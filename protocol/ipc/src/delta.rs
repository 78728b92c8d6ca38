//! The delta exchange of maps: what an agent's state sample carries of its collection, and
//! how a reader merges it straight from shared memory.
//!
//! The paper's sharing rule (Section II) hands a met robot the whole collection and keeps,
//! of each map, the newer copy. Sent whole that is `N` maps per robot per tick. But two
//! copies of robot `m`'s map differ only in the tiles whose version exceeds the older
//! copy's label ([`CoverageMap`]), so a sample only needs, per map, the tiles that changed
//! after the oldest label any possible reader holds:
//!
//! - the writer knows who can read it at tick `k` (the peers within `r_c` of the poses of
//!   `k`, which every agent has) and what they held at least: the labels of their samples
//!   of tick `k − 1` (labels only grow, so a reader holds at least those at tick `k`);
//! - a reader surely takes map `m` from another peer it meets when that peer's copy is
//!   newer (its owner, which labels its map with the tick, or a peer whose copy was newer
//!   already at `k − 1`): such a reader needs nothing of map `m` from this sample;
//! - per map it writes `from_m`, the smallest label of the readers that need it (or 0 when
//!   such a reader is unknown), and every tile with a version above `from_m`;
//! - a reader whose copy of map `m` is older than the sample's takes the tiles newer than
//!   its own label, which the sample holds whenever `from_m ≤` that label. The result is
//!   the sample's copy exactly, as the whole-collection exchange would give it.
//!
//! Layout of a payload (`u32` words), for a team of `N`:
//! `labels[N]`, then per map `m`: `from_m`, `count_m`, and `count_m` tiles of
//! `[index, version, 64 values as f32 bits]`, in increasing index order. Everything is
//! checked before anything is taken; a sample that fails a check changes nothing.

use std::mem::MaybeUninit;

use coverage::grid::TILE_CELLS;
use coverage::{CoverageMap, PeerMaps};
use nalgebra::Vector2;

use crate::invalid::Invalid;

/// Words of one tile in a payload: index, version, values.
pub const TILE_WORDS: usize = 2 + TILE_CELLS;

/// The largest payload a team of `team` robots with `tiles` tiles per map can need (every
/// tile of every map), in words.
pub fn max_words(team: usize, tiles: usize) -> usize {
    team + team * (2 + tiles * TILE_WORDS)
}

fn label_word(label: u64) -> u32 {
    u32::try_from(label).expect("scenario::MAX_TICKS keeps labels within u32")
}

/// What a writer knows of its possible readers: the labels each peer's last sample carried
/// (and that sample's tick), and its own map's label in its own last sample.
#[derive(Clone, Debug)]
pub struct Writer {
    owner: usize,
    own_published: u64,
    heard: Vec<Option<(u64, Vec<u32>)>>,
}

impl Writer {
    /// The writer of robot `owner`'s samples in a team of `team`, having heard nothing.
    pub fn new(team: usize, owner: usize) -> Writer {
        Writer {
            owner,
            own_published: 0,
            heard: vec![None; team],
        }
    }

    /// Peer `peer`'s sample of `tick` carried `labels` (checked by [`labels`]): what the
    /// peer holds at least from then on.
    pub fn heard(&mut self, peer: usize, tick: u64, labels: &[u32]) {
        match &mut self.heard[peer] {
            Some((k, held)) if held.len() == labels.len() => {
                *k = tick;
                held.copy_from_slice(labels);
            }
            slot => *slot = Some((tick, labels.to_vec())),
        }
    }

    /// Per map, the label after which the sample of `tick` carries every changed tile
    /// (`from_m`). For each of its readers (the live peers within `r_c`, see
    /// [`Meetings`]) the sample must reach back to the reader's copy of map `m` (the
    /// label in the reader's sample of `tick − 1`, or 0 for a reader not heard then: it
    /// may hold nothing), unless the reader surely takes map `m` from another peer it
    /// meets: one whose copy is newer (or as new with a smaller id) by what its sample of
    /// `tick − 1` said, or `m`'s owner, which covered at `tick − 1`, is alive, and so
    /// labels its map `tick` before publishing. A map no reader takes from this sample
    /// gets `from_m` = its label: no tiles.
    ///
    /// The own map always carries at least the tiles changed since the writer's previous
    /// sample, so that a monitor following every sample misses nothing. `full` asks for
    /// every tile of every map (`from_m = 0`).
    pub fn plan(
        &self,
        maps: &[CoverageMap],
        tick: u64,
        meetings: &Meetings<'_>,
        full: bool,
    ) -> Vec<u64> {
        let team = maps.len();
        let mut from: Vec<u64> = maps.iter().map(CoverageMap::label).collect();
        from[self.owner] = from[self.owner].min(self.own_published);
        if full {
            from.fill(0);
            return from;
        }
        let last = |j: usize| match &self.heard[j] {
            Some((k, labels)) if k + 1 == tick => Some(labels.as_slice()),
            _ => None,
        };
        // Owners whose map is labelled `tick` in their sample of `tick` (read only when
        // meetings are certain).
        let fresh: Vec<bool> = if meetings.certain {
            (0..team)
                .map(|j| meetings.alive(j) && last(j).is_some_and(|l| u64::from(l[j]) + 1 == tick))
                .collect()
        } else {
            Vec::new()
        };
        let mut sources: Vec<(usize, &[u32])> = Vec::with_capacity(team);
        for r in meetings.readers_of(self.owner) {
            let held = last(r);
            // The other peers `r` meets, listed the first time a map needs them.
            let mut listed = false;
            for (m, f) in from.iter_mut().enumerate() {
                let mine = maps[m].label();
                // The writer's own map and the reader's own (it may have lost it) are never
                // surely taken elsewhere, nor is anything when meetings are uncertain.
                let elsewhere = m != self.owner
                    && m != r
                    && meetings.certain
                    && ((fresh[m] && meetings.meet(r, m)) || {
                        if !listed {
                            sources.clear();
                            sources.extend(
                                (0..team)
                                    .filter(|&p| p != r && p != self.owner && meetings.meet(r, p))
                                    .filter_map(|p| last(p).map(|l| (p, l))),
                            );
                            listed = true;
                        }
                        sources.iter().any(|(p, l)| {
                            let theirs = u64::from(l[m]);
                            theirs > mine || (theirs == mine && *p < self.owner)
                        })
                    });
                if !elsewhere {
                    *f = (*f).min(held.map_or(0, |l| u64::from(l[m])));
                }
            }
        }
        from
    }

    /// The sample planned was published with `maps`.
    pub fn published(&mut self, maps: &[CoverageMap]) {
        self.own_published = maps[self.owner].label();
    }
}

/// Who meets whom at one tick, as every agent can tell from the tick's poses: the robots
/// alive then (`positions[j]` is `None` for the others) and `r_c`, with the meeting's own
/// range test (`coverage::within_range`).
#[derive(Clone, Copy, Debug)]
pub struct Meetings<'a> {
    pub positions: &'a [Option<Vector2<f64>>],
    pub comm_radius: f64,
    /// Every live pair within `r_c` meets, at this tick (the scenario's `meeting =
    /// "while_in_range"` and `exchange = "same_tick"`). Otherwise pairs within `r_c` only
    /// may meet (`"on_entry"`, or `"next_tick"`, where a peer may die before its sample is
    /// read), and [`Writer::plan`] assumes nothing of where a reader takes its maps.
    pub certain: bool,
}

impl Meetings<'_> {
    fn alive(&self, j: usize) -> bool {
        self.positions[j].is_some()
    }

    /// Whether live robots `a` and `b` are within `r_c` of each other.
    fn meet(&self, a: usize, b: usize) -> bool {
        match (self.positions[a], self.positions[b]) {
            (Some(pa), Some(pb)) => coverage::within_range(pa, pb, self.comm_radius),
            _ => false,
        }
    }

    /// The peers that may read robot `writer`'s sample.
    pub fn readers_of(&self, writer: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.positions.len()).filter(move |&j| j != writer && self.meet(writer, j))
    }
}

/// Words the payload of `maps` with `from` (see [`Writer::plan`]) takes.
pub fn words(maps: &[CoverageMap], from: &[u64]) -> usize {
    maps.len()
        + maps
            .iter()
            .zip(from)
            .map(|(map, &f)| 2 + map.tiles_changed_since(f).count() * TILE_WORDS)
            .sum::<usize>()
}

/// Writes the payload of `maps` with `from` into `out` (of exactly [`words`] words).
pub fn write(maps: &[CoverageMap], from: &[u64], out: &mut [MaybeUninit<u32>]) {
    let (labels, mut rest) = out.split_at_mut(maps.len());
    for (slot, map) in labels.iter_mut().zip(maps) {
        slot.write(label_word(map.label()));
    }
    for (map, &f) in maps.iter().zip(from) {
        // The head, its count of tiles written once they are.
        let (head, mut body) = rest.split_at_mut(2);
        head[0].write(label_word(f));
        let mut count = 0;
        for t in map.tiles_changed_since(f) {
            let (tile, after) = body.split_at_mut(TILE_WORDS);
            tile[0].write(t as u32);
            tile[1].write(label_word(map.tile_version(t)));
            for (slot, v) in tile[2..].iter_mut().zip(map.tile(t)) {
                slot.write(v.to_bits());
            }
            body = after;
            count += 1;
        }
        head[1].write(count);
        rest = body;
    }
    debug_assert!(rest.is_empty(), "the payload was sized by `words`");
}

/// The payload of `maps` with `from`, as a vector: for transports other than a loaned
/// shared-memory sample (which [`write()`] fills in place), benchmarks and tests.
#[allow(unsafe_code)]
pub fn payload(maps: &[CoverageMap], from: &[u64]) -> Vec<u32> {
    let mut out = vec![MaybeUninit::uninit(); words(maps, from)];
    write(maps, from, &mut out);
    // SAFETY: `write` wrote every word.
    out.into_iter()
        .map(|w| unsafe { w.assume_init() })
        .collect()
}

/// The labels at the head of a payload, checked against the sample's tick.
pub fn labels(payload: &[u32], team: usize, tick: u64) -> Result<&[u32], Invalid> {
    let labels = payload
        .get(..team)
        .ok_or(Invalid::Shape("state payload length"))?;
    if let Some(l) = labels.iter().find(|l| u64::from(**l) > tick) {
        return Err(Invalid::Stale {
            tick: u64::from(*l),
            expected: tick,
        });
    }
    Ok(labels)
}

/// One map of a checked payload.
#[derive(Clone, Copy, Debug)]
pub struct MapDelta<'a> {
    pub label: u64,
    /// Every tile changed after this label is in `tiles`.
    pub from: u64,
    tiles: &'a [u32],
}

/// One tile of a [`MapDelta`].
pub struct TileDelta<'a> {
    pub index: usize,
    pub version: u64,
    values: &'a [u32],
}

impl TileDelta<'_> {
    /// Checks the tile's values: finite and non-negative.
    pub fn check(&self) -> Result<(), Invalid> {
        // Below the bits of +infinity: finite and positive (or +0); and -0.
        let fine = |b: u32| b < 0x7f80_0000 || b == 0x8000_0000;
        if self.values.iter().all(|b| fine(*b)) {
            Ok(())
        } else {
            Err(Invalid::NonFinite("coverage value"))
        }
    }

    /// The tile's values, as they are (see [`TileDelta::check`]).
    fn unchecked_values(&self) -> [f32; TILE_CELLS] {
        let mut tile = [0f32; TILE_CELLS];
        for (dst, src) in tile.iter_mut().zip(self.values) {
            *dst = f32::from_bits(*src);
        }
        tile
    }
}

impl<'a> MapDelta<'a> {
    pub fn tiles(&self) -> impl Iterator<Item = TileDelta<'a>> + 'a {
        self.tiles.chunks_exact(TILE_WORDS).map(|w| TileDelta {
            index: w[0] as usize,
            version: u64::from(w[1]),
            values: &w[2..],
        })
    }

    /// Whether the tiles a copy labelled `held` lacks are all here.
    pub fn completes(&self, held: u64) -> bool {
        self.from <= held
    }

    /// Whether every tile of the map is here (what a map with label 0 needs none of).
    pub fn is_whole(&self) -> bool {
        self.from == 0 || self.label == 0
    }

    /// Checks the values of the tiles newer than `held` (what a copy labelled `held` would
    /// take), before anything of them is written.
    pub fn check_newer(&self, held: u64) -> Result<(), Invalid> {
        self.tiles()
            .filter(|t| t.version > held)
            .try_for_each(|t| t.check())
    }

    /// Brings `map` up to this copy: writes the tiles newer than its label (checked with
    /// [`MapDelta::check_newer`] first) and the label; calls `changed` with each tile.
    fn write_newer(&self, map: &mut CoverageMap, changed: &mut dyn FnMut(usize)) {
        let held = map.label();
        for t in self.tiles().filter(|t| t.version > held) {
            map.write_tile(t.index, t.version, &t.unchecked_values());
            changed(t.index);
        }
        map.set_label(self.label);
    }
}

/// A state payload whose structure has been checked whole: labels within the tick, `from`
/// within each label, tile indices in range and increasing, versions in `(from, label]`,
/// and no word left over.
#[derive(Debug)]
pub struct Delta<'a> {
    maps: Vec<MapDelta<'a>>,
}

impl<'a> Delta<'a> {
    /// Checks `payload` (a sample of `tick` from a team of `team`, `tiles` tiles per map).
    pub fn parse(
        payload: &'a [u32],
        team: usize,
        tiles: usize,
        tick: u64,
    ) -> Result<Delta<'a>, Invalid> {
        let labels = labels(payload, team, tick)?;
        let mut at = team;
        let mut maps = Vec::with_capacity(team);
        for label in labels {
            let label = u64::from(*label);
            let head = payload
                .get(at..at + 2)
                .ok_or(Invalid::Shape("state payload length"))?;
            let (from, count) = (u64::from(head[0]), head[1] as usize);
            if from > label {
                return Err(Invalid::Shape("delta starts after its map's label"));
            }
            if count > tiles {
                return Err(Invalid::Shape("more tiles than a map has"));
            }
            let body = payload
                .get(at + 2..at + 2 + count * TILE_WORDS)
                .ok_or(Invalid::Shape("state payload length"))?;
            let mut last = None;
            for w in body.chunks_exact(TILE_WORDS) {
                let (index, version) = (w[0] as usize, u64::from(w[1]));
                if index >= tiles || last.is_some_and(|l| index <= l) {
                    return Err(Invalid::Shape("tile index"));
                }
                if version <= from || version > label {
                    return Err(Invalid::Shape("tile version outside its delta"));
                }
                last = Some(index);
            }
            maps.push(MapDelta {
                label,
                from,
                tiles: body,
            });
            at += 2 + count * TILE_WORDS;
        }
        if at != payload.len() {
            return Err(Invalid::Shape("state payload length"));
        }
        Ok(Delta { maps })
    }

    pub fn map(&self, m: usize) -> MapDelta<'a> {
        self.maps[m]
    }

    pub fn labels(&self) -> impl Iterator<Item = u64> + '_ {
        self.maps.iter().map(|m| m.label)
    }
}

/// The checked samples of the peers a reader meets, by robot id: their maps at the start
/// of the tick, which `coverage::Agent::meet` reads (the sharing rule is the core's, this
/// only reads the bytes). Only the tiles newer than the reader's copy are read, and a
/// chosen copy's values are checked before anything is written.
pub struct PeerDeltas<'a> {
    by_id: Vec<Option<Delta<'a>>>,
}

impl<'a> PeerDeltas<'a> {
    /// No sample yet, for a team of `team`.
    pub fn new(team: usize) -> PeerDeltas<'a> {
        PeerDeltas {
            by_id: (0..team).map(|_| None).collect(),
        }
    }

    /// Peer `peer`'s sample of the tick.
    pub fn insert(&mut self, peer: usize, delta: Delta<'a>) {
        if peer >= self.by_id.len() {
            self.by_id.resize_with(peer + 1, || None);
        }
        self.by_id[peer] = Some(delta);
    }

    fn map(&self, peer: usize, m: usize) -> Option<MapDelta<'a>> {
        self.by_id.get(peer)?.as_ref().map(|d| d.map(m))
    }
}

impl<'a> FromIterator<(usize, Delta<'a>)> for PeerDeltas<'a> {
    fn from_iter<I: IntoIterator<Item = (usize, Delta<'a>)>>(samples: I) -> PeerDeltas<'a> {
        let mut deltas = PeerDeltas::new(0);
        for (peer, delta) in samples {
            deltas.insert(peer, delta);
        }
        deltas
    }
}

impl PeerMaps for PeerDeltas<'_> {
    fn label(&self, peer: usize, m: usize) -> u64 {
        self.map(peer, m).map_or(0, |d| d.label)
    }

    fn raise_to_labels(&self, peer: usize, newest: &mut [u64]) {
        // Nothing of a peer without a sample can be read: its labels are 0.
        if let Some(Some(delta)) = self.by_id.get(peer) {
            coverage::meeting::raise_to(newest, delta.labels());
        }
    }

    fn reaches(&self, peer: usize, m: usize, held: u64) -> bool {
        self.map(peer, m).is_some_and(|d| d.completes(held))
    }

    fn check(&self, peer: usize, m: usize, held: u64) -> bool {
        self.map(peer, m)
            .is_some_and(|d| d.check_newer(held).is_ok())
    }

    fn copy_into(
        &self,
        peer: usize,
        m: usize,
        into: &mut CoverageMap,
        changed: &mut dyn FnMut(usize),
    ) {
        // `check` passed: the core asks it before it copies.
        if let Some(d) = self.map(peer, m) {
            d.write_newer(into, changed);
        }
    }
}

/// Brings `map` (a copy of robot `robot`'s own map, e.g. the monitor's) up to the sample's.
/// Returns the tiles taken, or [`Invalid::Gap`] when the delta does not reach back to
/// `map`'s label (the follower missed samples and needs a whole one).
pub fn own_map_into(
    map: &mut CoverageMap,
    delta: &Delta<'_>,
    robot: usize,
) -> Result<Vec<usize>, Invalid> {
    let d = delta.map(robot);
    if d.label <= map.label() {
        return Ok(Vec::new());
    }
    if !d.completes(map.label()) {
        return Err(Invalid::Gap {
            held: map.label(),
            from: d.from,
        });
    }
    d.check_newer(map.label())?;
    let mut tiles = Vec::new();
    d.write_newer(map, &mut |t| tiles.push(t));
    Ok(tiles)
}

/// The collection of maps a sample carries whole (see [`MapDelta::is_whole`]), values
/// checked; an error if the sample is not whole. What the robot acts on is then the core's
/// sum of it (`coverage::map_memory::acted_on_row_major`).
pub fn whole_collection(
    delta: &Delta<'_>,
    grid: &coverage::Grid,
) -> Result<Vec<CoverageMap>, Invalid> {
    delta
        .maps
        .iter()
        .map(|d| {
            if !d.is_whole() {
                return Err(Invalid::Shape("a sample without the whole collection"));
            }
            d.check_newer(0)?;
            let mut map = CoverageMap::new(grid);
            d.write_newer(&mut map, &mut |_| {});
            Ok(map)
        })
        .collect()
}
