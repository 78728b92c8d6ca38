//! A robot's collection of maps in a state sample: writing it, and merging a peer's
//! collection straight from shared memory (only the tiles newer than the reader's copy are
//! read).

use std::mem::MaybeUninit;

use coverage::grid::TILE_CELLS;
use coverage::{CoverageMap, Domain, MapMemory};

use crate::messages::{Invalid, map_words};

/// Writes `maps` into a state payload of `maps.len() * map_words(tiles)` words.
pub fn write_collection(maps: &[CoverageMap], out: &mut [MaybeUninit<u32>]) {
    let mut w = 0;
    let mut put = |v: u32| {
        out[w].write(v);
        w += 1;
    };
    for map in maps {
        let tiles = map.tile_count();
        put(label_word(map.label()));
        for t in 0..tiles {
            put(label_word(map.tile_version(t)));
        }
        for t in 0..tiles {
            for v in map.tile(t) {
                put(v.to_bits());
            }
        }
    }
}

fn label_word(label: u64) -> u32 {
    u32::try_from(label).expect("scenario::MAX_TICKS keeps labels within u32")
}

/// One map of a state payload, checked.
struct MapView<'a> {
    label: u64,
    versions: &'a [u32],
    values: &'a [u32],
}

fn map_view(words: &[u32], m: usize, tiles: usize, tick: u64) -> Result<MapView<'_>, Invalid> {
    let base = m * map_words(tiles);
    let label = u64::from(words[base]);
    if label > tick {
        return Err(Invalid::Stale {
            tick: label,
            expected: tick,
        });
    }
    let versions = &words[base + 1..base + 1 + tiles];
    if versions.iter().any(|v| u64::from(*v) > label) {
        return Err(Invalid::Shape("tile version newer than its map"));
    }
    Ok(MapView {
        label,
        versions,
        values: &words[base + 1 + tiles..base + map_words(tiles)],
    })
}

/// The tiles of `view` that changed after label `mine`, decoded and checked (finite,
/// non-negative): `(tile, version, values)`.
fn newer_tiles(
    view: &MapView<'_>,
    mine: u64,
) -> Result<Vec<(usize, u64, [f32; TILE_CELLS])>, Invalid> {
    let mut out = Vec::new();
    for (t, version) in view.versions.iter().enumerate() {
        if u64::from(*version) <= mine {
            continue;
        }
        let mut tile = [0f32; TILE_CELLS];
        for (dst, src) in tile
            .iter_mut()
            .zip(&view.values[t * TILE_CELLS..(t + 1) * TILE_CELLS])
        {
            *dst = f32::from_bits(*src);
        }
        if tile.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(Invalid::NonFinite("coverage value"));
        }
        out.push((t, u64::from(*version), tile));
    }
    Ok(out)
}

/// The sharing rule (Section II) against a peer's collection in shared memory: for every
/// map whose copy in `words` is newer than the one in `memory`, the tiles that changed
/// after the reader's label are read and written in. `tick` is the tick of the sample: a
/// label beyond it is a corrupt or hostile sample. The whole collection is checked before
/// anything is taken: an invalid one changes nothing. Returns the maps taken.
pub fn merge_collection(
    memory: &mut MapMemory,
    domain: &Domain,
    words: &[u32],
    tick: u64,
) -> Result<usize, Invalid> {
    let tiles = domain.grid().tile_count();
    let team = memory.maps().len();
    let mut updates = Vec::new();
    for m in 0..team {
        let view = map_view(words, m, tiles, tick)?;
        let mine = memory.maps()[m].label();
        if view.label > mine {
            updates.push((m, view.label, newer_tiles(&view, mine)?));
        }
    }
    for (m, label, newer) in &updates {
        for (t, version, tile) in newer {
            memory.write_tile(domain, *m, *t, *version, tile);
        }
        memory.finish_map(*m, *label);
    }
    Ok(updates.len())
}

/// The own map (`robot`'s) of a state payload into `map`, for the monitor: checked whole,
/// then the tiles newer than `map`'s label are taken. Returns the tiles taken.
pub fn own_map_into(
    map: &mut CoverageMap,
    words: &[u32],
    robot: usize,
    tiles: usize,
    tick: u64,
) -> Result<Vec<usize>, Invalid> {
    let view = map_view(words, robot, tiles, tick)?;
    if view.label <= map.label() {
        return Ok(Vec::new());
    }
    let newer = newer_tiles(&view, map.label())?;
    for (t, version, tile) in &newer {
        map.write_tile(*t, *version, tile);
    }
    map.set_label(view.label);
    Ok(newer.iter().map(|(t, _, _)| *t).collect())
}

/// The merged coverage a robot acts on, from its collection in a state payload, row-major
/// over the grid: the sum of all its maps in robot order (as `MapMemory` sums them), or
/// only map `own` when the scenario's lack is computed from the own map.
pub fn merged_row_major(
    words: &[u32],
    team: usize,
    grid: &coverage::Grid,
    own: Option<usize>,
) -> Vec<f32> {
    let tiles = grid.tile_count();
    let value = |m: usize, i: usize| f32::from_bits(words[m * map_words(tiles) + 1 + tiles + i]);
    grid.all()
        .cells()
        .map(|(ix, iy)| {
            let i = grid.index(ix, iy);
            match own {
                Some(m) => value(m, i),
                None => {
                    let mut sum = 0.0f32;
                    for m in 0..team {
                        sum += value(m, i);
                    }
                    sum
                }
            }
        })
        .collect()
}
