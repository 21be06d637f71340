//! Several results analysed together (a parameter sweep): a table with one row per
//! result, and α and the effective aeration widths against the swept parameter.
//!
//! Owns reading the swept value from each result's `config_yaml` (`--sweep-key`,
//! a dotted key such as `pack.amount.porosity`; a missing or non-numeric value is an
//! error naming the file) and the sweep outputs `sweep.csv`, `sweep_alpha.png/svg`,
//! `sweep_width.png/svg`. Without a key, results are placed by their order. The x
//! axis names the key with its unit ([`axis_label`]); results that did not reach a
//! steady state are drawn apart (hollow and not joined: [`split_by_steady`]; orange on the α
//! figure, the share's colour on the width figure).

use super::output::{csv_field, fmt_num, summary_rows, Value};
use super::plot::{
    chart, draw_legend, figure, register_font, span, write_png, Axes, DrawResult, FigureStyle,
};
use super::{Analysis, SpargeResult};
use anyhow::{anyhow, bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// One result of a sweep.
#[derive(Clone, Debug)]
pub struct SweepEntry {
    /// The swept parameter's value (its position in the sweep without a key).
    pub param: f64,
    /// The analysis.
    pub analysis: Analysis,
}

/// The swept value of `key` in a result's configuration.
pub fn sweep_value(r: &SpargeResult, key: &str) -> Result<f64> {
    match r.config.get(key) {
        None => bail!("{}: config_yaml has no key `{key}`", r.path.display()),
        Some(v) => v.as_f64().ok_or_else(|| {
            anyhow!(
                "{}: config key `{key}` is {}, not a number",
                r.path.display(),
                v.render()
            )
        }),
    }
}

/// Writes `sweep.csv` and the sweep figures into `dir`.
pub fn write_sweep(
    entries: &[SweepEntry],
    key: Option<&str>,
    dir: &Path,
    svg: bool,
    style: &FigureStyle,
) -> Result<()> {
    let param = key.unwrap_or("index");
    let mut csv = String::new();
    if let Some(first) = entries.first() {
        let rows = summary_rows(&first.analysis);
        let mut header = vec![csv_field(param)];
        for r in &rows {
            header.push(csv_field(&r.key));
            if r.err.is_some() {
                header.push(csv_field(&format!("{}_err", r.key)));
            }
        }
        let _ = writeln!(csv, "{}", header.join(","));
        for e in entries {
            let mut line = vec![fmt_num(e.param)];
            for r in summary_rows(&e.analysis) {
                line.push(match &r.value {
                    Value::Num(v) => fmt_num(*v),
                    Value::Missing => String::new(),
                    Value::Text(t) => csv_field(t),
                });
                if r.err.is_some() || rows.iter().any(|h| h.key == r.key && h.err.is_some()) {
                    line.push(r.err.map(fmt_num).unwrap_or_default());
                }
            }
            let _ = writeln!(csv, "{}", line.join(","));
        }
    }
    std::fs::write(dir.join("sweep.csv"), csv)?;
    let label = axis_label(key);
    figure!(dir, "sweep_alpha", svg, style, |r| draw_sweep_alpha(
        r, entries, &label
    ));
    figure!(dir, "sweep_width", svg, style, |r| draw_sweep_width(
        r, entries, &label
    ));
    Ok(())
}

/// The x-axis title of a sweep: the key with the unit of its last part, from the
/// suffix (`bubble.size.radius_m` → `bubble.size.radius_m (m)`, a key without a unit
/// suffix is dimensionless: `pack.amount.porosity (–)`); without a key the position.
pub fn axis_label(key: Option<&str>) -> String {
    match key {
        None => "position in the sweep (order of the files)".to_string(),
        Some(k) => {
            let last = k.rsplit('.').next().unwrap_or(k);
            match crate::checkpoint::measurement_unit(last) {
                "1" => format!("{k} (–)"),
                unit => format!("{k} ({unit})"),
            }
        }
    }
}

/// The entries that reached a steady state and those that did not (drawn apart:
/// a transient result is not a point of the curve).
pub fn split_by_steady(entries: &[SweepEntry]) -> (Vec<&SweepEntry>, Vec<&SweepEntry>) {
    entries.iter().partition(|e| e.analysis.time.steady.reached)
}

/// Orange of the results that are not steady.
const TRANSIENT: RGBColor = RGBColor(230, 120, 0);

/// The one-screen sweep table.
pub fn terminal_table(entries: &[SweepEntry], key: Option<&str>) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{:>12} {:>14} {:>10} {:>10} {:>10} {:>9} {:>8} {:>7}",
        key.unwrap_or("index"),
        "alpha (deg)",
        "w50 (m)",
        "w80 (m)",
        "w95 (m)",
        "sigma (m)",
        "vented",
        "steady"
    );
    for e in entries {
        let a = &e.analysis;
        let alpha = match (&a.angle.fit, a.angle.alpha_err_deg) {
            (Some(f), Some(er)) => format!("{:.2}±{:.2}", f.alpha_deg, er),
            (Some(f), None) => format!("{:.2}", f.alpha_deg),
            _ => "n/a".into(),
        };
        let w = |s: f64| {
            a.roi
                .windows
                .iter()
                .find(|w| (w.share - s).abs() < 1e-9)
                .map_or("n/a".into(), |w| format!("{:.4}", 2.0 * w.half_width_m))
        };
        let _ = writeln!(
            o,
            "{:>12} {:>14} {:>10} {:>10} {:>10} {:>9} {:>8} {:>7}",
            fmt_num(e.param),
            alpha,
            w(0.5),
            w(0.8),
            w(0.95),
            a.roi
                .normal
                .as_ref()
                .map_or("n/a".into(), |n| format!("{:.4}", n.sigma_m)),
            a.vented_total,
            if a.time.steady.reached { "yes" } else { "NO" }
        );
    }
    o
}

/// Share of a sweep figure's y range added above the data, where the legend sits.
const LEGEND_HEADROOM: f64 = 0.4;

fn param_span(entries: &[SweepEntry]) -> std::ops::Range<f64> {
    let lo = entries.iter().map(|e| e.param).fold(f64::INFINITY, f64::min);
    let hi = entries.iter().map(|e| e.param).fold(f64::NEG_INFINITY, f64::max);
    let pad = if hi > lo { 0.08 * (hi - lo) } else { 0.0 };
    span(lo - pad, hi + pad)
}

fn draw_sweep_alpha<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[SweepEntry],
    param: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let points = |set: &[&SweepEntry]| -> Vec<(f64, f64, f64)> {
        set.iter()
            .filter_map(|e| {
                let a = &e.analysis.angle;
                a.fit
                    .map(|f| (e.param, f.alpha_deg, a.alpha_err_deg.unwrap_or(0.0)))
            })
            .collect()
    };
    let (steady, transient) = split_by_steady(entries);
    let (pts, loose) = (points(&steady), points(&transient));
    let all = pts.iter().chain(&loose);
    let lo = all.clone().map(|p| p.1 - p.2).fold(0.0, f64::min);
    let hi = all.map(|p| p.1 + p.2).fold(1.0, f64::max) * 1.1;
    // Headroom for the legend (upper left), which must not hide a point.
    let hi = hi + LEGEND_HEADROOM * (hi - lo);
    let axes = Axes {
        x_desc: param,
        y_desc: "α (deg), bootstrap ±1σ",
        y_label_area_px: 70,
        grid: true,
        equal_aspect: false,
    };
    let caption = "Aeration angle".to_string();
    let mut c = chart(root, &caption, param_span(entries), span(lo, hi), axes)?;
    for &(x, y, e) in pts.iter().chain(&loose) {
        c.draw_series(std::iter::once(PathElement::new(
            vec![(x, y - e), (x, y + e)],
            BLACK.stroke_width(1),
        )))?;
    }
    c.draw_series(LineSeries::new(
        pts.iter().map(|p| (p.0, p.1)),
        BLUE.stroke_width(2),
    ))?;
    c.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 5, BLUE.filled())))?
        .label("steady state")
        .legend(|(x, y)| Circle::new((x + 9, y), 5, BLUE.filled()));
    if !loose.is_empty() {
        c.draw_series(
            loose
                .iter()
                .map(|p| Circle::new((p.0, p.1), 6, TRANSIENT.stroke_width(2))),
        )?
        .label("NOT steady (transient): not on the curve")
        .legend(|(x, y)| Circle::new((x + 9, y), 6, TRANSIENT.stroke_width(2)));
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

fn draw_sweep_width<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[SweepEntry],
    param: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut shares: Vec<f64> = entries
        .iter()
        .flat_map(|e| e.analysis.roi.windows.iter().map(|w| w.share))
        .collect();
    shares.sort_by(f64::total_cmp);
    shares.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let hi = entries
        .iter()
        .flat_map(|e| e.analysis.roi.windows.iter().map(|w| 2.0 * w.half_width_m))
        .fold(1e-3, f64::max)
        * (1.1 + LEGEND_HEADROOM);
    let axes = Axes {
        x_desc: param,
        y_desc: "centred window width (m)",
        y_label_area_px: 70,
        grid: true,
        equal_aspect: false,
    };
    let caption = "Effective aeration width".to_string();
    let (steady, transient) = split_by_steady(entries);
    let mut c = chart(root, &caption, param_span(entries), span(0.0, hi), axes)?;
    let colours = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (i, &s) in shares.iter().enumerate() {
        let col = colours[i % colours.len()];
        let width = |set: &[&SweepEntry]| -> Vec<(f64, f64)> {
            set.iter()
                .filter_map(|e| {
                    e.analysis
                        .roi
                        .windows
                        .iter()
                        .find(|w| (w.share - s).abs() < 1e-9)
                        .map(|w| (e.param, 2.0 * w.half_width_m))
                })
                .collect()
        };
        let pts = width(&steady);
        c.draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))?
            .label(format!("{:.0} % of exits", 100.0 * s))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
        c.draw_series(pts.into_iter().map(|p| Circle::new(p, 4, col.filled())))?;
        c.draw_series(
            width(&transient)
                .into_iter()
                .map(|p| Circle::new(p, 6, col.stroke_width(2))),
        )?;
    }
    // Hollow in the share's colour, so that transient widths still tell 50 % from 95 %.
    if !transient.is_empty() {
        c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("hollow: NOT steady (transient), not on the curves")
            .legend(|(x, y)| Circle::new((x + 9, y), 6, BLACK.stroke_width(2)));
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}
