//! The checkpoint layout as h5py users see it: writes a checkpoint and runs
//! `tests/h5py_check.py`, which checks every name, shape and dtype documented in
//! `docs/CHECKPOINT.md`. Needs python3 with h5py and numpy (`scripts/test`
//! installs them); set `SPARGE_SKIP_H5PY=1` to skip where they cannot be had.

use sparge_pipe::checkpoint::{self, Checkpoint, Provenance, RngState, Stage, Status};
use sparge_pipe::engine::{ContactState, State};
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::contact_law::ContactHistory;
use sparge_pipe::scene::Wall;
use std::path::Path;
use std::process::Command;

/// True when `python3 -c "import h5py, numpy"` works; otherwise fails the test
/// (or returns false under `SPARGE_SKIP_H5PY=1`).
fn h5py_available() -> bool {
    let probe = Command::new("python3")
        .args(["-c", "import h5py, numpy"])
        .output();
    let why = match probe {
        Ok(out) if out.status.success() => return true,
        Ok(out) => format!(
            "python3 cannot import h5py/numpy: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ),
        Err(e) => format!("python3 not found: {e}"),
    };
    if std::env::var("SPARGE_SKIP_H5PY").as_deref() == Ok("1") {
        eprintln!("SKIPPED h5py layout check (SPARGE_SKIP_H5PY=1): {why}");
        return false;
    }
    panic!("{why}.\nThe h5py layout check needs python3 with h5py and numpy: run scripts/test (which installs h5py), or set SPARGE_SKIP_H5PY=1 to skip this test.");
}

/// A checkpoint large enough that the big arrays are compressed, with every
/// optional part present (rng, parent, measurements).
fn sample(n: u64, with_parent: bool) -> Checkpoint {
    let mut particles = Particles::default();
    for i in 0..n {
        let kind = if i % 5 == 0 {
            ParticleKind::Bubble
        } else {
            ParticleKind::Soil
        };
        let x = i as f64 * 1e-3;
        particles.push(
            i,
            kind,
            0.004,
            2e-4,
            Vec3::new(x, -x, 0.5 * x),
            Vec3::new(0.0, 0.0, -x),
            i < 10,
        );
    }
    let h = |a: f64| ContactHistory {
        shear_force_n: Vec3::new(a, 0.0, -a),
        rolling_moment_n_m: Vec3::new(0.0, a, 0.0),
    };
    Checkpoint {
        stage: Stage::Settle,
        status: Status::Periodic,
        config_yaml: "seed: 7\n".into(),
        models: Default::default(),
        state: State {
            particles,
            step: 10,
            time_s: 1e-4,
            dt_s: 1e-5,
        },
        contacts: ContactState {
            pairs: (0..n.saturating_sub(1))
                .map(|i| ([i, i + 1], h(i as f64)))
                .collect(),
            walls: (0..n.min(3)).map(|i| ((i, i as u16), h(1.0))).collect(),
        },
        walls: vec![
            Wall::new("floor", Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0)),
            Wall::new("x_min", Vec3::new(-0.1, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)),
            Wall::new("x_max", Vec3::new(0.1, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)),
        ],
        rng: Some(RngState {
            seed: 7,
            stream: 1,
            word_pos: u128::MAX - 5,
        }),
        provenance: Provenance {
            program_version: "0.1.0".into(),
            seed: 7,
            parent_path: with_parent.then(|| "pack.h5".into()),
            parent_sha256: with_parent.then(|| "0".repeat(64)),
            parent_stage: with_parent.then(|| "pack".into()),
            command_line: "sparge-pipe settle".into(),
            resumed_by: Vec::new(),
            run_started_utc: Some("2026-12-15T17:20:11Z".into()),
            host: Some("node-17".into()),
            threads: Some(2),
            wall_time_s: Some(12.5),
            invocation_started: None,
        },
        measurements: [("porosity".to_string(), 0.39), ("bed_height_m".to_string(), 0.2)]
            .into_iter()
            .collect(),
    }
}

fn run_check(path: &Path, ckpt: &Checkpoint) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/h5py_check.py");
    let sizes = [
        ckpt.state.particles.len(),
        ckpt.contacts.pairs.len(),
        ckpt.contacts.walls.len(),
        ckpt.walls.len(),
    ];
    let out = Command::new("python3")
        .arg(&script)
        .arg(path)
        .args(sizes.iter().map(|s| s.to_string()))
        .output()
        .expect("python3 runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "h5py check failed for {}:\n{text}",
        path.display()
    );
}

#[test]
fn h5py_sees_the_documented_layout() {
    if !h5py_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, ckpt) in [
        ("big.h5", sample(5000, true)),
        ("small.h5", sample(4, false)),
        ("empty.h5", sample(0, false)),
    ] {
        let path = dir.path().join(name);
        checkpoint::write(&path, &ckpt, false).unwrap();
        run_check(&path, &ckpt);
    }
}
