//! Numeric outputs of `analyze`: `summary.csv` (one row per quantity), `analysis.h5`
//! (every number and raw profile) and the one-screen terminal summary.
//!
//! Owns the list of summary quantities ([`summary_rows`]): add a quantity there and it
//! appears in the CSV, in the root attributes of `analysis.h5` and in the sweep
//! table. The HDF5 layout is documented in `docs/ANALYZE.md`.

use super::Analysis;
use anyhow::{anyhow, Context, Result};
use hdf5::types::VarLenUnicode;
use std::fmt::Write as _;
use std::path::Path;

/// A value in the summary.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A number (may be non-finite: `inf` for an unbounded ratio).
    Num(f64),
    /// Not available (empty in CSV, NaN in HDF5).
    Missing,
    /// Text.
    Text(String),
}

/// One summary quantity.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Name (snake_case, unit suffix where it has one).
    pub key: String,
    /// Value.
    pub value: Value,
    /// One-standard-deviation uncertainty, where known.
    pub err: Option<f64>,
    /// Unit (empty: dimensionless or text).
    pub unit: &'static str,
}

impl Row {
    /// The value as a number, if it is one.
    pub fn number(&self) -> Option<f64> {
        match self.value {
            Value::Num(v) => Some(v),
            _ => None,
        }
    }
}

fn num(key: &str, v: f64, unit: &'static str) -> Row {
    Row {
        key: key.into(),
        value: Value::Num(v),
        err: None,
        unit,
    }
}
fn opt(key: &str, v: Option<f64>, unit: &'static str) -> Row {
    Row {
        key: key.into(),
        value: v.map_or(Value::Missing, Value::Num),
        err: None,
        unit,
    }
}
fn text(key: &str, v: &str) -> Row {
    Row {
        key: key.into(),
        value: Value::Text(v.into()),
        err: None,
        unit: "",
    }
}

/// The summary quantities of one analysis, in output order.
pub fn summary_rows(a: &Analysis) -> Vec<Row> {
    let t = &a.time;
    let s = &t.steady;
    let ang = &a.angle;
    let roi = &a.roi;
    let mut rows = vec![
        text("source_file", &a.path.display().to_string()),
        num("vented_total", a.vented_total as f64, ""),
        opt("injected_total", a.injected_total.map(|v| v as f64), ""),
        opt("in_box_end", a.in_box_end.map(|v| v as f64), ""),
        num("run_start_s", t.t0_s, "s"),
        num("run_end_s", t.t_end_s, "s"),
        num("window_start_s", s.start_s, "s"),
        num("window_end_s", s.end_s, "s"),
        text("window_source", s.source.as_str()),
        text("steady_reached", if s.reached { "true" } else { "false" }),
        text("steady_rate_level", if s.level { "true" } else { "false" }),
        opt("steady_rate_change", s.rate_change, ""),
        opt("steady_vented_over_injected", s.balance, ""),
        num("exits_in_window", s.exits_in_window as f64, ""),
        text("steady_reason", &s.reason),
    ];
    let f = ang.fit.as_ref();
    rows.push(Row {
        key: "alpha_deg".into(),
        value: f.map_or(Value::Missing, |f| Value::Num(f.alpha_deg)),
        err: ang.alpha_err_deg,
        unit: "deg",
    });
    rows.extend([
        opt("alpha_ci95_low_deg", ang.alpha_ci95_deg.map(|c| c[0]), "deg"),
        opt("alpha_ci95_high_deg", ang.alpha_ci95_deg.map(|c| c[1]), "deg"),
        num("angle_share", ang.share, ""),
        opt("beam_height_m", f.map(|f| f.beam_height_m), "m"),
        opt("width_at_beam_m", f.map(|f| f.width_at_beam_m), "m"),
        opt("cone_slope", f.map(|f| f.slope), ""),
        opt("apex_height_m", f.and_then(|f| f.apex_height_m), "m"),
        opt(
            "apex_z_m",
            f.and_then(|f| f.apex_height_m).map(|h| h + ang.z0_m),
            "m",
        ),
        opt("angle_planes_used", f.map(|f| f.planes_used as f64), ""),
        num("angle_bubbles", ang.bubbles as f64, ""),
        num("angle_passages", ang.passages_raw.len() as f64, ""),
        num("bootstrap_replicates", ang.bootstrap_alpha_deg.len() as f64, ""),
        num("bootstrap_failed", ang.bootstrap_failed as f64, ""),
        num("roi_bin_width_m", roi.bin_width_m, "m"),
        num("roi_depth_y_m", roi.depth_y_m, "m"),
        num("roi_duration_s", roi.duration_s, "s"),
        num("roi_exits_used", roi.exits_used as f64, ""),
        num("roi_exits_outside_box", roi.exits_outside as f64, ""),
    ]);
    for w in &roi.windows {
        let p = (w.share * 100.0).round();
        rows.push(num(&format!("width_{p}pct_m"), 2.0 * w.half_width_m, "m"));
    }
    let peak_flux = roi.flux_x.iter().copied().fold(f64::NAN, f64::max);
    rows.extend([
        num("peak_flux_per_m2_s", peak_flux, "1/(m2 s)"),
        opt("peak_to_min_nonempty", roi.peak_to_min_nonempty, ""),
        opt("peak_to_min_all_bins", roi.peak_to_min_all(), ""),
        num("empty_bins", roi.empty_bins as f64, ""),
    ]);
    let nf = roi.normal.as_ref();
    rows.push(Row {
        key: "x_mean_m".into(),
        value: nf.map_or(Value::Missing, |n| Value::Num(n.mean_m)),
        err: nf.map(|n| n.mean_err_m),
        unit: "m",
    });
    rows.push(Row {
        key: "x_sigma_m".into(),
        value: nf.map_or(Value::Missing, |n| Value::Num(n.sigma_m)),
        err: nf.map(|n| n.sigma_err_m),
        unit: "m",
    });
    rows.extend([
        opt("hist_normal_r2", nf.and_then(|n| n.r2), ""),
        opt("ks_statistic", nf.map(|n| n.ks_d), ""),
        opt("ks_p_value", nf.map(|n| n.ks_p), ""),
        opt("ad_a2", nf.and_then(|n| n.ad).map(|a| a.0), ""),
        opt("ad_a2_star", nf.and_then(|n| n.ad).map(|a| a.1), ""),
        opt("ad_p_value", nf.and_then(|n| n.ad).map(|a| a.2), ""),
        opt("rise_time_mean_s", t.rise.mean_s, "s"),
        opt("rise_time_median_s", t.rise.median_s, "s"),
        opt("rise_time_p05_s", t.rise.p05_s, "s"),
        opt("rise_time_p95_s", t.rise.p95_s, "s"),
    ]);
    rows
}

/// Quotes a CSV field when needed (RFC 4180).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Reads a table of [`csv_field`]s back: fields split at commas outside quotes,
/// `""` inside quotes one quote, a quoted field holding commas and newlines; one
/// row per line.
pub fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let (mut rows, mut row, mut field) = (Vec::new(), Vec::new(), String::new());
    let (mut quoted, mut chars) = (false, text.chars().peekable());
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            (_, '"') => quoted = !quoted,
            (false, ',') => row.push(std::mem::take(&mut field)),
            (false, '\n') => {
                row.push(std::mem::take(&mut field));
                rows.push(std::mem::take(&mut row));
            }
            _ => field.push(c),
        }
    }
    if !field.is_empty() || !row.is_empty() {
        row.push(field);
        rows.push(row);
    }
    rows
}

/// Formats a number for tables: shortest round-trip, `inf`/`nan` spelled out.
pub fn fmt_num(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{v}")
    }
}

/// Writes `summary.csv`: `quantity,value,uncertainty,unit`.
pub fn write_summary_csv(a: &Analysis, path: &Path) -> Result<()> {
    let mut s = String::from("quantity,value,uncertainty,unit\n");
    for r in summary_rows(a) {
        let v = match &r.value {
            Value::Num(v) => fmt_num(*v),
            Value::Missing => String::new(),
            Value::Text(t) => csv_field(t),
        };
        let e = r.err.map(fmt_num).unwrap_or_default();
        let _ = writeln!(s, "{},{},{},{}", r.key, v, e, r.unit);
    }
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

fn h5err(e: hdf5::Error) -> anyhow::Error {
    anyhow!("HDF5: {e}")
}

fn ds_f64(g: &hdf5::Group, name: &str, v: &[f64], units: &str) -> Result<()> {
    let ds = g.new_dataset_builder().with_data(v).create(name).map_err(h5err)?;
    if !units.is_empty() {
        str_attr(&ds, "units", units)?;
    }
    Ok(())
}

fn ds_u64(g: &hdf5::Group, name: &str, v: &[u64]) -> Result<()> {
    g.new_dataset_builder().with_data(v).create(name).map_err(h5err)?;
    Ok(())
}

fn ds2_u64(g: &hdf5::Group, name: &str, v: &[u64], rows: usize, cols: usize) -> Result<()> {
    let arr = ndarray::Array2::from_shape_vec((rows, cols), v.to_vec())?;
    g.new_dataset_builder()
        .with_data(&arr)
        .create(name)
        .map_err(h5err)?;
    Ok(())
}

fn ds2_f64(g: &hdf5::Group, name: &str, v: &[f64], rows: usize, cols: usize, units: &str) -> Result<()> {
    let arr = ndarray::Array2::from_shape_vec((rows, cols), v.to_vec())?;
    let ds = g
        .new_dataset_builder()
        .with_data(&arr)
        .create(name)
        .map_err(h5err)?;
    str_attr(&ds, "units", units)
}

fn str_attr(loc: &hdf5::Location, name: &str, value: &str) -> Result<()> {
    let v: VarLenUnicode = value.parse().map_err(|e| anyhow!("attribute {name}: {e}"))?;
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)
        .map_err(h5err)?
        .write_scalar(&v)
        .map_err(h5err)
}

fn f64_attr(loc: &hdf5::Location, name: &str, value: f64) -> Result<()> {
    loc.new_attr::<f64>()
        .shape(())
        .create(name)
        .map_err(h5err)?
        .write_scalar(&value)
        .map_err(h5err)
}

fn nan(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

/// The `program_version` attribute of the analysed file, when it has one.
fn source_program_version(path: &Path) -> Option<String> {
    let f = hdf5::File::open(path).ok()?;
    let v = f
        .attr("program_version")
        .ok()?
        .read_scalar::<VarLenUnicode>()
        .ok()?;
    Some(v.as_str().to_string())
}

/// Writes `analysis.h5`: the summary as root attributes, raw profiles as datasets.
pub fn write_analysis_h5(a: &Analysis, path: &Path) -> Result<()> {
    write_h5(a, path).with_context(|| format!("writing {}", path.display()))
}

fn write_h5(a: &Analysis, path: &Path) -> Result<()> {
    let file = hdf5::File::create(path).map_err(h5err)?;
    str_attr(&file, "format", "sparge-pipe analysis")?;
    // Provenance: which program analysed which file (its checksum), when and how.
    str_attr(&file, "program_version", crate::run_env::PROGRAM_VERSION)?;
    let sha = crate::checkpoint::file_sha256(&a.path)?;
    str_attr(&file, "source_sha256", &sha)?;
    if let Some(v) = source_program_version(&a.path) {
        str_attr(&file, "source_program_version", &v)?;
    }
    str_attr(&file, "analyzed_utc", &crate::run_env::utc_now())?;
    str_attr(&file, "command_line", &crate::run_env::command_line())?;
    for r in summary_rows(a) {
        match &r.value {
            Value::Num(v) => f64_attr(&file, &r.key, *v)?,
            Value::Missing => f64_attr(&file, &r.key, f64::NAN)?,
            Value::Text(t) => str_attr(&file, &r.key, t)?,
        }
        if let Some(e) = r.err {
            f64_attr(&file, &format!("{}_err", r.key), e)?;
        }
    }

    let ang = &a.angle;
    let g = file.create_group("angle").map_err(h5err)?;
    ds_f64(&g, "plane_height_m", &ang.plane_h_m, "m")?;
    let plane_z: Vec<f64> = ang.plane_h_m.iter().map(|h| h + ang.z0_m).collect();
    ds_f64(&g, "plane_z_m", &plane_z, "m")?;
    ds_u64(
        &g,
        "passages_per_plane",
        &ang.passages.iter().map(|&v| v as u64).collect::<Vec<_>>(),
    )?;
    ds_f64(
        &g,
        "half_width_m",
        &ang.half_width_m.iter().map(|w| nan(*w)).collect::<Vec<_>>(),
        "m",
    )?;
    let in_fit: Vec<u8> = ang.in_fit.iter().map(|&b| b as u8).collect();
    g.new_dataset_builder()
        .with_data(&in_fit[..])
        .create("in_fit")
        .map_err(h5err)?;
    let fitted: Vec<f64> = ang
        .plane_h_m
        .iter()
        .map(|&h| ang.fit.map_or(f64::NAN, |f| f.width_at(h)))
        .collect();
    ds_f64(&g, "fitted_half_width_m", &fitted, "m")?;
    ds_f64(&g, "bootstrap_alpha_deg", &ang.bootstrap_alpha_deg, "deg")?;
    let p = g.create_group("passages").map_err(h5err)?;
    ds_u64(
        &p,
        "id",
        &ang.passages_raw.iter().map(|p| p.id).collect::<Vec<_>>(),
    )?;
    ds_u64(
        &p,
        "plane",
        &ang.passages_raw
            .iter()
            .map(|p| p.plane as u64)
            .collect::<Vec<_>>(),
    )?;
    ds_f64(
        &p,
        "x_m",
        &ang.passages_raw.iter().map(|p| p.x_m).collect::<Vec<_>>(),
        "m",
    )?;
    ds_f64(
        &p,
        "y_m",
        &ang.passages_raw.iter().map(|p| p.y_m).collect::<Vec<_>>(),
        "m",
    )?;
    ds_f64(
        &p,
        "time_s",
        &ang.passages_raw.iter().map(|p| p.time_s).collect::<Vec<_>>(),
        "s",
    )?;
    let sv = g.create_group("side_view").map_err(h5err)?;
    ds_f64(&sv, "plane_height_m", &ang.side.plane_h_m, "m")?;
    ds_f64(&sv, "edges_x_m", &ang.side.edges_x_m, "m")?;
    let nx = ang.side.edges_x_m.len().saturating_sub(1);
    ds2_u64(&sv, "counts", &ang.side.counts, ang.side.plane_h_m.len(), nx)?;

    let roi = &a.roi;
    let g = file.create_group("roi").map_err(h5err)?;
    ds_f64(&g, "edges_x_m", &roi.edges_x_m, "m")?;
    ds_u64(&g, "counts_x", &roi.counts_x)?;
    ds_f64(&g, "flux_x", &roi.flux_x, "1/(m2 s)")?;
    let m = g.create_group("map").map_err(h5err)?;
    ds_f64(&m, "edges_x_m", &roi.map_edges_x_m, "m")?;
    ds_f64(&m, "edges_y_m", &roi.map_edges_y_m, "m")?;
    let (mx, my) = (roi.map_edges_x_m.len() - 1, roi.map_edges_y_m.len() - 1);
    ds2_u64(&m, "counts", &roi.map_counts, my, mx)?;
    ds2_f64(&m, "flux", &roi.map_flux, my, mx, "1/(m2 s)")?;
    ds_f64(
        &g,
        "window_share",
        &roi.windows.iter().map(|w| w.share).collect::<Vec<_>>(),
        "",
    )?;
    ds_f64(
        &g,
        "window_half_width_m",
        &roi.windows.iter().map(|w| w.half_width_m).collect::<Vec<_>>(),
        "m",
    )?;

    let t = &a.time;
    let g = file.create_group("time").map_err(h5err)?;
    ds_f64(&g, "rate_edges_s", &t.rate_edges_s, "s")?;
    ds_u64(&g, "vented_per_bin", &t.vented_per_bin)?;
    ds_f64(&g, "vented_rate", &t.vented_rate_per_s, "1/s")?;
    ds_f64(&g, "injected_rate", &t.injected_rate_per_s, "1/s")?;
    ds_f64(&g, "rise_time_s", &t.rise.values_s, "s")?;
    ds_f64(&g, "rise_hist_edges_s", &t.rise.hist_edges_s, "s")?;
    ds_u64(&g, "rise_hist_counts", &t.rise.hist_counts)?;
    Ok(())
}

fn show(v: Option<f64>, scale: f64, prec: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:.*}", prec, x * scale),
        Some(x) if x.is_infinite() => "inf".into(),
        _ => "n/a".into(),
    }
}

/// The one-screen terminal summary of one analysis.
pub fn terminal_summary(a: &Analysis) -> String {
    let t = &a.time;
    let s = &t.steady;
    let mut o = String::new();
    let _ = writeln!(o, "== {} ==", a.path.display());
    let _ = writeln!(
        o,
        "run {:.4}–{:.4} s   injected {}   vented {}   in box at end {}",
        t.t0_s,
        t.t_end_s,
        a.injected_total.map_or("n/a".into(), |v| v.to_string()),
        a.vented_total,
        a.in_box_end.map_or("n/a".into(), |v| v.to_string())
    );
    if s.reached {
        let _ = writeln!(
            o,
            "steady state: REACHED ({}), window {:.4}–{:.4} s",
            s.reason, s.start_s, s.end_s
        );
    } else {
        let _ = writeln!(o, "steady state: NOT REACHED: {}", s.reason);
        let _ = writeln!(
            o,
            "  statistics taken over {:.4}–{:.4} s ({}); treat them as transient",
            s.start_s,
            s.end_s,
            s.source.as_str()
        );
    }
    let ang = &a.angle;
    match &ang.fit {
        Some(f) => {
            let _ = writeln!(
                o,
                "aeration angle α = {:.2} ± {} deg (95 % CI {}), {} % extent, {} planes, {} bubbles",
                f.alpha_deg,
                show(ang.alpha_err_deg, 1.0, 2),
                ang.alpha_ci95_deg
                    .map_or("n/a".into(), |c| format!("{:.2}–{:.2}", c[0], c[1])),
                (100.0 * ang.share).round(),
                f.planes_used,
                ang.bubbles
            );
            let _ = writeln!(
                o,
                "  beam up to {:.3} m (width {:.4} m), cone apex at {} m above the nozzle",
                f.beam_height_m,
                f.width_at_beam_m,
                show(f.apex_height_m, 1.0, 3)
            );
        }
        None => {
            let _ = writeln!(
                o,
                "aeration angle: not fitted ({} passages of {} bubbles: fewer than 3 usable planes)",
                ang.passages_raw.len(),
                ang.bubbles
            );
        }
    }
    let roi = &a.roi;
    let widths: Vec<String> = roi
        .windows
        .iter()
        .map(|w| format!("{:.0} %: {:.4} m", 100.0 * w.share, 2.0 * w.half_width_m))
        .collect();
    let _ = writeln!(o, "effective aeration width  {}", widths.join("   "));
    let _ = writeln!(
        o,
        "exit flux: peak {} 1/(m² s), peak/min {} over non-empty bins ({} of {} bins empty)",
        show(Some(roi.flux_x.iter().copied().fold(0.0, f64::max)), 1.0, 1),
        show(roi.peak_to_min_nonempty, 1.0, 1),
        roi.empty_bins,
        roi.counts_x.len()
    );
    match &roi.normal {
        Some(n) => {
            let _ = writeln!(
                o,
                "exit x: μ = {:.4} ± {:.4} m, σ = {:.4} ± {:.4} m, R² = {}, KS D = {:.4} (p = {:.3}), AD p = {}",
                n.mean_m,
                n.mean_err_m,
                n.sigma_m,
                n.sigma_err_m,
                show(n.r2, 1.0, 3),
                n.ks_d,
                n.ks_p,
                show(n.ad.map(|a| a.2), 1.0, 3)
            );
        }
        None => {
            let _ = writeln!(o, "exit x: fewer than two exits in the window");
        }
    }
    let _ = writeln!(
        o,
        "rise time: median {} s, 5–95 % {}–{} s",
        show(t.rise.median_s, 1.0, 4),
        show(t.rise.p05_s, 1.0, 4),
        show(t.rise.p95_s, 1.0, 4)
    );
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_of_quoted_fields_reads_back_as_written() {
        let rows = [
            vec!["task", "case", "nozzle.size_m"],
            vec!["0", "a,b", "[0.01, 0.01, 0.01]"],
            vec!["1", "say \"so\"", "two\nlines"],
            vec!["2", "", ""],
        ];
        let text: String = rows
            .iter()
            .map(|r| r.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        assert_eq!(parse_csv(&text), rows);
        assert_eq!(parse_csv(text.trim_end()), rows, "no newline after the last row");
    }
}
