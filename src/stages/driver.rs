//! The loop of the dynamic stages (`settle`, `sparge`): one driver owns what they
//! share, a stage supplies what is its own.
//!
//! The driver owns the start of a run ([`start`]: the bed-in-box check, the time
//! step of a new run, the engine and what every checkpoint is made with), the step
//! limit, the progress bar and log, pausing (at a step,
//! after a wall-time limit, or on a signal) with a fresh periodic checkpoint, the
//! periodic checkpoints at the stage's interval, the instability message (naming
//! the last good checkpoint; nothing is written for a bad state), the final write
//! and the removal of the superseded periodic checkpoint.
//!
//! A stage implements [`DynamicStage`]: its step hooks (`before_step`,
//! `after_step`), its stop rule (`after_step` returning [`Flow::Stop`], and
//! `done`), what it records between checkpoints (`record`, `on_interval`,
//! `finish`) and how it writes a checkpoint with its own groups (`write`). One step
//! of the loop, in order: `before_step` → `Engine::step` → `after_step` → `record`
//! → progress → pause check → `on_interval` and a periodic checkpoint (every
//! `checkpoint_every` steps; on a pause, the checkpoint alone).
//! To add a dynamic stage, implement the trait and call [`start`] and [`drive`].

use super::{periodic_path, progress, remove_periodic, StageOptions};
use crate::checkpoint::{Checkpoint, CheckpointError, Models, Provenance, RngState, Stage, Status};
use crate::config::Config;
use crate::engine::{ContactState, Engine, ForceBalance, State};
use crate::particles::Particles;
use crate::scene::{Scene, Wall};
use anyhow::bail;
use indicatif::ProgressBar;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What a stage's `after_step` decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Take the next step.
    Continue,
    /// The stage's stop rule is met: finish now (no periodic checkpoint of this step).
    Stop,
}

/// The bounds of a run, from the stage's configuration and the time step.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// The run ends at this step (its maximum time), s.
    pub max_steps: u64,
    /// The maximum time, for the progress log, s.
    pub max_time_s: f64,
    /// Steps between periodic checkpoints (at least 1).
    pub checkpoint_every: u64,
}

impl Limits {
    /// The limits of a run of at most `max_time_s` with a periodic checkpoint every
    /// `checkpoint_interval_s`, at the step `dt_s`.
    pub fn new(max_time_s: f64, checkpoint_interval_s: f64, dt_s: f64) -> Self {
        Limits {
            max_steps: (max_time_s / dt_s).ceil() as u64,
            max_time_s,
            checkpoint_every: ((checkpoint_interval_s / dt_s).ceil() as u64).max(1),
        }
    }
}

/// A dynamic stage as the driver sees it.
pub trait DynamicStage {
    /// The stage's name, for the progress bar and log.
    const NAME: &'static str;

    /// Whether the step about to be taken (`step`, counted from 1) measures the
    /// force balance.
    fn measure_balance(&self, _step: u64) -> bool {
        false
    }

    /// Before each step (sparge injects the bubbles due).
    fn before_step(&mut self, _engine: &mut Engine) {}

    /// After each step, with its force balance when measured: the stop rule, and
    /// changes to the particles (sparge vents, settle changes phase).
    fn after_step(&mut self, engine: &mut Engine, balance: Option<ForceBalance>, bar: &ProgressBar) -> Flow;

    /// Whether the run is over before the next step, besides the step limit.
    fn done(&self) -> bool {
        false
    }

    /// What the stage records after a step (counted as output time).
    fn record(&mut self, _engine: &Engine, _bar: &ProgressBar) {}

    /// The details of a progress log line.
    fn details(&self) -> String;

    /// At every checkpoint interval, before the periodic checkpoint (not on a pause
    /// off the interval: a split run must record what an uninterrupted one does).
    fn on_interval(&mut self, _engine: &Engine) {}

    /// Writes a checkpoint of the current state to `path`, with the stage's own
    /// groups and its XDMF sidecar.
    fn write(&mut self, engine: &mut Engine, path: &Path, status: Status, force: bool) -> anyhow::Result<()>;

    /// Before the result is written: what the end of a run adds.
    fn finish(&mut self, _engine: &Engine) {}

    /// What the stage knows of why particle `particle_id` went unstable (a line for
    /// the instability message), if anything.
    fn instability_context(&self, _engine: &Engine, _particle_id: u64) -> Option<String> {
        None
    }
}

/// What every checkpoint of a run records besides its state: the configuration,
/// the walls and the provenance.
#[derive(Clone, Debug)]
pub struct MadeWith {
    /// The resolved configuration (`config::to_yaml`).
    pub config_yaml: String,
    /// Its models ([`Models::of`]).
    pub models: Models,
    /// The scene's walls.
    pub walls: Vec<Wall>,
    /// The run's provenance.
    pub provenance: Provenance,
}

impl MadeWith {
    /// Lends `engine`'s state and contact history to a checkpoint for `write`, and
    /// takes the state back after, whatever `write` returns: a checkpoint costs no
    /// copy of the particles (a transient 100 bytes a particle at every write).
    pub fn with_checkpoint<R>(
        &self,
        (stage, status): (Stage, Status),
        engine: &mut Engine,
        rng: Option<RngState>,
        measurements: BTreeMap<String, f64>,
        write: impl FnOnce(&Checkpoint) -> R,
    ) -> R {
        let contacts = engine.contact_state();
        let mut checkpoint = Checkpoint {
            stage,
            status,
            config_yaml: self.config_yaml.clone(),
            models: self.models,
            state: std::mem::take(&mut engine.state),
            contacts,
            walls: self.walls.clone(),
            rng,
            provenance: self.provenance.clone(),
            measurements,
        };
        let written = write(&checkpoint);
        engine.state = std::mem::take(&mut checkpoint.state);
        written
    }
}

/// What every dynamic stage does before its first step: refuse a bed that the
/// scene's box walls would cut, take the time step `time_step_s` chooses for a new
/// run (a resumed one keeps its own: the bits of one run), create the output's
/// directory, and note what every checkpoint of the run is made with.
#[allow(
    clippy::too_many_arguments,
    reason = "the pieces of a run the stage has gathered"
)]
pub fn start(
    options: &StageOptions,
    config: &Config,
    scene: Scene,
    mut state: State,
    history: ContactState,
    provenance: Provenance,
    time_step_s: impl FnOnce(&Config, &Particles, &Scene) -> anyhow::Result<f64>,
) -> anyhow::Result<(Engine, MadeWith)> {
    crate::checkpoint::validate::check_bed_in_box(
        &state.particles,
        &scene.walls,
        &config.r#box,
        &options.input.display().to_string(),
    )?;
    if !options.resume {
        state.dt_s = time_step_s(config, &state.particles, &scene)?;
    }
    let made_with = MadeWith {
        config_yaml: crate::config::to_yaml(config),
        models: Models::of(config),
        walls: scene.walls.clone(),
        provenance,
    };
    let engine = Engine::new(scene, state, history);
    super::create_parent_dir(&options.output)?;
    Ok((engine, made_with))
}

/// `stage.write`; a full disk before anything of this output was written leaves a
/// resumed run the checkpoint it resumed (elsewhere) as its last good one.
fn write<S: DynamicStage>(
    stage: &mut S,
    engine: &mut Engine,
    options: &StageOptions,
    path: &Path,
    status: Status,
    force: bool,
) -> anyhow::Result<()> {
    let mut result = stage.write(engine, path, status, force);
    if let Some(CheckpointError::NoSpace { last_good, .. }) = result
        .as_mut()
        .err()
        .and_then(|e| e.downcast_mut::<CheckpointError>())
    {
        let written = [&options.output, &periodic_path(&options.output)]
            .iter()
            .any(|p| p.is_file());
        if options.resume && !written {
            *last_good = options.input.display().to_string();
        }
    }
    result
}

/// How a driven run ended, with what the driver measured of it.
#[derive(Clone, Debug)]
pub struct Driven {
    /// `Some(step)` when the run paused at that step with a periodic checkpoint;
    /// `None` when it finished and the result was written.
    pub paused_at: Option<u64>,
    /// The file written last: the periodic checkpoint, or the result.
    pub written: PathBuf,
    /// The periodic checkpoint's path.
    pub periodic: PathBuf,
    /// The first step of this invocation.
    pub first_step: u64,
    /// Wall time of this invocation.
    pub wall_time: Duration,
    /// Time spent recording and writing checkpoints.
    pub output_time: Duration,
}

/// Runs `stage` on `engine` until its stop rule, the step limit or a pause.
pub fn drive<S: DynamicStage>(
    stage: &mut S,
    engine: &mut Engine,
    options: &StageOptions,
    limits: Limits,
) -> anyhow::Result<Driven> {
    let periodic = periodic_path(&options.output);
    let first_step = engine.state.step;
    let bar = progress::stage_bar(S::NAME, limits.max_steps, first_step, engine.state.dt_s);
    let started = Instant::now();
    let _listening = super::interrupt::listen();
    let mut log = progress::ProgressLog::new(first_step);
    let mut output_time = Duration::ZERO;
    let driven = |paused_at, written: &Path, output_time| Driven {
        paused_at,
        written: written.to_path_buf(),
        periodic: periodic.clone(),
        first_step,
        wall_time: started.elapsed(),
        output_time,
    };
    while engine.state.step < limits.max_steps && !stage.done() {
        stage.before_step(engine);
        let measure = stage.measure_balance(engine.state.step + 1);
        let balance = match engine.step(measure) {
            Ok(b) => b,
            Err(instability) => {
                bar.abandon();
                let last_good = if periodic.exists() {
                    &periodic
                } else {
                    &options.input
                };
                let context = stage
                    .instability_context(engine, instability.particle_id)
                    .map(|c| format!("\n{c}"))
                    .unwrap_or_default();
                bail!(
                    "{instability}{context}\nnothing was written for this state; the last good checkpoint is {}",
                    last_good.display()
                );
            }
        };
        if stage.after_step(engine, balance, &bar) == Flow::Stop {
            break;
        }
        let t_out = Instant::now();
        stage.record(engine, &bar);
        let step = engine.state.step;
        if step.is_multiple_of(256) {
            bar.set_position(step);
            log.tick(
                S::NAME,
                step,
                limits.max_steps,
                engine.state.time_s,
                limits.max_time_s,
                &stage.details(),
            );
        }
        let pause = options.stop_at_step == Some(step)
            || options
                .wall_time_limit
                .is_some_and(|limit| started.elapsed() >= limit)
            || super::interrupt::stop_requested();
        let on_interval = step.is_multiple_of(limits.checkpoint_every);
        if on_interval {
            stage.on_interval(engine);
        }
        if on_interval || pause {
            write(stage, engine, options, &periodic, Status::Periodic, true)?;
        }
        output_time += t_out.elapsed();
        if pause {
            bar.abandon();
            return Ok(driven(Some(step), &periodic, output_time));
        }
    }
    bar.finish_and_clear();
    let t_out = Instant::now();
    stage.finish(engine);
    write(
        stage,
        engine,
        options,
        &options.output,
        Status::Final,
        options.force,
    )?;
    remove_periodic(&periodic)?;
    output_time += t_out.elapsed();
    Ok(driven(None, &options.output, output_time))
}
