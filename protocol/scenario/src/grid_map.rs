//! Grid maps in the format of the MovingAI / MAPF benchmark (`.map` files: Sturtevant,
//! "Benchmarks for Grid-Based Pathfinding"; Stern et al., "Multi-Agent Pathfinding:
//! Definitions, Variants, and Benchmarks", SoCS 2019), read as a scenario's walls.
//!
//! The format: a header of four lines, `type octile`, `height H`, `width W`, `map`, then H
//! rows of W characters: `.` `G` `S` passable, `@` `O` `T` `W` blocked. Row 0 is the top of
//! the picture: map cell (row `r`, column `q`) of edge `c` is the box `[q c, (q + 1) c] x
//! [(H - 1 - r) c, (H - r) c]` of the domain `[0, W c] x [0, H c]`, so that the domain looks
//! as the file does. Blocked cells become few wall boxes (runs of a row, merged with the
//! same runs of the rows below); free pockets cut off from the largest free region (no
//! robot could reach them, nor see into them) are filled and reported.

use crate::Box2;

/// A parsed map: passable or blocked, row by row from the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GridMap {
    pub width: usize,
    pub height: usize,
    /// `blocked[r * width + q]`.
    blocked: Vec<bool>,
}

/// The largest map read: 4096 cells a side (the largest benchmark maps are 1024 or so).
pub const MAX_SIDE: usize = 4096;

/// A free region filled because no robot could reach it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pocket {
    pub cells: usize,
    /// Its bounding rows and columns (inclusive), in the map's own numbering.
    pub rows: [usize; 2],
    pub columns: [usize; 2],
}

impl GridMap {
    /// Parses a map file's text; an error names the line and column at fault.
    pub fn parse(text: &str) -> Result<GridMap, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
        let mut header = |key: &str| -> Result<(usize, String), String> {
            let (n, line) = lines
                .next()
                .ok_or_else(|| format!("line {}: the header ends before `{key}`", key_line(key)))?;
            let mut words = line.split_whitespace();
            match words.next() {
                Some(k) if k == key => Ok((n, words.collect::<Vec<_>>().join(" "))),
                _ => Err(format!(
                    "line {n}, column 1: expected `{key}{}`, found {:?}",
                    if key == "map" { "" } else { " ..." },
                    shorten(line)
                )),
            }
        };
        let (n, kind) = header("type")?;
        if kind != "octile" {
            return Err(format!(
                "line {n}, column 6: the type must be `octile`, found {kind:?}"
            ));
        }
        let mut side = |key: &str| -> Result<usize, String> {
            let (n, value) = header(key)?;
            match value.parse::<usize>() {
                Ok(v) if (1..=MAX_SIDE).contains(&v) => Ok(v),
                _ => Err(format!(
                    "line {n}, column {}: {key} must be a whole number from 1 to {MAX_SIDE}, \
                     found {:?}",
                    key.len() + 2,
                    shorten(&value)
                )),
            }
        };
        let height = side("height")?;
        let width = side("width")?;
        let (n, rest) = header("map")?;
        if !rest.is_empty() {
            return Err(format!("line {n}, column 5: nothing may follow `map`"));
        }
        let mut blocked = Vec::with_capacity(width * height);
        for r in 0..height {
            let (n, row) = lines
                .next()
                .ok_or_else(|| format!("line {}: the map has {r} rows, not {height}", n + r + 1))?;
            let mut count = 0;
            for (q, ch) in row.chars().enumerate() {
                if q >= width {
                    return Err(format!(
                        "line {n}, column {}: the row is longer than the width {width}",
                        q + 1
                    ));
                }
                blocked.push(match ch {
                    '.' | 'G' | 'S' => false,
                    '@' | 'O' | 'T' | 'W' => true,
                    other => {
                        return Err(format!(
                            "line {n}, column {}: {other:?} is no map character (passable: \
                             . G S; blocked: @ O T W)",
                            q + 1
                        ));
                    }
                });
                count += 1;
            }
            if count < width {
                return Err(format!(
                    "line {n}, column {}: the row has {count} characters, not {width}",
                    count + 1
                ));
            }
        }
        if let Some((n, extra)) = lines.find(|(_, l)| !l.trim().is_empty()) {
            return Err(format!(
                "line {n}: the map has more than its {height} rows ({:?})",
                shorten(extra)
            ));
        }
        Ok(GridMap {
            width,
            height,
            blocked,
        })
    }

    pub fn is_blocked(&self, row: usize, column: usize) -> bool {
        self.blocked[row * self.width + column]
    }

    /// How many cells are passable.
    pub fn free_cells(&self) -> usize {
        self.blocked.iter().filter(|b| !**b).count()
    }

    /// Fills every free region but the largest (4-connected: robots pass between cells
    /// that share a side, never through a corner), returning what it filled, largest
    /// first. A map without free cells is left as it is.
    pub fn fill_pockets(&mut self) -> Vec<Pocket> {
        let (w, h) = (self.width, self.height);
        let mut region = vec![usize::MAX; w * h];
        let mut regions: Vec<Pocket> = Vec::new();
        let mut stack = Vec::new();
        for start in 0..w * h {
            if self.blocked[start] || region[start] != usize::MAX {
                continue;
            }
            let id = regions.len();
            let mut pocket = Pocket {
                cells: 0,
                rows: [start / w; 2],
                columns: [start % w; 2],
            };
            region[start] = id;
            stack.push(start);
            while let Some(i) = stack.pop() {
                let (r, q) = (i / w, i % w);
                pocket.cells += 1;
                pocket.rows = [pocket.rows[0].min(r), pocket.rows[1].max(r)];
                pocket.columns = [pocket.columns[0].min(q), pocket.columns[1].max(q)];
                let neighbours = [
                    (r > 0).then(|| i - w),
                    (r + 1 < h).then(|| i + w),
                    (q > 0).then(|| i - 1),
                    (q + 1 < w).then(|| i + 1),
                ];
                for j in neighbours.into_iter().flatten() {
                    if !self.blocked[j] && region[j] == usize::MAX {
                        region[j] = id;
                        stack.push(j);
                    }
                }
            }
            regions.push(pocket);
        }
        // The largest region stays (the first of equal ones, in reading order).
        let Some(kept) = (0..regions.len()).max_by_key(|&k| (regions[k].cells, usize::MAX - k))
        else {
            return Vec::new();
        };
        for (i, b) in self.blocked.iter_mut().enumerate() {
            if region[i] != usize::MAX && region[i] != kept {
                *b = true;
            }
        }
        let mut filled: Vec<Pocket> = regions
            .into_iter()
            .enumerate()
            .filter(|(k, _)| *k != kept)
            .map(|(_, p)| p)
            .collect();
        filled.sort_by_key(|p| std::cmp::Reverse(p.cells));
        filled
    }

    /// The blocked cells as few boxes of the domain, for map cells of edge `cell`: each
    /// row's runs of blocked cells, a run merged with the same run of the rows below it.
    pub fn wall_boxes(&self, cell: f64) -> Vec<Box2> {
        let (w, h) = (self.width, self.height);
        // Open boxes by their run `[q0, q1)`: the row where each started.
        let mut open: Vec<(usize, usize, usize)> = Vec::new();
        let mut boxes = Vec::new();
        let mut close = |q0: usize, q1: usize, top: usize, end: usize| {
            // Rows `top..end` from the top of the picture.
            boxes.push(Box2 {
                min: [q0 as f64 * cell, (h - end) as f64 * cell],
                max: [q1 as f64 * cell, (h - top) as f64 * cell],
            });
        };
        for r in 0..=h {
            let mut runs = Vec::new();
            if r < h {
                let mut q = 0;
                while q < w {
                    if self.is_blocked(r, q) {
                        let q0 = q;
                        while q < w && self.is_blocked(r, q) {
                            q += 1;
                        }
                        runs.push((q0, q));
                    } else {
                        q += 1;
                    }
                }
            }
            let mut still_open = Vec::new();
            for (q0, q1, top) in open.drain(..) {
                if runs.contains(&(q0, q1)) {
                    still_open.push((q0, q1, top));
                } else {
                    close(q0, q1, top, r);
                }
            }
            for (q0, q1) in runs {
                if !still_open.iter().any(|&(a, b, _)| (a, b) == (q0, q1)) {
                    still_open.push((q0, q1, r));
                }
            }
            open = still_open;
        }
        boxes
    }
}

/// Which line of the header `key` is on.
fn key_line(key: &str) -> usize {
    match key {
        "type" => 1,
        "height" => 2,
        "width" => 3,
        _ => 4,
    }
}

/// A line as quoted in an error: at most 40 characters.
fn shorten(line: &str) -> String {
    match line.char_indices().nth(40) {
        Some((at, _)) => format!("{}...", &line[..at]),
        None => line.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(rows: &[&str]) -> String {
        format!(
            "type octile\nheight {}\nwidth {}\nmap\n{}\n",
            rows.len(),
            rows[0].len(),
            rows.join("\n")
        )
    }

    #[test]
    fn a_map_reads_as_its_picture() {
        let m = GridMap::parse(&map(&["@@.", "...", "T.S"])).unwrap();
        assert_eq!((m.width, m.height, m.free_cells()), (3, 3, 6));
        assert!(m.is_blocked(0, 0) && m.is_blocked(2, 0) && !m.is_blocked(2, 2));
        // Rows from the top: the top row's run is the box at the top of the domain.
        let boxes = m.wall_boxes(2.0);
        assert_eq!(
            boxes,
            vec![
                Box2 {
                    min: [0.0, 4.0],
                    max: [4.0, 6.0]
                },
                Box2 {
                    min: [0.0, 0.0],
                    max: [2.0, 2.0]
                },
            ]
        );
    }

    /// The boxes cover exactly the blocked cells, and runs repeated down the rows merge.
    #[test]
    fn boxes_cover_the_blocked_cells_exactly_and_few() {
        let rows = ["@@..@@", "@@..@@", "@@....", "......", "@@@@@@"];
        let m = GridMap::parse(&map(&rows)).unwrap();
        let boxes = m.wall_boxes(1.0);
        assert_eq!(boxes.len(), 3, "{boxes:?}");
        for r in 0..m.height {
            for q in 0..m.width {
                let (x, y) = (q as f64 + 0.5, (m.height - 1 - r) as f64 + 0.5);
                let inside = boxes
                    .iter()
                    .filter(|b| b.min[0] < x && x < b.max[0] && b.min[1] < y && y < b.max[1])
                    .count();
                assert_eq!(inside, usize::from(m.is_blocked(r, q)), "cell {r}, {q}");
            }
        }
    }

    /// Free regions cut off from the largest (a corner touch does not join them) are
    /// filled and reported with where they are.
    #[test]
    fn pockets_are_filled_and_reported() {
        let rows = ["...@.", "...@.", "@@@@@", "..@.@", "..@@."];
        let mut m = GridMap::parse(&map(&rows)).unwrap();
        let filled = m.fill_pockets();
        assert_eq!(
            filled,
            vec![
                Pocket {
                    cells: 4,
                    rows: [3, 4],
                    columns: [0, 1]
                },
                Pocket {
                    cells: 2,
                    rows: [0, 1],
                    columns: [4, 4]
                },
                Pocket {
                    cells: 1,
                    rows: [3, 3],
                    columns: [3, 3]
                },
                Pocket {
                    cells: 1,
                    rows: [4, 4],
                    columns: [4, 4]
                },
            ]
        );
        assert_eq!(m.free_cells(), 6, "the largest region stays");
    }

    #[test]
    fn bad_maps_are_refused_naming_line_and_column() {
        let cases = [
            ("type grid\nheight 1\nwidth 1\nmap\n.\n", "line 1, column 6"),
            (
                "type octile\nwidth 1\nheight 1\nmap\n.\n",
                "line 2, column 1: expected `height",
            ),
            (
                "type octile\nheight 0\nwidth 1\nmap\n.\n",
                "line 2, column 8",
            ),
            (
                "type octile\nheight 2\nwidth x\nmap\n.\n",
                "line 3, column 7",
            ),
            (
                "type octile\nheight 1\nwidth 2\nmap\n.\n",
                "line 5, column 2: the row has 1",
            ),
            (
                "type octile\nheight 1\nwidth 2\nmap\n...\n",
                "line 5, column 3: the row is longer",
            ),
            (
                "type octile\nheight 1\nwidth 2\nmap\n.x\n",
                "line 5, column 2: 'x' is no map",
            ),
            (
                "type octile\nheight 2\nwidth 1\nmap\n.\n",
                "line 6: the map has 1 rows, not 2",
            ),
            (
                "type octile\nheight 1\nwidth 1\nmap\n.\n.\n",
                "line 6: the map has more",
            ),
            (
                "type octile\nheight 1\n",
                "line 3: the header ends before `width`",
            ),
        ];
        for (text, expected) in cases {
            let err = GridMap::parse(text).unwrap_err();
            assert!(err.contains(expected), "{text:?}: {err}");
        }
        // Windows line ends and a trailing blank line are fine.
        assert!(GridMap::parse("type octile\r\nheight 1\r\nwidth 1\r\nmap\r\n.\r\n\r\n").is_ok());
    }
}
