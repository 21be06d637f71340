//! Time behaviour of a sparge run: bubbles vented per unit time, the rise-time
//! distribution, and the steady-state window over which the other statistics are
//! taken (with a flag saying whether a steady state was reached at all).
//!
//! Definition of the default window (documented in `docs/ANALYZE.md`): the run
//! `[t0, t_end]` is cut into `rate_bins` equal bins. A window `[t_s, t_end]` is
//! *level* when a least-squares line through its binned exit rate (at least four
//! bins) changes by at most `level_tolerance` of the window's mean rate from its start
//! to its end, its first bin's rate is at least `1 − level_tolerance` of that mean
//! (the rate has levelled off where the window starts, so a window cannot open in the
//! empty or rising start of the run), it spans at least `min_window_fraction` of the run (a short tail of a
//! steadily growing rate would otherwise look level), and it holds at least
//! `min_exits` exits. The default window starts at
//! the first bin edge whose window is level (the longest level tail of the run). A
//! steady state is *reached* when the window is level and, where the counters allow
//! the check, the bubbles vented in the window are at least `min_balance` of those
//! injected in it (otherwise bubbles are still accumulating in the bed, MODEL.md §7).
//! When no level window exists, the statistics are taken over the whole run and the
//! flag says so.

use super::input::SpargeResult;
use super::stats;

/// Options of the time analysis.
#[derive(Clone, Debug)]
pub struct TimeOptions {
    /// Number of equal time bins over the run for the vented rate. Default 20.
    pub rate_bins: usize,
    /// Start of the steady-state window, s, instead of the automatic one.
    pub steady_from_s: Option<f64>,
    /// Largest relative change of the exit rate across a level window. Default 0.25.
    pub level_tolerance: f64,
    /// Smallest vented/injected ratio in the window for a steady state. Default 0.8.
    pub min_balance: f64,
    /// Smallest number of exits in a steady window. Default 100.
    pub min_exits: usize,
    /// Shortest automatic window, as a fraction of the run. Default 0.25.
    pub min_window_fraction: f64,
    /// Bins of the rise-time histogram. Default 40.
    pub rise_bins: usize,
}

impl Default for TimeOptions {
    fn default() -> Self {
        TimeOptions {
            rate_bins: 20,
            steady_from_s: None,
            level_tolerance: 0.25,
            min_balance: 0.8,
            min_exits: 100,
            min_window_fraction: 0.25,
            rise_bins: 40,
        }
    }
}

/// How the statistics window was chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowSource {
    /// The longest level tail of the run (the default).
    Auto,
    /// Given by the user (`--steady-from-s`).
    User,
    /// No level window was found: the whole run.
    WholeRun,
}

impl WindowSource {
    /// Name used in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            WindowSource::Auto => "auto",
            WindowSource::User => "user",
            WindowSource::WholeRun => "whole-run",
        }
    }
}

/// The window over which statistics are taken and whether it is a steady state.
#[derive(Clone, Debug)]
pub struct SteadyState {
    /// Window start, s.
    pub start_s: f64,
    /// Window end (end of the run), s.
    pub end_s: f64,
    /// How the window was chosen.
    pub source: WindowSource,
    /// Relative change of the fitted exit rate across the window (None: no exits).
    pub rate_change: Option<f64>,
    /// Bubbles vented in the window over bubbles injected in it (None: no counters).
    pub balance: Option<f64>,
    /// Exits whose time lies in the window.
    pub exits_in_window: usize,
    /// The window is level (see the module doc).
    pub level: bool,
    /// A steady state was reached (level, enough exits, balance met where known).
    pub reached: bool,
    /// One sentence saying why (or why not).
    pub reason: String,
}

impl SteadyState {
    /// Window length, s.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
    /// True when time `t` lies in the window.
    pub fn contains(&self, t: f64) -> bool {
        t >= self.start_s && t <= self.end_s
    }
}

/// Summary of the rise times (exit − injection) of the exits in the window.
#[derive(Clone, Debug, Default)]
pub struct RiseTimes {
    /// The rise times, s, in exit order.
    pub values_s: Vec<f64>,
    /// Mean, s.
    pub mean_s: Option<f64>,
    /// Median, s.
    pub median_s: Option<f64>,
    /// 5 % quantile, s.
    pub p05_s: Option<f64>,
    /// 95 % quantile, s.
    pub p95_s: Option<f64>,
    /// Histogram bin edges, s.
    pub hist_edges_s: Vec<f64>,
    /// Histogram counts.
    pub hist_counts: Vec<u64>,
}

/// Result of the time analysis.
#[derive(Clone, Debug)]
pub struct TimeResult {
    /// Start of the run (first counter sample, or earliest injection), s.
    pub t0_s: f64,
    /// End of the run, s.
    pub t_end_s: f64,
    /// Rate bin edges, s (`rate_bins + 1`).
    pub rate_edges_s: Vec<f64>,
    /// Exits per rate bin.
    pub vented_per_bin: Vec<u64>,
    /// Exits per second per rate bin, 1/s.
    pub vented_rate_per_s: Vec<f64>,
    /// Injections per second per rate bin from the counters, 1/s (empty without counters).
    pub injected_rate_per_s: Vec<f64>,
    /// The statistics window.
    pub steady: SteadyState,
    /// Rise times in the window.
    pub rise: RiseTimes,
}

/// Runs the time analysis.
pub fn analyze_time(r: &SpargeResult, opt: &TimeOptions) -> TimeResult {
    let ex = &r.exits;
    let mut t0 = r.counters.time_s.first().copied().unwrap_or(f64::INFINITY);
    for &t in &ex.injection_time_s {
        t0 = t0.min(t);
    }
    if !t0.is_finite() {
        t0 = 0.0;
    }
    let mut t_end = r.time_s;
    for &t in &ex.time_s {
        t_end = t_end.max(t);
    }
    if t_end <= t0 {
        t_end = t0 + 1e-12;
    }
    let nb = opt.rate_bins.max(1);
    let (edges, counts) = bin_times(&ex.time_s, t0, t_end, nb);
    let w = (t_end - t0) / nb as f64;
    let rate: Vec<f64> = counts.iter().map(|&c| c as f64 / w).collect();
    let injected_rate: Vec<f64> = if r.counters.time_s.len() >= 2 {
        edges
            .windows(2)
            .map(|e| (interp_counter(r, e[1]) - interp_counter(r, e[0])) / (e[1] - e[0]))
            .collect()
    } else {
        Vec::new()
    };

    let steady = choose_window(r, opt, t0, t_end, &edges);
    let values: Vec<f64> = ex
        .time_s
        .iter()
        .zip(&ex.injection_time_s)
        .filter(|(t, _)| steady.contains(**t))
        .map(|(t, ti)| t - ti)
        .collect();
    let rise = rise_summary(values, opt.rise_bins.max(1));
    TimeResult {
        t0_s: t0,
        t_end_s: t_end,
        rate_edges_s: edges,
        vented_per_bin: counts,
        vented_rate_per_s: rate,
        injected_rate_per_s: injected_rate,
        steady,
        rise,
    }
}

/// Equal bins over `[a, b]`; a time equal to `b` falls in the last bin; times outside
/// are not counted.
fn bin_times(times: &[f64], a: f64, b: f64, n: usize) -> (Vec<f64>, Vec<u64>) {
    let w = (b - a) / n as f64;
    let edges: Vec<f64> = (0..=n).map(|i| a + w * i as f64).collect();
    let mut counts = vec![0u64; n];
    for &t in times {
        if t >= a && t <= b {
            let i = (((t - a) / w) as usize).min(n - 1);
            counts[i] += 1;
        }
    }
    (edges, counts)
}

/// Injected count at time `t`, linearly interpolated in the counters (held flat
/// outside them).
fn interp_counter(r: &SpargeResult, t: f64) -> f64 {
    let ts = &r.counters.time_s;
    let inj = &r.counters.injected;
    if ts.is_empty() {
        return 0.0;
    }
    if t <= ts[0] {
        return inj[0] as f64;
    }
    for i in 1..ts.len() {
        if t <= ts[i] {
            let f = if ts[i] > ts[i - 1] {
                (t - ts[i - 1]) / (ts[i] - ts[i - 1])
            } else {
                1.0
            };
            return inj[i - 1] as f64 + f * (inj[i] as f64 - inj[i - 1] as f64);
        }
    }
    *inj.last().unwrap_or(&0) as f64
}

/// The rate in a window `[start, end]` re-binned into `k >= 4` bins.
struct Trend {
    /// Relative change of the least-squares rate across the window (None: no exits).
    change: Option<f64>,
    /// First bin's rate over the window's mean rate (0 without exits).
    first_over_mean: f64,
    /// Exits in the window.
    exits: usize,
}

fn rate_trend(times: &[f64], start: f64, end: f64, k: usize) -> Trend {
    let k = k.max(4);
    let (edges, counts) = bin_times(times, start, end, k);
    let n: u64 = counts.iter().sum();
    if n == 0 || end <= start {
        return Trend {
            change: None,
            first_over_mean: 0.0,
            exits: n as usize,
        };
    }
    let w = (end - start) / k as f64;
    let centres: Vec<f64> = edges.windows(2).map(|e| 0.5 * (e[0] + e[1])).collect();
    let rates: Vec<f64> = counts.iter().map(|&c| c as f64 / w).collect();
    let mean = n as f64 / (end - start);
    let change = stats::fit_line(&centres, &rates).map(|(_, b)| b * (end - start) / mean);
    Trend {
        change,
        first_over_mean: rates[0] / mean,
        exits: n as usize,
    }
}

fn choose_window(r: &SpargeResult, opt: &TimeOptions, t0: f64, t_end: f64, edges: &[f64]) -> SteadyState {
    let times = &r.exits.time_s;
    let nb = edges.len() - 1;
    let bins_in = |start: f64| ((nb as f64) * (t_end - start) / (t_end - t0)).round() as usize;
    let is_level = |t: &Trend| {
        t.change.is_some_and(|c| c.abs() <= opt.level_tolerance)
            && t.first_over_mean >= 1.0 - opt.level_tolerance
            && t.exits >= opt.min_exits
    };
    let (start, source) = match opt.steady_from_s {
        Some(t) => (t.clamp(t0, t_end), WindowSource::User),
        None => {
            let mut found = None;
            let latest = t_end - opt.min_window_fraction * (t_end - t0);
            for &s in edges[..nb.saturating_sub(3)]
                .iter()
                .filter(|&&s| s <= latest + 1e-12 * t_end.abs())
            {
                if is_level(&rate_trend(times, s, t_end, bins_in(s))) {
                    found = Some(s);
                    break;
                }
            }
            match found {
                Some(s) => (s, WindowSource::Auto),
                None => (t0, WindowSource::WholeRun),
            }
        }
    };
    let trend = rate_trend(times, start, t_end, bins_in(start));
    let level = is_level(&trend);
    let (change, n) = (trend.change, trend.exits);
    let balance = if r.counters.time_s.len() >= 2 {
        let inj = interp_counter(r, t_end) - interp_counter(r, start);
        (inj > 0.0).then(|| n as f64 / inj)
    } else {
        None
    };
    let balance_ok = balance.is_none_or(|b| b >= opt.min_balance);
    let reached = level && balance_ok;
    let reason = if n < opt.min_exits {
        format!("only {n} exits in the window (at least {} needed)", opt.min_exits)
    } else if !level && change.is_some_and(|c| c.abs() <= opt.level_tolerance) {
        format!(
            "the exit rate at the window start is {:.0} % of the window mean (at least {:.0} % needed)",
            100.0 * trend.first_over_mean,
            100.0 * (1.0 - opt.level_tolerance)
        )
    } else if !level {
        match change {
            Some(c) => format!(
                "the exit rate changes by {:.0} % across the window (tolerance {:.0} %)",
                100.0 * c,
                100.0 * opt.level_tolerance
            ),
            None => "no exits in the window".to_string(),
        }
    } else if !balance_ok {
        format!(
            "exit rate level, but only {:.1} % of the bubbles injected in the window vented \
             (at least {:.0} % needed): bubbles accumulate in the box",
            100.0 * balance.unwrap_or(0.0),
            100.0 * opt.min_balance
        )
    } else {
        match balance {
            Some(b) => format!(
                "exit rate level within {:.0} % and vented/injected = {:.2}",
                100.0 * opt.level_tolerance,
                b
            ),
            None => format!(
                "exit rate level within {:.0} % (no counters: injection balance not checked)",
                100.0 * opt.level_tolerance
            ),
        }
    };
    SteadyState {
        start_s: start,
        end_s: t_end,
        source,
        rate_change: change,
        balance,
        exits_in_window: n,
        level,
        reached,
        reason,
    }
}

fn rise_summary(values: Vec<f64>, bins: usize) -> RiseTimes {
    let s = stats::sorted(&values);
    let mean = (!s.is_empty()).then(|| s.iter().sum::<f64>() / s.len() as f64);
    let hi = s.last().copied().unwrap_or(0.0);
    let lo = 0.0f64.min(s.first().copied().unwrap_or(0.0));
    let top = if hi > lo { hi } else { lo + 1.0 };
    let (edges, counts) = bin_times(&s, lo, top, bins);
    RiseTimes {
        mean_s: mean,
        median_s: stats::quantile_sorted(&s, 0.5),
        p05_s: stats::quantile_sorted(&s, 0.05),
        p95_s: stats::quantile_sorted(&s, 0.95),
        hist_edges_s: edges,
        hist_counts: counts,
        values_s: values,
    }
}
