//! `swarm plot`: the paper's figures from a trace or an experiment.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use crate::flags::PlotArgs;
use crate::out_dir::create_dir;
use crate::say;

/// `swarm plot`.
pub fn run(args: &PlotArgs) -> Result<()> {
    let PlotArgs {
        input,
        fps,
        frames,
        gif_size,
        no_gif,
        ..
    } = args;
    let (out, fps, frames, gif_size, no_gif) =
        (args.out.as_deref(), *fps, *frames, *gif_size, *no_gif);
    figures::init_fonts()?;
    let dir = if input.is_dir() {
        input.to_path_buf()
    } else {
        input.parent().map_or(PathBuf::from("."), Path::to_path_buf)
    };
    let out = out.map_or(dir.clone(), Path::to_path_buf);
    create_dir(&out)?;
    let runs = dir.join("runs.csv");
    let trace_path = if input.is_dir() {
        dir.join(recording::FILE_NAME)
    } else {
        input.to_path_buf()
    };
    let mut written = Vec::new();
    if input.is_dir() && runs.exists() {
        written.extend(figures::experiment::path_and_time(&runs, &out)?);
    } else {
        if !trace_path.exists() {
            bail!(
                "{}: no {} or runs.csv here (record a run with `swarm simulate --record`, or run `swarm experiment`)",
                input.display(),
                recording::FILE_NAME
            );
        }
        if trace_path.extension().is_some_and(|e| e == "postcard") {
            bail!(
                "{}: a trace of an earlier version of this program (postcard); runs are now \
                 recorded as {} (record the run again with --record)",
                trace_path.display(),
                recording::FILE_NAME
            );
        }
        let trace = recording::read(&trace_path)?;
        let target = |name: &str| out.join(name);
        figures::timeseries::error_curve(&trace, &target("fig3_error.png"))?;
        figures::timeseries::actions(&trace, &target("fig4_actions.png"))?;
        written.extend([target("fig3_error.png"), target("fig4_actions.png")]);
        if !trace.snapshots.is_empty() {
            figures::maps::penalty_maps(&trace, &target("fig5_penalty.png"))?;
            figures::maps::global_maps(&trace, &target("fig6_global.png"))?;
            written.extend([target("fig5_penalty.png"), target("fig6_global.png")]);
        } else {
            eprintln!(
                "swarm: the trace has no snapshots (its times lie beyond the run): no Figs. 5 and 6"
            );
        }
        if !no_gif {
            let options = figures::maps::AnimationOptions {
                fps,
                max_frames: frames,
                size: gif_size,
            };
            let n = figures::maps::animation(&trace, &target("animation.gif"), options)?;
            say!("animation: {n} frames at {fps} fps");
            written.push(target("animation.gif"));
        }
    }
    for w in written {
        say!("wrote {}", w.display());
    }
    Ok(())
}
