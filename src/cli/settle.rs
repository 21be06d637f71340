//! `sparge-pipe settle`: settle a packed sample under gravity in water.

use super::ConfigArgs;
use anyhow::bail;
use sparge_pipe::stages::settle::{describe, settle, SettleEnd, SettleOptions, SettleReport};
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `settle`.
#[derive(Debug, clap::Args)]
pub struct SettleArgs {
    /// The packed sample (a `pack` checkpoint).
    input: Option<PathBuf>,
    #[command(flatten)]
    config: ConfigArgs,
    /// Continue this periodic settle checkpoint (with its own configuration).
    #[arg(long, conflicts_with = "input")]
    resume: Option<PathBuf>,
    /// Output checkpoint (default: OUTPUT_DIR/settle.h5 of the configuration).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Overwrite an existing output.
    #[arg(long)]
    force: bool,
    /// Pause at this step, writing the periodic checkpoint (continue with --resume).
    #[arg(long)]
    stop_at_step: Option<u64>,
    /// Pause after this many seconds of wall time, writing the periodic checkpoint.
    #[arg(long)]
    wall_time_limit_s: Option<f64>,
    /// Also print the wall time per phase and the throughput (BENCHMARKS.md).
    #[arg(long)]
    report_timers: bool,
}

/// Runs `settle`.
pub fn run(args: SettleArgs) -> anyhow::Result<()> {
    let (input, resume) = match (args.input, args.resume) {
        (Some(i), None) => (i, false),
        (None, Some(r)) => (r, true),
        _ => bail!("give the packed sample to settle, or --resume PERIODIC_CHECKPOINT"),
    };
    if resume && args.config.is_given() {
        bail!("--resume continues with the checkpoint's own configuration; drop --config/--set");
    }
    let config = if resume { None } else { args.config.load_over(&input)? };
    let output = match args.output {
        Some(o) => o,
        None => match &config {
            Some(c) => PathBuf::from(&c.output.dir).join("settle.h5"),
            None => input.with_file_name("settle.h5"),
        },
    };
    let options = SettleOptions {
        input,
        resume,
        config,
        output,
        force: args.force,
        stop_at_step: args.stop_at_step,
        wall_time_limit: args.wall_time_limit_s.map(Duration::from_secs_f64),
    };
    let report_timers = args.report_timers;
    match settle(&options)? {
        SettleEnd::Finished(report) => {
            println!("{}", describe(&report));
            if report_timers {
                println!("{}", describe_timers(&report));
            }
        }
        SettleEnd::Paused { step, periodic } => {
            println!("paused at step {step}; continue with: sparge-pipe settle --resume {}", periodic.display())
        }
    }
    Ok(())
}

/// Wall time per phase of this invocation and the particle-steps per second.
fn describe_timers(r: &SettleReport) -> String {
    let wall = r.wall_time.as_secs_f64().max(1e-9);
    let t = &r.timers;
    let (n, c, i) = (t.neighbour.as_secs_f64(), t.contacts.as_secs_f64(), t.integration.as_secs_f64());
    let other = (wall - n - c - i).max(0.0);
    let pct = |x: f64| 100.0 * x / wall;
    format!(
        "timers: wall {wall:.2} s, {} steps of {} particles, {:.4e} particle-steps/s; neighbour {n:.2} s ({:.1} %), \
         contacts {c:.2} s ({:.1} %), integration {i:.2} s ({:.1} %), other (measurements, checkpoints) {other:.2} s ({:.1} %)",
        r.steps_this_run,
        r.particles,
        r.particles as f64 * r.steps_this_run as f64 / wall,
        pct(n),
        pct(c),
        pct(i),
        pct(other),
    )
}
