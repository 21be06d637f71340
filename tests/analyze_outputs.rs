//! The files `analyze` writes: every figure is a PNG of the expected size, the tables
//! and the HDF5 hold the numbers, and a missing dataset is a clear error. (The CLI and
//! the sweep are in `analyze_cli.rs`.)

mod support;

use sparge_pipe::analyze::{self, plot, AnalyzeOptions};
use support::synthetic::{check_figures, plume};

#[test]
fn one_result_writes_tables_hdf5_and_valid_pngs() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("r.h5");
    plume(1, 0.15, "").write(&input);
    let out = tmp.path().join("out");
    let opt = AnalyzeOptions {
        svg: true,
        ..Default::default()
    };
    let a = analyze::analyze_file(&input, &out, &opt).unwrap();
    check_figures(&out, &plot::FIGURES);
    for name in ["exit_histogram", "lateral_extent", "rise_time", "exit_rate"] {
        let svg = std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{name}.svg");
    }
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(csv.starts_with("quantity,value,uncertainty,unit\n"));
    assert!(csv.lines().any(|l| l.starts_with("alpha_deg,")));
    assert!(csv.lines().any(|l| l.starts_with("steady_reached,")));
    let h5 = hdf5::File::open(out.join("analysis.h5")).unwrap();
    let counts: Vec<u64> = h5.dataset("roi/counts_x").unwrap().read_raw().unwrap();
    assert_eq!(
        counts.iter().sum::<u64>() as usize,
        a.roi.exits_used - a.roi.exits_outside
    );
    let w: Vec<f64> = h5.dataset("angle/half_width_m").unwrap().read_raw().unwrap();
    assert_eq!(w.len(), 40);
    let text_attr = |name: &str| -> String {
        h5.attr(name)
            .unwrap_or_else(|_| panic!("analysis.h5 has no {name}"))
            .read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap()
            .to_string()
    };
    assert_eq!(text_attr("program_version"), sparge_pipe::stages::PROGRAM_VERSION);
    assert_eq!(
        text_attr("source_sha256"),
        sparge_pipe::checkpoint::file_sha256(&input).unwrap()
    );
    assert!(text_attr("analyzed_utc").ends_with('Z'));
    let alpha: f64 = h5.attr("alpha_deg").unwrap().read_scalar().unwrap();
    assert_eq!(alpha, a.angle.fit.unwrap().alpha_deg);
    let text = analyze::output::terminal_summary(&a);
    assert!(text.lines().count() <= 24, "{text}");
    assert!(text.contains("steady state"));
}

#[test]
fn missing_dataset_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("r.h5");
    plume(1, 0.1, "").write(&p);
    {
        let f = hdf5::File::open_rw(&p).unwrap();
        f.group("exits").unwrap().unlink("injection_time_s").unwrap();
    }
    let err = analyze::SpargeResult::open(&p).unwrap_err();
    let msg = format!("{err:#}");
    assert!(msg.contains("/exits/injection_time_s"), "{msg}");

    let q = tmp.path().join("settle.h5");
    let f = hdf5::File::create(&q).unwrap();
    let v: hdf5::types::VarLenUnicode = "settle".parse().unwrap();
    f.new_attr::<hdf5::types::VarLenUnicode>()
        .shape(())
        .create("stage")
        .unwrap()
        .write_scalar(&v)
        .unwrap();
    drop(f);
    let msg = format!("{:#}", analyze::SpargeResult::open(&q).unwrap_err());
    assert!(msg.contains("\"settle\""), "{msg}");
}
