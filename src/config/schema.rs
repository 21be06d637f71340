//! The configuration schema: every key a scene or pipeline file may hold.
//!
//! Owns the serde types, their defaults (the values of `MODEL.md`) and the doc of
//! every field (meaning, unit, default). Loading, `--set` overrides and validation
//! live in `load.rs` and `validate.rs`; the engine never sees these types raw, it is
//! handed the typed scene built by `crate::scene`.
//!
//! To add a key: add the field with `#[serde(default = ...)]` and a doc line here,
//! check its range in `validate.rs`, and use it where the scene is built.

use crate::physics::contact_law::ContactModel;
use crate::physics::fluid::DragModel;
use serde::{Deserialize, Serialize};

/// Schema version written into every checkpoint; bump on incompatible change.
pub const CONFIG_VERSION: u32 = 1;

/// A whole scene and pipeline description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Schema version of this file (currently 1).
    #[serde(default = "default_version")]
    pub version: u32,
    /// Seed of every random draw (packing, injection). Default 42.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Simulation box (MODEL.md §4).
    #[serde(default)]
    pub r#box: BoxConfig,
    /// Water properties and level (MODEL.md §3).
    #[serde(default)]
    pub water: WaterConfig,
    /// Gravitational acceleration magnitude, m/s², acting along -z. Default 9.81.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: f64,
    /// Soil grains.
    #[serde(default)]
    pub soil: SoilConfig,
    /// Air bubbles (MODEL.md §5).
    #[serde(default)]
    pub bubble: BubbleConfig,
    /// The nozzle box where bubbles are injected (MODEL.md §5).
    #[serde(default)]
    pub nozzle: NozzleConfig,
    /// Contact parameters by contact kind (MODEL.md §2).
    #[serde(default)]
    pub contacts: ContactTableConfig,
    /// Time stepping and neighbour search.
    #[serde(default)]
    pub numerics: NumericsConfig,
    /// The `pack` stage.
    #[serde(default)]
    pub pack: PackConfig,
    /// The `settle` stage.
    #[serde(default)]
    pub settle: SettleConfig,
    /// The `sparge` stage.
    #[serde(default)]
    pub sparge: SpargeConfig,
    /// Where results go and which stages `run` executes.
    #[serde(default)]
    pub output: OutputConfig,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            version: default_version(),
            seed: default_seed(),
            r#box: BoxConfig::default(),
            water: WaterConfig::default(),
            gravity_m_s2: default_gravity(),
            soil: SoilConfig::default(),
            bubble: BubbleConfig::default(),
            nozzle: NozzleConfig::default(),
            contacts: ContactTableConfig::default(),
            numerics: NumericsConfig::default(),
            pack: PackConfig::default(),
            settle: SettleConfig::default(),
            sparge: SpargeConfig::default(),
            output: OutputConfig::default(),
        }
    }
}

fn default_version() -> u32 {
    CONFIG_VERSION
}
fn default_seed() -> u64 {
    42
}
fn default_gravity() -> f64 {
    9.81
}

/// The box: x and y centred on the nozzle, z up from the floor. Walls on all
/// sides; soil sees the floor and the four side walls (infinite planes), the top
/// plane is the water surface where bubbles vent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoxConfig {
    /// Width along x, m. Default 0.6.
    pub x_m: f64,
    /// Depth along y, m. Default 0.12.
    pub y_m: f64,
    /// Height along z, m. Default 0.8.
    pub z_m: f64,
}
impl Default for BoxConfig {
    fn default() -> Self {
        BoxConfig {
            x_m: 0.6,
            y_m: 0.12,
            z_m: 0.8,
        }
    }
}

/// Water at rest (MODEL.md §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaterConfig {
    /// Height of the water surface above the floor, m. Default: the box top.
    pub surface_z_m: Option<f64>,
    /// Density, kg/m³. Default 1000.
    pub density_kg_m3: f64,
    /// Dynamic viscosity, Pa s. Default 1.3e-3 (water at about 10 °C; the source
    /// prints 1.3, see MODEL.md §3).
    pub viscosity_pa_s: f64,
    /// Drag law: `stokes` (6 π η R v on the immersed part, MODEL.md §3). Default stokes.
    pub drag: DragModel,
}
impl Default for WaterConfig {
    fn default() -> Self {
        WaterConfig {
            surface_z_m: None,
            density_kg_m3: 1000.0,
            viscosity_pa_s: 1.3e-3,
            drag: DragModel::Stokes,
        }
    }
}

/// A particle size distribution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum SizeDistribution {
    /// Every particle has the same radius.
    Monosize {
        /// Radius, m.
        radius_m: f64,
    },
    /// Radius uniformly distributed between two bounds.
    Uniform {
        /// Smallest radius, m.
        min_radius_m: f64,
        /// Largest radius, m.
        max_radius_m: f64,
    },
}

impl SizeDistribution {
    /// The largest radius the distribution can produce, m.
    pub fn max_radius_m(&self) -> f64 {
        match *self {
            SizeDistribution::Monosize { radius_m } => radius_m,
            SizeDistribution::Uniform { max_radius_m, .. } => max_radius_m,
        }
    }
    /// The smallest radius the distribution can produce, m.
    pub fn min_radius_m(&self) -> f64 {
        match *self {
            SizeDistribution::Monosize { radius_m } => radius_m,
            SizeDistribution::Uniform { min_radius_m, .. } => min_radius_m,
        }
    }
    /// Mean particle volume, m³ (exact for both variants).
    pub fn mean_volume_m3(&self) -> f64 {
        let four_thirds_pi = 4.0 / 3.0 * std::f64::consts::PI;
        match *self {
            SizeDistribution::Monosize { radius_m } => four_thirds_pi * radius_m.powi(3),
            SizeDistribution::Uniform {
                min_radius_m: a,
                max_radius_m: b,
            } => {
                if b == a {
                    four_thirds_pi * a.powi(3)
                } else {
                    // mean of r³ for r ~ U(a, b)
                    four_thirds_pi * (b.powi(4) - a.powi(4)) / (4.0 * (b - a))
                }
            }
        }
    }
}

/// Soil grains (MODEL.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SoilConfig {
    /// Grain density, kg/m³. Default 1650.
    pub density_kg_m3: f64,
    /// Grain sizes. Default monosize radius 8e-4 m.
    pub size: SizeDistribution,
}
impl Default for SoilConfig {
    fn default() -> Self {
        SoilConfig {
            density_kg_m3: 1650.0,
            size: SizeDistribution::Monosize { radius_m: 8e-4 },
        }
    }
}

/// Bubbles (MODEL.md §5). Used by `sparge`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BubbleConfig {
    /// Gas density, kg/m³. Default 1.5.
    pub density_kg_m3: f64,
    /// Bubble sizes. Default monosize radius 1e-3 m.
    pub size: SizeDistribution,
}
impl Default for BubbleConfig {
    fn default() -> Self {
        BubbleConfig {
            density_kg_m3: 1.5,
            size: SizeDistribution::Monosize { radius_m: 1e-3 },
        }
    }
}

/// Parameters of the rolling-resistance linear law for one contact kind (MODEL.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactParams {
    /// Effective modulus E*, Pa; k_n = π min(R1,R2)² E* / (R1 + R2).
    pub effective_modulus_pa: f64,
    /// Normal-to-shear stiffness ratio κ = k_n / k_s. Default 1.0.
    #[serde(default = "one")]
    pub stiffness_ratio: f64,
    /// Coulomb friction coefficient μ. Default 0.4.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Rolling resistance coefficient μ_r. Default 0.3.
    #[serde(default = "default_rolling")]
    pub rolling_friction: f64,
    /// Normal critical damping ratio β_n, in [0, 1). Default 0.1.
    #[serde(default = "default_damping")]
    pub normal_damping_ratio: f64,
    /// Shear critical damping ratio β_s, in [0, 1). Default 0.1.
    #[serde(default = "default_damping")]
    pub shear_damping_ratio: f64,
}
fn one() -> f64 {
    1.0
}
fn default_friction() -> f64 {
    0.4
}
fn default_rolling() -> f64 {
    0.3
}
fn default_damping() -> f64 {
    0.1
}

impl ContactParams {
    /// Parameters with the MODEL.md defaults and the given effective modulus.
    pub fn with_modulus(effective_modulus_pa: f64) -> Self {
        ContactParams {
            effective_modulus_pa,
            stiffness_ratio: one(),
            friction: default_friction(),
            rolling_friction: default_rolling(),
            normal_damping_ratio: default_damping(),
            shear_damping_ratio: default_damping(),
        }
    }
}

/// The contact parameter table, one entry per contact kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactTableConfig {
    /// Contact law of every kind: `rolling_resistance_linear` (MODEL.md §2), whose
    /// parameters are the ones below. Default rolling_resistance_linear.
    pub model: ContactModel,
    /// Soil–soil. Default E* = 50 MPa.
    pub soil_soil: ContactParams,
    /// Soil–wall. Default E* = 50 MPa.
    pub soil_wall: ContactParams,
    /// Soil–bubble. Default E* = 1e5 Pa.
    pub soil_bubble: ContactParams,
    /// Bubble–bubble. Default E* = 1e5 Pa.
    pub bubble_bubble: ContactParams,
    /// Bubble–wall. Default E* = 1e5 Pa.
    pub bubble_wall: ContactParams,
}
impl Default for ContactTableConfig {
    fn default() -> Self {
        ContactTableConfig {
            model: ContactModel::RollingResistanceLinear,
            soil_soil: ContactParams::with_modulus(5.0e7),
            soil_wall: ContactParams::with_modulus(5.0e7),
            soil_bubble: ContactParams::with_modulus(1.0e5),
            bubble_bubble: ContactParams::with_modulus(1.0e5),
            bubble_wall: ContactParams::with_modulus(1.0e5),
        }
    }
}

/// How the time step is chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "mode", rename_all = "snake_case")]
pub enum TimeStepConfig {
    /// dt = safety × min over the scene's contact kinds of the critical step
    /// max(sqrt(m_c / k_n), c_c / k_n), taken at the lightest particle and the
    /// stiffest contact; c_c / k_n (the overdamped bound) counts only for bubbles that
    /// do not spin (frictionless), whose Stokes drag always acts (docs/MODEL.md).
    Auto {
        /// Safety factor, in (0, 1]. Default 0.05: a collision then takes about 60
        /// steps and restitution is within 1 % for β = 0.1 (BENCHMARKS.md); at 0.2
        /// the error reaches 2.6 %.
        #[serde(default = "default_safety")]
        safety: f64,
    },
    /// A fixed time step; must not exceed the critical step max(sqrt(m_c / k_n), c_c / k_n).
    Fixed {
        /// Time step, s.
        dt_s: f64,
        /// Skip the stable-limit check (for stability studies: a run that goes
        /// unstable stops with a message). Default false.
        #[serde(default)]
        unchecked: bool,
    },
}
fn default_safety() -> f64 {
    0.05
}
impl Default for TimeStepConfig {
    fn default() -> Self {
        TimeStepConfig::Auto {
            safety: default_safety(),
        }
    }
}

/// Numerical settings shared by every dynamic stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NumericsConfig {
    /// Time step choice. Default auto with safety 0.05. The sparge stage takes
    /// `sparge.time_step` instead when that is set (same form; unset by default).
    pub time_step: TimeStepConfig,
    /// Narrowest Verlet skin, as a fraction of the smallest radius. Default 0.4. The
    /// lists widen it (up to 3×) while particles leave it within a few steps and
    /// narrow it back when they slow down. Changes the speed, never the results, so a
    /// resume may change it.
    pub skin_fraction: f64,
    /// Largest displacement in one step, as a fraction of the particle's radius,
    /// before the run is stopped as unstable. Default 0.5.
    pub max_step_displacement_fraction: f64,
}
impl Default for NumericsConfig {
    fn default() -> Self {
        NumericsConfig {
            time_step: TimeStepConfig::default(),
            skin_fraction: 0.4,
            max_step_displacement_fraction: 0.5,
        }
    }
}

/// An axis-aligned region, m. Missing bounds default to the box's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegionConfig {
    /// Lower x bound, m (box: -x_m/2).
    pub x_min_m: Option<f64>,
    /// Upper x bound, m (box: +x_m/2).
    pub x_max_m: Option<f64>,
    /// Lower y bound, m (box: -y_m/2).
    pub y_min_m: Option<f64>,
    /// Upper y bound, m (box: +y_m/2).
    pub y_max_m: Option<f64>,
    /// Lower z bound, m (box: 0).
    pub z_min_m: Option<f64>,
    /// Upper z bound, m (box: z_m). May exceed the box top: soil sees no top wall.
    pub z_max_m: Option<f64>,
}

/// How many grains `pack` places.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum PackAmount {
    /// An exact number of grains.
    Count(usize),
    /// The number of grains that fills the region at this porosity (PFC `ball
    /// distribute` semantics: count = (1 - porosity) × region volume / mean volume).
    Porosity(f64),
}

/// The `pack` stage: random sequential addition (MODEL.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PackConfig {
    /// Count or target porosity. Default count 2000.
    pub amount: PackAmount,
    /// Region the centres are drawn in (a grain lies wholly inside it). Default: the box.
    pub region: RegionConfig,
    /// Attempts per grain before giving up. Default 10000.
    pub max_attempts_per_particle: u64,
}
impl Default for PackConfig {
    fn default() -> Self {
        PackConfig {
            amount: PackAmount::Count(2000),
            region: RegionConfig::default(),
            max_attempts_per_particle: 10_000,
        }
    }
}

/// The `settle` stage (MODEL.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SettleConfig {
    /// Stop when the mechanical ratio (ratio-average) falls below this. Default 1e-5.
    pub ratio_limit: f64,
    /// Stop at this simulated time at the latest, s. Default 10.
    pub max_time_s: f64,
    /// Do not test the ratio before this simulated time, s. Default 0.05.
    pub min_time_s: f64,
    /// Cundall local damping coefficient in [0, 1). Default 0.7 (PFC's usual
    /// settling value); it removes kinetic energy, not static forces.
    pub local_damping: f64,
    /// Steps between evaluations of the mechanical ratio. Default 100.
    pub ratio_interval_steps: u64,
    /// Simulated time between periodic checkpoints, s. Default 0.5.
    pub checkpoint_interval_s: f64,
    /// Distance from the walls and below the bed surface excluded from the porosity
    /// sampling box, in units of the largest soil radius. Default 4.
    pub sampling_margin_radii: f64,
    /// Preparation friction: soil–soil and soil–wall friction used while the grains
    /// settle, to control the density (lower friction packs denser). When set, the
    /// sample first settles with it (to `preparation.ratio_limit`), then the
    /// contact table's values are restored and it settles to `ratio_limit`. Default: none (the table's values
    /// throughout; with MODEL.md's μ = 0.4, μ_r = 0.3 a bed settles near porosity 0.49).
    pub preparation: Option<PreparationFriction>,
    /// Settle to this measured bed porosity (in the sampling box) instead of taking
    /// what the table's friction gives, by the method it names (docs/STUDIES.md).
    /// Default: none. Excludes `preparation` (the method chooses it).
    pub target_porosity: Option<TargetPorosity>,
}

/// The smallest bed porosity a target may ask for: monosize spheres settled with
/// no friction at all pack near random close packing (0.36 in the bulk; 0.379
/// measured on the 400-grain test sample, docs/STUDIES.md).
pub const TARGET_POROSITY_MIN: f64 = 0.37;
/// The largest: the table's friction itself (MODEL.md's mu = 0.4, mu_r = 0.3: about
/// 0.49 on the porosity-study sample, 0.527 on the 400-grain test sample with its
/// walls close by), near random loose packing.
pub const TARGET_POROSITY_MAX: f64 = 0.50;

/// A target bed porosity and how to reach it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetPorosity {
    /// The measured porosity to reach, in [TARGET_POROSITY_MIN, TARGET_POROSITY_MAX]
    /// = [0.37, 0.50].
    pub porosity: f64,
    /// How it is reached. Default `preparation_friction`.
    #[serde(default)]
    pub method: TargetMethod,
    /// Accepted distance of the measured porosity from the target. Default 0.005.
    #[serde(default = "default_target_tolerance")]
    pub tolerance: f64,
    /// Settle runs (trials) at most. Default 10.
    #[serde(default = "default_target_trials")]
    pub max_trials: u32,
}

fn default_target_tolerance() -> f64 {
    0.005
}
fn default_target_trials() -> u32 {
    10
}

/// How a target porosity is reached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetMethod {
    /// Bisection on the preparation friction: the sample settles with the table's
    /// soil–soil friction and rolling friction scaled by s in [0, 1] (lower packs
    /// denser: s = 0 frictionless, s = 1 the table's), restored afterwards as with
    /// `settle.preparation`; s is bisected on the real sample until the measured
    /// porosity is within the tolerance.
    #[default]
    PreparationFriction,
}

/// Friction coefficients used while preparing (settling) a sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreparationFriction {
    /// Coulomb friction μ while settling.
    pub friction: f64,
    /// Rolling resistance μ_r while settling. Default 0.
    #[serde(default)]
    pub rolling_friction: f64,
    /// The preparation ends when the mechanical ratio falls below this; the
    /// table's friction then holds the grains where they are while the sample
    /// settles to `settle.ratio_limit`. Default 1e-3 (a low-friction bed creeps
    /// for seconds before reaching 1e-5, without getting denser).
    #[serde(default = "default_preparation_ratio")]
    pub ratio_limit: f64,
}

fn default_preparation_ratio() -> f64 {
    1e-3
}

impl PreparationFriction {
    /// Preparation with these coefficients and the default ratio limit.
    pub fn new(friction: f64, rolling_friction: f64) -> Self {
        PreparationFriction {
            friction,
            rolling_friction,
            ratio_limit: default_preparation_ratio(),
        }
    }
}
impl Default for SettleConfig {
    fn default() -> Self {
        SettleConfig {
            ratio_limit: 1e-5,
            max_time_s: 10.0,
            min_time_s: 0.05,
            local_damping: 0.7,
            ratio_interval_steps: 100,
            checkpoint_interval_s: 0.5,
            sampling_margin_radii: 4.0,
            preparation: None,
            target_porosity: None,
        }
    }
}

/// Outputs and the pipeline run by `run`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Output directory. Default `out`.
    pub dir: String,
    /// Stages `run` executes in order. Default [pack, settle].
    pub stages: Vec<StageName>,
}
impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            dir: "out".into(),
            stages: vec![StageName::Pack, StageName::Settle],
        }
    }
}

/// A pipeline stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StageName {
    /// Random sequential addition of the soil.
    Pack,
    /// Gravity settling to equilibrium.
    Settle,
    /// Bubble injection through the fixed soil.
    Sparge,
    /// Aeration angle, radius of influence, figures.
    Analyze,
}

/// The nozzle: a box on the floor where `sparge` injects the bubbles (MODEL.md §5).
/// Read by `sparge`, and by `pack` and `settle` when it is kept free of soil. Its
/// keys were once `sparge.nozzle_*`; those are still read (`config::renamed`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NozzleConfig {
    /// Edge lengths of the box (x, y, z), m. Default 0.01 each.
    pub size_m: [f64; 3],
    /// Centre in x and y, m; the bottom sits on the floor. Default (0, 0).
    pub center_xy_m: [f64; 2],
    /// How the nozzle meets the soil. Default `remove_soil`.
    pub mode: NozzleMode,
}

impl Default for NozzleConfig {
    fn default() -> Self {
        NozzleConfig {
            size_m: [0.01, 0.01, 0.01],
            center_xy_m: [0.0, 0.0],
            mode: NozzleMode::RemoveSoil,
        }
    }
}

/// How the nozzle box meets a settled bed that covers the floor (MODEL.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NozzleMode {
    /// Soil grains intersecting the nozzle box are removed when sparging starts
    /// (the settled file is left untouched; the count is reported).
    RemoveSoil,
    /// The soil is kept; bubbles are injected only where they meet no grain.
    FreeSpaceOnly,
    /// The nozzle box is kept free of soil from the start: `pack` places no grain
    /// in it and `settle` holds the bed off it with a solid box wall, so the bed
    /// settles around an empty cavity (the settled sample must be made so).
    KeptFree,
}

/// When a due bubble finds no room in the nozzle (MODEL.md §7: injection needs a
/// policy).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FullNozzle {
    /// It waits and is tried again every step (`injection_attempts` positions per
    /// step); due bubbles arriving while one waits are dropped. A shorter step tries
    /// more often, so the rate a crowded nozzle admits depends on the step.
    WaitOne,
    /// Each due bubble is tried once, with `injection_attempts` positions, in the step
    /// it comes due, and dropped if none fits: the same tries per second at any step
    /// (for comparing time steps, and for the overdamped reading's long step).
    Drop,
}

/// Whether the soil moves during `sparge`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SoilMotion {
    /// Not integrated; its pairs never searched (MODEL.md §5).
    Fixed,
    /// Integrated like the bubbles.
    Mobile,
}

/// The `sparge` stage (MODEL.md §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpargeConfig {
    /// Whether the soil is fixed (MODEL.md §5, default) or integrated like any
    /// particle (`mobile`: soil–soil pairs searched and computed; offered to measure
    /// what fixing saves, BENCHMARKS.md, and to look at bed disturbance).
    pub soil: SoilMotion,
    /// Time between two injections, s. Default 5.0e-6.
    pub injection_interval_s: f64,
    /// Initial upward velocity of a new bubble, m/s. Default 1.0.
    pub injection_velocity_m_s: f64,
    /// Largest overlap of a new bubble with any body, as a fraction of its radius;
    /// a crowded nozzle waits instead of ejecting bubbles (MODEL.md §7). Default 0.25.
    pub max_injection_overlap_fraction: f64,
    /// Random positions tried per due injection before it waits for room (or is
    /// dropped, see `full_nozzle`). Default 20.
    pub injection_attempts: u32,
    /// What a due bubble that finds no room does: `wait_one` (default) or `drop`.
    pub full_nozzle: FullNozzle,
    /// Cundall local damping of the bubbles, in [0, 1). Default 0 (none).
    pub local_damping: f64,
    /// Stop at this simulated time, s. Default 0.5.
    pub max_time_s: f64,
    /// Stop when this many bubbles have vented. Default: no limit.
    pub max_vented: Option<u64>,
    /// Track the trajectory of every k-th injected bubble. Default 10.
    pub trajectory_every_bubble: u64,
    /// Record tracked bubbles every m steps. Default 1000 (1.3 ms at the default
    /// bubbles' step, 2 mm of rise at the Stokes velocity): a run of the source's
    /// scale tracks thousands of bubbles for seconds, and every sample is kept in
    /// memory and in each checkpoint (50 steps made gigabytes).
    pub trajectory_every_steps: u64,
    /// Record the injected/vented/in-box counters every this many steps. Default 100.
    pub counters_every_steps: u64,
    /// Simulated time between checkpoints (each with a bubble snapshot), s. Default 0.05.
    pub checkpoint_interval_s: f64,
    /// The sparge stage's own time step, in place of `numerics.time_step` (which the
    /// pack and settle of the same pipeline keep, so one sample serves sparges of any
    /// step). Default: none, the step of `numerics.time_step`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_step: Option<TimeStepConfig>,
}

impl Default for SpargeConfig {
    fn default() -> Self {
        SpargeConfig {
            soil: SoilMotion::Fixed,
            injection_interval_s: 5.0e-6,
            injection_velocity_m_s: 1.0,
            max_injection_overlap_fraction: 0.25,
            injection_attempts: 20,
            full_nozzle: FullNozzle::WaitOne,
            local_damping: 0.0,
            max_time_s: 0.5,
            max_vented: None,
            trajectory_every_bubble: 10,
            trajectory_every_steps: 1000,
            counters_every_steps: 100,
            checkpoint_interval_s: 0.05,
            time_step: None,
        }
    }
}
