//! Figs. 3 and 4: curves over time.

use std::path::Path;

use outcome::Trace;
use plotters::prelude::*;

use crate::{PlotError, robot_colour};

fn norm(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// Fig. 3: the normalised coverage error `e_Dx` over time, the completion time marked.
pub fn error_curve(trace: &Trace, out: &Path) -> Result<(), PlotError> {
    let root = BitMapBackend::new(out, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let t_end = trace.ticks.last().map_or(1.0, |t| t.time).max(trace.dt);
    let caption = match trace.t_complete {
        Some(t) => format!("Normalised coverage error: total coverage at t = {t:.1}"),
        None => "Normalised coverage error (coverage not completed)".to_string(),
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end * 1.02, 0.0..1.02)?;
    chart
        .configure_mesh()
        .x_desc("time t (time units)")
        .y_desc("e_Dx(t)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 15))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            trace.ticks.iter().map(|t| (t.time, t.error)),
            BLUE.stroke_width(2),
        ))?
        .label("e_Dx (4)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if let Some(t) = trace.t_complete {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(t, 0.0), (t, 1.02)],
                6,
                4,
                RED.stroke_width(2),
            ))?
            .label(format!("completion, t = {t:.1}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .label_font(("sans-serif", 15))
        .draw()?;
    root.present()?;
    Ok(())
}

/// Fig. 4: per robot, `|u_i|` (solid), its global component (dotted) and its local
/// component (dashed) over time.
pub fn actions(trace: &Trace, out: &Path) -> Result<(), PlotError> {
    let robots = trace.ranges.len();
    let height = 100 + 230 * robots as u32;
    let root = BitMapBackend::new(out, (900, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let (title, body) = root.split_vertically(70);
    let (title, key) = title.split_vertically(42);
    title.titled(
        "Action of each robot: |u_i| and its global and local components (10)(11)",
        ("sans-serif", 22),
    )?;
    // One key for every panel, so that no legend hides a curve.
    key.draw_text(
        "solid, robot colour: |u_i|      dotted black: global component      dashed, light: local component",
        &("sans-serif", 15).into_text_style(&key),
        (70, 4),
    )?;
    let t_end = trace.ticks.last().map_or(1.0, |t| t.time).max(trace.dt);
    let top = trace
        .ticks
        .iter()
        .flat_map(|t| t.robots.iter().map(|r| norm(r.velocity)))
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.1;
    for (i, area) in body.split_evenly((robots, 1)).iter().enumerate() {
        let colour = robot_colour(i);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("robot {i}"), ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end * 1.02, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc("time t (time units)")
            .y_desc("speed (units / time)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 13))
            .draw()?;
        let series = |f: fn(&outcome::trace::RobotRecord) -> [f64; 2]| {
            trace
                .ticks
                .iter()
                .map(move |t| (t.time, norm(f(&t.robots[i]))))
        };
        chart
            .draw_series(LineSeries::new(
                series(|r| r.velocity),
                colour.stroke_width(2),
            ))?
            .label("|u_i|")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(DashedLineSeries::new(
                series(|r| r.global),
                2,
                3,
                BLACK.stroke_width(1),
            ))?
            .label("global component")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
        chart
            .draw_series(DashedLineSeries::new(
                series(|r| r.local),
                8,
                5,
                colour.mix(0.6).stroke_width(1),
            ))?
            .label("local component")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.mix(0.6).stroke_width(1))
            });
    }
    root.present()?;
    Ok(())
}
