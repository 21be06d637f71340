//! Progress of the dynamic stages (settle, sparge). On a terminal, a bar: the share
//! of the maximum time done, the simulated time, the step rate with its unit and the
//! ETA, measured from where this invocation started (so a resumed run shows its own
//! rate and a true ETA, not one inflated by the steps before the resume). When stderr
//! is not a terminal (a cluster job's log, a pipe) the bar draws nothing, so a running
//! settle or sparge writes one plain line every `--log-interval-s` (default 60 s)
//! instead: simulated time, steps, the stage's counts, the step rate and an ETA.
//!
//! Owns the bar's layout, the log interval (set once by the command line) and the clock
//! of one run; the stages own what their line says.

use indicatif::{ProgressBar, ProgressState, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The simulated time `pos` steps of `dt_s` give, as the bar shows it.
pub fn sim_time_label(pos: u64, dt_s: f64) -> String {
    format!("{:.4} s", pos as f64 * dt_s)
}

/// A step rate as the bar shows it, with its unit.
pub fn rate_label(steps_per_s: f64) -> String {
    if steps_per_s >= 100.0 {
        format!("{steps_per_s:.0} steps/s")
    } else {
        format!("{steps_per_s:.1} steps/s")
    }
}

/// A bar for `stage` up to `max_steps` steps of `dt_s`, starting at `start_step`
/// (a resumed run's step; the rate and ETA count from there).
pub fn stage_bar(stage: &str, max_steps: u64, start_step: u64, dt_s: f64) -> ProgressBar {
    let max_time_s = max_steps as f64 * dt_s;
    let template = format!(
        "{stage} {{bar:30}} {{percent:>3}}%  t = {{sim_time}} of {max_time_s:.4} s  {{rate}}  ETA {{eta}}  {{msg}}"
    );
    let style = ProgressStyle::with_template(&template)
        .expect("static template")
        .with_key(
            "sim_time",
            move |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = w.write_str(&sim_time_label(s.pos(), dt_s));
            },
        )
        .with_key("rate", |s: &ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = w.write_str(&rate_label(s.per_sec()));
        });
    let bar = ProgressBar::new(max_steps).with_style(style);
    start_at(&bar, start_step);
    bar
}

/// Moves `bar` to `step` without counting the jump as progress made now.
fn start_at(bar: &ProgressBar, step: u64) {
    bar.set_position(step);
    bar.reset_eta();
}

/// Default interval between progress lines, s.
pub const DEFAULT_LOG_INTERVAL_S: f64 = 60.0;

/// The interval in milliseconds (u64::MAX: never).
static INTERVAL_MS: AtomicU64 = AtomicU64::new((DEFAULT_LOG_INTERVAL_S * 1000.0) as u64);

/// Sets the interval between progress lines (the `--log-interval-s` option).
pub fn set_log_interval(interval: Duration) {
    INTERVAL_MS.store(
        interval.as_millis().min(u64::MAX as u128) as u64,
        Ordering::Relaxed,
    );
}

/// The progress clock of one run.
pub struct ProgressLog {
    active: bool,
    interval: Duration,
    started: Instant,
    last: Instant,
    first_step: u64,
}

impl ProgressLog {
    /// A clock for a run starting at `first_step`; it writes only when stderr is
    /// not a terminal.
    pub fn new(first_step: u64) -> Self {
        let now = Instant::now();
        ProgressLog {
            active: !std::io::stderr().is_terminal(),
            interval: Duration::from_millis(INTERVAL_MS.load(Ordering::Relaxed)),
            started: now,
            last: now,
            first_step,
        }
    }

    /// Writes `stage: t T of MAX s, step S of N, DETAILS, R steps/s, ETA E` when
    /// the interval has passed since the last line.
    pub fn tick(
        &mut self,
        stage: &str,
        step: u64,
        max_steps: u64,
        time_s: f64,
        max_time_s: f64,
        details: &str,
    ) {
        if !self.active || self.last.elapsed() < self.interval {
            return;
        }
        self.last = Instant::now();
        eprintln!(
            "{}",
            self.line(stage, step, max_steps, time_s, max_time_s, details)
        );
    }

    fn line(
        &self,
        stage: &str,
        step: u64,
        max_steps: u64,
        time_s: f64,
        max_time_s: f64,
        details: &str,
    ) -> String {
        let wall_s = self.started.elapsed().as_secs_f64();
        let rate = (step - self.first_step.min(step)) as f64 / wall_s.max(1e-9);
        let eta = if rate > 0.0 {
            format_duration(max_steps.saturating_sub(step) as f64 / rate)
        } else {
            "n/a".into()
        };
        format!(
            "{stage}: t {time_s:.4} s of {max_time_s} s, step {step} of {max_steps}, {details}, {rate:.0} steps/s, \
             ETA {eta} (to the maximum time)"
        )
    }
}

/// Seconds as `1h02m`, `3m05s` or `12s`.
fn format_duration(s: f64) -> String {
    let s = s.round() as u64;
    match (s / 3600, (s % 3600) / 60, s % 60) {
        (0, 0, sec) => format!("{sec}s"),
        (0, m, sec) => format!("{m}m{sec:02}s"),
        (h, m, _) => format!("{h}h{m:02}m"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_carry_units() {
        assert_eq!(sim_time_label(1000, 1e-5), "0.0100 s");
        assert_eq!(rate_label(12345.6), "12346 steps/s");
        assert_eq!(rate_label(12.34), "12.3 steps/s");
    }

    /// A resumed run starts its bar at the checkpoint's step: the rate counts the
    /// steps made since, not the million before (which gave a huge rate and an ETA
    /// of zero after `--resume`).
    #[test]
    fn a_resumed_bar_measures_only_its_own_steps() {
        let bar = ProgressBar::hidden();
        bar.set_length(2_000_000);
        start_at(&bar, 1_000_000);
        std::thread::sleep(std::time::Duration::from_millis(50));
        bar.inc(10);
        assert_eq!(bar.position(), 1_000_010);
        assert!(bar.per_sec() < 1e4, "{} steps/s", bar.per_sec());
        assert!(bar.eta() > std::time::Duration::from_secs(60), "{:?}", bar.eta());
    }

    #[test]
    fn a_line_says_time_steps_details_rate_and_eta() {
        let mut p = ProgressLog::new(100);
        p.started = Instant::now() - Duration::from_secs(10);
        let line = p.line("sparge", 1100, 2100, 0.25, 0.5, "vented 3");
        assert!(
            line.starts_with(
                "sparge: t 0.2500 s of 0.5 s, step 1100 of 2100, vented 3, 100 steps/s, ETA 10s"
            ),
            "{line}"
        );
        assert_eq!(format_duration(3725.0), "1h02m");
        assert_eq!(format_duration(185.0), "3m05s");
    }
}
