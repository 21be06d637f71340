//! Several results analysed together (a parameter sweep): a table with one row per
//! result, and α and the effective aeration widths against the swept parameter.
//!
//! Owns reading the swept value from each result's `config_yaml` (`--sweep-key`,
//! a dotted key such as `pack.amount.porosity`; a missing or non-numeric value is an
//! error naming the file) and the sweep outputs `sweep.csv`, `sweep_alpha.png/svg`,
//! `sweep_width.png/svg`. Without a key, results are placed by their order.

use super::output::{csv_field, fmt_num, summary_rows, Value};
use super::plot::{
    chart, draw_legend, figure, register_font, span, write_png, Axes, DrawResult, FIGURE_SIZE,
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
pub fn write_sweep(entries: &[SweepEntry], key: Option<&str>, dir: &Path, svg: bool) -> Result<()> {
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
    figure!(dir, "sweep_alpha", svg, |r| draw_sweep_alpha(r, entries, param));
    figure!(dir, "sweep_width", svg, |r| draw_sweep_width(r, entries, param));
    Ok(())
}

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
    let pts: Vec<(f64, f64, f64)> = entries
        .iter()
        .filter_map(|e| {
            let a = &e.analysis.angle;
            a.fit
                .map(|f| (e.param, f.alpha_deg, a.alpha_err_deg.unwrap_or(0.0)))
        })
        .collect();
    let lo = pts.iter().map(|p| p.1 - p.2).fold(0.0, f64::min);
    let hi = pts.iter().map(|p| p.1 + p.2).fold(1.0, f64::max) * 1.1;
    let axes = Axes {
        x_desc: param,
        y_desc: "α (deg)",
        y_label_area_px: 70,
        grid: true,
    };
    let caption = format!("Aeration angle against {param}");
    let mut c = chart(root, &caption, param_span(entries), span(lo, hi), axes)?;
    for &(x, y, e) in &pts {
        c.draw_series(std::iter::once(PathElement::new(
            vec![(x, y - e), (x, y + e)],
            BLACK.stroke_width(1),
        )))?;
    }
    c.draw_series(LineSeries::new(
        pts.iter().map(|p| (p.0, p.1)),
        BLUE.stroke_width(2),
    ))?;
    c.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 5, BLUE.filled())))?;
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
        * 1.1;
    let axes = Axes {
        x_desc: param,
        y_desc: "centred window width (m)",
        y_label_area_px: 70,
        grid: true,
    };
    let caption = format!("Effective aeration width against {param}");
    let mut c = chart(root, &caption, param_span(entries), span(0.0, hi), axes)?;
    let colours = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (i, &s) in shares.iter().enumerate() {
        let col = colours[i % colours.len()];
        let pts: Vec<(f64, f64)> = entries
            .iter()
            .filter_map(|e| {
                e.analysis
                    .roi
                    .windows
                    .iter()
                    .find(|w| (w.share - s).abs() < 1e-9)
                    .map(|w| (e.param, 2.0 * w.half_width_m))
            })
            .collect();
        c.draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))?
            .label(format!("{:.0} % of exits", 100.0 * s))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
        c.draw_series(pts.into_iter().map(|p| Circle::new(p, 4, col.filled())))?;
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}
