//! Instability is reported, not written (issue 3, deliverable 6): a sparge run at a
//! time step far above the stable limit stops with a message naming the step, the
//! particle and the likely cause, writes no result, and leaves a last good periodic
//! checkpoint that reads back and holds no NaN or infinity anywhere.
//!
//! Reference: the stable limit of the explicit step, `dt < sqrt(m_c / k_n)`: for the
//! default bubble (R = 1 mm, 1.5 kg/m³) against a wall, k_n = π R E* = 314 N/m and
//! sqrt(m / k_n) = 4.47e-6 s. The test uses dt = 5e-5 s (11 × the limit) with
//! `unchecked: true`; bubbles injected touching one another or a grain then gain
//! speed without bound within a few steps. Tolerance: exact (messages, counts, every
//! float finite).

mod support;

use sparge_pipe::checkpoint::{self, Stage, Status};
use sparge_pipe::config::{Config, TimeStepConfig};
use sparge_pipe::stages::sparge::{periodic_path, sparge, SpargeEnd};
use support::h5::*;
use support::sparge::*;

const DT_S: f64 = 5e-5;

fn unstable_config(unchecked: bool) -> Config {
    let mut c = scene_config();
    c.numerics.time_step = TimeStepConfig::Fixed {
        dt_s: DT_S,
        unchecked,
    };
    // A checkpoint at every step, so the last good one is the step before the blow-up.
    c.sparge.checkpoint_interval_s = DT_S;
    c.sparge.max_time_s = 0.01;
    checked(c)
}

/// Step number and particle id named by an instability message.
fn parse_instability(message: &str) -> (u64, u64) {
    let after = |key: &str| -> u64 {
        let rest = &message[message
            .find(key)
            .unwrap_or_else(|| panic!("no {key:?} in: {message}"))
            + key.len()..];
        rest.split(|ch: char| !ch.is_ascii_digit())
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    (after("numerical instability at step "), after("particle "))
}

/// The run stops with the message (step, particle, kind, likely cause naming the
/// time step), no result file is written, and the periodic checkpoint left behind
/// is the last good state: a sparge periodic checkpoint of the step before, that
/// `checkpoint::read` and the sparge record reader accept, with every float of the
/// file finite (every dataset and attribute scanned with the hdf5 crate). Resumed,
/// it goes unstable again at the same step and particle (the blow-up is
/// deterministic, and the checkpoint really is where the run was).
#[test]
fn a_run_at_a_step_far_above_the_limit_stops_with_the_message_and_a_clean_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    // Settled at a stable step; only sparge gets the unstable one.
    let settled = make_settled(dir.path(), &scene_config());
    let out = dir.path().join("sparge.h5");
    let err = match sparge(&options(&settled, &out, Some(unstable_config(true)))) {
        Err(e) => format!("{e:#}"),
        Ok(SpargeEnd::Finished(r)) => panic!(
            "a run at 11 × the stable step finished: {}",
            sparge_pipe::stages::sparge::describe(&r)
        ),
        Ok(SpargeEnd::Paused { step, .. }) => panic!("paused at {step}"),
    };
    println!("{err}");
    let (step, particle) = parse_instability(&err);
    assert!(
        err.contains("likely cause") && err.contains("time step"),
        "the message names the likely cause: {err}"
    );
    assert!(
        err.contains(&format!("{DT_S:.3e}")),
        "the message gives the time step: {err}"
    );
    assert!(
        err.contains("(bubble)") || err.contains("(soil)"),
        "the message names the particle's kind: {err}"
    );
    let periodic = periodic_path(&out);
    assert!(
        err.contains(&periodic.display().to_string()),
        "the message names the last good checkpoint: {err}"
    );
    assert!(!out.exists(), "no result may be written for an unstable run");
    assert!(!out.with_extension("xdmf").exists(), "no XDMF sidecar either");

    let last_good = checkpoint::read(&periodic).expect("the last good checkpoint reads back");
    assert_eq!(
        (last_good.stage, last_good.status),
        (Stage::Sparge, Status::Periodic)
    );
    assert_eq!(
        last_good.state.step,
        step - 1,
        "the last good checkpoint is the step before the instability"
    );
    assert!(
        last_good.state.particles.id.contains(&particle) || step == 1,
        "the named particle was in the last good state"
    );
    let f = read_sparge(&periodic);
    assert!(f.record.injection.requested > 0);
    let (bad, scanned) = non_finite_floats(&periodic);
    assert!(
        bad.is_empty(),
        "non-finite values in {}: {bad:?}",
        periodic.display()
    );
    assert!(scanned > 1000, "the scan saw only {scanned} floats");
    let (bad, _) = non_finite_floats(&settled);
    assert!(bad.is_empty(), "non-finite values in the settled input: {bad:?}");
    println!("stopped at step {step} (particle {particle}); last good checkpoint at step {}: {scanned} floats, all finite", last_good.state.step);

    let mut resume = options(&periodic, &out, None);
    resume.resume = true;
    let again = format!(
        "{:#}",
        sparge(&resume).expect_err("the resumed run goes unstable again")
    );
    assert_eq!(parse_instability(&again), (step, particle), "resumed: {again}");
    assert!(!out.exists());
}

/// Without `unchecked`, the same time step is refused before anything runs, with
/// an error naming the key and the stable limit.
#[test]
fn the_same_step_is_refused_when_checked() {
    let dir = tempfile::tempdir().unwrap();
    let settled = make_settled(dir.path(), &scene_config());
    let out = dir.path().join("sparge.h5");
    let err = format!(
        "{:#}",
        sparge(&options(&settled, &out, Some(unstable_config(false)))).expect_err("refused")
    );
    println!("{err}");
    assert!(
        err.contains("numerics.time_step.dt_s") && err.contains("stable limit"),
        "{err}"
    );
    assert!(
        !out.exists() && !periodic_path(&out).exists(),
        "nothing is written"
    );
}

/// A bubble fired out of an injection overlap (the source's full rate forced with
/// overlaps up to 0.9 R, a step near the critical one) is named as such: the message
/// says how many steps before it was injected, into what overlap, and which two
/// settings bound its first displacement. Reference: released from an overlap δ a
/// bubble leaves at about δ·sqrt(k_n/m), so its displacement per step grows with the
/// step (docs/MODEL.md, "Time step"; BENCHMARKS.md "Numerical stability": 3 mm bubbles
/// into a crowded nozzle stop at half the critical step).
#[test]
fn a_bubble_fired_out_of_an_injection_overlap_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let settled = make_settled(dir.path(), &scene_config());
    let mut c = scene_config();
    for law in [
        &mut c.contacts.bubble_bubble,
        &mut c.contacts.soil_bubble,
        &mut c.contacts.bubble_wall,
    ] {
        law.friction = 0.0;
        law.rolling_friction = 0.0;
    }
    c.bubble.size = sparge_pipe::config::SizeDistribution::Monosize { radius_m: 3e-3 };
    c.sparge.max_injection_overlap_fraction = 0.9;
    c.sparge.injection_interval_s = 5e-6;
    c.numerics.time_step = TimeStepConfig::Auto { safety: 0.9 };
    let out = dir.path().join("sparge.h5");
    let err = match sparge(&options(&settled, &out, Some(checked(c)))) {
        Err(e) => format!("{e:#}"),
        Ok(_) => panic!("3 mm bubbles into a crowded nozzle at 0.9 of the critical step ran"),
    };
    println!("{err}");
    let (_, particle) = parse_instability(&err);
    assert!(
        err.contains(&format!("bubble {particle} was injected "))
            && err.contains("up to 0.9 of its radius (sparge.max_injection_overlap_fraction)")
            && err.contains("numerics.time_step.safety"),
        "the message names the injection overlap and the settings that bound it: {err}"
    );
    assert!(!out.exists(), "no result may be written for an unstable run");
}
