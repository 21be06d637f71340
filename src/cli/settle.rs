//! `sparge-pipe settle`: settle a packed sample under gravity in water.

use super::{describe_phases, print_end, RunControl};
use sparge_pipe::stages::settle::{describe, settle, SettleReport};
use std::path::PathBuf;

/// Arguments of `settle`.
#[derive(Debug, clap::Args)]
pub struct SettleArgs {
    /// The packed sample (a `pack` checkpoint).
    input: Option<PathBuf>,
    /// Continue this periodic settle checkpoint (with its own configuration).
    #[arg(long, conflicts_with = "input")]
    resume: Option<PathBuf>,
    #[command(flatten)]
    control: RunControl,
}

/// Runs `settle`.
pub fn run(args: SettleArgs) -> anyhow::Result<()> {
    let report_timers = args.control.report_timers;
    let options = args
        .control
        .options(args.input, args.resume, "packed sample", "settle.h5")?;
    print_end(
        "settle",
        settle(&options)?,
        describe,
        report_timers,
        describe_timers,
    )
}

/// Wall time per phase of this invocation and the particle-steps per second.
fn describe_timers(r: &SettleReport) -> String {
    let wall = r.wall_time.as_secs_f64().max(1e-9);
    let t = &r.timers;
    let other = (wall - (t.neighbour + t.contacts + t.integration).as_secs_f64()).max(0.0);
    format!(
        "timers: wall {wall:.2} s, {} steps of {} particles, {:.4e} particle-steps/s; {}, other (measurements, checkpoints) {other:.2} s ({:.1} %)",
        r.steps_this_run,
        r.particles,
        r.particles as f64 * r.steps_this_run as f64 / wall,
        describe_phases(t, wall),
        100.0 * other / wall,
    )
}
