//! The study's sweep figures (`collect/study_alpha.png`, `collect/study_width50.png`):
//! a measured quantity against the measured bed porosity (never the requested
//! one). Every case is a point, filled when its run reached a steady state and
//! hollow when it did not, with its own uncertainty as a bar where the quantity has
//! one (α: `analyze`'s bootstrap standard deviation); the replicates of one point of
//! the sweep (cases that differ only in `seed`) get their mean (a black cross) with
//! the interval mean ± one standard deviation of the replicates.
//!
//! To add a figure: a [`Metric`] and a call in [`write_figures`].

use crate::analyze::plot::{
    chart, register_font, span, write_png, Axes, DrawResult, FigureStyle, FIGURE_SIZE,
};
use anyhow::anyhow;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// One analysed case, as the figures see it.
#[derive(Clone, Debug)]
pub struct Point {
    /// The swept values other than the seed (replicates share it).
    pub group: String,
    /// Measured bed porosity.
    pub porosity: f64,
    /// Aeration angle α, deg.
    pub alpha_deg: Option<f64>,
    /// Its bootstrap standard deviation, deg.
    pub alpha_err_deg: Option<f64>,
    /// Width of the centred window holding 50 % of the exits, m.
    pub width_50pct_m: Option<f64>,
    /// Whether the run reached a steady state.
    pub steady: bool,
}

/// A quantity to plot.
struct Metric {
    name: &'static str,
    y_desc: &'static str,
    caption: &'static str,
    value: fn(&Point) -> Option<f64>,
    /// The case's own uncertainty of `value` (a bar of ± it).
    err: fn(&Point) -> Option<f64>,
}

/// Writes the study figures into `dir`.
pub fn write_figures(points: &[Point], dir: &Path) -> anyhow::Result<()> {
    let metrics = [
        Metric {
            name: "study_alpha",
            y_desc: "α (deg)",
            caption: "Aeration angle against measured porosity",
            value: |p| p.alpha_deg,
            err: |p| p.alpha_err_deg,
        },
        Metric {
            name: "study_width50",
            y_desc: "50 % exit window width (m)",
            caption: "Effective aeration width against measured porosity",
            value: |p| p.width_50pct_m,
            err: |_| None,
        },
    ];
    register_font()?;
    for m in &metrics {
        let size = FIGURE_SIZE;
        let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| anyhow!("figure {}: {e}", m.name))?;
            draw(&root, points, m).map_err(|e| anyhow!("figure {}: {e}", m.name))?;
            root.present().map_err(|e| anyhow!("figure {}: {e}", m.name))?;
        }
        write_png(
            &dir.join(format!("{}.png", m.name)),
            &buf,
            size,
            FigureStyle::default().dpi,
        )?;
    }
    Ok(())
}

/// Mean and sample standard deviation (None for one value).
pub fn mean_sd(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = (v.len() > 1).then(|| (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    (mean, sd)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, points: &[Point], m: &Metric) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let pts: Vec<(&Point, f64)> = points
        .iter()
        .filter_map(|p| (m.value)(p).map(|v| (p, v)))
        .collect();
    // Each case's own interval, v ± err: (x, low, high).
    let bars: Vec<(f64, f64, f64)> = pts
        .iter()
        .filter_map(|&(p, v)| (m.err)(p).map(|e| (p.porosity, v - e, v + e)))
        .collect();
    let mut groups: BTreeMap<&str, Vec<(f64, f64)>> = BTreeMap::new();
    for &(p, v) in &pts {
        groups.entry(p.group.as_str()).or_default().push((p.porosity, v));
    }
    // Replicate means with mean ± sd: (x, y, sd).
    let means: Vec<(f64, f64, f64)> = groups
        .values()
        .filter(|g| g.len() > 1)
        .map(|g| {
            let (x, _) = mean_sd(&g.iter().map(|m| m.0).collect::<Vec<_>>());
            let (y, sd) = mean_sd(&g.iter().map(|m| m.1).collect::<Vec<_>>());
            (x, y, sd.unwrap_or(0.0))
        })
        .collect();
    let xs = pts.iter().map(|(p, _)| p.porosity);
    let (xlo, xhi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let pad = if xhi > xlo { 0.1 * (xhi - xlo) } else { 0.01 };
    let ys = pts
        .iter()
        .map(|&(_, v)| (v, v))
        .chain(bars.iter().map(|&(_, lo, hi)| (lo, hi)))
        .chain(means.iter().map(|&(_, y, sd)| (y - sd, y + sd)));
    let (ylo, yhi) = ys.fold((0.0f64, f64::NEG_INFINITY), |(a, b), (lo, hi)| {
        (a.min(lo), b.max(hi))
    });
    let ypad = 0.1 * (yhi - ylo).abs().max(1e-12);
    let axes = Axes {
        x_desc: "measured porosity",
        y_desc: m.y_desc,
        y_label_area_px: 70,
        grid: true,
        equal_aspect: false,
    };
    let mut c = chart(
        root,
        m.caption,
        span(xlo - pad, xhi + pad),
        span(ylo - ypad, yhi + ypad),
        axes,
    )?;
    for &(x, lo, hi) in &bars {
        c.draw_series(std::iter::once(PathElement::new(
            vec![(x, lo), (x, hi)],
            BLACK.mix(0.5),
        )))?;
    }
    for (steady, label) in [(true, "case (steady state)"), (false, "case (no steady state)")] {
        let style = if steady {
            BLUE.filled()
        } else {
            RED.stroke_width(2)
        };
        c.draw_series(
            pts.iter()
                .filter(|(p, _)| p.steady == steady)
                .map(|&(p, v)| Circle::new((p.porosity, v), 5, style)),
        )?
        .label(label)
        .legend(move |(x, y)| Circle::new((x + 9, y), 5, style));
    }
    for &(x, y, sd) in &means {
        c.draw_series(std::iter::once(PathElement::new(
            vec![(x, y - sd), (x, y + sd)],
            BLACK.stroke_width(2),
        )))?;
    }
    c.draw_series(
        means
            .iter()
            .map(|&(x, y, _)| Cross::new((x, y), 7, BLACK.stroke_width(2))),
    )?
    .label("replicate mean ± sd")
    .legend(|(x, y)| Cross::new((x + 9, y), 6, BLACK.stroke_width(2)));
    crate::analyze::plot::draw_legend(&mut c, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replicates_get_a_mean_and_a_sample_standard_deviation() {
        assert_eq!(mean_sd(&[1.0]), (1.0, None));
        let (m, sd) = mean_sd(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        assert!((sd.unwrap() - 1.0).abs() < 1e-12);
    }
}
