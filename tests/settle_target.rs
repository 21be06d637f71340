//! `settle.target_porosity`: a sample asked for by its measured bed porosity is
//! settled to it, within the tolerance (±0.005), by bisection on the preparation
//! friction; the target, the method's setting, the trial count and the measured
//! value are recorded; `run` finds the result up to date; a target outside the
//! documented reachable range is refused with the range in the message.
//!
//! The sample: 400 grains of 2.5 mm in a 6 × 6 cm box, soft contacts (E* = 5 MPa),
//! a few seconds per trial. On it, preparation friction scale s = 0 gives porosity
//! 0.379, s = 0.5 gives 0.454 and s = 1 (the table's friction) 0.527 (docs/STUDIES.md).

mod support;

use support::{binary::*, bits::*, pipeline::*};

const SAMPLE: &str = "\
seed: 7
box: {x_m: 0.06, y_m: 0.06, z_m: 0.2}
soil:
  size: {kind: monosize, radius_m: 2.5e-3}
contacts:
  soil_soil: {effective_modulus_pa: 5.0e6}
  soil_wall: {effective_modulus_pa: 5.0e6}
pack:
  amount: {count: 400}
  region: {z_max_m: 0.08}
numerics:
  time_step: {mode: auto, safety: 0.25}
settle:
  ratio_limit: 1.0e-4
  max_time_s: 1.5
  min_time_s: 0.05
  checkpoint_interval_s: 10
  sampling_margin_radii: 2.0
  target_porosity: {porosity: 0.44}
output: {dir: out, stages: [pack, settle]}
";

#[test]
fn a_target_porosity_is_reached_within_the_tolerance_and_recorded() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_config(dir, "target.yaml", SAMPLE);
    let run = sparge(dir, &["run", "--config", "target.yaml"]).expect_ok("run to a target porosity");
    let settled = read(&dir.join("out/settle.h5"));
    let porosity = measurement(&settled, "porosity");
    assert!(
        (porosity - 0.44).abs() <= 0.005,
        "measured {porosity}, target 0.44 ± 0.005"
    );
    assert_eq!(measurement(&settled, "target_porosity"), 0.44);
    assert_eq!(measurement(&settled, "target_tolerance"), 0.005);
    let s = measurement(&settled, "target_setting");
    assert!(s > 0.0 && s < 1.0, "preparation friction scale {s}");
    assert_eq!(measurement(&settled, "preparation_friction"), s * 0.4);
    assert!(measurement(&settled, "target_trials") >= 1.0);
    assert!(
        settled.config_yaml.contains("target_porosity"),
        "the requested configuration is the result's"
    );
    assert!(run.stdout.contains("target 0.44 reached"), "{}", run.stdout);
    let trials: Vec<_> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".trial"))
        .collect();
    assert!(
        trials.is_empty(),
        "trials are removed once one reached the target: {trials:?}"
    );
    let again = sparge(dir, &["run", "--config", "target.yaml"]).expect_ok("second run");
    assert!(again.stdout.contains("Settle: up to date"), "{}", again.stdout);
}

#[test]
fn a_target_outside_the_reachable_range_is_refused_with_the_range() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_config(
        dir,
        "target.yaml",
        &SAMPLE.replace("porosity: 0.44", "porosity: 0.30"),
    );
    let e = sparge(dir, &["run", "--config", "target.yaml"]).expect_failure("target 0.30");
    assert!(
        e.stderr.contains("target.yaml:19: settle.target_porosity.porosity = 0.3: must be in the reachable range [0.37, 0.5]"),
        "{}",
        e.stderr
    );
    write_config(
        dir,
        "both.yaml",
        &SAMPLE.replace(
            "  target_porosity:",
            "  preparation: {friction: 0.1}\n  target_porosity:",
        ),
    );
    let e = sparge(dir, &["run", "--config", "both.yaml"]).expect_failure("target and preparation");
    assert!(e.stderr.contains("drop settle.preparation"), "{}", e.stderr);
}
