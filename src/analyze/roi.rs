//! Radius of influence (MODEL.md §6): where the bubbles cross the water surface.
//!
//! Owns the exit flux profile along x (exits per unit area per unit time in bins of
//! `bin_width_m` over the box width; the area of an x bin is its width times the box
//! depth y), the x–y flux map, the centred windows holding given shares of the exits
//! (effective aeration width), the peak-to-minimum ratio, and the normal fit of the
//! exit x with its goodness of fit. Only exits inside the statistics window count.
//!
//! Flux of bin j: `q_j = n_j / (Δx · L_y · Δt)` [1/(m² s)], with `n_j` the exits in
//! the bin, `Δx` its width, `L_y` the box depth and `Δt` the window length.

use super::input::SpargeResult;
use super::stats;
use super::timing::SteadyState;

/// Options of the radius-of-influence analysis.
#[derive(Clone, Debug)]
pub struct RoiOptions {
    /// Requested x bin width, m (the source's 4 mm). The box width is cut into
    /// `round(x_m / bin_width_m)` equal bins, so the bin used may differ slightly.
    pub bin_width_m: f64,
    /// Requested y bin width of the x–y map, m. Default 4 mm.
    pub map_bin_width_m: f64,
    /// Shares of exits whose centred window is reported. Default 50, 80, 95 %.
    pub shares: Vec<f64>,
}

impl Default for RoiOptions {
    fn default() -> Self {
        RoiOptions {
            bin_width_m: 0.004,
            map_bin_width_m: 0.004,
            shares: vec![0.5, 0.8, 0.95],
        }
    }
}

/// The normal fit of the exit x and its goodness of fit.
#[derive(Clone, Debug)]
pub struct NormalFit {
    /// Number of exits.
    pub n: usize,
    /// Sample mean of x, m.
    pub mean_m: f64,
    /// Standard error of the mean, `σ/√n`, m.
    pub mean_err_m: f64,
    /// Sample standard deviation of x, m.
    pub sigma_m: f64,
    /// Standard error of σ for normal data, `σ/√(2(n-1))`, m.
    pub sigma_err_m: f64,
    /// R² of the binned counts against `n (Φ(b) - Φ(a))` per bin (None: no spread).
    pub r2: Option<f64>,
    /// Kolmogorov–Smirnov statistic against the fitted normal.
    pub ks_d: f64,
    /// Its asymptotic p-value (conservative since μ, σ are fitted).
    pub ks_p: f64,
    /// Anderson–Darling `A²`, `A*²` and p-value (composite test; None below 8 exits).
    pub ad: Option<(f64, f64, f64)>,
}

/// A centred window around the nozzle axis.
#[derive(Clone, Copy, Debug)]
pub struct Window {
    /// Share of the exits it holds.
    pub share: f64,
    /// Half-width, m: the `share` quantile of `|x - x_nozzle|`.
    pub half_width_m: f64,
}

/// Result of the radius-of-influence analysis.
#[derive(Clone, Debug)]
pub struct RoiResult {
    /// x bin edges, m.
    pub edges_x_m: Vec<f64>,
    /// Exits per x bin.
    pub counts_x: Vec<u64>,
    /// Flux per x bin, 1/(m² s).
    pub flux_x: Vec<f64>,
    /// x bin width used, m.
    pub bin_width_m: f64,
    /// Box depth y, m.
    pub depth_y_m: f64,
    /// Window length, s.
    pub duration_s: f64,
    /// x edges of the map, m.
    pub map_edges_x_m: Vec<f64>,
    /// y edges of the map, m.
    pub map_edges_y_m: Vec<f64>,
    /// Map counts, row-major `[iy][ix]` (ny rows of nx).
    pub map_counts: Vec<u64>,
    /// Map flux, 1/(m² s), same layout.
    pub map_flux: Vec<f64>,
    /// Exits in the window (the histogram's total plus `exits_outside`).
    pub exits_used: usize,
    /// Exits in the window whose x or y lies outside the box (not binned).
    pub exits_outside: usize,
    /// Centred windows (effective aeration widths are twice the half-widths).
    pub windows: Vec<Window>,
    /// Peak over minimum count among non-empty bins (None: no exits).
    pub peak_to_min_nonempty: Option<f64>,
    /// Bins with no exit.
    pub empty_bins: usize,
    /// The normal fit (None: fewer than two exits).
    pub normal: Option<NormalFit>,
}

impl RoiResult {
    /// Peak over minimum count over all bins: infinite when a bin is empty.
    pub fn peak_to_min_all(&self) -> Option<f64> {
        if self.empty_bins > 0 && self.exits_used > 0 {
            Some(f64::INFINITY)
        } else {
            self.peak_to_min_nonempty
        }
    }
}

/// Equal edges from `lo` to `hi` with about `requested` width.
fn edges(lo: f64, hi: f64, requested: f64) -> Vec<f64> {
    let n = ((hi - lo) / requested).round().max(1.0) as usize;
    (0..=n).map(|i| lo + (hi - lo) * i as f64 / n as f64).collect()
}

fn bin_of(edges: &[f64], v: f64) -> Option<usize> {
    let n = edges.len() - 1;
    let (lo, hi) = (edges[0], edges[n]);
    if !(v >= lo && v <= hi) {
        return None;
    }
    Some((((v - lo) / (hi - lo) * n as f64) as usize).min(n - 1))
}

/// Runs the radius-of-influence analysis over the exits in `window`.
pub fn analyze_roi(r: &SpargeResult, window: &SteadyState, opt: &RoiOptions) -> RoiResult {
    let [lx, ly, _] = r.box_m;
    let ex = &r.exits;
    let sel: Vec<usize> = (0..ex.len()).filter(|&i| window.contains(ex.time_s[i])).collect();
    let xs: Vec<f64> = sel.iter().map(|&i| ex.x_m[i]).collect();
    let ys: Vec<f64> = sel.iter().map(|&i| ex.y_m[i]).collect();
    let dt = window.duration_s().max(f64::MIN_POSITIVE);

    let ex_edges = edges(-0.5 * lx, 0.5 * lx, opt.bin_width_m);
    let ey_edges = edges(-0.5 * ly, 0.5 * ly, opt.map_bin_width_m);
    let nx = ex_edges.len() - 1;
    let ny = ey_edges.len() - 1;
    let dx = lx / nx as f64;
    let dy = ly / ny as f64;
    let mut counts_x = vec![0u64; nx];
    let mut map_counts = vec![0u64; nx * ny];
    let mut outside = 0;
    for (&x, &y) in xs.iter().zip(&ys) {
        match (bin_of(&ex_edges, x), bin_of(&ey_edges, y)) {
            (Some(ix), Some(iy)) => {
                counts_x[ix] += 1;
                map_counts[iy * nx + ix] += 1;
            }
            _ => outside += 1,
        }
    }
    let flux_x = counts_x.iter().map(|&c| c as f64 / (dx * ly * dt)).collect();
    let map_flux = map_counts.iter().map(|&c| c as f64 / (dx * dy * dt)).collect();

    let x_n = r.nozzle_center_m[0];
    let dist = stats::sorted(&xs.iter().map(|x| (x - x_n).abs()).collect::<Vec<_>>());
    let windows = opt
        .shares
        .iter()
        .filter_map(|&s| {
            stats::quantile_sorted(&dist, s).map(|h| Window {
                share: s,
                half_width_m: h,
            })
        })
        .collect();

    let nonempty: Vec<u64> = counts_x.iter().copied().filter(|&c| c > 0).collect();
    let peak_to_min_nonempty = nonempty
        .iter()
        .max()
        .zip(nonempty.iter().min())
        .map(|(&hi, &lo)| hi as f64 / lo as f64);
    let empty_bins = counts_x.iter().filter(|&&c| c == 0).count();

    let normal = stats::mean_std(&xs).map(|(mu, sigma)| {
        let n = xs.len();
        let (ks_d, ks_p, r2) = if sigma > 0.0 {
            let d = stats::ks_statistic(&xs, |x| stats::normal_cdf((x - mu) / sigma));
            let binned = (n - outside) as f64;
            let expected: Vec<f64> = ex_edges
                .windows(2)
                .map(|e| {
                    binned * (stats::normal_cdf((e[1] - mu) / sigma) - stats::normal_cdf((e[0] - mu) / sigma))
                })
                .collect();
            let observed: Vec<f64> = counts_x.iter().map(|&c| c as f64).collect();
            (d, stats::ks_p_value(d, n), stats::r_squared(&observed, &expected))
        } else {
            (1.0, 0.0, None)
        };
        NormalFit {
            n,
            mean_m: mu,
            mean_err_m: sigma / (n as f64).sqrt(),
            sigma_m: sigma,
            sigma_err_m: sigma / (2.0 * (n as f64 - 1.0)).sqrt(),
            r2,
            ks_d,
            ks_p,
            ad: stats::anderson_darling_normal(&xs),
        }
    });

    RoiResult {
        edges_x_m: ex_edges,
        counts_x,
        flux_x,
        bin_width_m: dx,
        depth_y_m: ly,
        duration_s: dt,
        map_edges_x_m: edges(-0.5 * lx, 0.5 * lx, opt.bin_width_m),
        map_edges_y_m: ey_edges,
        map_counts,
        map_flux,
        exits_used: xs.len(),
        exits_outside: outside,
        windows,
        peak_to_min_nonempty,
        empty_bins,
        normal,
    }
}
