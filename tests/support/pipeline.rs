//! Pipeline configurations as YAML text, for the tests that run the binary: a small
//! pack-then-settle scene ([`PipelineScene`], [`pipeline_yaml`], [`small_config`])
//! written into a test's directory ([`write_config`]).

use std::path::{Path, PathBuf};

/// Writes `yaml` to `dir/name` and returns the path.
pub fn write_config(dir: &Path, name: &str, yaml: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, yaml).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
    path
}

/// A small pipeline configuration for quick tests: `count` monosize grains of
/// radius 5 mm packed by RSA into the lower `pack_z_max_m` of a 6 × 6 cm box (the
/// grains fall onto each other within a few hundredths of a second), settling
/// bounded by `max_time_s`, plus `settle_extra` YAML lines (indented two spaces)
/// under `settle:`.
pub fn small_config(count: usize, pack_z_max_m: f64, max_time_s: f64, settle_extra: &str) -> String {
    pipeline_yaml(
        &PipelineScene {
            count,
            pack_z_max_m,
            max_time_s,
            ..PipelineScene::default()
        },
        settle_extra,
    )
}

/// The knobs of [`pipeline_yaml`].
#[derive(Clone, Debug)]
pub struct PipelineScene {
    /// Grain radius, m.
    pub radius_m: f64,
    /// Box width in x and y, m.
    pub box_xy_m: f64,
    /// Box height, m.
    pub box_z_m: f64,
    /// Number of grains.
    pub count: usize,
    /// Top of the pack region, m.
    pub pack_z_max_m: f64,
    /// `settle.max_time_s`, s.
    pub max_time_s: f64,
    /// Soil–soil and soil–wall effective modulus, Pa (None: MODEL.md's 50 MPa).
    pub modulus_pa: Option<f64>,
    /// `settle.checkpoint_interval_s`, s.
    pub checkpoint_interval_s: f64,
}

impl Default for PipelineScene {
    fn default() -> Self {
        PipelineScene {
            radius_m: 0.005,
            box_xy_m: 0.06,
            box_z_m: 0.3,
            count: 100,
            pack_z_max_m: 0.06,
            max_time_s: 0.1,
            modulus_pa: None,
            checkpoint_interval_s: 0.01,
        }
    }
}

/// A pipeline configuration (pack then settle, output dir `out`, seed 7, automatic
/// time step with safety 0.2, no minimum settling time) for a [`PipelineScene`],
/// plus `settle_extra` YAML lines under `settle:`.
pub fn pipeline_yaml(s: &PipelineScene, settle_extra: &str) -> String {
    let contacts = match s.modulus_pa {
        Some(e) => format!("contacts:\n  soil_soil: {{effective_modulus_pa: {e:e}}}\n  soil_wall: {{effective_modulus_pa: {e:e}}}\n"),
        None => String::new(),
    };
    format!(
        "version: 1
seed: 7
box: {{x_m: {xy}, y_m: {xy}, z_m: {z}}}
soil:
  size: {{kind: monosize, radius_m: {r}}}
{contacts}pack:
  amount: {{count: {count}}}
  region: {{z_min_m: 0.0, z_max_m: {zmax}}}
numerics:
  time_step: {{mode: auto, safety: 0.2}}
settle:
  max_time_s: {t}
  min_time_s: 0.0
  checkpoint_interval_s: {ci}
{settle_extra}
output:
  dir: out
  stages: [pack, settle]
",
        xy = s.box_xy_m,
        z = s.box_z_m,
        r = s.radius_m,
        count = s.count,
        zmax = s.pack_z_max_m,
        t = s.max_time_s,
        ci = s.checkpoint_interval_s,
    )
}
