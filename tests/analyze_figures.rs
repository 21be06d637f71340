//! Each figure is drawn from the data: the functions the figures draw (bars, ROI
//! markers, captions, the transient flag, the scene lines, the sweep's split and axis
//! title) give what the data say; the figure options (size, DPI, text scale) reach
//! the files.

mod support;

use sparge_pipe::analyze::plot::{
    alpha_label, histogram_bars, roi_markers, scene_lines, transient_note, FigureStyle,
};
use sparge_pipe::analyze::sweep::{axis_label, split_by_steady, SweepEntry};
use sparge_pipe::analyze::{self, AnalyzeOptions, SpargeResult};
use support::synthetic::{plume, png_size};

fn analysed(s: &support::synthetic::Synthetic) -> (SpargeResult, analyze::Analysis) {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("r.h5");
    s.write(&p);
    let r = SpargeResult::open(&p).unwrap();
    let a = analyze::analyze(&r, &AnalyzeOptions::default());
    (r, a)
}

/// The exit histogram's bars hold every binned exit of the window (flux × bin width
/// × box depth × window length), and its ROI markers hold their share of the
/// window's exits around the nozzle axis.
#[test]
fn exit_histogram_bars_and_roi_widths_are_the_exits() {
    let (r, a) = analysed(&plume(3, 0.15, ""));
    let roi = &a.roi;
    let bars = histogram_bars(&a);
    assert_eq!(bars.len(), roi.counts_x.len());
    let exits: f64 = bars
        .iter()
        .map(|(x0, x1, q)| q * (x1 - x0) * roi.depth_y_m * roi.duration_s)
        .sum();
    let binned = (roi.exits_used - roi.exits_outside) as f64;
    assert!((exits - binned).abs() < 1e-6 * binned, "{exits} vs {binned}");
    let s = &a.time.steady;
    let xs: Vec<f64> = (0..r.exits.x_m.len())
        .filter(|&i| r.exits.time_s[i] >= s.start_s && r.exits.time_s[i] <= s.end_s)
        .map(|i| r.exits.x_m[i])
        .collect();
    assert_eq!(xs.len(), roi.exits_used);
    let markers = roi_markers(&a);
    assert_eq!(
        markers.iter().map(|m| m.0).collect::<Vec<_>>(),
        vec![0.5, 0.8, 0.95]
    );
    for (share, lo, hi) in markers {
        assert!((lo + hi) / 2.0 - a.nozzle_center_m[0] < 1e-12);
        let inside = xs.iter().filter(|&&x| x >= lo - 1e-12 && x <= hi + 1e-12).count() as f64;
        let got = inside / xs.len() as f64;
        assert!(
            got >= share && got <= share + 2.0 / xs.len() as f64,
            "{share}: {got}"
        );
    }
}

/// The captions give α with its bootstrap uncertainty and interval; rise-time and
/// exit-rate figures draw every bubble; a non-steady result is flagged, a steady
/// one not.
#[test]
fn captions_counts_and_the_transient_flag_follow_the_data() {
    let (_, a) = analysed(&plume(4, 0.15, ""));
    let f = a.angle.fit.expect("a cone");
    let label = alpha_label(&a.angle);
    assert!(label.starts_with(&format!(
        "α = {:.1}° ± {:.1}°",
        f.alpha_deg,
        a.angle.alpha_err_deg.unwrap()
    )));
    let [lo, hi] = a.angle.alpha_ci95_deg.unwrap();
    assert!(label.contains(&format!("95 % CI {lo:.1}–{hi:.1}°")), "{label}");
    let rise = &a.time.rise;
    assert_eq!(rise.hist_counts.iter().sum::<u64>() as usize, rise.values_s.len());
    let t = &a.time;
    let vented: f64 = t
        .rate_edges_s
        .windows(2)
        .zip(&t.vented_rate_per_s)
        .map(|(e, r)| r * (e[1] - e[0]))
        .sum();
    assert!((vented - a.vented_total as f64).abs() < 1e-6, "{vented}");
    assert!(a.time.steady.reached, "{}", a.time.steady.reason);
    assert_eq!(transient_note(&a), None);

    // Far more injected than vented: bubbles accumulate, not steady (MODEL.md §7).
    let mut s = plume(4, 0.15, "");
    s.counters_from_exits(50_000.0, 20);
    let (_, b) = analysed(&s);
    let note = transient_note(&b).expect("flagged");
    assert!(
        note.contains("TRANSIENT") && note.contains(&b.time.steady.reason),
        "{note}"
    );
}

/// The side view's water and bed lines: the surface of the configuration and the
/// bed of the file's soil (a real sparge result of the small test scene).
#[test]
fn the_side_view_draws_the_water_and_bed_surfaces_of_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let config = support::sparge::scene_config();
    let settled = support::sparge::make_settled(dir.path(), &config);
    let out = dir.path().join("sparge.h5");
    support::sparge::run_to_end(&support::sparge::options(&settled, &out, None));
    let r = SpargeResult::open(&out).unwrap();
    let a = analyze::analyze(&r, &AnalyzeOptions::default());
    let lines = scene_lines(&a);
    assert_eq!(lines[0].0, "water surface");
    assert_eq!(lines[0].1, support::sparge::SURFACE_Z_M);
    let ckpt = sparge_pipe::checkpoint::read(&out).unwrap();
    let soil_top = (0..ckpt.state.particles.id.len())
        .filter(|&i| ckpt.state.particles.kind[i] == sparge_pipe::particles::ParticleKind::Soil)
        .map(|i| ckpt.state.particles.position_m[i].z + ckpt.state.particles.radius_m[i])
        .fold(0.0, f64::max);
    let (name, bed, _) = lines[1];
    assert_eq!(name, "bed surface");
    assert!(
        bed > 0.0 && bed <= soil_top,
        "bed {bed}, highest grain top {soil_top}"
    );
}

/// The sweep's x axis carries the key's unit; non-steady results are set apart.
#[test]
fn sweep_axes_have_units_and_transient_results_stand_apart() {
    assert_eq!(
        axis_label(Some("bubble.size.radius_m")),
        "bubble.size.radius_m (m)"
    );
    assert_eq!(
        axis_label(Some("pack.amount.porosity")),
        "pack.amount.porosity (–)"
    );
    assert!(axis_label(None).contains("position"));
    let (_, steady) = analysed(&plume(5, 0.15, ""));
    let mut s = plume(6, 0.15, "");
    s.counters_from_exits(50_000.0, 20);
    let (_, transient) = analysed(&s);
    let entries = vec![
        SweepEntry {
            param: 0.3,
            analysis: steady.clone(),
        },
        SweepEntry {
            param: 0.35,
            analysis: transient,
        },
        SweepEntry {
            param: 0.4,
            analysis: steady,
        },
    ];
    let (on_curve, apart) = split_by_steady(&entries);
    assert_eq!(
        on_curve.iter().map(|e| e.param).collect::<Vec<_>>(),
        vec![0.3, 0.4]
    );
    assert_eq!(apart.iter().map(|e| e.param).collect::<Vec<_>>(), vec![0.35]);
}

/// Size, DPI (the PNG's pHYs chunk) and text scale reach the figures; bad values
/// are refused.
#[test]
fn figure_size_dpi_and_font_scale_options() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("r.h5");
    plume(7, 0.15, "").write(&p);
    let style = FigureStyle {
        size_px: FigureStyle::parse_size("1200x700").unwrap(),
        dpi: 300,
        font_scale: 1.5,
    }
    .validated()
    .unwrap();
    let opt = AnalyzeOptions {
        figures: style,
        ..Default::default()
    };
    let out = tmp.path().join("out");
    analyze::analyze_file(&p, &out, &opt).unwrap();
    for name in analyze::plot::FIGURES {
        let png = out.join(format!("{name}.png"));
        assert_eq!(png_size(&png), (1200, 700), "{name}");
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
        let reader = decoder.read_info().unwrap();
        let dims = reader.info().pixel_dims.expect("pHYs");
        assert_eq!(dims.xppu, (300.0f64 / 0.0254).round() as u32);
        assert!(out.join(format!("{name}.svg")).is_file(), "{name}.svg");
    }
    assert!(FigureStyle::parse_size("1200").is_err());
    let bad = FigureStyle {
        font_scale: 0.0,
        ..Default::default()
    };
    assert!(bad.validated().is_err());
}
