//! Aeration angle on synthetic straight trajectories: a cone of known half-angle
//! comes back within 0.5°, a cylinder gives about 0°, the bootstrap is seeded.
//!
//! A cone of half-angle α holding 90 % of the passages: lateral slopes uniform in
//! `±tan α / 0.9`, so the 90 % quantile of `|x|` at height h is `h tan α`.

mod support;

use rand::Rng;
use sparge_pipe::analyze::{self, AnalyzeOptions, SpargeResult};
use support::synthetic::{rng, Synthetic};

fn bubbles(slopes: Vec<f64>, x0: Vec<f64>) -> Synthetic {
    let n = slopes.len();
    let mut s = Synthetic {
        time_s: 2.0,
        ..Default::default()
    };
    let t0: Vec<f64> = (0..n).map(|i| 1.5 * i as f64 / n as f64).collect();
    s.rising_bubbles(&x0, &slopes, &t0, 1.7, 0.01);
    s.counters_from_exits(n as f64 / 1.5, 20);
    s
}

fn cone(alpha_deg: f64, n: usize, seed: u64) -> Synthetic {
    let mut r = rng(seed);
    let t = alpha_deg.to_radians().tan() / 0.9;
    let slopes = (0..n).map(|_| (2.0 * r.random::<f64>() - 1.0) * t).collect();
    bubbles(slopes, vec![0.0; n])
}

fn run(s: &Synthetic, opt: &AnalyzeOptions) -> analyze::Analysis {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.h5");
    s.write(&p);
    analyze::analyze(&SpargeResult::open(&p).unwrap(), opt)
}

fn opts() -> AnalyzeOptions {
    let mut o = AnalyzeOptions::default();
    o.time.steady_from_s = Some(0.0);
    o.angle.bootstrap = 50;
    o
}

#[test]
fn cone_of_known_half_angle_is_recovered() {
    for (alpha, seed) in [(10.0, 1), (20.0, 2)] {
        let a = run(&cone(alpha, 1500, seed), &opts());
        let f = a.angle.fit.expect("fit");
        assert!(
            (f.alpha_deg - alpha).abs() < 0.5,
            "α = {} for {alpha}",
            f.alpha_deg
        );
        let err = a.angle.alpha_err_deg.unwrap();
        assert!(err > 0.0 && err < 0.5, "bootstrap error {err}");
        // Apex at the nozzle (within a few mm).
        assert!(
            f.apex_height_m.unwrap().abs() < 0.01,
            "apex {:?}",
            f.apex_height_m
        );
        assert_eq!(a.angle.bubbles, 1500);
        if alpha == 20.0 {
            // tan 20° · 0.795 m > 0.9 · 0.3 m: the top planes are wall-confined and left out.
            assert!(a.angle.in_fit.iter().any(|&u| !u));
        }
    }
}

#[test]
fn cylinder_gives_zero_angle() {
    let n = 1500;
    let mut r = rng(3);
    let x0 = (0..n).map(|_| (2.0 * r.random::<f64>() - 1.0) * 0.02).collect();
    let a = run(&bubbles(vec![0.0; n], x0), &opts());
    let f = a.angle.fit.expect("fit");
    assert!(f.alpha_deg.abs() < 0.5, "α = {}", f.alpha_deg);
    // Every plane has the same extent: 90 % of ±20 mm.
    for w in a.angle.half_width_m.iter().flatten() {
        assert!((w - 0.018).abs() < 0.002, "{w}");
    }
}

#[test]
fn fixed_beam_height_and_seeded_bootstrap() {
    let s = cone(15.0, 800, 4);
    let mut o = opts();
    o.angle.beam_height_m = Some(0.1);
    let a = run(&s, &o);
    let b = run(&s, &o);
    let f = a.angle.fit.unwrap();
    assert!((f.alpha_deg - 15.0).abs() < 0.7, "{}", f.alpha_deg);
    assert_eq!(f.beam_height_m, 0.1);
    assert_eq!(a.angle.bootstrap_alpha_deg, b.angle.bootstrap_alpha_deg);
    o.angle.seed = 99;
    let c = run(&s, &o);
    assert_ne!(a.angle.bootstrap_alpha_deg, c.angle.bootstrap_alpha_deg);
}

#[test]
fn no_trajectories_gives_no_fit_and_no_panic() {
    let mut s = Synthetic::default();
    s.exit(1, 0.0, 0.0, 0.5, 0.1);
    s.counters_from_exits(10.0, 4);
    let a = run(&s, &opts());
    assert!(a.angle.fit.is_none());
    assert!(a.angle.alpha_err_deg.is_none());
}
