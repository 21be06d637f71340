//! `sparge-pipe sparge`: inject bubbles into a settled sample.

use super::{describe_phases, print_end, RunControl};
use sparge_pipe::stages::sparge::{describe, sparge, SpargeReport};
use std::path::PathBuf;

/// Arguments of `sparge`.
#[derive(Debug, clap::Args)]
pub struct SpargeArgs {
    /// The settled sample (a `settle` checkpoint; only read).
    input: Option<PathBuf>,
    /// Continue this periodic sparge checkpoint (with its own configuration).
    #[arg(long, conflicts_with = "input")]
    resume: Option<PathBuf>,
    #[command(flatten)]
    control: RunControl,
}

/// Runs `sparge`.
pub fn run(args: SpargeArgs) -> anyhow::Result<()> {
    let report_timers = args.control.report_timers;
    let options = args
        .control
        .options(args.input, args.resume, "settled sample", "sparge.h5")?;
    print_end(
        "sparge",
        sparge(&options)?,
        describe,
        report_timers,
        describe_timers,
    )
}

/// Wall time per phase of this invocation and the bubble-steps per second.
fn describe_timers(r: &SpargeReport) -> String {
    let wall = r.wall_time.as_secs_f64().max(1e-9);
    let t = &r.timers;
    let o = r.output_time.as_secs_f64();
    let other = (wall - (t.neighbour + t.contacts + t.integration).as_secs_f64() - o).max(0.0);
    let pct = |x: f64| 100.0 * x / wall;
    format!(
        "timers: wall {wall:.2} s, {} bubble-steps, {:.4e} bubble-steps/s; {}, output {o:.2} s ({:.1} %), \
         other (injection, venting) {other:.2} s ({:.1} %)",
        r.bubble_steps,
        r.bubble_steps as f64 / wall,
        describe_phases(t, wall),
        pct(o),
        pct(other),
    )
}
