//! Radius of influence on synthetic exits: normal fit recovers μ and σ within their
//! statistical error and the KS/AD tests accept it; a uniform sample is rejected;
//! histogram counts add up; flux units checked by hand.

mod support;

use rand::Rng;
use sparge_pipe::analyze::{self, AnalyzeOptions, SpargeResult};
use support::synthetic::{gauss, rng, Synthetic};

fn analyze_synthetic(s: &Synthetic, opt: &AnalyzeOptions) -> analyze::Analysis {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.h5");
    s.write(&p);
    let r = SpargeResult::open(&p).unwrap();
    analyze::analyze(&r, opt)
}

fn whole_run() -> AnalyzeOptions {
    let mut o = AnalyzeOptions::default();
    o.time.steady_from_s = Some(0.0);
    o
}

fn exits(n: usize, draw: impl Fn(&mut rand_chacha::ChaCha8Rng) -> f64) -> Synthetic {
    let mut r = rng(7);
    let mut s = Synthetic::default();
    for i in 0..n {
        let x = draw(&mut r);
        let y = (r.random::<f64>() - 0.5) * 0.12;
        let t = 0.1 + 0.9 * r.random::<f64>();
        s.exit(i as u64, x, y, t, t - 0.3);
    }
    s.counters_from_exits(n as f64, 10);
    s
}

#[test]
fn normal_exits_give_back_mu_sigma_and_pass_the_tests() {
    let (mu, sigma) = (0.01, 0.05);
    let s = exits(4000, |r| mu + sigma * gauss(r));
    let a = analyze_synthetic(&s, &whole_run());
    let n = a.roi.normal.as_ref().unwrap();
    assert_eq!(n.n, 4000);
    // 3 standard errors: fails by chance with probability 0.3 % (the seed is fixed).
    assert!(
        (n.mean_m - mu).abs() < 3.0 * n.mean_err_m,
        "mean {} vs {mu} ± {}",
        n.mean_m,
        n.mean_err_m
    );
    assert!(
        (n.sigma_m - sigma).abs() < 3.0 * n.sigma_err_m,
        "sigma {} vs {sigma} ± {}",
        n.sigma_m,
        n.sigma_err_m
    );
    assert!(n.ks_p > 0.05, "KS p = {}", n.ks_p);
    let (_, _, ad_p) = n.ad.unwrap();
    assert!(ad_p > 0.05, "AD p = {ad_p}");
    assert!(n.r2.unwrap() > 0.9, "R² = {:?}", n.r2);
    // Centred windows of a normal around 0.01: the 50 % window is near 2·0.674σ.
    let w50 = a.roi.windows.iter().find(|w| w.share == 0.5).unwrap();
    assert!((2.0 * w50.half_width_m - 2.0 * 0.674 * sigma).abs() < 0.01);
}

#[test]
fn uniform_exits_are_rejected() {
    let s = exits(4000, |r| (r.random::<f64>() - 0.5) * 0.5);
    let a = analyze_synthetic(&s, &whole_run());
    let n = a.roi.normal.as_ref().unwrap();
    assert!(n.ks_p < 1e-3, "KS p = {}", n.ks_p);
    assert!(n.ad.unwrap().2 < 1e-3, "AD p = {:?}", n.ad);
}

/// The source's count: 100,000 uniform exits are far from normal (A*² about 1,100,
/// where the p-value's approximation had climbed back to 1).
#[test]
fn a_hundred_thousand_uniform_exits_are_rejected() {
    let s = exits(100_000, |r| (r.random::<f64>() - 0.5) * 0.5);
    let a = analyze_synthetic(&s, &whole_run());
    let (_, a2s, p) = a.roi.normal.as_ref().unwrap().ad.unwrap();
    assert!(a2s > 307.0 && p < 1e-100, "A*² = {a2s}, AD p = {p}");
}

#[test]
fn histogram_counts_sum_to_the_vented_count() {
    let s = exits(1234, |r| 0.03 * gauss(r));
    let a = analyze_synthetic(&s, &whole_run());
    let vented = *s.counter_vented.last().unwrap() as usize;
    assert_eq!(vented, 1234);
    assert_eq!(a.roi.counts_x.iter().sum::<u64>() as usize, vented);
    assert_eq!(a.roi.map_counts.iter().sum::<u64>() as usize, vented);
    assert_eq!(a.roi.exits_used, vented);
    assert_eq!(a.roi.exits_outside, 0);
    // 0.6 m in 4 mm bins.
    assert_eq!(a.roi.counts_x.len(), 150);
    assert!((a.roi.bin_width_m - 0.004).abs() < 1e-15);
}

/// 10 exits in [0, 4 mm) and 5 in [-4 mm, 0) over a 2 s window in a box 0.12 m
/// deep: flux = 10 / (0.004 m · 0.12 m · 2 s) = 10416.67 1/(m² s), and half that.
#[test]
fn flux_per_area_per_time_by_hand() {
    let mut s = Synthetic {
        time_s: 2.0,
        ..Default::default()
    };
    for i in 0..10 {
        s.exit(i, 0.001, 0.0, 0.5 + 0.1 * i as f64, 0.1);
    }
    for i in 10..15 {
        s.exit(i, -0.002, 0.01, 1.0, 0.1);
    }
    s.counters_from_exits(10.0, 4);
    let a = analyze_synthetic(&s, &whole_run());
    assert!((a.roi.duration_s - 2.0).abs() < 1e-12);
    let q = &a.roi.flux_x;
    assert!((q[75] - 10.0 / (0.004 * 0.12 * 2.0)).abs() < 1e-6, "{}", q[75]);
    assert!((q[75] - 10_416.666_666_7).abs() < 1e-3);
    assert!((q[74] - 5_208.333_333_3).abs() < 1e-3);
    assert_eq!(q.iter().filter(|&&v| v > 0.0).count(), 2);
    // Map: 4 mm × 4 mm cells: 10 / (0.004 · 0.004 · 2) in the cell at x 75, y 15.
    let nx = a.roi.map_edges_x_m.len() - 1;
    assert!((a.roi.map_flux[15 * nx + 75] - 10.0 / (0.004 * 0.004 * 2.0)).abs() < 1e-6);
    // Peak to minimum over non-empty bins 10/5; with empty bins the all-bin ratio is infinite.
    assert_eq!(a.roi.peak_to_min_nonempty, Some(2.0));
    assert_eq!(a.roi.peak_to_min_all(), Some(f64::INFINITY));
    assert_eq!(a.roi.empty_bins, 148);
}
