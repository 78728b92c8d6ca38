//! The paper's figures, headless, as PNG (plotters' bitmap backend), and an animation of a
//! run as GIF, drawn from a recorded [`outcome::Trace`] or an experiment directory:
//!
//! * Fig. 3, [`timeseries::error_curve`]: `e_Dx` over time, completion marked;
//! * Fig. 4, [`timeseries::actions`]: per robot `|u_i|` and its global and local components;
//! * Fig. 5, [`maps::penalty_maps`]: per robot and time, the penalisation map `P(Υ)` of its
//!   merged coverage, with positions, ranges, `r_c`, action and objective;
//! * Fig. 6, [`maps::global_maps`]: the team's coverage at several times;
//! * Fig. 7, [`experiment::path_and_time`]: histograms and box plots of an experiment;
//! * the video, [`maps::animation`].
//!
//! Every robot has the same colour in every figure ([`robot_colour`]).

#![forbid(unsafe_code)]

pub mod exchange;
pub mod experiment;
pub mod maps;
pub mod timeseries;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// A part of a bitmap figure.
type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// A chart on a bitmap, both axes in `f64`.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A figure that could not be drawn.
#[derive(Debug)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlotError {}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> PlotError {
        PlotError(format!("drawing: {e}"))
    }
}

/// Where a sans-serif TrueType font may be (Debian's fonts-dejavu-core first).
pub const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers the font every figure uses: `SWARM_FONT` if set, else the first of
/// [`FONT_PATHS`] that exists. Call once before drawing.
pub fn init_fonts() -> Result<(), PlotError> {
    static DONE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let candidates: Vec<String> = std::env::var("SWARM_FONT")
            .into_iter()
            .chain(FONT_PATHS.iter().map(|s| s.to_string()))
            .collect();
        for path in &candidates {
            if let Ok(bytes) = std::fs::read(path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                return plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                    .map_err(|_| format!("{path}: not a usable font"));
            }
        }
        Err(format!(
            "no font found (tried {}); install Debian's fonts-dejavu-core or set SWARM_FONT to a .ttf file",
            candidates.join(", ")
        ))
    })
    .clone()
    .map_err(PlotError)
}

/// The colour of robot `i`, the same in every figure.
pub fn robot_colour(i: usize) -> RGBColor {
    const COLOURS: [RGBColor; 10] = [
        RGBColor(228, 26, 28),
        RGBColor(55, 126, 184),
        RGBColor(77, 175, 74),
        RGBColor(152, 78, 163),
        RGBColor(255, 127, 0),
        RGBColor(166, 86, 40),
        RGBColor(247, 129, 191),
        RGBColor(0, 190, 190),
        RGBColor(120, 120, 0),
        RGBColor(60, 60, 60),
    ];
    COLOURS[i % COLOURS.len()]
}

/// The colour of each strategy in Fig. 7.
pub fn strategy_colour(name: &str) -> RGBColor {
    match name {
        "nearest" => RGBColor(214, 96, 77),
        "sweep" => RGBColor(77, 172, 38),
        _ => RGBColor(67, 147, 195),
    }
}
