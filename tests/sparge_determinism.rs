//! A small sparge run resumes bit for bit and gives the same bits for 1 and 2
//! threads and for any neighbour skin (issue 3; STYLE.md: rapier's snapshot round
//! trip and thread-count determinism tests).
//!
//! Scene (`tests/support/sparge.rs`, enlarged here): 200 soil grains of 5 mm
//! diameter, a 2 × 2 × 1 cm nozzle (so that more than a thousand bubbles get in),
//! one injection due every 1.5e-5 s, 0.02 s of sparging at the automatic step with
//! safety 0.5 (≈ 1,330 injections due, ≈ 1,100 injected, a few dozen vented). The
//! runs go through the binary, each in a fresh process: uninterrupted with
//! `--threads 2`, the same split by `--stop-at-step` and `--resume`, and
//! uninterrupted with `--threads 1`. `SPARGE_MIN_SHARE_WORK=64` (set by
//! `support::sparge::binary`) makes the 2-thread runs split every step between the
//! two threads, which their timers confirm.
//!
//! Reference: the uninterrupted 2-thread run. Tolerance: none: the exits table, the
//! trajectories, the counters, the injection bookkeeping, the final particles, the
//! contact history and the generator state must be identical (compared through
//! their `Debug` text, which prints every f64 so that it reads back to the same
//! bits and tells −0 from +0).

mod support;

use sparge_pipe::config::{Config, TimeStepConfig};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use support::binary::*;
use support::sparge::*;

fn determinism_config() -> Config {
    let mut c = scene_config();
    c.numerics.time_step = TimeStepConfig::Auto { safety: 0.5 };
    c.nozzle.size_m = [0.02, 0.02, 0.01];
    c.sparge.injection_interval_s = 1.5e-5;
    c.sparge.max_time_s = 0.02;
    c.sparge.checkpoint_interval_s = 0.004;
    checked(c)
}

/// The settled input and the uninterrupted 2-thread run, shared by both tests.
struct Reference {
    dir: PathBuf,
    settled: PathBuf,
    result: SpargeFile,
}

fn reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sparge_determinism");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let settled = make_settled(&dir, &determinism_config());
        let out = dir.join("uninterrupted-2.h5");
        let stdout = timed("uninterrupted, 2 threads", || {
            run_binary(&[
                "--threads",
                "2",
                "sparge",
                s(&settled),
                "-o",
                s(&out),
                "--report-timers",
            ])
        });
        println!("{}", stdout.trim());
        assert!(
            stdout.contains("threads at work: up to 2"),
            "the 2-thread run must split its steps:\n{stdout}"
        );
        let result = read_sparge(&out);
        assert!(
            result.record.exits.len() >= 10,
            "the reference run must vent bubbles: {}",
            result.record.exits.len()
        );
        assert!(
            result.ckpt.measurements["injected"] >= 1000.0,
            "the reference run must inject a thousand bubbles"
        );
        Reference { dir, settled, result }
    })
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Asserts that two results hold the same bits (see the module doc); `what` names
/// the comparison.
fn assert_same_bits(what: &str, a: &SpargeFile, b: &SpargeFile) {
    let (ra, rb) = (&a.record, &b.record);
    if ra.exits != rb.exits || format!("{:?}", ra.exits) != format!("{:?}", rb.exits) {
        let k = ra
            .exits
            .iter()
            .zip(&rb.exits)
            .position(|(x, y)| format!("{x:?}") != format!("{y:?}"));
        panic!(
            "{what}: /exits differ ({} vs {} rows; first difference at row {k:?}: {:?} vs {:?})",
            ra.exits.len(),
            rb.exits.len(),
            k.map(|k| ra.exits[k]),
            k.map(|k| rb.exits[k])
        );
    }
    // Debug text prints every f64 so that it reads back to the same bits.
    let same = |name: &str, x: &dyn std::fmt::Debug, y: &dyn std::fmt::Debug| {
        assert!(format!("{x:?}") == format!("{y:?}"), "{what}: {name} differ")
    };
    same("final particles", &a.ckpt.state, &b.ckpt.state);
    same("contact history", &a.ckpt.contacts, &b.ckpt.contacts);
    same("generator state", &a.ckpt.rng, &b.ckpt.rng);
    same("/trajectories", &ra.track, &rb.track);
    same("/counters", &ra.counters, &rb.counters);
    same("/injection", &ra.injection, &rb.injection);
    same("/snapshots", &ra.snapshots, &rb.snapshots);
    same("measurements", &a.ckpt.measurements, &b.ckpt.measurements);
}

/// `sparge --stop-at-step N` (N = 60 % of the run, not a checkpoint step) then
/// `sparge --resume PERIODIC` gives the same bits as the uninterrupted run,
/// snapshots included.
///
/// Regression: the pause used to add a bubble snapshot of its own to the record,
/// so the split run's `/snapshots` had one group more than the uninterrupted run's
/// (everything else already matched).
#[test]
fn a_run_split_by_resume_gives_the_same_bits_as_one_run() {
    let r = reference();
    let steps = r.result.ckpt.state.step;
    let n = steps * 3 / 5 + 7;
    let out = r.dir.join("split.h5");
    let paused = timed("first part", || {
        run_binary_paused(&[
            "--threads",
            "2",
            "sparge",
            s(&r.settled),
            "-o",
            s(&out),
            "--stop-at-step",
            &n.to_string(),
        ])
    });
    assert!(paused.contains(&format!("paused at step {n}")), "{paused}");
    assert!(!out.exists(), "a paused run writes no result");
    let periodic = sparge_pipe::stages::sparge::periodic_path(&out);
    let part = read_sparge(&periodic);
    assert_eq!(part.ckpt.state.step, n);
    assert!(!part.record.exits.is_empty() || n < steps, "sanity");
    timed("resumed part", || {
        run_binary(&[
            "--threads",
            "2",
            "sparge",
            "--resume",
            s(&periodic),
            "-o",
            s(&out),
        ])
    });
    assert!(
        !periodic.exists(),
        "the periodic checkpoint is removed when the run finishes"
    );
    let split = read_sparge(&out);
    println!("split at step {n} of {steps}; {} exits", split.record.exits.len());
    assert_same_bits("split run vs uninterrupted", &r.result, &split);
    // The provenance says the run was resumed, by which binary and command.
    let resumes = &split.ckpt.provenance.resumed_by;
    assert_eq!(resumes.len(), 1, "{resumes:?}");
    assert!(
        resumes[0].starts_with(sparge_pipe::stages::PROGRAM_VERSION) && resumes[0].contains("--resume"),
        "{resumes:?}"
    );
    assert!(r.result.ckpt.provenance.resumed_by.is_empty());
    // The run environment: started when the first invocation did, wall time summed.
    let p = &split.ckpt.provenance;
    assert!(
        p.run_started_utc.as_deref().is_some_and(|d| d.ends_with('Z')),
        "{p:?}"
    );
    assert!(p.host.is_some() && p.threads.is_some_and(|t| t >= 1), "{p:?}");
    assert!(p.wall_time_s.is_some_and(|w| w > 0.0), "{p:?}");
    assert!(
        split.ckpt.provenance.program_version.contains("(commit "),
        "{}",
        split.ckpt.provenance.program_version
    );
}

/// `--threads 1` gives the same bits as `--threads 2`.
#[test]
fn one_and_two_threads_give_the_same_bits() {
    let r = reference();
    let out = r.dir.join("uninterrupted-1.h5");
    timed("uninterrupted, 1 thread", || {
        run_binary(&["--threads", "1", "sparge", s(&r.settled), "-o", s(&out)])
    });
    let one = read_sparge(&out);
    let p = &one.ckpt.state.particles;
    println!(
        "{} particles, {} contact pairs in the history at the end",
        p.len(),
        one.ckpt.contacts.pairs.len()
    );
    assert_same_bits("1 thread vs 2 threads", &r.result, &one);
}

/// A run made for a shorter time (`sparge.max_time_s` 60 % of the reference's),
/// paused, and resumed with `--set sparge.max_time_s` of the reference gives the
/// reference's bits, also with a thicker neighbour skin: the stop criteria and the
/// skin may change on resume, and only they (any
/// other key is refused, naming the ones allowed).
#[test]
fn a_resume_may_extend_the_run_time_and_nothing_else() {
    let r = reference();
    let steps = r.result.ckpt.state.step;
    let n = steps * 3 / 10 + 5;
    let out = r.dir.join("extended.h5");
    let short = "sparge.max_time_s=0.012";
    run_binary_paused(&[
        "--threads",
        "2",
        "sparge",
        s(&r.settled),
        "-o",
        s(&out),
        "--set",
        short,
        "--stop-at-step",
        &n.to_string(),
    ]);
    let periodic = sparge_pipe::stages::sparge::periodic_path(&out);
    let refused = binary()
        .args([
            "sparge",
            "--resume",
            s(&periodic),
            "-o",
            s(&out),
            "--set",
            "sparge.injection_interval_s=2e-5",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && stderr.contains("stop criteria") && stderr.contains("sparge.max_vented"),
        "{stderr}"
    );
    run_binary(&[
        "--threads",
        "2",
        "sparge",
        "--resume",
        s(&periodic),
        "-o",
        s(&out),
        "--set",
        "sparge.max_time_s=0.02",
        "--set",
        "numerics.skin_fraction=0.8",
    ]);
    let extended = read_sparge(&out);
    assert_same_bits(
        "run extended (and its skin changed) on resume vs uninterrupted",
        &r.result,
        &extended,
    );
    assert!(
        extended.ckpt.config_yaml.contains("skin_fraction: 0.8"),
        "the new skin is recorded"
    );
    assert!(
        extended.ckpt.provenance.resumed_by[0].contains("sparge.max_time_s=0.02"),
        "{:?}",
        extended.ckpt.provenance.resumed_by
    );
}

/// The neighbour lists' skin changes how often they are rebuilt, never the bits:
/// a touching pair is always listed, and the force sums run in slot order whatever
/// the apart candidates. A thinner skin (many more re-listings and rebuilds) and a
/// thicker one (many more candidates) give the reference's bits; a pair missed by
/// the lists would change them.
#[test]
fn the_neighbour_skin_changes_the_speed_and_not_the_bits() {
    let r = reference();
    for skin in ["0.15", "1.0"] {
        let out = r.dir.join(format!("skin-{skin}.h5"));
        let stdout = run_binary(&[
            "--threads",
            "2",
            "sparge",
            s(&r.settled),
            "-o",
            s(&out),
            "--set",
            &format!("numerics.skin_fraction={skin}"),
            "--report-timers",
        ]);
        println!("skin {skin}: {}", stdout.lines().last().unwrap_or(""));
        assert_same_bits(
            &format!("skin fraction {skin} vs 0.4"),
            &r.result,
            &read_sparge(&out),
        );
    }
}

/// Frictionless bubbles (μ = μ_r = 0 on every bubble contact, MODEL.md §5) take the
/// engine's normal-force-only path: 1 and 2 threads still give the same bits, no
/// bubble ever spins and no contact keeps a shear or rolling history.
#[test]
fn frictionless_bubbles_give_the_same_bits_for_1_and_2_threads_and_never_spin() {
    let r = reference();
    let mut sets = vec![];
    for kind in ["soil_bubble", "bubble_bubble", "bubble_wall"] {
        for coefficient in ["friction", "rolling_friction"] {
            sets.push("--set".to_string());
            sets.push(format!("contacts.{kind}.{coefficient}=0"));
        }
    }
    let run = |threads: &str| {
        let out = r.dir.join(format!("frictionless-{threads}.h5"));
        let mut args = vec![
            "--threads",
            threads,
            "sparge",
            s(&r.settled),
            "-o",
            s(&out),
            "--report-timers",
        ];
        args.extend(sets.iter().map(String::as_str));
        let stdout = timed(&format!("frictionless, --threads {threads}"), || {
            run_binary(&args)
        });
        (read_sparge(&out), stdout)
    };
    let (two, stdout) = run("2");
    assert!(
        stdout.contains("threads at work: up to 2"),
        "the 2-thread run must split its steps:\n{stdout}"
    );
    let (one, _) = run("1");
    assert_same_bits("frictionless, 1 thread vs 2 threads", &two, &one);
    assert_ne!(
        two.record.exits.len(),
        r.result.record.exits.len(),
        "frictionless bubbles vent differently from the default ones"
    );
    let p = &two.ckpt.state.particles;
    assert!(
        p.angular_velocity_rad_s.iter().all(|w| w.norm() == 0.0),
        "a frictionless bubble spins"
    );
    let c = &two.ckpt.contacts;
    assert!(!c.pairs.is_empty(), "the run ends with touching contacts");
    for h in c
        .pairs
        .iter()
        .map(|(_, h)| h)
        .chain(c.walls.iter().map(|(_, h)| h))
    {
        assert_eq!(
            h.shear_force_n.norm() + h.rolling_moment_n_m.norm(),
            0.0,
            "a frictionless history"
        );
    }
}

/// A finished run resumed with a later `sparge.max_time_s` is extended, with the bits
/// of the uninterrupted longer run (issue 12). The short run ends off its counter and
/// checkpoint intervals, so the counter row and the snapshot that finishing added are
/// left out on the way; a resume of a finished run that asks for nothing more is
/// refused. The extension, written into another directory, still names its sample
/// as its parent.
#[test]
fn a_finished_run_extended_gives_the_bits_of_one_longer_run() {
    let r = reference();
    let short = r.dir.join("finished-short.h5");
    let _ = std::fs::remove_file(&short);
    run_binary(&[
        "--threads",
        "2",
        "sparge",
        s(&r.settled),
        "-o",
        s(&short),
        "--set",
        "sparge.max_time_s=0.0113",
    ]);
    let first = read_sparge(&short);
    let (step, t) = (first.ckpt.state.step, first.ckpt.state.time_s);
    let c = determinism_config();
    assert!(
        step % c.sparge.counters_every_steps != 0 && first.record.counters.last().unwrap().0 == t,
        "the short run must end off its counter interval, with a final row"
    );
    let every = (c.sparge.checkpoint_interval_s / first.ckpt.state.dt_s).ceil() as u64;
    assert!(
        step % every != 0,
        "the short run must end off its checkpoint interval"
    );
    let out = r.dir.join("longer").join("finished-extended.h5");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let _ = std::fs::remove_file(&out);
    run_binary(&[
        "--threads",
        "2",
        "sparge",
        "--resume",
        s(&short),
        "-o",
        s(&out),
        "--set",
        "sparge.max_time_s=0.02",
    ]);
    let extended = read_sparge(&out);
    assert_same_bits("finished run extended vs uninterrupted", &r.result, &extended);
    let parent = extended.ckpt.provenance.parent_path.clone().unwrap();
    assert_eq!(
        out.parent().unwrap().join(&parent).canonicalize().unwrap(),
        r.settled.canonicalize().unwrap(),
        "the extension's parent ({parent}) is its sample"
    );
    let refused = binary()
        .args([
            "sparge",
            "--resume",
            s(&out),
            "-o",
            s(&r.dir.join("nothing-more.h5")),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && stderr.contains("to extend it"),
        "{stderr}"
    );
}
