//! Hostile checkpoint contents (issue 15, catalogue part 2): copies of real pack,
//! settle and sparge results, each damaged one way (a NaN, a negative radius, a
//! grain outside the box, a duplicate id, a wrong stage, a changed byte, a cut
//! file), given to the stage that reads it and to `inspect --verify`. Each must be
//! refused naming the dataset, row and value (or the checksum), before any work;
//! `--verify` must say what to rerun. One line per case.

mod support;

use std::path::Path;
use support::hostile::Expect::*;
use support::hostile::*;
use support::{binary::*, h5::*};

/// A damage done to a copy of a fixture.
type Tamper = fn(&Path);

/// (name, fixture copied, damage, arguments with `{in}` for the damaged copy, outcome).
type Row = (
    &'static str,
    &'static str,
    Tamper,
    &'static [&'static str],
    Expect,
);

fn nothing(_: &Path) {}
fn nan_position(p: &Path) {
    tamper(p, "particles/position_m", 0, f64::NAN)
}
fn inf_velocity(p: &Path) {
    tamper(p, "particles/velocity_m_s", 4, f64::INFINITY)
}
fn nan_spin(p: &Path) {
    tamper(p, "particles/angular_velocity_rad_s", 8, f64::NAN)
}
fn negative_radius(p: &Path) {
    tamper(p, "particles/radius_m", 3, -2.5e-3)
}
fn zero_radius(p: &Path) {
    tamper(p, "particles/radius_m", 3, 0.0)
}
fn nan_radius(p: &Path) {
    tamper(p, "particles/radius_m", 3, f64::NAN)
}
fn negative_mass(p: &Path) {
    tamper(p, "particles/mass_kg", 5, -1.0)
}
fn zero_mass(p: &Path) {
    tamper(p, "particles/mass_kg", 5, 0.0)
}
fn outside_x(p: &Path) {
    tamper(p, "particles/position_m", 3 * 7, 1.0)
}
fn below_floor(p: &Path) {
    tamper(p, "particles/position_m", 3 * 7 + 2, -0.5)
}
fn slightly_out(p: &Path) {
    tamper(p, "particles/position_m", 3 * 7 + 2, -3e-3)
}
fn duplicate_id(p: &Path) {
    tamper(p, "particles/id", 1, 0u64)
}
fn unsorted_id(p: &Path) {
    tamper(p, "particles/id", 0, 1_000_000u64)
}
fn bad_kind(p: &Path) {
    tamper(p, "particles/kind", 2, 7u8)
}
fn bad_fixed(p: &Path) {
    tamper(p, "particles/fixed", 2, 3u8)
}
fn negative_dt(p: &Path) {
    set_root_attr(p, "dt_s", -1e-5f64)
}
fn nan_dt(p: &Path) {
    set_root_attr(p, "dt_s", f64::NAN)
}
fn nan_time(p: &Path) {
    set_root_attr(p, "time_s", f64::NAN)
}
fn negative_time(p: &Path) {
    set_root_attr(p, "time_s", -1.0f64)
}
fn bogus_stage(p: &Path) {
    set_root_str_attr(p, "stage", "bogus")
}
fn bogus_status(p: &Path) {
    set_root_str_attr(p, "status", "halfway")
}
fn other_format(p: &Path) {
    set_root_str_attr(p, "format", "someone else's")
}
fn no_format(p: &Path) {
    delete_root_attr(p, "format")
}
fn schema_2(p: &Path) {
    set_root_attr(p, "schema_version", 2u32)
}
fn no_mass(p: &Path) {
    delete_dataset(p, "particles", "mass_kg")
}
fn short_radius(p: &Path) {
    replace_f64(p, "particles", "radius_m", &[2.5e-3; 3])
}
fn no_step(p: &Path) {
    delete_root_attr(p, "step")
}
fn no_checksum(p: &Path) {
    delete_root_attr(p, "content_sha256")
}
fn wrong_checksum(p: &Path) {
    set_root_str_attr(p, "content_sha256", "00")
}
fn small_move(p: &Path) {
    tamper(p, "particles/position_m", 3 * 7 + 2, 0.01)
}
fn counter_time(p: &Path) {
    tamper(p, "counters/time_s", 1, 0.5)
}
fn track_moved(p: &Path) {
    tamper(p, "trajectories/position_m", 0, 0.5)
}
fn pair_unknown(p: &Path) {
    set_pairs(p, &[[0, 999_999]], [0.0; 3])
}
fn pair_reversed(p: &Path) {
    set_pairs(p, &[[5, 3]], [0.0; 3])
}
fn nan_shear(p: &Path) {
    set_pairs(p, &[[0, 1]], [f64::NAN, 0.0, 0.0])
}
fn wall_normal(p: &Path) {
    tamper(p, "walls/normal", 2, 2.0)
}
fn wall_nan(p: &Path) {
    tamper(p, "walls/point_m", 0, f64::NAN)
}
fn config_garbage(p: &Path) {
    set_root_str_attr(p, "config_yaml", "box: [unclosed")
}
fn config_empty(p: &Path) {
    set_root_str_attr(p, "config_yaml", "")
}
fn config_bad_value(p: &Path) {
    set_root_str_attr(p, "config_yaml", "gravity_m_s2: -3\n")
}
fn cut_half(p: &Path) {
    truncate(p, 0.5)
}
fn cut_all(p: &Path) {
    truncate(p, 0.0)
}
fn text(p: &Path) {
    std::fs::write(p, "not an HDF5 file\n").unwrap()
}
fn random_bytes(p: &Path) {
    std::fs::write(
        p,
        (0..4096u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect::<Vec<_>>(),
    )
    .unwrap()
}
/// Flips bytes inside the raw data of one dataset (bit rot the checksum must see).
/// Not in the file's metadata: libhdf5 itself can crash on corrupted attribute
/// messages (a segfault in H5Aiterate, found by fuzzing; issue 15).
fn flip_byte(p: &Path) {
    let (offset, len) = {
        let file = hdf5::File::open(p).unwrap();
        let d = file.dataset("particles/position_m").unwrap();
        (
            d.offset().expect("contiguous") as usize,
            d.storage_size() as usize,
        )
    };
    let mut b = std::fs::read(p).unwrap();
    for k in (offset..offset + len).step_by(97) {
        b[k] ^= 0xff;
    }
    std::fs::write(p, b).unwrap();
}

const SETTLE_IN: &[&str] = &["sparge", "{in}", "-o", "{out}"];
const PACK_IN: &[&str] = &["settle", "{in}", "-o", "{out}"];
const VERIFY: &[&str] = &["inspect", "--verify", "{in}"];
const INSPECT: &[&str] = &["inspect", "{in}"];
const ANALYZE: &[&str] = &["analyze", "{in}", "-o", "{out}"];

const ROWS: &[Row] = &[
    ("nan-position-sparge", "settle.h5", nan_position, SETTLE_IN, Fails("/particles/position_m row 0 (particle id 0) = (NaN,")),
    ("nan-position-verify", "settle.h5", nan_position, VERIFY, Fails("verification failed")),
    ("nan-position-settle", "pack.h5", nan_position, PACK_IN, Fails("/particles/position_m row 0 (particle id 0) = (NaN,")),
    ("nan-position-inspect", "pack.h5", nan_position, INSPECT, Fails("/particles/position_m row 0")),
    ("inf-velocity-sparge", "settle.h5", inf_velocity, SETTLE_IN, Fails("/particles/velocity_m_s row 1 (particle id 1) = (")),
    ("nan-spin-settle", "pack.h5", nan_spin, PACK_IN, Fails("/particles/angular_velocity_rad_s row 2 (particle id 2) = (0, 0, NaN): not finite")),
    ("negative-radius-sparge", "settle.h5", negative_radius, SETTLE_IN, Fails("/particles/radius_m row 3 (particle id 3) = -0.0025: expected a finite radius > 0 m")),
    ("negative-radius-settle", "pack.h5", negative_radius, PACK_IN, Fails("/particles/radius_m row 3 (particle id 3) = -0.0025")),
    ("zero-radius-settle", "pack.h5", zero_radius, PACK_IN, Fails("/particles/radius_m row 3 (particle id 3) = 0: expected a finite radius > 0 m")),
    ("nan-radius-verify", "pack.h5", nan_radius, VERIFY, Fails("verification failed")),
    ("negative-mass-settle", "pack.h5", negative_mass, PACK_IN, Fails("/particles/mass_kg row 5 (particle id 5) = -1: expected a finite mass > 0 kg")),
    ("zero-mass-sparge", "settle.h5", zero_mass, SETTLE_IN, Fails("/particles/mass_kg row 5 (particle id 5) = 0")),
    ("outside-x-settle", "pack.h5", outside_x, PACK_IN, Fails("beyond wall x_max (at most 0.0025 m is allowed)")),
    ("outside-x-sparge", "settle.h5", outside_x, SETTLE_IN, Fails("/particles/position_m row 7 (particle id 7) = (1,")),
    ("below-floor-settle", "pack.h5", below_floor, PACK_IN, Fails("beyond wall floor")),
    ("below-floor-verify", "settle.h5", below_floor, VERIFY, Fails("verification failed")),
    ("slightly-below-floor", "pack.h5", slightly_out, PACK_IN, Fails("beyond wall floor")),
    ("duplicate-id-settle", "pack.h5", duplicate_id, PACK_IN, Fails("not strictly increasing")),
    ("unsorted-id-sparge", "settle.h5", unsorted_id, SETTLE_IN, Fails("not strictly increasing")),
    ("bad-kind-settle", "pack.h5", bad_kind, PACK_IN, Fails("particle 2 has kind code 7 (0 soil, 1 bubble)")),
    ("bad-fixed-sparge", "settle.h5", bad_fixed, SETTLE_IN, Fails("particle 2 has fixed = 3 (0 or 1)")),
    ("negative-dt-sparge", "settle.h5", negative_dt, SETTLE_IN, Fails("root attribute `dt_s` = -0.00001: expected a finite time step > 0 s (0 only before the first step)")),
    ("nan-dt-verify", "settle.h5", nan_dt, VERIFY, Fails("verification failed")),
    ("nonzero-dt-pack", "pack.h5", negative_dt, PACK_IN, Fails("root attribute `dt_s` = -0.00001: expected a finite time step")),
    ("nan-time-sparge", "settle.h5", nan_time, SETTLE_IN, Fails("root attribute `time_s` = NaN")),
    ("negative-time-settle", "pack.h5", negative_time, PACK_IN, Fails("root attribute `time_s` = -1")),
    ("bogus-stage-settle", "pack.h5", bogus_stage, PACK_IN, Fails("stage is \"bogus\", expected \"pack\", \"settle\" or \"sparge\"")),
    ("bogus-stage-verify", "pack.h5", bogus_stage, VERIFY, Fails("verification failed")),
    ("bogus-status-sparge", "settle.h5", bogus_status, SETTLE_IN, Fails("status is \"halfway\", expected \"final\" or \"periodic\"")),
    ("other-format-settle", "pack.h5", other_format, PACK_IN, Fails("not a sparge-pipe checkpoint: its `format` attribute is \"someone else's\"")),
    ("no-format-verify", "pack.h5", no_format, VERIFY, Ok("skipped")),
    ("schema-2-settle", "pack.h5", schema_2, PACK_IN, Fails("checkpoint schema version 2, but this sparge-pipe reads version 1")),
    ("no-mass-sparge", "settle.h5", no_mass, SETTLE_IN, Fails("missing dataset /particles/mass_kg")),
    ("short-radius-settle", "pack.h5", short_radius, PACK_IN, Fails("/particles/radius_m has shape [3], expected [200]")),
    ("no-step-sparge", "settle.h5", no_step, SETTLE_IN, Fails("missing attribute /step")),
    ("no-checksum-sparge-runs", "settle.h5", no_checksum, &["sparge", "{in}", "-o", "{out}", "--stop-at-step", "1"], Pauses("paused at step 1")),
    ("no-checksum-verify-notice", "settle.h5", no_checksum, VERIFY, Ok("no checksum (written before checksums were recorded); contents valid")),
    ("wrong-checksum-sparge", "settle.h5", wrong_checksum, SETTLE_IN, Fails("the datasets do not match the stored checksum (root attribute `content_sha256` 00")),
    ("small-move-sparge", "settle.h5", small_move, SETTLE_IN, Fails("the file was changed or damaged after it was written")),
    ("small-move-verify", "settle.h5", small_move, VERIFY, Fails("verification failed")),
    // analyze checks the checksum in its one pass over what it reads (and the rest).
    ("small-move-analyze", "sparge.h5", small_move, ANALYZE, Fails("the file was changed or damaged after it was written")),
    ("counter-time-analyze", "sparge.h5", counter_time, ANALYZE, Fails("the file was changed or damaged after it was written")),
    ("track-moved-analyze", "sparge.h5", track_moved, ANALYZE, Fails("the file was changed or damaged after it was written")),
    ("flipped-byte-analyze", "sparge.h5", flip_byte, ANALYZE, Fails("the datasets do not match the stored checksum")),
    ("pair-unknown-sparge", "settle.h5", pair_unknown, SETTLE_IN, Fails("particle 999999 does not exist")),
    ("pair-reversed-sparge", "settle.h5", pair_reversed, SETTLE_IN, Fails("is not ordered by id")),
    ("nan-shear-sparge", "settle.h5", nan_shear, SETTLE_IN, Fails("/contacts/pair_shear_force_n row 0 = (NaN")),
    ("wall-normal-settle", "pack.h5", wall_normal, PACK_IN, Fails("expected a finite point and a unit normal")),
    ("wall-nan-sparge", "settle.h5", wall_nan, SETTLE_IN, Fails("/walls/normal row 0 (floor)")),
    ("config-garbage-settle", "pack.h5", config_garbage, PACK_IN, Fails("{in}")),
    ("config-empty-settle", "pack.h5", config_empty, PACK_IN, Fails("root attribute `config_yaml` is empty: a checkpoint with particles carries its configuration")),
    ("config-bad-value-sparge", "settle.h5", config_bad_value, SETTLE_IN, Fails("gravity_m_s2")),
    ("cut-half-settle", "pack.h5", cut_half, PACK_IN, Fails("not a sparge-pipe checkpoint: not a readable HDF5 file")),
    ("cut-half-sparge", "settle.h5", cut_half, SETTLE_IN, Fails("not a readable HDF5 file")),
    ("cut-half-verify", "sparge.h5", cut_half, VERIFY, Fails("verification failed")),
    ("empty-file-settle", "pack.h5", cut_all, PACK_IN, Fails("not a readable HDF5 file")),
    ("text-file-sparge", "pack.h5", text, SETTLE_IN, Fails("not a readable HDF5 file")),
    ("random-bytes-settle", "pack.h5", random_bytes, PACK_IN, Fails("not a readable HDF5 file")),
    ("random-bytes-inspect", "pack.h5", random_bytes, INSPECT, Fails("not a readable HDF5 file")),
    ("flipped-byte-verify", "sparge.h5", flip_byte, VERIFY, Fails("verification failed")),
    ("sparge-into-settle", "sparge.h5", nothing, PACK_IN, Fails("a sparge checkpoint, but settle starts from the result of pack or settle")),
    ("pack-into-sparge", "pack.h5", nothing, SETTLE_IN, Fails("is not a settled sample (stage pack, final)")),
    ("sparge-into-sparge", "sparge.h5", nothing, SETTLE_IN, Fails("is not a settled sample (stage sparge, final)")),
    ("resume-a-pack", "pack.h5", nothing, &["settle", "--resume", "{in}", "-o", "{out}"], Fails("is not a periodic settle checkpoint (stage pack)")),
    ("resume-sparge-of-settle", "settle.h5", nothing, &["sparge", "--resume", "{in}", "-o", "{out}"], Fails("is not a sparge checkpoint (stage settle)")),
    ("verify-good-settle", "settle.h5", nothing, VERIFY, Ok("(settle, final; checksum matches)")),
    ("verify-good-sparge", "sparge.h5", nothing, VERIFY, Ok("(sparge, final; checksum matches)")),
    ("verify-good-pack", "pack.h5", nothing, VERIFY, Ok("1 checkpoints: 1 ok, 0 without checksum, 0 bad, 0 stale")),
];

#[test]
fn damaged_checkpoints_are_refused_naming_dataset_row_and_value() {
    let dir = tempdir();
    let dir = dir.path();
    std::fs::copy(fixtures().join("scene.yaml"), dir.join("scene.yaml")).unwrap();
    let mut cases: Vec<Case> = Vec::new();
    let mut args_store: Vec<Vec<String>> = Vec::new();
    for (name, source, tamper, args, _) in ROWS {
        let input = format!("in-{name}.h5");
        let path = copy_fixture(dir, source, &input);
        tamper(&path);
        args_store.push(args.iter().map(|a| a.replace("{in}", &input)).collect());
    }
    // The table runner takes 'static arguments: leak the few strings of this test.
    let leaked: &'static [Vec<String>] = Box::leak(args_store.into_boxed_slice());
    for ((name, _, _, _, expect), args) in ROWS.iter().zip(leaked) {
        let args: Vec<&'static str> = args.iter().map(|s| &*s.clone().leak()).collect();
        let expect = match *expect {
            Fails("{in}") => Fails(Box::leak(format!("in-{name}.h5").into_boxed_str())),
            e => e,
        };
        cases.push((*name, Box::leak(args.into_boxed_slice()), expect));
    }
    run_table(dir, &cases);
}

/// `inspect --verify DIR` over a study-like directory: a good chain, a damaged
/// file, a child whose parent changed since, a non-checkpoint HDF5 file and a
/// temporary file; it lists each, names what to rerun, and fails.
#[test]
fn verify_of_a_directory_says_what_to_rerun() {
    let dir = tempdir();
    let d = dir.path();
    std::fs::create_dir_all(d.join("case0")).unwrap();
    std::fs::create_dir_all(d.join("case1")).unwrap();
    for f in ["pack.h5", "settle.h5", "sparge.h5"] {
        copy_fixture(&d.join("case0"), f, f);
        copy_fixture(&d.join("case1"), f, f);
    }
    small_move(&d.join("case1/sparge.h5"));
    std::fs::copy(fixtures().join("pack.h5"), d.join("case0/other.h5")).unwrap();
    let c = hdf5::File::create(d.join("case0/analysis.h5")).unwrap();
    drop(c);
    std::fs::write(d.join("case0/.sparge.h5.tmp-1-0"), "partial").unwrap();
    let run = run_in(d, &["inspect", "--verify", "."], &[]);
    assert_eq!(run.code, Some(1), "{run:?}");
    for want in [
        "ok       ./case0/settle.h5 (settle, final; checksum matches)",
        "BAD      ./case1/sparge.h5: ",
        "rerun: ",
        "skipped  ./case0/analysis.h5: an HDF5 file without the root attribute `format`",
        "7 checkpoints: 6 ok, 0 without checksum, 1 bad, 0 stale; 1 other files skipped",
    ] {
        assert!(run.stdout.contains(want), "{want:?} not in\n{}", run.stdout);
    }
    assert!(
        !run.stdout.contains(".tmp-"),
        "temporary files are not checkpoints:\n{}",
        run.stdout
    );
    assert!(!run.stderr.contains("panicked"));

    // A parent replaced after its child was made: the child is stale.
    std::fs::copy(d.join("case0/pack.h5"), d.join("case0/settle.h5")).unwrap();
    let run = run_in(d, &["inspect", "--verify", "case0"], &[]);
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(
        run.stdout
            .contains("STALE    case0/sparge.h5: its parent case0/settle.h5 changed since it was made"),
        "{}",
        run.stdout
    );
    assert!(run.stdout.contains("rerun: "), "{}", run.stdout);
}

/// A stage whose input records a parent that is there but changed since (the
/// settled sample's pack re-made, the run's own input replaced before a resume)
/// goes on with a warning naming the parent and both SHA-256 (the input itself is
/// valid; its provenance no longer is); an unchanged or missing parent says nothing.
#[test]
fn a_changed_parent_of_the_input_is_a_warning_naming_it() {
    let dir = tempdir();
    let d = dir.path();
    for f in ["pack.h5", "settle.h5"] {
        copy_fixture(d, f, f);
    }
    let short = ["--set", "sparge.max_time_s=0.0004"];
    let sparge = |out: &str| {
        let mut args = vec!["sparge", "settle.h5", "-o", out];
        args.extend(short);
        run_in(d, &args, &[])
    };
    let quiet = sparge("a.h5");
    assert_eq!(quiet.code, Some(0), "{quiet:?}");
    assert!(!quiet.stderr.contains("warning"), "{quiet:?}");

    small_move(&d.join("pack.h5"));
    let warned = sparge("b.h5");
    assert_eq!(warned.code, Some(0), "{warned:?}");
    assert!(
        warned
            .stderr
            .contains("warning: settle.h5: its parent pack.h5 changed since it was made (SHA-256 recorded "),
        "{}",
        warned.stderr
    );

    // Resumed: the parent of a periodic checkpoint is the file the run started from.
    copy_fixture(d, "pack.h5", "pack.h5");
    let paused = run_in(
        d,
        &["settle", "pack.h5", "-o", "s.h5", "--stop-at-step", "5"],
        &[],
    );
    assert_eq!(paused.code, Some(75), "{paused:?}");
    copy_fixture(d, "settle.h5", "pack.h5");
    let resumed = run_in(
        d,
        &[
            "settle",
            "--resume",
            "s.periodic.h5",
            "-o",
            "s.h5",
            "--stop-at-step",
            "10",
        ],
        &[],
    );
    assert_eq!(resumed.code, Some(75), "{resumed:?}");
    assert!(
        resumed
            .stderr
            .contains("warning: s.periodic.h5: its parent pack.h5 changed since it was made")
            && resumed
                .stderr
                .contains("the run continues from the state it holds"),
        "{}",
        resumed.stderr
    );

    std::fs::remove_file(d.join("pack.h5")).unwrap();
    let missing = sparge("c.h5");
    assert_eq!(missing.code, Some(0), "{missing:?}");
    assert!(!missing.stderr.contains("warning"), "{missing:?}");
}
