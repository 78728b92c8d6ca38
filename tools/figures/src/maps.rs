//! Figs. 5 and 6 and the animation: maps of the domain with the robots drawn on them.

use std::path::Path;

use coverage::penalty::penalty;
use coverage::{Domain, Rect};
use outcome::Trace;
use outcome::trace::RobotRecord;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use scenario::Scenario;

use crate::{Area, Chart, PlotError, robot_colour};

/// The domain of a trace's scenario (for `Λ*` and the cell layout).
pub fn trace_domain(trace: &Trace) -> Result<Domain, PlotError> {
    let scenario = Scenario::from_toml(&trace.scenario)
        .map_err(|e| PlotError(format!("the trace's scenario: {e}")))?;
    Ok(scenario.build_domain())
}

/// The domain of a trace for the map figures, which need its snapshots.
fn snapshot_domain(trace: &Trace) -> Result<Domain, PlotError> {
    if trace.snapshots.is_empty() {
        return Err(PlotError(
            "the trace has no snapshots (record with --snapshots)".into(),
        ));
    }
    trace_domain(trace)
}

fn colour_of(v: f64) -> RGBColor {
    ViridisRGB.get_color(v.clamp(0.0, 1.0) as f32)
}

/// The interior walls of a trace's scenario.
fn walls_of(trace: &Trace) -> Result<Vec<Rect>, PlotError> {
    let scenario = Scenario::from_toml(&trace.scenario)
        .map_err(|e| PlotError(format!("the trace's scenario: {e}")))?;
    Ok(scenario.wall_boxes())
}

/// Draws `value(ix, iy)` in `[0, 1]` over the domain as coloured cells, and the walls
/// over them (grey, outlined).
fn draw_cells(
    chart: &mut Chart,
    trace: &Trace,
    value: &dyn Fn(usize, usize) -> f64,
) -> Result<(), PlotError> {
    let walls = walls_of(trace)?;
    let (wx, wy) = (
        trace.size[0] / trace.nx as f64,
        trace.size[1] / trace.ny as f64,
    );
    chart.draw_series((0..trace.ny).flat_map(|iy| {
        (0..trace.nx).map(move |ix| {
            let (x, y) = (ix as f64 * wx, iy as f64 * wy);
            Rectangle::new(
                [(x, y), (x + wx, y + wy)],
                colour_of(value(ix, iy)).filled(),
            )
        })
    }))?;
    let wall = |w: &Rect, style: ShapeStyle| {
        Rectangle::new([(w.min.x, w.min.y), (w.max.x, w.max.y)], style)
    };
    chart.draw_series(
        walls
            .iter()
            .map(|w| wall(w, RGBColor(110, 110, 110).filled())),
    )?;
    chart.draw_series(walls.iter().map(|w| wall(w, BLACK.stroke_width(1))))?;
    Ok(())
}

/// The free cells of `trace`'s grid that `coverage` (row-major, as a snapshot holds its
/// maps) leaves not covered, as `(ix, iy)`.
fn uncovered_cells(domain: &Domain, trace: &Trace, coverage: &[f32]) -> Vec<(usize, usize)> {
    let grid = domain.grid();
    (0..trace.ny)
        .flat_map(|iy| (0..trace.nx).map(move |ix| (ix, iy)))
        .filter(|&(ix, iy)| {
            let i = grid.index(ix, iy);
            domain.free_space().is_free(i) && !domain.is_covered(i, coverage[iy * trace.nx + ix])
        })
        .collect()
}

/// At most this many cells not covered get a ring drawn round them as well as their outline.
const RINGED_CELLS: usize = 24;

/// Marks `cells`: each outlined in red and, when they are few (a stall leaves a handful),
/// ringed with a circle of a fixed size in pixels, seen however small a cell is.
fn mark_cells(chart: &mut Chart, trace: &Trace, cells: &[(usize, usize)]) -> Result<(), PlotError> {
    let (wx, wy) = (
        trace.size[0] / trace.nx as f64,
        trace.size[1] / trace.ny as f64,
    );
    let corner = |&(ix, iy): &(usize, usize)| (ix as f64 * wx, iy as f64 * wy);
    chart.draw_series(cells.iter().map(|c| {
        let (x, y) = corner(c);
        Rectangle::new([(x, y), (x + wx, y + wy)], RED.stroke_width(1))
    }))?;
    if cells.len() <= RINGED_CELLS {
        let centre = |c: &(usize, usize)| {
            let (x, y) = corner(c);
            (x + wx / 2.0, y + wy / 2.0)
        };
        for style in [WHITE.stroke_width(4), RED.stroke_width(2)] {
            chart.draw_series(cells.iter().map(|c| Circle::new(centre(c), 6, style)))?;
        }
    }
    Ok(())
}

/// The caption's words for `snap`: its time, and at the end of a run that did not complete
/// (`uncovered`: how many free cells are not covered), that count.
fn when(snap: &outcome::trace::Snapshot, uncovered: Option<usize>) -> String {
    match uncovered {
        Some(n) => format!("t = {:.0}: {n} not covered (red)", snap.time),
        None => format!("t = {:.0}", snap.time),
    }
}

fn circle(centre: [f64; 2], r: f64) -> Vec<(f64, f64)> {
    (0..=72)
        .map(|k| {
            let a = k as f64 / 72.0 * std::f64::consts::TAU;
            (centre[0] + r * a.cos(), centre[1] + r * a.sin())
        })
        .collect()
}

/// What is drawn for each robot on a map.
struct Overlay<'a> {
    positions: &'a [[f64; 2]],
    /// Per robot: (action, objective) where known.
    records: Option<&'a [RobotRecord]>,
    objectives: Option<&'a [Option<[f64; 2]>]>,
    /// Which robots get their ranges, action and objective drawn (all: `None`).
    focus: Option<usize>,
}

fn draw_robots(chart: &mut Chart, trace: &Trace, o: &Overlay) -> Result<(), PlotError> {
    for (i, p) in o.positions.iter().enumerate() {
        let colour = robot_colour(i);
        let full = o.focus.is_none_or(|f| f == i);
        if full {
            // Actuator domain: thick dashed; communication radius: thin dotted.
            chart.draw_series(DashedLineSeries::new(
                circle(*p, trace.ranges[i]),
                6,
                4,
                colour.stroke_width(3),
            ))?;
            // Black dots with a white halo: visible on dark and bright cells alike.
            chart.draw_series(DashedLineSeries::new(
                circle(*p, trace.comm_radius),
                3,
                5,
                WHITE.stroke_width(3),
            ))?;
            chart.draw_series(DashedLineSeries::new(
                circle(*p, trace.comm_radius),
                3,
                5,
                BLACK.stroke_width(1),
            ))?;
            let record = o.records.map(|r| &r[i]);
            if let Some(r) = record {
                let scale = trace.ranges[i];
                let tip = (p[0] + r.velocity[0] * scale, p[1] + r.velocity[1] * scale);
                chart.draw_series(LineSeries::new(
                    vec![(p[0], p[1]), tip],
                    WHITE.stroke_width(3),
                ))?;
                chart.draw_series(LineSeries::new(
                    vec![(p[0], p[1]), tip],
                    colour.stroke_width(2),
                ))?;
            }
            let objective = record
                .and_then(|r| r.objective)
                .or_else(|| o.objectives.and_then(|obj| obj[i]));
            if let Some(q) = objective {
                let d = trace.size[0].max(trace.size[1]) / 60.0;
                let rhombus = vec![
                    (q[0] - d, q[1]),
                    (q[0], q[1] + d),
                    (q[0] + d, q[1]),
                    (q[0], q[1] - d),
                ];
                chart.draw_series(std::iter::once(Polygon::new(
                    rhombus.clone(),
                    colour.filled(),
                )))?;
                let mut outline = rhombus;
                outline.push(outline[0]);
                chart.draw_series(LineSeries::new(outline, WHITE.stroke_width(1)))?;
            }
        }
        chart.draw_series(std::iter::once(Circle::new(
            (p[0], p[1]),
            5,
            colour.filled(),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(
            (p[0], p[1]),
            5,
            WHITE.stroke_width(1),
        )))?;
    }
    Ok(())
}

/// A figure of `panels` (width, height) pixels of map panels, with `title` above them
/// and a colour bar labelled `bar` beside: the whole (to present) and the panels' area.
fn framed<'a>(
    out: &'a Path,
    panels: (u32, u32),
    title: &str,
    bar: &str,
) -> Result<(Area<'a>, Area<'a>), PlotError> {
    let (title_height, bar_width) = (60, 110);
    let root = BitMapBackend::new(out, (panels.0 + bar_width, panels.1 + title_height))
        .into_drawing_area();
    root.fill(&WHITE)?;
    let (title_area, body) = root.split_vertically(title_height);
    title_area.titled(title, ("sans-serif", 22))?;
    let (panels, bar_area) = body.split_horizontally(panels.0);
    colour_bar(&bar_area, bar)?;
    Ok((root, panels))
}

fn map_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    trace: &Trace,
    caption: &str,
    labels: bool,
) -> Result<Chart<'a, 'b>, PlotError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(6)
        .x_label_area_size(if labels { 30 } else { 5 })
        .y_label_area_size(if labels { 40 } else { 5 })
        .build_cartesian_2d(0.0..trace.size[0], 0.0..trace.size[1])?;
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .label_style(("sans-serif", 12))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"));
    if labels {
        mesh.x_desc("x (units)").y_desc("y (units)");
    } else {
        mesh.disable_axes();
    }
    mesh.draw()?;
    Ok(chart)
}

/// A vertical colour bar for `[0, 1]` labelled `label`.
fn colour_bar(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    label: &str,
) -> Result<(), PlotError> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(40)
        .margin_right(10)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
    chart
        .configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc(label)
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series((0..100).map(|k| {
        let v = k as f64 / 100.0;
        Rectangle::new([(0.0, v), (1.0, v + 0.01)], colour_of(v + 0.005).filled())
    }))?;
    Ok(())
}

/// The record of `tick` (or the nearest recorded before it).
fn records_at(trace: &Trace, tick: u64) -> Option<&[RobotRecord]> {
    trace
        .ticks
        .iter()
        .rev()
        .find(|t| t.tick <= tick)
        .map(|t| t.robots.as_slice())
}

/// One map panel of a snapshot: a value per cell, every robot on it (ranges, action and
/// objective for `focus`, or for all), and the cells `uncovered` marked.
struct SnapshotPanel<'a> {
    snap: &'a outcome::trace::Snapshot,
    caption: &'a str,
    /// Whether the axes are labelled.
    labels: bool,
    focus: Option<usize>,
    uncovered: Option<&'a [(usize, usize)]>,
}

impl SnapshotPanel<'_> {
    fn draw(
        &self,
        area: &Area,
        trace: &Trace,
        value: &dyn Fn(usize, usize) -> f64,
    ) -> Result<(), PlotError> {
        let mut chart = map_chart(area, trace, self.caption, self.labels)?;
        draw_cells(&mut chart, trace, value)?;
        draw_robots(
            &mut chart,
            trace,
            &Overlay {
                positions: &self.snap.positions,
                records: records_at(trace, self.snap.tick),
                objectives: None,
                focus: self.focus,
            },
        )?;
        mark_cells(&mut chart, trace, self.uncovered.unwrap_or_default())
    }
}

/// Fig. 5: for every robot (columns) at every snapshot time (rows), the penalisation map
/// `P(Υ)` of its merged coverage, with every robot's position and, for the robot itself,
/// its actuator range (dashed), communication radius (dotted), action and objective. At the
/// end of a run that did not complete ([`Trace::end_snapshot`]) the cells each robot's
/// memory holds as not covered are marked: a robot that knows of them and stands still is
/// a stall.
pub fn penalty_maps(trace: &Trace, out: &Path) -> Result<(), PlotError> {
    let domain = snapshot_domain(trace)?;
    let grid = domain.grid();
    let robots = trace.ranges.len();
    let cell = 300u32;
    let (root, panels) = framed(
        out,
        (cell * robots as u32, cell * trace.snapshots.len() as u32),
        "Penalisation map P(Υ) of each robot's merged coverage (24)",
        "P(Υ): 0 covered, 1 uncovered",
    )?;
    let areas = panels.split_evenly((trace.snapshots.len(), robots));
    let end = trace.end_snapshot().map(|e| e.tick);
    for (row, snap) in trace.snapshots.iter().enumerate() {
        for r in 0..robots {
            let area = &areas[row * robots + r];
            let merged = &snap.merged[r];
            let at = |ix: usize, iy: usize| merged[iy * trace.nx + ix];
            let uncovered =
                (end == Some(snap.tick)).then(|| uncovered_cells(&domain, trace, merged));
            let caption = format!(
                "robot {r}, {}",
                when(snap, uncovered.as_ref().map(Vec::len))
            );
            let panel = SnapshotPanel {
                snap,
                caption: &caption,
                labels: false,
                focus: Some(r),
                uncovered: uncovered.as_deref(),
            };
            panel.draw(area, trace, &|ix, iy| {
                penalty(domain.lack(grid.index(ix, iy), at(ix, iy)))
            })?;
        }
    }
    root.present()?;
    Ok(())
}

/// Fig. 6: the team's coverage `Λ/Λ*` at every snapshot time, with every robot; at the end
/// of a run that did not complete, its free cells not covered marked.
pub fn global_maps(trace: &Trace, out: &Path) -> Result<(), PlotError> {
    let domain = snapshot_domain(trace)?;
    let grid = domain.grid();
    let n = trace.snapshots.len();
    let cell = 420u32;
    let (root, panels) = framed(
        out,
        (cell * n as u32, cell),
        "Global coverage map Λ/Λ* through the coverage process",
        "Λ/Λ*",
    )?;
    let end = trace.end_snapshot().map(|e| e.tick);
    for (area, snap) in panels.split_evenly((1, n)).iter().zip(&trace.snapshots) {
        let at = |ix: usize, iy: usize| snap.global[iy * trace.nx + ix];
        let uncovered =
            (end == Some(snap.tick)).then(|| uncovered_cells(&domain, trace, &snap.global));
        let mut caption = when(snap, uncovered.as_ref().map(Vec::len));
        if uncovered.is_some() {
            caption.insert_str(0, "run not complete, ");
        }
        let panel = SnapshotPanel {
            snap,
            caption: &caption,
            labels: true,
            focus: None,
            uncovered: uncovered.as_deref(),
        };
        panel.draw(area, trace, &|ix, iy| {
            f64::from(at(ix, iy)) / domain.target(grid.index(ix, iy))
        })?;
    }
    root.present()?;
    Ok(())
}

/// Animation options.
#[derive(Clone, Copy, Debug)]
pub struct AnimationOptions {
    /// Frames per second of the GIF.
    pub fps: u32,
    /// At most this many frames (the recorded ones are subsampled evenly).
    pub max_frames: usize,
    /// Width and height in pixels.
    pub size: u32,
}

impl Default for AnimationOptions {
    fn default() -> AnimationOptions {
        AnimationOptions {
            fps: 10,
            max_frames: 120,
            size: 480,
        }
    }
}

/// Which recorded frames an animation of at most `max` frames shows.
pub fn frame_selection(recorded: usize, max: usize) -> Vec<usize> {
    if recorded <= max {
        return (0..recorded).collect();
    }
    (0..max)
        .map(|k| k * (recorded - 1) / (max - 1).max(1))
        .collect()
}

/// The narrowest animation, in pixels, that has room for its title and map.
pub const MIN_ANIMATION_SIZE: u32 = 100;

/// The run as a GIF (the paper's attached video): the team's coverage, robots, ranges and
/// objectives, one frame per recorded frame (subsampled to `max_frames`).
pub fn animation(trace: &Trace, out: &Path, options: AnimationOptions) -> Result<usize, PlotError> {
    if trace.frames.is_empty() {
        return Err(PlotError("the trace has no frames".into()));
    }
    if options.fps == 0 || options.max_frames == 0 || options.size < MIN_ANIMATION_SIZE {
        return Err(PlotError(format!(
            "fps and frames must be at least 1, size at least {MIN_ANIMATION_SIZE}"
        )));
    }
    let chosen = frame_selection(trace.frames.len(), options.max_frames);
    let delay_ms = 1000 / options.fps;
    let root = BitMapBackend::gif(out, (options.size, options.size + 30), delay_ms)
        .map_err(|e| PlotError(format!("{}: {e}", out.display())))?
        .into_drawing_area();
    for &k in &chosen {
        let frame = &trace.frames[k];
        root.fill(&WHITE)?;
        let mut chart = map_chart(
            &root,
            trace,
            &format!("t = {:.0}   (Λ/Λ*, robots, ranges, objectives)", frame.time),
            false,
        )?;
        draw_cells(&mut chart, trace, &|ix, iy| {
            f64::from(frame.coverage[iy * trace.nx + ix]) / 255.0
        })?;
        draw_robots(
            &mut chart,
            trace,
            &Overlay {
                positions: &frame.positions,
                records: None,
                objectives: Some(&frame.objectives),
                focus: None,
            },
        )?;
        root.present()?;
    }
    Ok(chosen.len())
}
