//! Checkpoint files: bit-exact round trip, no overwrite without `force`, refusal of
//! non-finite values (leaving no file behind), clear errors for files that are not
//! checkpoints, and the summary's provenance chain.

use sparge_pipe::checkpoint::{self, Checkpoint, CheckpointError, Provenance, RngState, Stage, Status};
use sparge_pipe::engine::{ContactState, State};
use sparge_pipe::math::Vec3;
use sparge_pipe::particles::{ParticleKind, Particles};
use sparge_pipe::physics::contact_law::ContactHistory;
use sparge_pipe::scene::Wall;
use std::collections::BTreeMap;
use std::path::Path;

fn history(a: f64) -> ContactHistory {
    ContactHistory {
        shear_force_n: Vec3::new(a, -0.1 * a, 1e-300),
        rolling_moment_n_m: Vec3::new(-a / 3.0, 0.0, f64::MIN_POSITIVE),
    }
}

/// A small checkpoint whose values exercise the f64 bits (thirds, subnormals, −0).
fn sample(stage: &str, parent: Option<(&str, &str, &str)>) -> Checkpoint {
    let mut particles = Particles::default();
    for i in 0..5u64 {
        let kind = if i % 2 == 0 {
            ParticleKind::Soil
        } else {
            ParticleKind::Bubble
        };
        let x = i as f64 / 3.0;
        particles.push(
            i * 10 + 1,
            kind,
            0.01 + x * 1e-3,
            1e-3 / 7.0,
            Vec3::new(x, -x, 0.1 + x),
            Vec3::new(-0.0, 1e-310, x),
            i == 4,
        );
        particles.angular_velocity_rad_s[i as usize] = Vec3::new(x * 2.0, std::f64::consts::PI, -x);
    }
    let walls = vec![
        Wall::new("floor", Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0)),
        Wall::new("x_min", Vec3::new(-0.1, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)),
        Wall::new("tilted", Vec3::new(0.0, 0.2, 0.0), Vec3::new(0.1, -1.0, 0.3)),
    ];
    let mut measurements = BTreeMap::new();
    measurements.insert("porosity".to_string(), 0.3871234567891234);
    measurements.insert("bed_height_m".to_string(), 0.25 / 3.0);
    measurements.insert("sampling_box_z_min_m".to_string(), 0.02);
    Checkpoint {
        stage: Stage::from_name(stage).expect("a stage name"),
        status: Status::Final,
        config_yaml: "seed: 42\nbox:\n  x_m: 0.2  # µ-units ✓\n".to_string(),
        models: Default::default(),
        state: State {
            particles,
            step: 123_456,
            time_s: 123_456.0 * 1.1e-5,
            dt_s: 1.1e-5,
        },
        contacts: ContactState {
            pairs: vec![
                ([1, 11], history(0.5)),
                ([11, 21], history(-2.0 / 3.0)),
                ([1, 31], history(1e-9)),
            ],
            walls: vec![((1, 0), history(0.25)), ((21, 2), history(7.0))],
        },
        walls,
        rng: Some(RngState {
            seed: 42,
            stream: 3,
            word_pos: (5u128 << 64) | 12345,
        }),
        provenance: Provenance {
            program_version: "0.1.0".to_string(),
            seed: 42,
            parent_path: parent.map(|p| p.0.to_string()),
            parent_sha256: parent.map(|p| p.1.to_string()),
            parent_stage: parent.map(|p| p.2.to_string()),
            command_line: "sparge-pipe settle --input pack.h5".to_string(),
            resumed_by: vec![
                "sparge-pipe 0.1.0 (commit x): sparge-pipe settle --resume a.periodic.h5".to_string(),
            ],
            run_started_utc: Some("2026-12-15T17:20:11Z".to_string()),
            host: Some("node-17".to_string()),
            threads: Some(2),
            wall_time_s: Some(3600.25),
            invocation_started: None,
        },
        measurements,
    }
}

/// Files in `dir` (to see that no temporary file is left).
fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn round_trip_is_bit_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("settle.h5");
    let ckpt = sample("settle", Some(("pack.h5", "ab12", "pack")));
    checkpoint::write(&path, &ckpt, false).unwrap();
    let back = checkpoint::read(&path).unwrap();
    assert_eq!(back, ckpt);
    // PartialEq on f64 treats -0.0 == 0.0; compare the bits where it matters.
    let bits = |c: &Checkpoint| -> Vec<u64> {
        let p = &c.state.particles;
        p.position_m
            .iter()
            .chain(&p.velocity_m_s)
            .chain(&p.angular_velocity_rad_s)
            .flat_map(|v| v.to_array())
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&back), bits(&ckpt));
    assert_eq!(files_in(dir.path()), vec!["settle.h5"]);
}

#[test]
fn empty_checkpoint_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.h5");
    let ckpt = Checkpoint {
        stage: Stage::Pack,
        status: Status::Periodic,
        config_yaml: String::new(),
        models: Default::default(),
        state: State::default(),
        contacts: ContactState::default(),
        walls: vec![],
        rng: None,
        provenance: Provenance::default(),
        measurements: BTreeMap::new(),
    };
    checkpoint::write(&path, &ckpt, false).unwrap();
    assert_eq!(checkpoint::read(&path).unwrap(), ckpt);
}

#[test]
fn large_arrays_are_compressed_and_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.h5");
    let mut ckpt = sample("pack", None);
    let mut p = Particles::default();
    for i in 0..20_000u64 {
        let x = (i as f64).sqrt() / 7.0;
        p.push(
            i,
            ParticleKind::Soil,
            0.005,
            1e-4,
            Vec3::new(x, x * 0.5, 1.0 / (1.0 + x)),
            Vec3::ZERO,
            false,
        );
    }
    ckpt.state.particles = p;
    ckpt.contacts.pairs = (0..10_000u64)
        .map(|i| ([i, i + 1], history(i as f64 / 9.0)))
        .collect();
    ckpt.contacts.walls.clear();
    checkpoint::write(&path, &ckpt, false).unwrap();
    assert_eq!(checkpoint::read(&path).unwrap(), ckpt);
}

#[test]
fn existing_file_is_kept_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.h5");
    let first = sample("pack", None);
    checkpoint::write(&path, &first, false).unwrap();
    let mut second = sample("pack", None);
    second.state.step = 7;
    let err = checkpoint::write(&path, &second, false).unwrap_err();
    assert!(matches!(err, CheckpointError::Exists { .. }), "{err}");
    let message = err.to_string();
    assert!(
        message.contains("out.h5") && message.contains("--force"),
        "{message}"
    );
    assert_eq!(checkpoint::read(&path).unwrap().state.step, first.state.step);
    assert_eq!(files_in(dir.path()), vec!["out.h5"]);

    checkpoint::write(&path, &second, true).unwrap();
    assert_eq!(checkpoint::read(&path).unwrap().state.step, 7);
    assert_eq!(files_in(dir.path()), vec!["out.h5"]);
}

#[test]
fn non_finite_values_are_refused_and_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan.h5");
    type Spoil = Box<dyn Fn(&mut Checkpoint)>;
    let cases: Vec<(&str, Spoil)> = vec![
        (
            "position_m",
            Box::new(|c| c.state.particles.position_m[2].y = f64::NAN),
        ),
        (
            "velocity_m_s",
            Box::new(|c| c.state.particles.velocity_m_s[0].z = f64::INFINITY),
        ),
        (
            "angular_velocity_rad_s",
            Box::new(|c| c.state.particles.angular_velocity_rad_s[4].x = f64::NEG_INFINITY),
        ),
        (
            // named by its history field (ContactLaw::HISTORY), as its dataset is
            "shear_force_n",
            Box::new(|c| c.contacts.pairs[1].1.shear_force_n.x = f64::NAN),
        ),
        (
            "rolling_moment_n_m",
            Box::new(|c| c.contacts.walls[0].1.rolling_moment_n_m.y = f64::NAN),
        ),
        (
            "porosity",
            Box::new(|c| *c.measurements.get_mut("porosity").unwrap() = f64::NAN),
        ),
        ("time_s", Box::new(|c| c.state.time_s = f64::INFINITY)),
    ];
    for (what, spoil) in cases {
        let mut ckpt = sample("settle", None);
        spoil(&mut ckpt);
        let err = checkpoint::write(&path, &ckpt, true).unwrap_err();
        assert!(matches!(err, CheckpointError::NonFinite { .. }), "{what}: {err}");
        let message = err.to_string();
        assert!(message.contains(what) && message.contains("nan.h5"), "{message}");
        assert!(
            files_in(dir.path()).is_empty(),
            "{what}: left {:?}",
            files_in(dir.path())
        );
    }
}

#[test]
fn failing_extra_writer_leaves_no_file_and_a_good_one_adds_groups() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sparge.h5");
    let ckpt = sample("sparge", Some(("settle.h5", "00", "settle")));
    let err =
        checkpoint::write_with(&path, &ckpt, false, |_, _| Err("exits table broken".into())).unwrap_err();
    assert!(err.to_string().contains("exits table broken"), "{err}");
    assert!(files_in(dir.path()).is_empty(), "left {:?}", files_in(dir.path()));

    checkpoint::write_with(&path, &ckpt, false, |file, digests| {
        let g = file.create_group("exits")?;
        let times = [1.0f64, 2.0, 3.0];
        g.new_dataset_builder().with_data(&times).create("time_s")?;
        // a stage's own datasets are part of the file's checksum
        digests.add("/exits/time_s", &[times.len()], &times);
        Ok(())
    })
    .unwrap();
    assert_eq!(checkpoint::read(&path).unwrap(), ckpt);
    let file = hdf5::File::open(&path).unwrap();
    assert_eq!(
        file.dataset("exits/time_s").unwrap().read_raw::<f64>().unwrap(),
        vec![1.0, 2.0, 3.0]
    );
    assert!(checkpoint::summary(&path)
        .unwrap()
        .contains("stage groups: exits"));
}

#[test]
fn files_that_are_not_checkpoints_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.h5");
    std::fs::write(&garbage, b"this is not HDF5 at all").unwrap();
    let err = checkpoint::read(&garbage).unwrap_err();
    assert!(matches!(err, CheckpointError::NotCheckpoint { .. }), "{err}");
    assert!(err.to_string().contains("garbage.h5"), "{err}");

    let other = dir.path().join("other.h5");
    hdf5::File::create(&other).unwrap().create_group("data").unwrap();
    let err = checkpoint::read(&other).unwrap_err();
    assert!(matches!(err, CheckpointError::NotCheckpoint { .. }), "{err}");
    assert!(checkpoint::summary(&other).is_err());

    let missing = dir.path().join("missing.h5");
    let err = checkpoint::read(&missing).unwrap_err();
    assert!(err.to_string().contains("missing.h5"), "{err}");

    // A checkpoint of a future schema version.
    let future = dir.path().join("future.h5");
    checkpoint::write(&future, &sample("pack", None), false).unwrap();
    {
        let file = hdf5::File::open_rw(&future).unwrap();
        file.delete_attr("schema_version").unwrap();
        file.new_attr::<u32>()
            .shape(())
            .create("schema_version")
            .unwrap()
            .write_scalar(&99u32)
            .unwrap();
    }
    let err = checkpoint::read(&future).unwrap_err();
    assert!(
        matches!(err, CheckpointError::SchemaVersion { found: 99, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("99"), "{err}");
}

#[test]
fn summary_follows_the_provenance_chain() {
    let dir = tempfile::tempdir().unwrap();
    let pack = dir.path().join("pack.h5");
    checkpoint::write(&pack, &sample("pack", Some(("gone.h5", "ff", "generate"))), false).unwrap();
    let pack_sha = checkpoint::file_sha256(&pack).unwrap();
    assert_eq!(pack_sha.len(), 64);

    let settle = dir.path().join("settle.h5");
    checkpoint::write(
        &settle,
        &sample("settle", Some(("pack.h5", &pack_sha, "pack"))),
        false,
    )
    .unwrap();
    let text = checkpoint::summary(&settle).unwrap();
    assert!(text.contains("stage:        settle (final)"), "{text}");
    assert!(
        text.contains("5 = 3 soil (1 fixed), 2 bubble (0 fixed)"),
        "{text}"
    );
    assert!(text.contains("porosity"), "{text}");
    assert!(
        text.contains("1. pack.h5") && text.contains("stage pack (final), SHA-256 matches"),
        "{text}"
    );
    assert!(text.contains("2. gone.h5") && text.contains("missing"), "{text}");

    // The parent changes after the child recorded its checksum.
    checkpoint::write(&pack, &sample("pack", None), true).unwrap();
    let text = checkpoint::summary(&settle).unwrap();
    assert!(text.contains("SHA-256 MISMATCH"), "{text}");

    let orphan = dir.path().join("orphan.h5");
    checkpoint::write(
        &orphan,
        &sample("settle", Some(("nowhere/pack.h5", "00", "pack"))),
        false,
    )
    .unwrap();
    let text = checkpoint::summary(&orphan).unwrap();
    assert!(text.contains("missing"), "{text}");
}

/// Run date, host, threads and wall time were added to the provenance (issue 14):
/// a file written before, without them, still reads, with `None` for each.
#[test]
fn files_without_the_run_environment_still_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("old.h5");
    checkpoint::write(&path, &sample("settle", None), false).unwrap();
    {
        let f = hdf5::File::open_rw(&path).unwrap();
        let g = f.group("provenance").unwrap();
        for name in ["run_started_utc", "host", "threads", "wall_time_s"] {
            g.delete_attr(name).unwrap();
        }
        f.unlink("measurement_units").unwrap();
    }
    let p = checkpoint::read(&path).unwrap().provenance;
    assert_eq!(
        (p.run_started_utc, p.host, p.threads, p.wall_time_s),
        (None, None, None, None)
    );
}

/// The wall time recorded is the earlier invocations' plus this one's so far; each
/// measurement's unit is stored beside it, from the suffix of its name.
#[test]
fn wall_time_accumulates_and_measurements_carry_units() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("settle.h5");
    let mut ckpt = sample("settle", None);
    ckpt.provenance.wall_time_s = Some(10.0);
    ckpt.provenance.invocation_started = Some(std::time::Instant::now() - std::time::Duration::from_secs(2));
    ckpt.measurements.insert("bed_height_m".into(), 0.2);
    ckpt.measurements.insert("preparation_end_time_s".into(), 1.5);
    checkpoint::write(&path, &ckpt, false).unwrap();
    let wall = checkpoint::read(&path).unwrap().provenance.wall_time_s.unwrap();
    assert!((12.0..13.0).contains(&wall), "{wall}");
    let f = hdf5::File::open(&path).unwrap();
    let units = f.group("measurement_units").unwrap();
    let unit = |name: &str| -> String {
        units
            .attr(name)
            .unwrap()
            .read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap()
            .to_string()
    };
    assert_eq!(units.attr_names().unwrap().len(), ckpt.measurements.len());
    assert_eq!(unit("bed_height_m"), "m");
    assert_eq!(unit("preparation_end_time_s"), "s");
    assert_eq!(checkpoint::measurement_unit("porosity"), "1");
    assert_eq!(checkpoint::measurement_unit("rise_speed_m_s"), "m/s");
}
