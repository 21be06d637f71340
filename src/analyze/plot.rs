//! Figures of `analyze`, drawn with `plotters` in a bundled font (DejaVu Sans,
//! `data/fonts/`, registered at first use: no fontconfig or system fonts needed).
//!
//! Owns the figure list and their look. Every figure is a generic draw function over
//! the plotters backend, rendered to PNG (RGB buffer encoded with the `png` crate,
//! with the DPI of [`FigureStyle`] in its `pHYs` chunk) and, where asked, SVG. What a
//! figure shows is computed by plain functions beside it ([`histogram_bars`],
//! [`roi_markers`], [`alpha_label`], [`transient_note`], …), which the tests check
//! against the data. Spatial figures (plume side view, exit map) have equal scales
//! on both axes. A result whose statistics window is not steady is flagged on every
//! figure. To add a figure: a `draw_*` function and a line in [`write_figures`] (or
//! `sweep`).

use super::Analysis;
use anyhow::{anyhow, Context, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Default size of every figure, pixels (width, height).
pub const FIGURE_SIZE: (u32, u32) = (900, 600);

/// Size, resolution and text size of the figures (`analyze --figure-size WxH
/// --dpi N --font-scale F`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureStyle {
    /// Width and height, pixels. Default [`FIGURE_SIZE`].
    pub size_px: (u32, u32),
    /// Resolution recorded in the PNG (how large it prints), dots per inch. Default
    /// 150: a 900-pixel figure is 15 cm wide, a journal's two columns.
    pub dpi: u32,
    /// Factor on every text size (ticks 18 px, axis titles 19 px, captions 22 px at
    /// 1). Default 1.
    pub font_scale: f64,
}

impl Default for FigureStyle {
    fn default() -> Self {
        FigureStyle {
            size_px: FIGURE_SIZE,
            dpi: 150,
            font_scale: 1.0,
        }
    }
}

impl FigureStyle {
    /// Checks the values (the CLI's, from the user).
    pub fn validated(self) -> Result<Self> {
        let (w, h) = self.size_px;
        if !(200..=10_000).contains(&w) || !(150..=10_000).contains(&h) {
            return Err(anyhow!(
                "figure size {w}x{h}: width 200 to 10000 and height 150 to 10000 pixels"
            ));
        }
        if !(10..=2400).contains(&self.dpi) {
            return Err(anyhow!("dpi {}: expected 10 to 2400", self.dpi));
        }
        if !(self.font_scale.is_finite() && (0.25..=5.0).contains(&self.font_scale)) {
            return Err(anyhow!("font scale {}: expected 0.25 to 5", self.font_scale));
        }
        Ok(self)
    }

    /// Parses `WIDTHxHEIGHT` (pixels).
    pub fn parse_size(s: &str) -> Result<(u32, u32)> {
        let (w, h) = s
            .split_once(['x', 'X'])
            .ok_or_else(|| anyhow!("figure size {s:?}: expected WIDTHxHEIGHT in pixels, e.g. 1200x800"))?;
        let n = |v: &str| {
            v.trim()
                .parse::<u32>()
                .map_err(|_| anyhow!("figure size {s:?}: expected WIDTHxHEIGHT in pixels, e.g. 1200x800"))
        };
        Ok((n(w)?, n(h)?))
    }
}

thread_local! {
    /// Text scale of the figure being drawn on this thread (set by `figure!` for the
    /// duration of one figure: the draw functions keep their plain signatures).
    static FONT_SCALE: std::cell::Cell<f64> = const { std::cell::Cell::new(1.0) };
}

/// Sets the text scale of this thread until the guard is dropped.
pub(crate) struct FontScale(f64);

impl FontScale {
    pub(crate) fn set(scale: f64) -> Self {
        FontScale(FONT_SCALE.with(|s| s.replace(scale)))
    }
}

impl Drop for FontScale {
    fn drop(&mut self) {
        FONT_SCALE.with(|s| s.set(self.0));
    }
}

/// `px` scaled by the current text scale.
pub(crate) fn scaled(px: u32) -> u32 {
    (px as f64 * FONT_SCALE.with(|s| s.get())).round().max(1.0) as u32
}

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

/// Encodes an RGB8 buffer as PNG, recording `dpi`.
pub fn write_png(path: &Path, rgb: &[u8], size: (u32, u32), dpi: u32) -> Result<()> {
    let f = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let per_m = (dpi as f64 / 0.0254).round() as u32;
    enc.set_pixel_dims(Some(png::PixelDimensions {
        xppu: per_m,
        yppu: per_m,
        unit: png::Unit::Meter,
    }));
    let mut w = enc
        .write_header()
        .with_context(|| format!("writing {}", path.display()))?;
    w.write_image_data(rgb)
        .with_context(|| format!("writing {}", path.display()))?;
    w.finish()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Renders one figure to `dir/name.png` (and `name.svg` when `svg`) in `style`.
macro_rules! figure {
    ($dir:expr, $name:expr, $svg:expr, $style:expr, $draw:expr) => {{
        register_font()?;
        let style: &$crate::analyze::plot::FigureStyle = $style;
        let size = style.size_px;
        let _scale = $crate::analyze::plot::FontScale::set(style.font_scale);
        let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| anyhow!("figure {}: {e}", $name))?;
            $draw(&root).map_err(|e| anyhow!("figure {}: {e}", $name))?;
            root.present().map_err(|e| anyhow!("figure {}: {e}", $name))?;
        }
        write_png(&$dir.join(format!("{}.png", $name)), &buf, size, style.dpi)?;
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

/// Writes every figure of one analysis into `dir` (PNG, and SVG when `svg`), each
/// flagged when the result is not steady.
pub fn write_figures(a: &Analysis, dir: &Path, svg: bool, style: &FigureStyle) -> Result<()> {
    macro_rules! flagged {
        ($name:expr, $draw:ident) => {
            figure!(dir, $name, svg, style, |r| draw_flagged(r, a, $draw))
        };
    }
    flagged!("exit_histogram", draw_exit_histogram);
    flagged!("exit_map", draw_exit_map);
    flagged!("plume_side", draw_plume_side);
    flagged!("lateral_extent", draw_lateral_extent);
    flagged!("rise_time", draw_rise_time);
    flagged!("exit_rate", draw_exit_rate);
    Ok(())
}

/// The warning a figure of a non-steady result carries (`None` when steady).
pub fn transient_note(a: &Analysis) -> Option<String> {
    (!a.time.steady.reached).then(|| format!("TRANSIENT, not steady: {}", a.time.steady.reason))
}

/// Draws the figure `draw` of `a` on `root`, below a banner with the
/// [`transient_note`] when there is one.
fn draw_flagged<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Analysis,
    draw: fn(&DrawingArea<DB, Shift>, &Analysis) -> DrawResult,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    match transient_note(a) {
        Some(note) => {
            let (top, rest) = root.split_vertically(scaled(16) + 12);
            draw_banner(&top, &note)?;
            draw(&rest, a)
        }
        None => draw(root, a),
    }
}

/// Draws a warning (e.g. [`transient_note`]) as a red banner filling `area` (the
/// strip above the figure, which is drawn below it).
pub fn draw_banner<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, note: &str) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let red = RGBColor(200, 0, 0);
    let (w, h) = area.dim_in_pixel();
    area.fill(&RGBColor(255, 235, 235))?;
    area.draw(&Rectangle::new(
        [(1, 1), (w as i32 - 2, h as i32 - 2)],
        red.stroke_width(2),
    ))?;
    // The longest reasons do not fit the width at the banner's size: smaller type,
    // then the reason cut with an ellipsis (the whole of it is in summary.csv).
    let room = w.saturating_sub(16);
    let fits = |text: &str, size: u32| {
        area.estimate_text_size(text, &font(size))
            .is_ok_and(|(tw, _)| tw <= room)
    };
    let size = (10..=15).rev().find(|&size| fits(note, size)).unwrap_or(10);
    let mut text = note.to_string();
    while !fits(&text, size) && text.chars().count() > 1 {
        text = text.trim_end_matches('…').to_string();
        text.pop();
        text = text.trim_end().to_string() + "…";
    }
    area.draw(&Text::new(text, (8, 5), font(size).color(&red)))?;
    Ok(())
}

/// α with its bootstrap uncertainty and 95 % interval, as the captions show it.
pub fn alpha_label(ang: &super::angle::AngleResult) -> String {
    let Some(f) = &ang.fit else {
        return "no cone fitted".to_string();
    };
    let mut s = format!("α = {:.1}°", f.alpha_deg);
    if let Some(e) = ang.alpha_err_deg {
        s += &format!(" ± {e:.1}°");
    }
    if let Some([lo, hi]) = ang.alpha_ci95_deg {
        s += &format!(" (95 % CI {lo:.1}–{hi:.1}°)");
    }
    s
}

/// The bars of the exit histogram: `(x_lo, x_hi, flux)`, flux in exits per m² and
/// second over the statistics window (exits in the bin / (width × box depth ×
/// window length)).
pub fn histogram_bars(a: &Analysis) -> Vec<(f64, f64, f64)> {
    let roi = &a.roi;
    roi.edges_x_m
        .windows(2)
        .zip(&roi.flux_x)
        .map(|(e, &q)| (e[0], e[1], q))
        .collect()
}

/// The horizontal lines of the side view: water surface and (when the file holds
/// soil) bed surface, with their heights, m.
pub fn scene_lines(a: &Analysis) -> Vec<(&'static str, f64, RGBColor)> {
    let mut v = vec![("water surface", a.surface_z_m, RGBColor(0, 90, 200))];
    if let Some(bed) = a.bed_height_m {
        v.push(("bed surface", bed, RGBColor(140, 90, 40)));
    }
    v
}

/// The ROI windows marked on the exit histogram: `(share, x_lo, x_hi)`, centred on
/// the nozzle axis.
pub fn roi_markers(a: &Analysis) -> Vec<(f64, f64, f64)> {
    let x0 = a.nozzle_center_m[0];
    a.roi
        .windows
        .iter()
        .map(|w| (w.share, x0 - w.half_width_m, x0 + w.half_width_m))
        .collect()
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
/// The bundled font at `size` pixels times the current text scale.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (FONT_FAMILY, scaled(size)).into_font().into()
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
        .label_font(font(16))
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
    /// One metre is as long on x as on y (spatial figures): the plot is narrowed
    /// or lowered, centred, to the data's aspect.
    pub equal_aspect: bool,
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
    let y_label_px = scaled(axes.y_label_area_px * 5 / 4);
    // (left, right, top, bottom) margins.
    let build = |area: &'a DrawingArea<DB, Shift>, m: [u32; 4]| {
        ChartBuilder::on(area)
            .caption(caption, font(22))
            .margin_left(m[0])
            .margin_right(m[1])
            .margin_top(m[2])
            .margin_bottom(m[3])
            .x_label_area_size(scaled(55))
            .y_label_area_size(y_label_px)
            .build_cartesian_2d(x.clone(), y.clone())
    };
    let mut margins = [15; 4];
    if axes.equal_aspect {
        margins = equal_aspect_margins(area.dim_in_pixel(), caption, &x, &y, y_label_px)?;
    }
    let mut c = build(area, margins)?;
    let mut mesh = c.configure_mesh();
    mesh.x_desc(axes.x_desc)
        .y_desc(axes.y_desc)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(font(18))
        .axis_desc_style(font(19))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(245, 245, 245));
    if !axes.grid {
        mesh.disable_mesh();
    }
    mesh.draw()?;
    Ok(c)
}

/// Margins (left, right, top, bottom) that give a chart on an area of `size_px`
/// equal scales on both axes: the chart is built once on a scratch bitmap to learn
/// its plotting area, then the longer side is shortened, centred.
fn equal_aspect_margins(
    size_px: (u32, u32),
    caption: &str,
    x: &std::ops::Range<f64>,
    y: &std::ops::Range<f64>,
    y_label_px: u32,
) -> std::result::Result<[u32; 4], Box<dyn std::error::Error>> {
    let mut scratch = vec![0u8; (size_px.0 * size_px.1 * 3) as usize];
    let (w, h) = {
        let area = BitMapBackend::with_buffer(&mut scratch, size_px).into_drawing_area();
        let c = ChartBuilder::on(&area)
            .caption(caption, font(22))
            .margin(15)
            .x_label_area_size(scaled(55))
            .y_label_area_size(y_label_px)
            .build_cartesian_2d(x.clone(), y.clone())?;
        c.plotting_area().dim_in_pixel()
    };
    let (dx, dy) = (x.end - x.start, y.end - y.start);
    let px_per_m = (w as f64 / dx).min(h as f64 / dy);
    let extra_w = (w as f64 - px_per_m * dx).round().max(0.0) as u32;
    let extra_h = (h as f64 - px_per_m * dy).round().max(0.0) as u32;
    Ok([
        15 + extra_w / 2,
        15 + extra_w - extra_w / 2,
        15 + extra_h / 2,
        15 + extra_h - extra_h / 2,
    ])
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
        .y_label_area_size(scaled(75))
        .build_cartesian_2d(0.0..1.0, span(0.0, top))?;
    c.configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&tick)
        .label_style(font(16))
        .axis_desc_style(font(17))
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
        equal_aspect: false,
    };
    let mut c = chart(root, &caption, span(-0.5 * lx, 0.5 * lx), span(0.0, ymax), axes)?;
    let bars = histogram_bars(a)
        .into_iter()
        .map(|(x0, x1, q)| Rectangle::new([(x0, 0.0), (x1, q)], RGBColor(70, 110, 180).mix(0.75).filled()));
    c.draw_series(bars)?
        .label(format!("{:.1} mm bins", 1e3 * roi.bin_width_m))
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], RGBColor(70, 110, 180).filled()));
    if !fit_curve.is_empty() {
        c.draw_series(LineSeries::new(fit_curve, RED.stroke_width(2)))?
            .label("normal fit")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
    }
    // The ROI windows: a dashed pair of lines each, lower the wider, labelled.
    let greys = [RGBColor(0, 120, 0), RGBColor(200, 120, 0), RGBColor(120, 0, 160)];
    for (k, (share, lo, hi)) in roi_markers(a).into_iter().enumerate() {
        let colour = greys[k % greys.len()];
        let top = ymax * (0.95 - 0.12 * k as f64);
        for x in [lo, hi] {
            c.draw_series(DashedLineSeries::new(
                vec![(x, 0.0), (x, top)],
                6,
                4,
                colour.stroke_width(2),
            ))?;
        }
        c.draw_series(std::iter::once(PathElement::new(
            vec![(lo, top), (hi, top)],
            colour.stroke_width(1),
        )))?
        .label(format!(
            "{:.0} % of exits: {:.1} mm wide",
            100.0 * share,
            1e3 * (hi - lo)
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

/// Exit flux map over x–y.
pub fn draw_exit_map<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let roi = &a.roi;
    let (lx, ly) = (a.box_m[0], a.box_m[1]);
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 - scaled(150));
    let max = roi.map_flux.iter().copied().fold(0.0, f64::max);
    let axes = Axes {
        x_desc: "x (m)",
        y_desc: "y (m)",
        y_label_area_px: 60,
        grid: false,
        equal_aspect: true,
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
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 - scaled(150));
    let caption = format!("Plume side view: {}", alpha_label(ang));
    let axes = Axes {
        x_desc: "x (m)",
        y_desc: "z (m)",
        y_label_area_px: 60,
        grid: false,
        equal_aspect: true,
    };
    // Room above the water line for it to show.
    let mut c = chart(
        &left,
        &caption,
        span(-0.5 * lx, 0.5 * lx),
        span(0.0, 1.04 * ztop),
        axes,
    )?;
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
    for (what, z, colour) in scene_lines(a) {
        let style = colour.stroke_width(2);
        c.draw_series(LineSeries::new(vec![(-0.5 * lx, z), (0.5 * lx, z)], style))?
            .label(what)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    }
    let [nx0, _, nz0] = a.nozzle_center_m;
    let [sx, _, sz] = a.nozzle_size_m;
    let nozzle = [(nx0 - 0.5 * sx, nz0 - 0.5 * sz), (nx0 + 0.5 * sx, nz0 + 0.5 * sz)];
    c.draw_series(std::iter::once(Rectangle::new(nozzle, BLACK.stroke_width(2))))?
        .label("nozzle")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], BLACK.stroke_width(2)));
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
    }
    draw_legend(&mut c, SeriesLabelPosition::MiddleRight)?;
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
    let caption = format!("{:.0} % lateral extent: {}", 100.0 * ang.share, alpha_label(ang));
    let axes = Axes {
        x_desc: "height above the nozzle (m)",
        y_desc: "half-width |x − x_nozzle| (m)",
        y_label_area_px: 70,
        grid: true,
        equal_aspect: false,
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
        equal_aspect: false,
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
        equal_aspect: false,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A spatial chart has as many pixels per metre on x as on y, whatever the
    /// shape of the area and of the data.
    #[test]
    fn equal_aspect_charts_have_one_scale() {
        register_font().unwrap();
        for (size, x, y) in [
            ((900, 600), 0.24, 0.0884),
            ((900, 600), 0.06, 0.2),
            ((400, 900), 1.0, 1.0),
        ] {
            let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
            let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
            let axes = Axes {
                x_desc: "x (m)",
                y_desc: "z (m)",
                y_label_area_px: 60,
                grid: false,
                equal_aspect: true,
            };
            let c = chart(&root, "caption", 0.0..x, 0.0..y, axes).unwrap();
            let (w, h) = c.plotting_area().dim_in_pixel();
            let (sx, sy) = (w as f64 / x, h as f64 / y);
            assert!(
                (sx - sy).abs() <= 2.0 * sx.max(sy) / (w.min(h) as f64),
                "{size:?}: {w} x {h} px"
            );
        }
    }
}
