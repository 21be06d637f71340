//! ParaView opens every kind of sidecar: the default XDMF reader (Xdmf3ReaderS),
//! through the pipeline of `scripts/paraview-view.py`, reads the soil and the
//! bubbles of each time step with the point counts, ids, radii and heights of the
//! HDF5 file, and the box outline; one image is rendered.
//!
//! Files: `pack` and `settle` results (soil only, one step), a `sparge` result (a
//! temporal series of bubble snapshots over the fixed soil) and a paused sparge
//! run's periodic checkpoint, of the small scene of `tests/support/sparge.rs`.
//!
//! Needs `pvpython` (Debian `paraview`) and, without a display, `xvfb-run`
//! (`xvfb`); `scripts/test` installs both. Where they are missing the test prints a
//! notice and passes, unless `SPARGE_REQUIRE_PARAVIEW=1` (set by `scripts/test`
//! once they are installed).

mod support;

use sparge_pipe::stages::sparge::{sparge, SpargeEnd};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use support::sparge::{make_settled, options, run_to_end, scene_config};

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(program).is_file()))
}

/// The command that runs pvpython here (under xvfb-run without a display), or why
/// there is none.
fn pvpython() -> Result<Command, String> {
    if !on_path("pvpython") {
        return Err("pvpython not found (Debian package paraview)".into());
    }
    if std::env::var_os("DISPLAY").is_some() {
        return Ok(Command::new("pvpython"));
    }
    if !on_path("xvfb-run") {
        return Err("no DISPLAY and xvfb-run not found (Debian package xvfb)".into());
    }
    // -noreset: by default the server resets when its last client leaves, and a
    // render window connecting during that reset fails ("bad X server connection",
    // seen about one run in three on a loaded machine); 24-bit colour for OpenGL.
    let mut c = Command::new("xvfb-run");
    c.args(["-a", "-s", "-screen 0 1024x768x24 -noreset", "pvpython"]);
    Ok(c)
}

fn read_f64(g: &hdf5::Group, name: &str) -> Vec<f64> {
    g.dataset(name).unwrap().read_raw().unwrap()
}

fn read_u64(g: &hdf5::Group, name: &str) -> Vec<u64> {
    g.dataset(name).unwrap().read_raw().unwrap()
}

/// (count, id sum, radius sum, z sum) of the rows of `g` where `keep`.
fn totals(g: &hdf5::Group, keep: impl Fn(usize) -> bool) -> (usize, u64, f64, f64) {
    let (id, r) = (read_u64(g, "id"), read_f64(g, "radius_m"));
    let pos = read_f64(g, "position_m");
    let rows: Vec<usize> = (0..id.len()).filter(|&i| keep(i)).collect();
    (
        rows.len(),
        rows.iter().map(|&i| id[i]).sum(),
        rows.iter().map(|&i| r[i]).sum(),
        rows.iter().map(|&i| pos[3 * i + 2]).sum(),
    )
}

/// The expectation lines of `tests/paraview_check.py` for one file, from the HDF5
/// file alone: per time step the soil (rows of `/particles` of kind 0) and the
/// bubbles (each snapshot, then the final state's bubbles if it is later).
fn expect(out: &mut String, h5: &Path, water: bool) {
    let f = hdf5::File::open(h5).unwrap();
    let p = f.group("particles").unwrap();
    let kind: Vec<u8> = p.dataset("kind").unwrap().read_raw().unwrap();
    let soil = totals(&p, |i| kind[i] == 0);
    let final_bubbles = totals(&p, |i| kind[i] != 0);
    let final_t: f64 = f.attr("time_s").unwrap().read_scalar().unwrap();
    let mut steps = Vec::new();
    if let Ok(s) = f.group("snapshots") {
        let mut names = s.member_names().unwrap();
        names.sort();
        for n in names {
            let g = s.group(&n).unwrap();
            let t: f64 = g.attr("time_s").unwrap().read_scalar().unwrap();
            steps.push((t, totals(&g, |_| true)));
        }
    }
    if steps.last().is_none_or(|s| final_t > s.0) {
        steps.push((final_t, final_bubbles));
    }
    // Box and nozzle: 12 edges each; the water surface: 4.
    let segments = 24 + if water { 4 } else { 0 };
    let xdmf = h5.with_extension("xdmf");
    writeln!(out, "file {} outline {segments}", xdmf.display()).unwrap();
    for (t, b) in steps {
        writeln!(
            out,
            "step {t:e} {} {} {} {} {:e} {:e} {:e}",
            soil.0, b.0, soil.1, b.1, soil.2, b.2, b.3
        )
        .unwrap();
    }
}

fn fixture_files(dir: &Path) -> Vec<PathBuf> {
    let config = scene_config();
    let settled = make_settled(dir, &config);
    let result = dir.join("sparge.h5");
    run_to_end(&options(&settled, &result, None));
    // A run paused between its checkpoints leaves a periodic checkpoint.
    let paused = dir.join("paused").join("sparge.h5");
    let mut o = options(&settled, &paused, None);
    o.stop_at_step = Some(3000);
    let periodic = match sparge(&o).expect("sparge") {
        SpargeEnd::Paused { periodic, .. } => periodic,
        SpargeEnd::Finished(_) => panic!("the run was to pause"),
    };
    vec![dir.join("packed.h5"), settled, periodic, result]
}

#[test]
fn paraview_reads_every_sidecar_as_the_hdf5_files_hold() {
    let command = pvpython();
    if let Err(why) = &command {
        assert!(
            std::env::var("SPARGE_REQUIRE_PARAVIEW").as_deref() != Ok("1"),
            "SPARGE_REQUIRE_PARAVIEW=1 but {why}"
        );
        eprintln!("NOTICE: skipping the ParaView test: {why}; scripts/test installs it");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let files = fixture_files(dir.path());
    let mut expected = String::new();
    for f in &files {
        assert!(
            f.with_extension("xdmf").is_file(),
            "no sidecar beside {}",
            f.display()
        );
        expect(&mut expected, f, true);
    }
    assert!(expected.matches("\nstep").count() >= 5, "{expected}");
    let exp_path = dir.path().join("expected.txt");
    std::fs::write(&exp_path, &expected).unwrap();
    let png = dir.path().join("view.png");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/paraview_check.py");
    let out = command
        .unwrap()
        .arg(&script)
        .arg(&exp_path)
        .arg(&png)
        .output()
        .unwrap();
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "paraview_check failed:\n{expected}\n{text}");
    assert!(text.contains("paraview_check: all good"), "{text}");
    // The rendered image: a PNG with soil and bubble colours on the white background.
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (640, 480));
    let channels = info.line_size / info.width as usize;
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    let (soil, bubble) = pixels.iter().fold((0, 0), |(s, b), p| {
        let (r, bl) = (p[0] as i32, p[2] as i32);
        (
            s + usize::from(r > bl + 40 && r > 60),
            b + usize::from(bl > r + 60),
        )
    });
    assert!(soil > 1000, "{soil} soil-coloured pixels");
    assert!(bubble > 20, "{bubble} bubble-coloured pixels");
}
