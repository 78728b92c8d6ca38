//! Fig. 7: histograms and box plots of an experiment (`runs.csv`), strategies side by side.

use std::collections::BTreeMap;
use std::path::Path;

use outcome::Stats;
use plotters::prelude::*;

use crate::{Area, Chart, PlotError, strategy_colour};

/// Per strategy, the total path lengths and times to completion of its completed runs.
pub type Samples = BTreeMap<String, (Vec<f64>, Vec<f64>)>;

/// Reads `runs.csv` as `swarm experiment` writes it ([`outcome::read_runs_csv`]).
pub fn read_runs(path: &Path) -> Result<Samples, PlotError> {
    let rows = outcome::read_runs_csv(path).map_err(PlotError)?;
    let mut samples = Samples::new();
    for r in rows.iter().filter(|r| r.completed) {
        let entry = samples.entry(r.strategy.name().to_string()).or_default();
        entry.0.push(r.path_total);
        entry.1.extend(r.t_complete);
    }
    if samples.is_empty() {
        return Err(PlotError(format!("{}: no completed runs", path.display())));
    }
    Ok(samples)
}

/// The samples' common axis, cut into bins, and each strategy's count per bin.
struct Bins {
    lo: f64,
    hi: f64,
    width: f64,
    counts: Vec<Vec<u32>>,
    /// The height of the histogram's frame: the largest count with room above it.
    top: f64,
}

impl Bins {
    const N: usize = 30;

    fn of(samples: &[(String, Vec<f64>)]) -> Bins {
        let (lo, hi) = samples
            .iter()
            .flat_map(|(_, v)| v.iter())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let span = (hi - lo).max(1.0);
        let (lo, hi) = (lo - 0.05 * span, hi + 0.05 * span);
        let width = (hi - lo) / Bins::N as f64;
        let counts: Vec<Vec<u32>> = samples
            .iter()
            .map(|(_, v)| {
                let mut c = vec![0u32; Bins::N];
                for x in v {
                    c[(((x - lo) / width) as usize).min(Bins::N - 1)] += 1;
                }
                c
            })
            .collect();
        let top = counts.iter().flatten().copied().max().unwrap_or(1) as f64 * 1.15;
        Bins {
            lo,
            hi,
            width,
            counts,
            top,
        }
    }
}

/// One quantity of Fig. 7: each strategy's samples, their bins, the quantity's name and
/// unit.
struct Quantity<'a> {
    samples: &'a [(String, Vec<f64>)],
    bins: Bins,
    what: &'a str,
    unit: &'a str,
}

impl Quantity<'_> {
    /// The quantity's axis title.
    fn axis(&self) -> String {
        format!("{} ({})", self.what, self.unit)
    }
}

/// Fig. 7 for one quantity: a histogram per strategy (overlaid, means marked) and a box
/// plot per strategy (box: 25th to 75th percentile, whiskers: 3 interquartile lengths,
/// crosses: outliers, circled dot: mean).
fn histogram_and_boxes(
    samples: &[(String, Vec<f64>)],
    what: &str,
    unit: &str,
    out: &Path,
) -> Result<(), PlotError> {
    let q = Quantity {
        samples,
        bins: Bins::of(samples),
        what,
        unit,
    };
    let root = BitMapBackend::new(out, (1000, 720)).into_drawing_area();
    root.fill(&WHITE)?;
    let (upper, lower) = root.split_vertically(480);
    histograms(&upper, &q)?;
    boxes(&lower, &q)?;
    root.present()?;
    Ok(())
}

/// The histograms, overlaid, each strategy's mean a dashed line.
fn histograms(area: &Area, q: &Quantity) -> Result<(), PlotError> {
    let Bins {
        lo, hi, width, top, ..
    } = q.bins;
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "{}: histogram of {} runs per strategy",
                q.what,
                q.samples[0].1.len()
            ),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..top)?;
    chart
        .configure_mesh()
        .x_desc(q.axis())
        .y_desc("number of runs")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 14))
        .draw()?;
    for ((name, values), c) in q.samples.iter().zip(&q.bins.counts) {
        let colour = strategy_colour(name);
        chart
            .draw_series(c.iter().enumerate().map(|(b, n)| {
                let x = lo + b as f64 * width;
                Rectangle::new(
                    [(x, 0.0), (x + width, f64::from(*n))],
                    colour.mix(0.45).filled(),
                )
            }))?
            .label(name.clone())
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 15, y + 5)], colour.mix(0.6).filled())
            });
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(mean, 0.0), (mean, top)],
                8,
                4,
                colour.stroke_width(2),
            ))?
            .label(format!("{name} mean {mean:.0}"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

/// A box plot per strategy, one above the other.
fn boxes(area: &Area, q: &Quantity) -> Result<(), PlotError> {
    let (lo, hi) = (q.bins.lo, q.bins.hi);
    let mut chart = ChartBuilder::on(area)
        .caption("box plot", ("sans-serif", 17))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(110)
        .build_cartesian_2d(lo..hi, 0.0..q.samples.len() as f64)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(0)
        .x_desc(q.axis())
        .x_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, (name, values)) in q.samples.iter().enumerate() {
        let y = k as f64 + 0.5;
        one_box(&mut chart, values, y, strategy_colour(name))?;
        chart.draw_series(std::iter::once(Text::new(
            name.clone(),
            (lo + 0.01 * (hi - lo), y + 0.3),
            ("sans-serif", 15),
        )))?;
    }
    Ok(())
}

/// One strategy's box at height `y`: box, median, whiskers, outliers and mean.
fn one_box(chart: &mut Chart, values: &[f64], y: f64, colour: RGBColor) -> Result<(), PlotError> {
    let s = Stats::of(values).expect("non-empty");
    let iqr = s.p75 - s.p25;
    let lo_w = values
        .iter()
        .copied()
        .filter(|v| *v >= s.p25 - 3.0 * iqr)
        .fold(f64::INFINITY, f64::min);
    let hi_w = values
        .iter()
        .copied()
        .filter(|v| *v <= s.p75 + 3.0 * iqr)
        .fold(f64::NEG_INFINITY, f64::max);
    chart.draw_series(std::iter::once(Rectangle::new(
        [(s.p25, y - 0.25), (s.p75, y + 0.25)],
        colour.mix(0.5).filled(),
    )))?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(s.p25, y - 0.25), (s.p75, y + 0.25)],
        BLACK.stroke_width(1),
    )))?;
    chart.draw_series(LineSeries::new(
        vec![(s.median, y - 0.25), (s.median, y + 0.25)],
        BLACK.stroke_width(2),
    ))?;
    chart.draw_series(LineSeries::new(
        vec![(lo_w, y), (s.p25, y)],
        BLACK.stroke_width(1),
    ))?;
    chart.draw_series(LineSeries::new(
        vec![(s.p75, y), (hi_w, y)],
        BLACK.stroke_width(1),
    ))?;
    chart.draw_series(
        values
            .iter()
            .filter(|v| **v < lo_w || **v > hi_w)
            .map(|v| Cross::new((*v, y), 5, RED.stroke_width(1))),
    )?;
    chart.draw_series(std::iter::once(Circle::new(
        (s.mean, y),
        7,
        BLACK.stroke_width(1),
    )))?;
    chart.draw_series(std::iter::once(Circle::new((s.mean, y), 2, BLACK.filled())))?;
    Ok(())
}

/// Fig. 7 from an experiment directory: `fig7_path.png` and `fig7_time.png` in `out`.
pub fn path_and_time(runs_csv: &Path, out: &Path) -> Result<Vec<std::path::PathBuf>, PlotError> {
    let samples = read_runs(runs_csv)?;
    let paths: Vec<(String, Vec<f64>)> = samples
        .iter()
        .map(|(k, v)| (k.clone(), v.0.clone()))
        .collect();
    let times: Vec<(String, Vec<f64>)> = samples
        .iter()
        .map(|(k, v)| (k.clone(), v.1.clone()))
        .collect();
    let (a, b) = (out.join("fig7_path.png"), out.join("fig7_time.png"));
    histogram_and_boxes(&paths, "total path length", "units", &a)?;
    histogram_and_boxes(&times, "time to completion", "time units", &b)?;
    Ok(vec![a, b])
}
