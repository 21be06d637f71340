//! Whole-pipeline determinism through the built binary: a settle split by
//! `--stop-at-step` and continued with `settle --resume` ends in the same state, bit
//! for bit, as one uninterrupted run (also across the switch from the preparation
//! friction to the table's); `--threads 1` and `--threads 2` give the same bits; the
//! same seed gives the same packing and another seed another one.
//!
//! Reference: exact equality (tolerance zero) of every f64 of the particle state
//! (positions, velocities, angular velocities) and of the contact history (shear
//! forces, rolling moments), compared by their bits (issue 2, "a settle split by
//! `--resume` gives the same particle state, bit for bit"; STYLE.md, rapier's
//! snapshot and thread-count tests).

mod support;

use std::path::Path;
use support::{binary::*, bits::*, pipeline::*};

/// 100 grains falling onto the floor and onto each other for 0.15 s (about 22,600
/// steps): long enough for a few hundred contacts with shear and rolling history,
/// short enough to take a second or two. Ends by `max_time_s`, not convergence.
fn falling_scene(dir: &Path) -> std::path::PathBuf {
    let config = write_config(dir, "scene.yaml", &small_config(100, 0.06, 0.15, ""));
    sparge(dir, &["pack", "--config", "scene.yaml", "-o", "pack.h5"]).expect_ok("pack");
    config
}

/// A settle split at step 10,000 (`--stop-at-step`, which writes
/// `split.periodic.h5`) and continued with `settle --resume split.periodic.h5` ends
/// with the same step, time, particle bits and contact-history bits as one
/// uninterrupted run of the same input. Tolerance: zero (bit equality).
#[test]
fn settle_split_by_resume_gives_the_same_bits_as_one_run() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    falling_scene(dir);

    sparge(dir, &["settle", "pack.h5", "-o", "whole.h5"]).expect_ok("uninterrupted settle");
    let paused = sparge(
        dir,
        &["settle", "pack.h5", "-o", "split.h5", "--stop-at-step", "10000"],
    )
    .expect_paused("settle to step 10000");
    assert!(
        paused.stdout.contains("paused at step 10000"),
        "stdout: {}",
        paused.stdout
    );
    assert!(
        !dir.join("split.h5").exists(),
        "a paused run must not write the final result"
    );
    let periodic = read(&dir.join("split.periodic.h5"));
    assert_eq!(periodic.state.step, 10_000);
    assert!(
        !periodic.contacts.pairs.is_empty(),
        "the split must carry particle–particle contact history"
    );
    assert!(
        !periodic.contacts.walls.is_empty(),
        "the split must carry particle–wall contact history"
    );

    sparge(
        dir,
        &["settle", "--resume", "split.periodic.h5", "-o", "split.h5"],
    )
    .expect_ok("resumed settle");
    assert!(
        !dir.join("split.periodic.h5").exists(),
        "the periodic checkpoint is removed once the result is written"
    );

    let (whole, split) = (read(&dir.join("whole.h5")), read(&dir.join("split.h5")));
    assert!(
        whole.state.step > 10_000 && measurement(&whole, "converged") == 0.0,
        "the run is bounded by max_time_s"
    );
    assert!(!whole.contacts.pairs.is_empty());
    assert_same_state(&whole, &split, "resumed vs uninterrupted");
    assert_eq!(
        whole.measurements, split.measurements,
        "measurements of the final checkpoints"
    );
}

/// With `settle.preparation` set, a split inside the preparation phase (step 200,
/// grains still falling) resumes in that phase, switches to the table's friction at
/// the same step as one uninterrupted run and ends, converged, in the same bits.
/// The scene (40 grains of 2 cm with soft contacts, E* = 5 MPa, about one layer;
/// one thread, as tiny scenes run faster so) reaches the relaxed ratio limit 1e-3
/// in both phases in about 24,000 steps. Tolerance: zero (bit equality).
#[test]
fn settle_split_inside_preparation_gives_the_same_bits_as_one_run() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    let scene = PipelineScene {
        radius_m: 0.02,
        box_xy_m: 0.24,
        box_z_m: 1.2,
        count: 40,
        pack_z_max_m: 0.12,
        max_time_s: 10.0,
        modulus_pa: Some(5.0e6),
        checkpoint_interval_s: 0.04,
    };
    let extra = "  ratio_limit: 1.0e-3\n  preparation: {friction: 0.1, rolling_friction: 0.0}\n";
    write_config(dir, "scene.yaml", &pipeline_yaml(&scene, extra));
    sparge(dir, &["pack", "--config", "scene.yaml", "-o", "pack.h5"]).expect_ok("pack");

    sparge(dir, &["--threads", "1", "settle", "pack.h5", "-o", "whole.h5"]).expect_ok("uninterrupted settle");
    sparge(
        dir,
        &[
            "--threads",
            "1",
            "settle",
            "pack.h5",
            "-o",
            "split.h5",
            "--stop-at-step",
            "200",
        ],
    )
    .expect_paused("settle to step 200");
    let periodic = read(&dir.join("split.periodic.h5"));
    assert_eq!(
        measurement(&periodic, "settle_phase"),
        0.0,
        "step 200 must lie in the preparation phase"
    );
    sparge(
        dir,
        &[
            "--threads",
            "1",
            "settle",
            "--resume",
            "split.periodic.h5",
            "-o",
            "split.h5",
        ],
    )
    .expect_ok("resumed settle");

    let (whole, split) = (read(&dir.join("whole.h5")), read(&dir.join("split.h5")));
    assert_eq!(
        measurement(&whole, "converged"),
        1.0,
        "the uninterrupted run must pass both phases: {:?}",
        whole.measurements
    );
    assert!(
        whole.state.step > 1000,
        "the phases must end well after the split: step {}",
        whole.state.step
    );
    assert!(!whole.contacts.pairs.is_empty());
    assert_same_state(&whole, &split, "resumed in preparation vs uninterrupted");
    assert_eq!(
        whole.measurements, split.measurements,
        "measurements of the final checkpoints"
    );
}

/// `--threads 1` and `--threads 2` settle the same packing to the same bits
/// (particle state and contact history), the 2-thread run with every step split
/// between the threads. Tolerance: zero (bit equality).
#[test]
fn settle_with_one_and_two_threads_gives_the_same_bits() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    falling_scene(dir);
    sparge(dir, &["--threads", "1", "settle", "pack.h5", "-o", "t1.h5"]).expect_ok("settle, 1 thread");
    let two = sparge(
        dir,
        &[
            "--threads",
            "2",
            "settle",
            "pack.h5",
            "-o",
            "t2.h5",
            "--report-timers",
        ],
    )
    .expect_ok("settle, 2 threads");
    // SPARGE_MIN_SHARE_WORK=64 (support::sparge) splits even these 100 grains.
    assert!(
        two.stdout.contains("threads at work: up to 2"),
        "the 2-thread settle must split its steps:\n{}",
        two.stdout
    );
    let (a, b) = (read(&dir.join("t1.h5")), read(&dir.join("t2.h5")));
    assert!(!a.contacts.pairs.is_empty());
    assert_same_state(&a, &b, "1 thread vs 2 threads");
    assert_eq!(a.measurements, b.measurements);
}

/// The same seed gives the same packing, bit for bit (positions, radii, masses; and
/// the recorded generator state); another seed (`--set seed=8`) gives other
/// positions. Reference: ChaCha8Rng is value-stable (rand_chacha docs).
#[test]
fn pack_same_seed_same_bits_other_seed_other_positions() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_config(dir, "scene.yaml", &small_config(300, 0.2, 0.1, ""));
    sparge(dir, &["pack", "--config", "scene.yaml", "-o", "a.h5"]).expect_ok("pack a");
    sparge(dir, &["pack", "--config", "scene.yaml", "-o", "b.h5"]).expect_ok("pack b");
    sparge(
        dir,
        &["pack", "--config", "scene.yaml", "--set", "seed=8", "-o", "c.h5"],
    )
    .expect_ok("pack c");
    let (a, b, c) = (
        read(&dir.join("a.h5")),
        read(&dir.join("b.h5")),
        read(&dir.join("c.h5")),
    );
    assert_eq!(a.state.particles.len(), 300);
    assert_same_particle_bits(&a.state.particles, &b.state.particles, "same seed");
    assert_eq!(a.rng, b.rng, "recorded generator state");
    assert_eq!(a.provenance.seed, 7);
    assert_eq!(c.provenance.seed, 8);
    assert_eq!(c.state.particles.len(), 300);
    let same = (0..300)
        .filter(|&k| a.state.particles.position_m[k] == c.state.particles.position_m[k])
        .count();
    assert_eq!(same, 0, "another seed must move every grain");
}
