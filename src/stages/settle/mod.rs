//! The `settle` stage: gravity switched on, the grains settle in water until the
//! mechanical ratio falls below the limit (MODEL.md §4), then the sample is
//! measured (porosity, bed height, coordination).
//!
//! Owns the stop rule (the ratio limit, after a preparation phase), the
//! measurements of the result and resume; the loop, pauses and periodic
//! checkpoints are the driver's (`driver`). Resume is exact: a run split by
//! `--resume` ends in the same particle state, bit for bit, as one run.

pub mod target;

use super::driver::{self, DynamicStage, Flow, Limits, MadeWith};
use super::{child_provenance, refuse_overwrite_run, StageEnd, StageOptions};
use crate::checkpoint::settle_state::{self, SettlePhase as Phase, SettleProgress, PREPARATION_END_KEY};
use crate::checkpoint::{self, Stage, Status};
use crate::config::Config;
use crate::engine::{Engine, ForceBalance, PhaseTimers};
use crate::math::{Aabb, Vec3};
use crate::measure;
use crate::particles::ParticleKind;
use crate::scene::{kept_free_nozzle, ContactKind, Scene};
use anyhow::{bail, Context};
use indicatif::ProgressBar;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What to settle and where to write it: `input` is a `pack` checkpoint (or any
/// final checkpoint), or with `resume` a periodic `settle` checkpoint.
pub type SettleOptions = StageOptions;

/// How a settle run ended.
pub type SettleEnd = StageEnd<SettleReport>;

/// The outcome of a finished settle run.
#[derive(Clone, Debug)]
pub struct SettleReport {
    /// The result file.
    pub output: PathBuf,
    /// Whether the ratio limit was reached (else the maximum time was).
    pub converged: bool,
    /// Last measured mechanical ratio.
    pub ratio: f64,
    /// Steps taken in total.
    pub steps: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Measurements stored in the checkpoint.
    pub measurements: BTreeMap<String, f64>,
    /// Wall time of this invocation.
    pub wall_time: Duration,
    /// Time per phase of this invocation.
    pub timers: PhaseTimers,
    /// Moving particles.
    pub particles: usize,
    /// Steps of this invocation.
    pub steps_this_run: u64,
}

/// The settling scene of a phase: in preparation, soil–soil and soil–wall contacts
/// take the preparation friction; a nozzle kept free is a wall.
fn scene_for(config: &Config, phase: Phase, smallest_radius_m: f64) -> Scene {
    let mut scene = Scene::from_config(config, config.settle.local_damping, smallest_radius_m);
    scene.walls.extend(kept_free_nozzle(&config.nozzle));
    if let (Phase::Preparation, Some(prep)) = (phase, &config.settle.preparation) {
        for kind in [ContactKind::SoilSoil, ContactKind::SoilWall] {
            let m = &mut scene.contacts.materials[kind.index()];
            m.friction = prep.friction;
            m.rolling_friction = prep.rolling_friction;
        }
    }
    scene
}

/// The inner faces of the walls of the default box (for the sampling box).
fn box_interior(config: &Config) -> Aabb {
    let b = &config.r#box;
    Aabb {
        min_m: Vec3::new(-b.x_m / 2.0, -b.y_m / 2.0, 0.0),
        max_m: Vec3::new(b.x_m / 2.0, b.y_m / 2.0, b.z_m),
    }
}

/// Porosity, bed height, coordination number and the sampling box, by name.
pub fn measure_sample(engine: &Engine, config: &Config) -> BTreeMap<String, f64> {
    let p = &engine.state.particles;
    let interior = box_interior(config);
    let mut m = BTreeMap::new();
    let Some(bed) = measure::bed_height_m(p, &interior) else {
        return m;
    };
    m.insert("bed_height_m".into(), bed);
    let r_max = p.radius_m.iter().cloned().fold(0.0, f64::max);
    if let Some(s) = measure::sampling_box(&interior, bed, config.settle.sampling_margin_radii * r_max) {
        m.insert("porosity".into(), measure::porosity_in(p, &s));
        m.insert(
            "coordination_number".into(),
            measure::coordination_number(p, &engine.contact_counts(), &s),
        );
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            m.insert(format!("sampling_box_{axis}_min_m"), s.min_m.axis(k));
            m.insert(format!("sampling_box_{axis}_max_m"), s.max_m.axis(k));
        }
    }
    m
}

/// Runs `settle`.
pub fn settle(options: &SettleOptions) -> anyhow::Result<SettleEnd> {
    let _lock = refuse_overwrite_run(options)?;
    let mut input =
        checkpoint::read(&options.input).with_context(|| format!("reading {}", options.input.display()))?;
    super::warn_if_parent_changed(&options.input, &input, options.resume);
    super::check_settle_memory(input.state.particles.len())?;
    let source = options.input.display().to_string();
    if options.resume {
        if input.stage != Stage::Settle || input.status != Status::Periodic {
            bail!(
                "{source} is not a periodic settle checkpoint (stage {}), so it cannot be resumed",
                input.stage
            );
        }
    } else {
        checkpoint::validate::expect_stage(&input, &options.input, "settle", &["pack", "settle"])?;
    }
    let config = super::input_config(&input, options, &source)?;
    let (state, provenance) = if options.resume {
        (
            std::mem::take(&mut input.state),
            super::resumed_provenance(&input.provenance, &options.input, &options.output),
        )
    } else {
        // A target porosity: trials of this stage, each without one (`settle::target`).
        if config.settle.target_porosity.is_some() {
            return target::settle_to_target(options, &config);
        }
        let provenance = child_provenance(config.seed, &options.output, &options.input, &input)?;
        let mut state = std::mem::take(&mut input.state);
        state.step = 0;
        state.time_s = 0.0;
        (state, provenance)
    };
    // Taken, not copied: the input's particles would otherwise stay alive beside the
    // engine's for the whole run (about 100 bytes a particle; BENCHMARKS.md, memory).
    let history = std::mem::take(&mut input.contacts);
    if state.particles.count_of(ParticleKind::Soil) == 0 {
        bail!("{} holds no soil grains to settle", options.input.display());
    }
    let r_min = state.particles.radius_m.iter().cloned().fold(f64::MAX, f64::min);
    let progress = if options.resume {
        SettleProgress::from_measurements(&input.measurements)
            .map_err(|e| anyhow::anyhow!("{source}: {e}"))?
    } else {
        SettleProgress {
            phase: match config.settle.preparation {
                Some(_) => Phase::Preparation,
                None => Phase::Final,
            },
            preparation_end_s: None,
        }
    };
    let scene = scene_for(&config, progress.phase, r_min);
    let (mut engine, made_with) = driver::start(
        options,
        &config,
        scene,
        state,
        history,
        provenance,
        super::time_step_s,
    )?;

    let dt = engine.state.dt_s;
    let limits = Limits::new(config.settle.max_time_s, config.settle.checkpoint_interval_s, dt);
    let mut run = Settling {
        min_steps: (config.settle.min_time_s / dt).ceil() as u64,
        config,
        r_min,
        progress,
        balance: ForceBalance::default(),
        converged: false,
        result: BTreeMap::new(),
        made_with,
    };
    let driven = driver::drive(&mut run, &mut engine, options, limits)?;
    let report = SettleReport {
        output: driven.written.clone(),
        converged: run.converged,
        ratio: run.balance.ratio(),
        steps: engine.state.step,
        time_s: engine.state.time_s,
        dt_s: dt,
        measurements: run.result,
        wall_time: driven.wall_time,
        timers: engine.profile(),
        particles: engine.state.particles.moving_count(),
        steps_this_run: engine.state.step - driven.first_step,
    };
    Ok(match driven.paused_at {
        Some(step) => SettleEnd::Paused {
            step,
            periodic: driven.periodic,
            report,
        },
        None => SettleEnd::Finished(report),
    })
}

/// A settle run as the driver steps it: the phase, the stop rule and the
/// measurements of the result.
struct Settling {
    config: Config,
    r_min: f64,
    /// The phase, and when the preparation ended (what periodic checkpoints hold).
    progress: SettleProgress,
    /// No stop before this step.
    min_steps: u64,
    /// The last measured force balance.
    balance: ForceBalance,
    /// Whether the ratio limit was reached.
    converged: bool,
    /// The result's measurements (made by `finish`).
    result: BTreeMap<String, f64>,
    made_with: MadeWith,
}

impl DynamicStage for Settling {
    const NAME: &'static str = "settle";

    fn measure_balance(&self, step: u64) -> bool {
        step.is_multiple_of(self.config.settle.ratio_interval_steps)
    }

    fn after_step(&mut self, engine: &mut Engine, balance: Option<ForceBalance>, bar: &ProgressBar) -> Flow {
        let Some(b) = balance else { return Flow::Continue };
        self.balance = b;
        bar.set_message(format!("ratio {:.2e}", b.ratio()));
        let s = &self.config.settle;
        let limit = match (&s.preparation, self.progress.phase) {
            (Some(prep), Phase::Preparation) => prep.ratio_limit,
            _ => s.ratio_limit,
        };
        if engine.state.step >= self.min_steps && b.ratio() < limit {
            if self.progress.phase == Phase::Final {
                self.converged = true;
                return Flow::Stop;
            }
            // Prepared: restore the table's friction and settle again.
            self.progress = SettleProgress {
                phase: Phase::Final,
                preparation_end_s: Some(engine.state.time_s),
            };
            engine.set_scene(scene_for(&self.config, Phase::Final, self.r_min));
        }
        Flow::Continue
    }

    fn details(&self) -> String {
        format!("mechanical ratio {:.2e}", self.balance.ratio())
    }

    fn finish(&mut self, engine: &Engine) {
        let s = &self.config.settle;
        let mut m = measure_sample(engine, &self.config);
        m.insert("mechanical_ratio".into(), self.balance.ratio());
        m.insert(
            settle_state::CONVERGED_KEY.into(),
            settle_state::converged_code(self.converged),
        );
        m.insert("ratio_limit".into(), s.ratio_limit);
        if let Some(prep) = &s.preparation {
            m.insert("preparation_friction".into(), prep.friction);
            m.insert("preparation_rolling_friction".into(), prep.rolling_friction);
            if let Some(t) = self.progress.preparation_end_s {
                m.insert(PREPARATION_END_KEY.into(), t);
            }
        }
        self.result = m;
    }

    fn write(&mut self, engine: &mut Engine, path: &Path, status: Status, force: bool) -> anyhow::Result<()> {
        let measurements = match status {
            Status::Final => self.result.clone(),
            Status::Periodic => self.progress.to_measurements(),
        };
        self.made_with
            .with_checkpoint(
                (Stage::Settle, status),
                engine,
                None,
                measurements,
                |checkpoint| checkpoint::write(path, checkpoint, force),
            )
            .with_context(|| format!("writing {}", path.display()))?;
        super::write_sidecar(path, status)
    }
}

/// The one-paragraph summary of a finished settle run.
pub fn describe(r: &SettleReport) -> String {
    let m = |k: &str| r.measurements.get(k).copied();
    let prepared = match (m("preparation_friction"), m(PREPARATION_END_KEY)) {
        (Some(mu), Some(t)) => format!(" (prepared with friction {mu} until {t:.3} s)"),
        (Some(mu), None) => format!(" (still in the preparation phase, friction {mu})"),
        _ => String::new(),
    };
    let target = match (m(target::TARGET_KEY), m(target::SETTING_KEY), m("target_trials")) {
        (Some(t), Some(s), Some(n)) => format!(
            " (target {t} reached in {n} trials: preparation friction scale {s:.4}, \
             settle.target_porosity.method preparation_friction)"
        ),
        _ => String::new(),
    };
    let porosity = match m("porosity") {
        Some(p) => format!("measured porosity {p:.4}{target} (sampling box away from walls and surface)"),
        None => "porosity not measured: the bed is too shallow for the sampling margin".to_string(),
    };
    format!(
        "{} {} grains{prepared} in {} steps of {:.3e} s ({:.4} s simulated, {:.1} s wall): mechanical ratio \
         {:.2e} ({}); {porosity}; bed height {:.4} m; coordination number {:.2}. Result: {}",
        if r.converged { "settled" } else { "did NOT settle" },
        r.particles,
        r.steps,
        r.dt_s,
        r.time_s,
        r.wall_time.as_secs_f64(),
        r.ratio,
        if r.converged {
            "below the limit"
        } else {
            "maximum time reached first"
        },
        m("bed_height_m").unwrap_or(f64::NAN),
        m("coordination_number").unwrap_or(f64::NAN),
        r.output.display()
    )
}
