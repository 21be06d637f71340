//! Time behaviour on synthetic exit times: the steady-state window starts where the
//! exit rate levels off, accumulation in the box is reported as no steady state, and
//! rise times are exit minus injection.

mod support;

use rand::Rng;
use sparge_pipe::analyze::timing::{analyze_time, TimeOptions, WindowSource};
use sparge_pipe::analyze::SpargeResult;
use support::synthetic::{rng, Synthetic};

fn read(s: &Synthetic) -> SpargeResult {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.h5");
    s.write(&p);
    SpargeResult::open(&p).unwrap()
}

/// Exit rate rising linearly to `plateau` at `t_ramp`, constant after, to `t_end`;
/// drawn by thinning a Poisson process.
fn ramp_then_plateau(plateau: f64, t_ramp: f64, t_end: f64, seed: u64) -> Synthetic {
    let mut r = rng(seed);
    let mut s = Synthetic {
        time_s: t_end,
        ..Default::default()
    };
    let mut t = 0.0;
    let mut id = 0;
    loop {
        t += -(1.0 - r.random::<f64>()).ln() / plateau;
        if t > t_end {
            break;
        }
        let p = (t / t_ramp).min(1.0);
        if r.random::<f64>() < p {
            s.exit(id, 0.0, 0.0, t, t - 0.4);
            id += 1;
        }
    }
    s
}

#[test]
fn window_starts_where_the_rate_levels_off() {
    let mut s = ramp_then_plateau(2000.0, 1.0, 3.0, 1);
    s.counters_from_exits(2000.0, 30);
    let t = analyze_time(&read(&s), &TimeOptions::default());
    let w = &t.steady;
    assert_eq!(w.source, WindowSource::Auto);
    assert!(w.reached, "{}", w.reason);
    // Bins of 0.15 s; the tolerance lets the window start a little inside the ramp.
    assert!(
        w.start_s > 0.5 && w.start_s < 1.35,
        "window starts at {}",
        w.start_s
    );
    assert!(w.balance.unwrap() > 0.9);
    let total: u64 = t.vented_per_bin.iter().sum();
    assert_eq!(total as usize, s.exit_t.len());
}

#[test]
fn accumulating_bubbles_are_not_a_steady_state() {
    // Level exit rate, but 100 times more injected than vented (MODEL.md §7).
    let mut s = ramp_then_plateau(500.0, 1e-6, 2.0, 2);
    s.counters_from_exits(50_000.0, 20);
    let t = analyze_time(&read(&s), &TimeOptions::default());
    assert!(t.steady.level, "{}", t.steady.reason);
    assert!(!t.steady.reached);
    assert!(t.steady.reason.contains("accumulate"), "{}", t.steady.reason);
}

#[test]
fn growing_rate_has_no_level_window() {
    // Rate 2000 t /s: enough exits that Poisson noise cannot hide the trend.
    let mut s = ramp_then_plateau(20000.0, 10.0, 2.0, 3);
    s.counters_from_exits(2000.0, 20);
    let t = analyze_time(&read(&s), &TimeOptions::default());
    assert_eq!(t.steady.source, WindowSource::WholeRun);
    assert!(!t.steady.reached);
    assert_eq!(t.steady.start_s, t.t0_s);
}

#[test]
fn user_window_and_rise_times() {
    let mut s = ramp_then_plateau(1000.0, 0.5, 2.0, 4);
    s.counters_from_exits(1000.0, 20);
    let o = TimeOptions {
        steady_from_s: Some(1.0),
        ..Default::default()
    };
    let t = analyze_time(&read(&s), &o);
    assert_eq!(t.steady.source, WindowSource::User);
    assert_eq!(t.steady.start_s, 1.0);
    let in_window = s.exit_t.iter().filter(|&&x| x >= 1.0).count();
    assert_eq!(t.steady.exits_in_window, in_window);
    assert_eq!(t.rise.values_s.len(), in_window);
    assert!((t.rise.median_s.unwrap() - 0.4).abs() < 1e-12);
    assert_eq!(t.rise.hist_counts.iter().sum::<u64>() as usize, in_window);
}
