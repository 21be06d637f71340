//! Pack + settle of about 2,000 monosize spheres through `sparge-pipe run` reaches
//! mechanical equilibrium (ratio-average below 1e-5) and a random-packing porosity.
//!
//! Reference: monosize random sphere packings lie between random close packing
//! (porosity ≈ 0.36) and random loose packing (≈ 0.45) (MODEL.md §4); the issue's
//! acceptance band is 0.36–0.47. A settled monosize bed has a mean coordination
//! number above 4 (a rigid frictional packing needs at least 4; frictionless
//! isostatic ones have 6).
//!
//! The scene is chosen for run time, not fidelity: 2,000 grains of radius 2 cm in a
//! 0.6 × 0.6 m box (bed about 16 radii deep, sampling box about 480 grains), soft
//! contacts E* = 5 MPa (a tenth of MODEL.md's; the deepest overlaps stay near
//! 0.05 % of a radius, so the packing is in the rigid limit), time step 0.2 √(m/kₙ).
//! Every other value is MODEL.md's (density 1650, μ = 0.4, μ_r = 0.3 in the final
//! phase, local damping 0.7, water). The bed is prepared with μ = 0.1, μ_r = 0
//! (`settle.preparation`, the documented density control; without it the bed
//! settles near porosity 0.49). Measured on the development machine (2 cores,
//! load average about 8): converged at 3.34 s simulated (39,800 steps; preparation
//! ended at 3.18 s), ratio 6.8e-7, porosity 0.401, coordination 5.37, bed 0.325 m,
//! 33 s of wall time (an earlier engine build needed 78,000 steps and about 95 s).

mod support;

use sparge_pipe::checkpoint::Stage;
use support::{binary::*, bits::*, pipeline::*};

/// Radius of the grains, m.
const RADIUS_M: f64 = 0.02;
/// Box width in x and y, m.
const BOX_XY_M: f64 = 0.6;

/// `run` packs and settles 2,000 grains; the settle checkpoint records
/// `converged = 1`, `mechanical_ratio < 1e-5` (the limit, also recorded), a
/// porosity in [0.36, 0.47], a coordination number in (4, 12), a sampling box inside
/// the box, `sampling_margin_radii` (4) radii away from the walls and below the bed
/// surface, and every grain inside the box.
#[test]
fn pack_and_settle_2000_spheres_reach_equilibrium_and_random_packing_porosity() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    let scene = PipelineScene {
        radius_m: RADIUS_M,
        box_xy_m: BOX_XY_M,
        box_z_m: 0.8,
        count: 2000,
        pack_z_max_m: 0.65,
        max_time_s: 10.0,
        modulus_pa: Some(5.0e6),
        checkpoint_interval_s: 0.5,
    };
    let extra = "  ratio_limit: 1.0e-5\n  preparation: {friction: 0.1, rolling_friction: 0.0}\n";
    write_config(dir, "settle2000.yaml", &pipeline_yaml(&scene, extra));
    let started = std::time::Instant::now();
    let run = sparge(dir, &["run", "--config", "settle2000.yaml"]).expect_ok("run");
    eprintln!(
        "pack + settle of 2000 grains: {:.1} s wall\n{}",
        started.elapsed().as_secs_f64(),
        run.stdout
    );
    assert!(
        run.stdout.contains("Settle: settled 2000 grains"),
        "stdout: {}",
        run.stdout
    );
    assert!(run.stdout.contains("measured porosity"), "stdout: {}", run.stdout);

    let c = read(&dir.join("out/settle.h5"));
    let m = |k: &str| measurement(&c, k);
    assert_eq!(c.stage, Stage::Settle);
    assert_eq!(c.state.particles.len(), 2000);
    assert_eq!(m("converged"), 1.0, "{:?}", c.measurements);
    assert_eq!(m("ratio_limit"), 1.0e-5);
    assert!(m("mechanical_ratio") < 1.0e-5, "ratio {}", m("mechanical_ratio"));
    let porosity = m("porosity");
    assert!(
        (0.36..=0.47).contains(&porosity),
        "porosity {porosity} outside [0.36, 0.47]"
    );
    let z = m("coordination_number");
    assert!(z > 4.0 && z < 12.0, "coordination number {z}");

    let bed = m("bed_height_m");
    let margin = 4.0 * RADIUS_M;
    let half = BOX_XY_M / 2.0;
    let eps = 1e-12;
    for axis in ["x", "y"] {
        let (lo, hi) = (
            m(&format!("sampling_box_{axis}_min_m")),
            m(&format!("sampling_box_{axis}_max_m")),
        );
        assert!(
            lo >= -half + margin - eps && hi <= half - margin + eps && lo < hi,
            "sampling box {axis}: {lo}..{hi}"
        );
    }
    let (lo, hi) = (m("sampling_box_z_min_m"), m("sampling_box_z_max_m"));
    assert!(
        lo >= margin - eps && hi <= bed - margin + eps && lo < hi,
        "sampling box z: {lo}..{hi}, bed {bed}"
    );
    assert!(bed > 0.25 && bed < 0.45, "bed height {bed} m");

    let p = &c.state.particles;
    for k in 0..p.len() {
        let (x, r) = (p.position_m[k], p.radius_m[k]);
        assert!(
            x.x.abs() <= half - 0.99 * r && x.y.abs() <= half - 0.99 * r && x.z >= 0.99 * r,
            "grain {} at {x:?}",
            p.id[k]
        );
    }
}
