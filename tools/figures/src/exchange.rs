//! The map-exchange benchmark's figure: time of a lock-step tick against team size, one
//! line per transport and grid (log-log).

use std::path::Path;

use plotters::prelude::*;

use crate::{PlotError, init_fonts, robot_colour};

/// One line of the figure: its name and `(agents, tick median in µs)` points.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Lines of one colour belong together (e.g. one transport).
    pub colour: usize,
    /// Dashed (e.g. the second grid resolution).
    pub dashed: bool,
}

/// Draws `series` into a PNG at `out`.
pub fn tick_times(series: &[Series], out: &Path) -> Result<(), PlotError> {
    init_fonts()?;
    let all = || series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = all().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if !(x0.is_finite() && y0 > 0.0 && x1 >= x0) {
        return Err(PlotError("nothing to plot".into()));
    }
    let root = BitMapBackend::new(out, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Map exchange: one lock-step tick, every agent within r_c",
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 * 0.8..x1 * 1.25).log_scale(),
            (y0 * 0.5..y1 * 2.0).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("agents")
        .y_desc("tick median (µs)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 15))
        .draw()?;
    for s in series {
        let colour = robot_colour(s.colour);
        let style = colour.stroke_width(2);
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.points.clone(), 8, 5, style))?
                .label(&s.name)
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (8, 0)], style)
                        + PathElement::new(vec![(12, 0), (20, 0)], style)
                });
        } else {
            chart
                .draw_series(LineSeries::new(s.points.clone(), style))?
                .label(&s.name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        chart.draw_series(s.points.iter().map(|p| Circle::new(*p, 4, colour.filled())))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .label_font(("sans-serif", 14))
        .draw()?;
    root.present()?;
    Ok(())
}
