//! Figures of `analyze`, drawn with `plotters` in a bundled font (DejaVu Sans,
//! `data/fonts/`, registered at first use: no fontconfig or system fonts needed).
//!
//! Owns the figure list and their look. Every figure is a generic draw function over
//! the plotters backend, rendered to PNG (RGB buffer encoded with the `png` crate)
//! and, where asked, SVG. To add a figure: a `draw_*` function and a line in
//! [`write_figures`] (or `sweep`).

use super::Analysis;
use anyhow::{anyhow, Context, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of every figure, pixels (width, height).
pub const FIGURE_SIZE: (u32, u32) = (900, 600);

/// The bundled font (DejaVu Sans, Bitstream Vera licence, `data/fonts/LICENSE`).
static FONT: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");

/// Font family name used in every figure.
pub const FONT_FAMILY: &str = "sans-serif";

/// Result type of a draw function.
pub type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Registers the bundled font with plotters (idempotent).
pub fn register_font() -> Result<()> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok =
        *ONCE.get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the bundled font could not be loaded"))
    }
}

/// Encodes an RGB8 buffer as PNG.
pub fn write_png(path: &Path, rgb: &[u8], size: (u32, u32)) -> Result<()> {
    let f = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc
        .write_header()
        .with_context(|| format!("writing {}", path.display()))?;
    w.write_image_data(rgb)
        .with_context(|| format!("writing {}", path.display()))?;
    w.finish()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Renders one figure to `dir/name.png` (and `name.svg` when `svg`).
macro_rules! figure {
    ($dir:expr, $name:expr, $svg:expr, $draw:expr) => {{
        register_font()?;
        let size = FIGURE_SIZE;
        let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| anyhow!("figure {}: {e}", $name))?;
            $draw(&root).map_err(|e| anyhow!("figure {}: {e}", $name))?;
            root.present().map_err(|e| anyhow!("figure {}: {e}", $name))?;
        }
        write_png(&$dir.join(format!("{}.png", $name)), &buf, size)?;
        if $svg {
            let p = $dir.join(format!("{}.svg", $name));
            let root = SVGBackend::new(&p, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| anyhow!("figure {}: {e}", $name))?;
            $draw(&root).map_err(|e| anyhow!("figure {}: {e}", $name))?;
            root.present().map_err(|e| anyhow!("figure {}: {e}", $name))?;
        }
    }};
}
pub(crate) use figure;

/// Names (without extension) of the figures of one analysis.
pub const FIGURES: [&str; 6] = [
    "exit_histogram",
    "exit_map",
    "plume_side",
    "lateral_extent",
    "rise_time",
    "exit_rate",
];

/// Writes every figure of one analysis into `dir`.
pub fn write_figures(a: &Analysis, dir: &Path, svg: bool) -> Result<()> {
    figure!(dir, "exit_histogram", svg, |r| draw_exit_histogram(r, a));
    // Heat maps are thousands of rectangles: PNG only.
    figure!(dir, "exit_map", false, |r| draw_exit_map(r, a));
    figure!(dir, "plume_side", false, |r| draw_plume_side(r, a));
    figure!(dir, "lateral_extent", svg, |r| draw_lateral_extent(r, a));
    figure!(dir, "rise_time", svg, |r| draw_rise_time(r, a));
    figure!(dir, "exit_rate", svg, |r| draw_exit_rate(r, a));
    Ok(())
}

/// Axis tick label: plain for moderate magnitudes, scientific otherwise; below 1e-12
/// it is round-off of a zero tick and shown as 0.
pub fn tick(v: &f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

/// The bundled font at a size.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (FONT_FAMILY, size).into_font().into()
}

/// The series legend of a chart, in the style every figure shares.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    c: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    c.configure_series_labels()
        .position(position)
        .label_font(font(14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// The axes of a figure: their descriptions, the room for the y tick labels, and
/// whether the grid is drawn (not under a colour map).
pub(crate) struct Axes<'s> {
    pub x_desc: &'s str,
    pub y_desc: &'s str,
    pub y_label_area_px: u32,
    pub grid: bool,
}

/// A chart over `x` × `y` in the look every figure shares (caption, margins, tick
/// labels and axis descriptions in the bundled font), its axes drawn.
pub(crate) fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    axes: Axes,
) -> std::result::Result<
    ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    Box<dyn std::error::Error>,
>
where
    DB::ErrorType: 'static,
{
    let mut c = ChartBuilder::on(area)
        .caption(caption, font(20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(axes.y_label_area_px)
        .build_cartesian_2d(x, y)?;
    let mut mesh = c.configure_mesh();
    mesh.x_desc(axes.x_desc)
        .y_desc(axes.y_desc)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(font(13))
        .axis_desc_style(font(15));
    if !axes.grid {
        mesh.disable_mesh();
    }
    mesh.draw()?;
    Ok(c)
}

/// A non-empty range around finite values (for axes of degenerate data).
pub fn span(lo: f64, hi: f64) -> std::ops::Range<f64> {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    if hi > lo {
        lo..hi
    } else {
        let d = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - d)..(hi + d)
    }
}

/// Viridis-like colour map on `[0, 1]`.
pub fn colour(f: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let f = f.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (f as usize).min(STOPS.len() - 2);
    let t = f - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + t * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

fn draw_colourbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    max: f64,
    label: &str,
    log: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let top = if log { (1.0 + max).log10() } else { max };
    let mut c = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(50)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, span(0.0, top))?;
    c.configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&tick)
        .label_style(font(12))
        .axis_desc_style(font(13))
        .draw()?;
    let n = 64;
    let yr = span(0.0, top);
    c.draw_series((0..n).map(|i| {
        let y0 = yr.start + (yr.end - yr.start) * i as f64 / n as f64;
        let y1 = yr.start + (yr.end - yr.start) * (i + 1) as f64 / n as f64;
        Rectangle::new(
            [(0.0, y0), (1.0, y1)],
            colour((i as f64 + 0.5) / n as f64).filled(),
        )
    }))?;
    Ok(())
}

/// Exit flux along x with the normal fit.
pub fn draw_exit_histogram<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let roi = &a.roi;
    let lx = a.box_m[0];
    let n_binned = (roi.exits_used - roi.exits_outside) as f64;
    let scale = n_binned / (roi.depth_y_m * roi.duration_s);
    let fit_curve: Vec<(f64, f64)> = match &roi.normal {
        Some(n) if n.sigma_m > 0.0 => (0..=400)
            .map(|i| {
                let x = -0.5 * lx + lx * i as f64 / 400.0;
                (x, scale * super::stats::normal_pdf(x, n.mean_m, n.sigma_m))
            })
            .collect(),
        _ => Vec::new(),
    };
    let ymax = roi
        .flux_x
        .iter()
        .copied()
        .chain(fit_curve.iter().map(|p| p.1))
        .fold(0.0, f64::max)
        * 1.1;
    let caption = match &roi.normal {
        Some(n) => format!(
            "Exit flux, {} exits: μ = {:.1} mm, σ = {:.1} mm, R² = {}",
            roi.exits_used,
            1e3 * n.mean_m,
            1e3 * n.sigma_m,
            n.r2.map_or("n/a".into(), |r| format!("{r:.3}"))
        ),
        None => format!("Exit flux, {} exits", roi.exits_used),
    };
    let axes = Axes {
        x_desc: "x (m)",
        y_desc: "exits per unit area and time (1/(m² s))",
        y_label_area_px: 80,
        grid: true,
    };
    let mut c = chart(root, &caption, span(-0.5 * lx, 0.5 * lx), span(0.0, ymax), axes)?;
    let bars = roi.edges_x_m.windows(2).zip(&roi.flux_x).map(|(e, &q)| {
        Rectangle::new(
            [(e[0], 0.0), (e[1], q)],
            RGBColor(70, 110, 180).mix(0.75).filled(),
        )
    });
    c.draw_series(bars)?
        .label(format!("{:.1} mm bins", 1e3 * roi.bin_width_m))
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], RGBColor(70, 110, 180).filled()));
    if !fit_curve.is_empty() {
        c.draw_series(LineSeries::new(fit_curve, RED.stroke_width(2)))?
            .label("normal fit")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
    }
    draw_legend(&mut c, SeriesLabelPosition::MiddleRight)?;
    Ok(())
}

/// Exit flux map over x–y.
pub fn draw_exit_map<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let roi = &a.roi;
    let (lx, ly) = (a.box_m[0], a.box_m[1]);
    let (left, right) = root.split_horizontally(FIGURE_SIZE.0 - 130);
    let max = roi.map_flux.iter().copied().fold(0.0, f64::max);
    let axes = Axes {
        x_desc: "x (m)",
        y_desc: "y (m)",
        y_label_area_px: 60,
        grid: false,
    };
    let caption = format!("Exit flux over the surface ({} exits)", roi.exits_used);
    let mut c = chart(
        &left,
        &caption,
        span(-0.5 * lx, 0.5 * lx),
        span(-0.5 * ly, 0.5 * ly),
        axes,
    )?;
    let nx = roi.map_edges_x_m.len() - 1;
    let ex = &roi.map_edges_x_m;
    let ey = &roi.map_edges_y_m;
    c.draw_series(roi.map_flux.iter().enumerate().map(|(k, &q)| {
        let (iy, ix) = (k / nx, k % nx);
        let col = if q > 0.0 && max > 0.0 {
            colour(q / max).filled()
        } else {
            WHITE.filled()
        };
        Rectangle::new([(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])], col)
    }))?;
    draw_colourbar(&right, max, "1/(m² s)", false)?;
    Ok(())
}

/// Side view: passage density over x and height, log colour, with the fitted cone.
pub fn draw_plume_side<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let ang = &a.angle;
    let sv = &ang.side;
    let lx = a.box_m[0];
    let z0 = ang.z0_m;
    let ztop = a.surface_z_m;
    let (left, right) = root.split_horizontally(FIGURE_SIZE.0 - 130);
    let caption = match &ang.fit {
        Some(f) => format!("Plume side view: α = {:.1}°", f.alpha_deg),
        None => "Plume side view (no cone fitted)".to_string(),
    };
    let axes = Axes {
        x_desc: "x (m)",
        y_desc: "z (m)",
        y_label_area_px: 60,
        grid: false,
    };
    let mut c = chart(&left, &caption, span(-0.5 * lx, 0.5 * lx), span(0.0, ztop), axes)?;
    let nx = sv.edges_x_m.len() - 1;
    let ns = sv.plane_h_m.len();
    let dz = if ns > 0 { (ztop - z0) / ns as f64 } else { 0.0 };
    let max = sv.counts.iter().copied().max().unwrap_or(0) as f64;
    let lmax = (1.0 + max).log10();
    let cells = sv
        .counts
        .iter()
        .enumerate()
        .filter(|(_, &n)| n > 0)
        .map(|(k, &n)| {
            let (ip, ix) = (k / nx, k % nx);
            let zc = z0 + sv.plane_h_m[ip];
            let f = if lmax > 0.0 {
                (1.0 + n as f64).log10() / lmax
            } else {
                0.0
            };
            Rectangle::new(
                [
                    (sv.edges_x_m[ix], zc - 0.5 * dz),
                    (sv.edges_x_m[ix + 1], zc + 0.5 * dz),
                ],
                colour(f).filled(),
            )
        });
    c.draw_series(cells)?;
    if let Some(f) = &ang.fit {
        let h_lo = f.apex_height_m.map_or(0.0, |h| h.max(0.0)).min(ztop - z0);
        let pts: Vec<(f64, f64)> = (0..=100)
            .map(|i| h_lo + (ztop - z0 - h_lo) * i as f64 / 100.0)
            .map(|h| {
                let w = (f.width_at_beam_m + f.slope * (h - f.beam_height_m)).max(0.0);
                let w = if h < f.beam_height_m && f.apex_height_m.is_none() {
                    f.width_at_beam_m
                } else {
                    w
                };
                (h, w)
            })
            .collect();
        let style = RED.stroke_width(2);
        c.draw_series(LineSeries::new(
            pts.iter().map(|&(h, w)| (a.nozzle_center_m[0] + w, z0 + h)),
            style,
        ))?
        .label(format!("fitted {:.0} % cone", 100.0 * ang.share))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        c.draw_series(LineSeries::new(
            pts.iter().map(|&(h, w)| (a.nozzle_center_m[0] - w, z0 + h)),
            style,
        ))?;
        c.draw_series(LineSeries::new(
            vec![
                (-0.5 * lx, z0 + f.beam_height_m),
                (0.5 * lx, z0 + f.beam_height_m),
            ],
            BLACK.mix(0.5).stroke_width(1),
        ))?
        .label("beam–cone transition")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.5)));
        draw_legend(&mut c, SeriesLabelPosition::MiddleRight)?;
    }
    draw_colourbar(&right, max, "log10(1 + passages per cell)", true)?;
    Ok(())
}

/// Lateral extent against height above the nozzle, with the fit.
pub fn draw_lateral_extent<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let ang = &a.angle;
    let hmax = ang.plane_h_m.last().copied().unwrap_or(1.0) * 1.03;
    let wmax = ang
        .half_width_m
        .iter()
        .flatten()
        .copied()
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.1;
    let caption = match (&ang.fit, ang.alpha_err_deg) {
        (Some(f), Some(e)) => format!(
            "{:.0} % lateral extent: α = {:.2} ± {:.2}°",
            100.0 * ang.share,
            f.alpha_deg,
            e
        ),
        (Some(f), None) => format!(
            "{:.0} % lateral extent: α = {:.2}°",
            100.0 * ang.share,
            f.alpha_deg
        ),
        _ => format!("{:.0} % lateral extent (no fit)", 100.0 * ang.share),
    };
    let axes = Axes {
        x_desc: "height above the nozzle (m)",
        y_desc: "half-width |x − x_nozzle| (m)",
        y_label_area_px: 70,
        grid: true,
    };
    let mut c = chart(root, &caption, span(0.0, hmax), span(0.0, wmax), axes)?;
    let pts = |used: bool| {
        ang.plane_h_m
            .iter()
            .zip(&ang.half_width_m)
            .zip(&ang.in_fit)
            .filter(move |(_, &u)| u == used)
            .filter_map(|((&h, w), _)| w.map(|w| (h, w)))
            .collect::<Vec<_>>()
    };
    c.draw_series(pts(true).into_iter().map(|p| Circle::new(p, 4, BLUE.filled())))?
        .label("planes in the fit")
        .legend(|(x, y)| Circle::new((x + 9, y), 4, BLUE.filled()));
    c.draw_series(
        pts(false)
            .into_iter()
            .map(|p| Circle::new(p, 4, BLUE.stroke_width(1))),
    )?
    .label("left out (few passages or wall)")
    .legend(|(x, y)| Circle::new((x + 9, y), 4, BLUE.stroke_width(1)));
    if let Some(f) = &ang.fit {
        let line: Vec<(f64, f64)> = (0..=200)
            .map(|i| hmax * i as f64 / 200.0)
            .map(|h| (h, f.width_at(h)))
            .collect();
        c.draw_series(LineSeries::new(line, RED.stroke_width(2)))?
            .label("hinge fit (beam, then cone)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

/// Rise-time histogram.
pub fn draw_rise_time<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let r = &a.time.rise;
    let e = &r.hist_edges_s;
    let lo = e.first().copied().unwrap_or(0.0);
    let hi = e.last().copied().unwrap_or(1.0);
    let ymax = r.hist_counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    let caption = format!(
        "Rise time (injection to exit), {} bubbles, median {}",
        r.values_s.len(),
        r.median_s.map_or("n/a".into(), |m| format!("{m:.4} s"))
    );
    let axes = Axes {
        x_desc: "rise time (s)",
        y_desc: "bubbles per bin",
        y_label_area_px: 70,
        grid: true,
    };
    let mut c = chart(root, &caption, span(lo, hi), span(0.0, ymax), axes)?;
    c.draw_series(e.windows(2).zip(&r.hist_counts).map(|(e, &n)| {
        Rectangle::new(
            [(e[0], 0.0), (e[1], n as f64)],
            RGBColor(90, 150, 90).mix(0.8).filled(),
        )
    }))?;
    Ok(())
}

/// Vented (and injected) per unit time, with the statistics window shaded.
pub fn draw_exit_rate<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let t = &a.time;
    let s = &t.steady;
    let ymax = t
        .vented_rate_per_s
        .iter()
        .chain(&t.injected_rate_per_s)
        .copied()
        .fold(0.0, f64::max)
        .max(1e-9)
        * 1.15;
    let state = if s.reached {
        "steady state reached"
    } else {
        "steady state NOT reached"
    };
    let axes = Axes {
        x_desc: "time (s)",
        y_desc: "bubbles per second (1/s)",
        y_label_area_px: 80,
        grid: true,
    };
    let caption = format!("Bubbles per unit time: {state}");
    let mut c = chart(root, &caption, span(t.t0_s, t.t_end_s), span(0.0, ymax), axes)?;
    let shade = if s.reached {
        GREEN.mix(0.15)
    } else {
        RGBColor(230, 120, 0).mix(0.15)
    };
    c.draw_series(std::iter::once(Rectangle::new(
        [(s.start_s, 0.0), (s.end_s, ymax)],
        shade.filled(),
    )))?
    .label(format!("statistics window ({})", s.source.as_str()))
    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], shade.filled()));
    let steps = |v: &[f64]| -> Vec<(f64, f64)> {
        t.rate_edges_s
            .windows(2)
            .zip(v)
            .flat_map(|(e, &r)| [(e[0], r), (e[1], r)])
            .collect()
    };
    c.draw_series(LineSeries::new(steps(&t.vented_rate_per_s), BLUE.stroke_width(2)))?
        .label("vented")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    if !t.injected_rate_per_s.is_empty() {
        c.draw_series(LineSeries::new(
            steps(&t.injected_rate_per_s),
            BLACK.mix(0.6).stroke_width(1),
        ))?
        .label("injected")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.6)));
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}
