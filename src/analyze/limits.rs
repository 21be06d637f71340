//! Options that only make sense against the data: checked once a result is read,
//! before any measurement, so that `analyze` never allocates for a bin count the
//! box cannot hold and never reports statistics of an empty window as if they
//! were results (issue 15). Each refusal is one line naming the option, the file
//! and what is allowed. To add a rule: one `if` in [`check`].

use super::{AnalyzeOptions, SpargeResult};
use anyhow::{bail, Result};

/// Most exit bins across the box width (`--bin-width-m`): far finer than any
/// bubble, and a map of bins × y bins still fits in memory.
pub const MAX_BINS: f64 = 100_000.0;

/// The end of the data of a result: its last time or last exit, s.
pub fn run_end_s(r: &SpargeResult) -> f64 {
    r.exits.time_s.iter().fold(r.time_s, |a, &t| a.max(t))
}

/// Refuses options that, for this result, would give no statistics or no
/// bounded memory.
pub fn check(r: &SpargeResult, opt: &AnalyzeOptions) -> Result<()> {
    let file = r.path.display();
    let lx = r.box_m[0];
    let bins = lx / opt.roi.bin_width_m;
    // A NaN count (a NaN width) is refused too.
    if bins.is_nan() || bins > MAX_BINS {
        bail!(
            "--bin-width-m {}: {bins:.3e} bins across the box width {lx} m of {file}; at most {MAX_BINS:.0} \
             (use a width of at least {:.3e} m)",
            opt.roi.bin_width_m,
            lx / MAX_BINS
        );
    }
    if let Some(start) = opt.time.steady_from_s {
        let end = run_end_s(r);
        if start >= end {
            bail!(
                "--steady-from-s {start}: at or after the end of the run of {file} ({end} s); the statistics \
                 window must start before it"
            );
        }
    }
    Ok(())
}
