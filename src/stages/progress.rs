//! The terminal progress bar of the dynamic stages (settle, sparge): the share of
//! the maximum time done, the simulated time, the step rate with its unit and the
//! ETA, measured from where this invocation started (so a resumed run shows its
//! own rate and a true ETA, not one inflated by the steps before the resume).

use indicatif::{ProgressBar, ProgressState, ProgressStyle};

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
}
