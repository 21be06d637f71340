//! Aeration angle α (MODEL.md §6): half the apex angle of the inverted cone in which
//! the plume spreads.
//!
//! Definition (also in `docs/ANALYZE.md`). Horizontal planes at heights
//! `h_k = (k + ½) H / n` above the nozzle centre (`H` = water surface − nozzle centre
//! height). A *passage* is a bubble's first upward crossing of a plane, its position
//! linearly interpolated between the two trajectory samples around it (a vented
//! bubble's trajectory is closed by its exit point at the surface). Only passages
//! whose time lies in the statistics window count. At each plane the *lateral
//! extent* `w_k` is the `share` quantile (type 1) of `|x − x_nozzle|` over its
//! passages (x only: the box is thin in y and its side walls confine the plume
//! there). Planes with fewer than `min_passages` passages, or whose extent reaches
//! `wall_fraction` of the half box width (wall-confined), are left out of the fit.
//! The profile is fitted by a hinge `w = c + b · max(h − h_b, 0)` (a near-nozzle beam
//! of constant width below `h_b`, a cone above), `h_b` chosen among the lower half of
//! the fitted planes by least squares, or fixed by `beam_height_m` (then a line
//! through the planes above it). `α = atan(b)`; the cone apex is where the fitted
//! line reaches zero width, `h_apex = h_b − c / b`. The uncertainty of α is the
//! standard deviation over bootstrap replicates that resample bubbles with
//! replacement (seeded ChaCha8, deterministic), with the percentile 95 % interval.

use super::input::SpargeResult;
use super::stats;
use super::timing::SteadyState;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, HashMap};

/// Options of the aeration-angle analysis.
#[derive(Clone, Debug)]
pub struct AngleOptions {
    /// Share of passages the lateral extent contains. Default 0.9.
    pub share: f64,
    /// Number of planes. Default 40.
    pub planes: usize,
    /// Height of the beam–cone transition above the nozzle, m; `None`: fitted.
    pub beam_height_m: Option<f64>,
    /// Bootstrap replicates. Default 200.
    pub bootstrap: usize,
    /// Seed of the bootstrap. Default 1.
    pub seed: u64,
    /// Fewest passages for a plane to enter the fit. Default 20.
    pub min_passages: usize,
    /// Planes whose extent reaches this fraction of the half box width are
    /// wall-confined and left out. Default 0.9.
    pub wall_fraction: f64,
    /// Planes of the side-view density image. Default 80.
    pub side_planes: usize,
    /// x bin of the side-view image, m. Default 4 mm.
    pub side_bin_m: f64,
}

impl Default for AngleOptions {
    fn default() -> Self {
        AngleOptions {
            share: 0.9,
            planes: 40,
            beam_height_m: None,
            bootstrap: 200,
            seed: 1,
            min_passages: 20,
            wall_fraction: 0.9,
            side_planes: 80,
            side_bin_m: 0.004,
        }
    }
}

/// One passage of a bubble through a plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Passage {
    /// Bubble id.
    pub id: u64,
    /// Plane index.
    pub plane: usize,
    /// Interpolated x, m.
    pub x_m: f64,
    /// Interpolated y, m.
    pub y_m: f64,
    /// Interpolated time, s.
    pub time_s: f64,
}

/// The fitted cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConeFit {
    /// Beam–cone transition height above the nozzle, m.
    pub beam_height_m: f64,
    /// Fitted extent at the transition, m.
    pub width_at_beam_m: f64,
    /// Slope `dw/dh`.
    pub slope: f64,
    /// `atan(slope)`, degrees.
    pub alpha_deg: f64,
    /// Apex height above the nozzle, m (None when the slope is not positive).
    pub apex_height_m: Option<f64>,
    /// Planes used.
    pub planes_used: usize,
}

impl ConeFit {
    /// The fitted extent at height `h` above the nozzle, m.
    pub fn width_at(&self, h: f64) -> f64 {
        self.width_at_beam_m + self.slope * (h - self.beam_height_m).max(0.0)
    }
}

/// Passage counts in an x–z grid for the side view.
#[derive(Clone, Debug, Default)]
pub struct SideView {
    /// Plane heights above the nozzle, m.
    pub plane_h_m: Vec<f64>,
    /// x bin edges, m.
    pub edges_x_m: Vec<f64>,
    /// Counts, row-major `[plane][x bin]`.
    pub counts: Vec<u64>,
}

/// Result of the aeration-angle analysis.
#[derive(Clone, Debug)]
pub struct AngleResult {
    /// Share used.
    pub share: f64,
    /// Nozzle centre height, m.
    pub z0_m: f64,
    /// Plane heights above the nozzle, m.
    pub plane_h_m: Vec<f64>,
    /// Passages per plane.
    pub passages: Vec<usize>,
    /// Lateral extent per plane, m (None: no passage).
    pub half_width_m: Vec<Option<f64>>,
    /// Whether each plane entered the fit.
    pub in_fit: Vec<bool>,
    /// The fit (None: fewer than three usable planes).
    pub fit: Option<ConeFit>,
    /// Bootstrap α of each successful replicate, degrees.
    pub bootstrap_alpha_deg: Vec<f64>,
    /// Replicates whose fit failed.
    pub bootstrap_failed: usize,
    /// Standard deviation of the bootstrap α, degrees.
    pub alpha_err_deg: Option<f64>,
    /// Percentile 95 % interval of the bootstrap α, degrees.
    pub alpha_ci95_deg: Option<[f64; 2]>,
    /// Bubbles with at least one passage.
    pub bubbles: usize,
    /// All passages (the raw profile).
    pub passages_raw: Vec<Passage>,
    /// The side-view grid.
    pub side: SideView,
}

/// Each bubble's samples, time-ordered, closed by its exit point.
fn tracks(r: &SpargeResult) -> BTreeMap<u64, Vec<(f64, [f64; 3])>> {
    let tr = &r.trajectories;
    let mut map: BTreeMap<u64, Vec<(f64, [f64; 3])>> = BTreeMap::new();
    for i in 0..tr.id.len() {
        map.entry(tr.id[i])
            .or_default()
            .push((tr.time_s[i], tr.position_m[i]));
    }
    let exits: HashMap<u64, usize> = r.exits.id.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    for (id, rows) in map.iter_mut() {
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let Some(&e) = exits.get(id) {
            let t = r.exits.time_s[e];
            if rows.last().is_none_or(|l| t > l.0) {
                rows.push((t, [r.exits.x_m[e], r.exits.y_m[e], r.surface_z_m]));
            }
        }
    }
    map
}

/// First upward crossings of planes at absolute heights `plane_z` within `window`.
fn crossings(
    tracks: &BTreeMap<u64, Vec<(f64, [f64; 3])>>,
    plane_z: &[f64],
    window: &SteadyState,
) -> Vec<Passage> {
    let mut out = Vec::new();
    for (&id, rows) in tracks {
        let mut seen = vec![false; plane_z.len()];
        for pair in rows.windows(2) {
            let (ta, a) = pair[0];
            let (tb, b) = pair[1];
            // Upward steps only (a NaN height is no step).
            if b[2].partial_cmp(&a[2]) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            // Planes with a_z < z <= b_z: plane_z is increasing.
            let first = plane_z.partition_point(|&z| z <= a[2]);
            for (k, &z) in plane_z.iter().enumerate().skip(first) {
                if z > b[2] {
                    break;
                }
                if seen[k] {
                    continue;
                }
                let f = (z - a[2]) / (b[2] - a[2]);
                let t = ta + f * (tb - ta);
                if window.contains(t) {
                    seen[k] = true;
                    out.push(Passage {
                        id,
                        plane: k,
                        x_m: a[0] + f * (b[0] - a[0]),
                        y_m: a[1] + f * (b[1] - a[1]),
                        time_s: t,
                    });
                }
            }
        }
    }
    out
}

/// Fits the cone to a profile; `usable` marks the planes that may enter.
fn fit_cone(h: &[f64], w: &[Option<f64>], usable: &[bool], beam: Option<f64>) -> Option<ConeFit> {
    let pts: Vec<(f64, f64)> = (0..h.len())
        .filter(|&k| usable[k])
        .filter_map(|k| w[k].map(|wk| (h[k], wk)))
        .collect();
    let to_fit = |hb: f64, pts: &[(f64, f64)]| -> Option<(f64, f64, f64)> {
        let u: Vec<f64> = pts.iter().map(|p| (p.0 - hb).max(0.0)).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let (c, b) = stats::fit_line(&u, &y)?;
        let sse = u.iter().zip(&y).map(|(ui, yi)| (yi - c - b * ui).powi(2)).sum();
        Some((c, b, sse))
    };
    let (hb, c, b, used) = match beam {
        Some(hb) => {
            let above: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.0 >= hb).collect();
            if above.len() < 3 {
                return None;
            }
            let (c, b, _) = to_fit(hb, &above)?;
            (hb, c, b, above.len())
        }
        None => {
            if pts.len() < 3 {
                return None;
            }
            let mut best: Option<(f64, f64, f64, f64)> = None;
            for i in 0..=(pts.len() / 2).min(pts.len() - 3) {
                let hb = pts[i].0;
                if let Some((c, b, sse)) = to_fit(hb, &pts) {
                    if best.is_none_or(|bst| sse < bst.3 * (1.0 - 1e-12)) {
                        best = Some((hb, c, b, sse));
                    }
                }
            }
            let (hb, c, b, _) = best?;
            (hb, c, b, pts.len())
        }
    };
    Some(ConeFit {
        beam_height_m: hb,
        width_at_beam_m: c,
        slope: b,
        alpha_deg: b.atan().to_degrees(),
        apex_height_m: (b > 0.0).then(|| hb - c / b),
        planes_used: used,
    })
}

/// Runs the aeration-angle analysis on the passages inside `window`.
pub fn analyze_angle(r: &SpargeResult, window: &SteadyState, opt: &AngleOptions) -> AngleResult {
    let z0 = r.nozzle_center_m[2];
    let x_n = r.nozzle_center_m[0];
    let height = (r.surface_z_m - z0).max(0.0);
    let n = opt.planes.max(1);
    let plane_h: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) * height / n as f64).collect();
    let plane_z: Vec<f64> = plane_h.iter().map(|h| z0 + h).collect();
    let tr = tracks(r);
    let raw = crossings(&tr, &plane_z, window);

    // Bubble indices and per-plane sorted (distance, bubble) lists.
    let mut bubble_index: BTreeMap<u64, usize> = BTreeMap::new();
    for p in &raw {
        let next = bubble_index.len();
        bubble_index.entry(p.id).or_insert(next);
    }
    let mut per_plane: Vec<Vec<(f64, usize)>> = vec![Vec::new(); n];
    for p in &raw {
        per_plane[p.plane].push(((p.x_m - x_n).abs(), bubble_index[&p.id]));
    }
    for list in &mut per_plane {
        list.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let wall = opt.wall_fraction * 0.5 * r.box_m[0];
    let profile = |weights: Option<&[u32]>| -> (Vec<usize>, Vec<Option<f64>>, Vec<bool>) {
        let mut counts = Vec::with_capacity(n);
        let mut widths = Vec::with_capacity(n);
        let mut usable = Vec::with_capacity(n);
        for list in &per_plane {
            let d: Vec<f64> = list.iter().map(|e| e.0).collect();
            let (c, w) = match weights {
                None => (list.len(), stats::quantile_sorted(&d, opt.share)),
                Some(wts) => {
                    let lw: Vec<u32> = list.iter().map(|e| wts[e.1]).collect();
                    let c = lw.iter().map(|&x| x as usize).sum();
                    (c, stats::weighted_quantile_sorted(&d, &lw, opt.share))
                }
            };
            counts.push(c);
            widths.push(w);
            usable.push(c >= opt.min_passages.max(1) && w.is_some_and(|w| w < wall));
        }
        (counts, widths, usable)
    };
    let (passages, half_width, in_fit) = profile(None);
    let fit = fit_cone(&plane_h, &half_width, &in_fit, opt.beam_height_m);

    let nb = bubble_index.len();
    let mut boot = Vec::new();
    let mut failed = 0;
    if fit.is_some() && nb > 1 {
        let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
        let mut wts = vec![0u32; nb];
        for _ in 0..opt.bootstrap {
            wts.iter_mut().for_each(|w| *w = 0);
            for _ in 0..nb {
                wts[rng.random_range(0..nb)] += 1;
            }
            let (_, w, u) = profile(Some(&wts));
            match fit_cone(&plane_h, &w, &u, opt.beam_height_m) {
                Some(f) => boot.push(f.alpha_deg),
                None => failed += 1,
            }
        }
    }
    let alpha_err = stats::mean_std(&boot).map(|(_, s)| s);
    let sb = stats::sorted(&boot);
    let ci = stats::quantile_sorted(&sb, 0.025)
        .zip(stats::quantile_sorted(&sb, 0.975))
        .map(|(a, b)| [a, b]);

    // Side view: finer planes, x bins over the box width.
    let ns = opt.side_planes.max(1);
    let side_h: Vec<f64> = (0..ns).map(|k| (k as f64 + 0.5) * height / ns as f64).collect();
    let side_z: Vec<f64> = side_h.iter().map(|h| z0 + h).collect();
    let lx = r.box_m[0];
    let nx = (lx / opt.side_bin_m).round().max(1.0) as usize;
    let edges_x: Vec<f64> = (0..=nx).map(|i| -0.5 * lx + lx * i as f64 / nx as f64).collect();
    let mut side_counts = vec![0u64; ns * nx];
    for p in crossings(&tr, &side_z, window) {
        let f = (p.x_m + 0.5 * lx) / lx;
        if (0.0..=1.0).contains(&f) {
            let ix = ((f * nx as f64) as usize).min(nx - 1);
            side_counts[p.plane * nx + ix] += 1;
        }
    }

    AngleResult {
        share: opt.share,
        z0_m: z0,
        plane_h_m: plane_h,
        passages,
        half_width_m: half_width,
        in_fit,
        fit,
        bootstrap_alpha_deg: boot,
        bootstrap_failed: failed,
        alpha_err_deg: alpha_err,
        alpha_ci95_deg: ci,
        bubbles: nb,
        passages_raw: raw,
        side: SideView {
            plane_h_m: side_h,
            edges_x_m: edges_x,
            counts: side_counts,
        },
    }
}
