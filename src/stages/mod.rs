//! Pipeline stages, each thin over the shared engine: `pack` (RSA placement),
//! `settle` (gravity settling to equilibrium), `sparge` (bubbles through the fixed
//! soil), `pipeline` (runs a whole pipeline file, skipping stages that are up to
//! date). The dynamic stages (settle, sparge) run in one loop, `driver`.
//!
//! Helpers shared by the stages live here: provenance of a child checkpoint, the
//! refusal to overwrite a result without `--force`, and (`interrupt`) pausing on a
//! signal.

pub mod driver;
pub mod fingerprint;
pub mod interrupt;
pub mod pack;
pub mod pipeline;
pub mod progress;
pub mod settle;
pub mod sparge;

use crate::checkpoint::{self, Checkpoint, Provenance};
use crate::config::Config;
use crate::engine::{self, TimeStepError};
use crate::particles::Particles;
use crate::scene::Scene;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What a dynamic stage (settle, sparge) reads and writes, and when it pauses.
#[derive(Clone, Debug)]
pub struct StageOptions {
    /// The input checkpoint, or with `resume` the stage's own periodic checkpoint.
    pub input: PathBuf,
    /// Continue the periodic checkpoint `input` with its own configuration.
    pub resume: bool,
    /// Configuration (default: the input's; on resume the checkpoint's own with
    /// at most its stop criteria changed, see [`resumed_config`]).
    pub config: Option<Config>,
    /// The result file.
    pub output: PathBuf,
    /// Overwrite an existing result.
    pub force: bool,
    /// Pause at this step with a periodic checkpoint (tests; splitting by hand).
    pub stop_at_step: Option<u64>,
    /// Pause after this much wall time with a periodic checkpoint (cluster jobs).
    pub wall_time_limit: Option<Duration>,
}

/// How a dynamic stage ended.
#[derive(Clone, Debug)]
pub enum StageEnd<R> {
    /// The result was written; the stage's report.
    Finished(R),
    /// Paused; continue with `--resume PERIODIC`.
    Paused {
        /// Step reached.
        step: u64,
        /// The periodic checkpoint written.
        periodic: PathBuf,
        /// The report so far (its output is the periodic checkpoint).
        report: R,
    },
}

/// Exit status of a command whose run paused with a periodic checkpoint
/// (`EX_TEMPFAIL` of sysexits.h): running it again continues. A finished run exits
/// 0, an error 1. Job scripts requeue on this status.
pub const EXIT_PAUSED: u8 = 75;

/// The error a command ends with when its run paused (the process then exits with
/// [`EXIT_PAUSED`]); the text says how to continue.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{0}")]
pub struct Paused(pub String);

/// The periodic checkpoint's naming is the checkpoint layer's; the stages name it too.
pub use crate::checkpoint::periodic_path;

/// The program version and command line recorded in provenance are the run
/// environment's; the stages record them.
pub use crate::run_env::{command_line, PROGRAM_VERSION};

/// The configuration a resumed stage continues with: the checkpoint's own, or
/// `given` when it differs from it only in the stop criteria (`sparge.max_time_s`,
/// `sparge.max_vented`, `settle.max_time_s`), which decide when a run ends and not
/// what it does before, and in the neighbour skin (`numerics.skin_fraction`), which
/// changes the speed and never the bits: a run so resumed continues bit for bit as
/// one started with the new settings.
pub fn resumed_config(stored: Config, given: Option<&Config>) -> anyhow::Result<Config> {
    let Some(given) = given else { return Ok(stored) };
    if with_resume_keys_of(given.clone(), &stored) != stored {
        bail!(
            "--resume continues with the checkpoint's own configuration; only its stop criteria and the \
             neighbour skin may change (--set sparge.max_time_s, sparge.max_vented, settle.max_time_s or \
             numerics.skin_fraction)"
        );
    }
    Ok(given.clone())
}

/// `config` with the keys a resumed run may change taken from `of`: the stop
/// criteria (`sparge.max_time_s`, `sparge.max_vented`, `settle.max_time_s`) and the
/// neighbour skin ([`resumed_config`]).
pub fn with_resume_keys_of(mut config: Config, of: &Config) -> Config {
    config.sparge.max_time_s = of.sparge.max_time_s;
    config.sparge.max_vented = of.sparge.max_vented;
    config.settle.max_time_s = of.settle.max_time_s;
    config.numerics.skin_fraction = of.numerics.skin_fraction;
    config
}

/// The configuration a stage runs with, decided once where the stage reads its
/// input `input` (named `source` in messages): on resume the checkpoint's own (with
/// at most the changes [`resumed_config`] allows), else the one given or, without
/// one, the input's; either way refused by [`check_models`] when its models cannot
/// go on from the input.
pub fn input_config(input: &Checkpoint, options: &StageOptions, source: &str) -> anyhow::Result<Config> {
    if options.resume {
        let stored = crate::config::load_str(&input.config_yaml, source, &[])?;
        check_models(input, source, options.config.as_ref().unwrap_or(&stored), true)?;
        resumed_config(stored, options.config.as_ref())
    } else {
        let config = match &options.config {
            Some(c) => c.clone(),
            None => crate::config::load_str(&input.config_yaml, source, &[])?,
        };
        check_models(input, source, &config, false)?;
        Ok(config)
    }
}

/// Refuses to go on from `input` with other models than made it: its contact
/// history has its contact model's layout, and a resumed run (`resuming`) must give
/// the bits of one uninterrupted run, so there the drag model must match too. A new
/// stage may change the contact model only when `input` holds no contact history.
pub fn check_models(input: &Checkpoint, source: &str, config: &Config, resuming: bool) -> anyhow::Result<()> {
    let (made, given) = (input.models, checkpoint::Models::of(config));
    let has_history = !input.contacts.pairs.is_empty() || !input.contacts.walls.is_empty();
    if made.contact != given.contact && (resuming || has_history) {
        bail!(
            "{source} was made with contacts.model = {}, but the configuration asks for {}: a run cannot \
             change its contact model (its contact history is that model's)",
            made.contact,
            given.contact
        );
    }
    if resuming && made.drag != given.drag {
        bail!(
            "{source} was made with water.drag = {}, but the configuration asks for {}: a resumed run \
             cannot change its drag model",
            made.drag,
            given.drag
        );
    }
    Ok(())
}

/// The provenance of a run resumed from `resumed_from` into `output`: its own, plus
/// this invocation (its line in `resumed_by`, its host and threads, its wall time
/// added to the stored one). The parent path, relative to the directory of the file
/// it was stored in, is made relative to `output`'s (an extension written elsewhere
/// still names its sample).
pub fn resumed_provenance(stored: &Provenance, resumed_from: &Path, output: &Path) -> Provenance {
    let mut provenance = stored.clone();
    provenance.parent_path = stored
        .parent_from(resumed_from)
        .map(|parent| relative_to_dir_of(output, &parent).display().to_string());
    provenance
        .resumed_by
        .push(format!("{PROGRAM_VERSION}: {}", command_line()));
    this_invocation(provenance)
}

/// The provenance of a new run of a first stage (no parent): this program, this
/// command line, started now.
pub fn new_run_provenance(seed: u64) -> Provenance {
    this_invocation(Provenance {
        program_version: PROGRAM_VERSION.to_string(),
        seed,
        command_line: command_line(),
        run_started_utc: Some(crate::run_env::utc_now()),
        ..Default::default()
    })
}

/// `p` with this invocation's host, thread count and start.
fn this_invocation(p: Provenance) -> Provenance {
    Provenance {
        host: Some(crate::run_env::host_name()),
        threads: Some(crate::run_env::threads()),
        invocation_started: Some(std::time::Instant::now()),
        ..p
    }
}

/// Warns when the parent recorded by the input checkpoint (read from `input_path`)
/// is there but no longer the file the input was made from: the input is still
/// valid, its provenance no longer is (issue 15). Resumed, the parent is the file
/// the run started from.
pub fn warn_if_parent_changed(input_path: &Path, input: &Checkpoint, resume: bool) {
    let Some(changed) = checkpoint::verify::parent_changed(input_path, &input.provenance) else {
        return;
    };
    let input = input_path.display();
    if resume {
        eprintln!("warning: {input}: its {changed}; the run continues from the state it holds");
    } else {
        eprintln!(
            "warning: {input}: its {changed}; the run goes on from {input} as it is \
             (`sparge-pipe inspect --verify` says what to rerun)"
        );
    }
}

/// Bytes a particle takes in a running settle or sparge (its state, contacts,
/// neighbour lists and per-thread shares): 589 B measured as the peak resident
/// size over the count of a settle of 1e6 grains, rounded up.
pub const RUN_BYTES_PER_PARTICLE: f64 = 600.0;
/// Bytes a sparge run records per injected bubble (its injection time and exit row).
const RECORD_BYTES_PER_BUBBLE: f64 = 48.0;

/// Refuses, before the engine is built, a settle of `particles` that would not fit
/// this machine's memory (the estimate is in the message).
pub fn check_settle_memory(particles: usize) -> anyhow::Result<()> {
    let n = particles as f64;
    crate::run_env::check_memory(
        &format!("settling {n:.4e} particles"),
        n * RUN_BYTES_PER_PARTICLE,
        "fewer or coarser grains (pack.amount, soil.size)",
    )
    .map_err(anyhow::Error::msg)
}

/// Refuses, before the engine is built, a sparge run whose soil (`soil`
/// particles) and bubbles would not fit this machine's memory. The bubbles at once
/// are at most the injections of the whole run (`sparge.max_time_s` over
/// `sparge.injection_interval_s`) and at most as many as fill the water of the box.
pub fn check_sparge_memory(config: &Config, soil: usize) -> anyhow::Result<()> {
    let s = &config.sparge;
    let injections = (s.max_time_s / s.injection_interval_s).ceil() + 1.0;
    let b = &config.r#box;
    let water_m3 = b.x_m * b.y_m * config.water.surface_z_m.unwrap_or(b.z_m).min(b.z_m);
    let fill = (water_m3 / config.bubble.size.mean_volume_m3()).ceil();
    let bubbles = injections.min(fill).max(0.0);
    let estimate = (soil as f64 + bubbles) * RUN_BYTES_PER_PARTICLE + injections * RECORD_BYTES_PER_BUBBLE;
    crate::run_env::check_memory(
        &format!(
            "sparging {:.4e} soil grains with up to {bubbles:.4e} bubbles at once (over {injections:.4e} injections)",
            soil as f64
        ),
        estimate,
        "a shorter sparge.max_time_s, a longer sparge.injection_interval_s, larger bubbles or a smaller box",
    )
    .map_err(anyhow::Error::msg)
}

/// Provenance of the checkpoint `output` made from `parent` (read from
/// `parent_path`). The parent path is recorded relative to the output's directory,
/// so a study folder can be moved whole.
pub fn child_provenance(
    seed: u64,
    output: &Path,
    parent_path: &Path,
    parent: &Checkpoint,
) -> anyhow::Result<Provenance> {
    Ok(Provenance {
        parent_path: Some(relative_to_dir_of(output, parent_path).display().to_string()),
        parent_sha256: Some(
            checkpoint::file_sha256(parent_path)
                .with_context(|| format!("checksumming {}", parent_path.display()))?,
        ),
        parent_stage: Some(parent.stage.to_string()),
        ..new_run_provenance(seed)
    })
}

/// The time step of `config`'s `numerics.time_step` for these particles in `scene`
/// ([`engine::choose_time_step_s`]); a fixed step above the stable limit is an
/// error naming its key.
pub fn time_step_s(config: &Config, particles: &Particles, scene: &Scene) -> anyhow::Result<f64> {
    time_step_of_s("numerics.time_step", &config.numerics.time_step, particles, scene)
}

/// The step `choice` (the configuration's key `key`) gives for these particles in
/// `scene`; a fixed step above the stable limit is an error naming `key.dt_s`.
pub fn time_step_of_s(
    key: &str,
    choice: &crate::config::TimeStepConfig,
    particles: &Particles,
    scene: &Scene,
) -> anyhow::Result<f64> {
    engine::choose_time_step_s(choice, particles, scene).map_err(|e| match e {
        TimeStepError::AboveCritical { .. } => {
            crate::config::key_error("configuration", None, &format!("{key}.dt_s"), e.to_string()).into()
        }
        TimeStepError::NothingMoves => e.into(),
    })
}

/// Writes the ParaView sidecar of a checkpoint just written. A periodic checkpoint's
/// sidecar is a convenience: a file removed meanwhile must not end the run (issue 15),
/// so its failure is a warning; a final one's is an error.
pub fn write_sidecar(path: &Path, status: checkpoint::Status) -> anyhow::Result<()> {
    match crate::xdmf::write_xdmf_sidecar(path) {
        Err(e) if status != checkpoint::Status::Final => {
            eprintln!("warning: {e:#}; the run goes on");
            Ok(())
        }
        other => other.map(|_| ()),
    }
}

/// Fails early, before any work, when `path` exists and `force` is not set, or is
/// a directory (with or without `force`).
pub fn refuse_overwrite(path: &Path, force: bool) -> anyhow::Result<()> {
    if path.is_dir() {
        bail!(
            "{} is a directory; give the output as a file name (e.g. {})",
            path.display(),
            path.join("result.h5").display()
        );
    }
    if path.exists() && !force {
        bail!("{} exists; pass --force to overwrite it", path.display());
    }
    Ok(())
}

/// Refuses what a dynamic stage must not replace without `--force`: its result, and
/// (starting afresh) the periodic checkpoint of a paused run, whose progress would be
/// lost: that one is continued with `--resume`; and an output that is the input
/// itself. Then takes the output's lock, held by the caller for the whole run
/// (`checkpoint::lock`): a second writer of the same output is refused.
pub fn refuse_overwrite_run(options: &StageOptions) -> anyhow::Result<checkpoint::lock::OutputLock> {
    crate::checkpoint::lock::refuse_output_is_input(&options.input, &options.output, options.resume)?;
    refuse_overwrite(&options.output, options.force)?;
    let periodic = periodic_path(&options.output);
    if !options.resume && !options.force && periodic.exists() {
        bail!(
            "{} holds a paused run of {}: continue it with --resume {}, or pass --force to start over \
             (the paused run is then lost)",
            periodic.display(),
            options.output.display(),
            periodic.display()
        );
    }
    create_parent_dir(&options.output)?;
    checkpoint::lock::OutputLock::acquire(&options.output)
}

/// Removes a periodic checkpoint superseded by the stage's result, with its
/// ParaView sidecar.
pub fn remove_periodic(periodic: &Path) -> anyhow::Result<()> {
    for file in [periodic.to_path_buf(), periodic.with_extension("xdmf")] {
        if file.exists() {
            std::fs::remove_file(&file).with_context(|| format!("removing {}", file.display()))?;
        }
    }
    Ok(())
}

/// Creates the parent directory of an output file.
pub fn create_parent_dir(path: &Path) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}

/// `target` as seen from the directory of `file` (absolute if no relative path exists).
pub fn relative_to_dir_of(file: &Path, target: &Path) -> std::path::PathBuf {
    // Absolute and with `..` taken lexically (a stored parent path joined to its
    // file's directory has them).
    let absolute = |p: &Path| {
        let mut out = std::path::PathBuf::new();
        for c in std::path::absolute(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .components()
        {
            match c {
                std::path::Component::ParentDir if out.parent().is_some() => {
                    out.pop();
                }
                std::path::Component::CurDir => {}
                c => out.push(c),
            }
        }
        out
    };
    let base = absolute(file);
    let base = base.parent().unwrap_or(Path::new("/"));
    let target = absolute(target);
    let (b, t): (Vec<_>, Vec<_>) = (base.components().collect(), target.components().collect());
    let common = b.iter().zip(&t).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return target;
    }
    let mut rel = std::path::PathBuf::new();
    for _ in common..b.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c);
    }
    rel
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parent_paths_are_recorded_relative_to_the_child() {
        assert_eq!(
            relative_to_dir_of(Path::new("/a/b/settle.h5"), Path::new("/a/b/pack.h5")),
            Path::new("pack.h5")
        );
        assert_eq!(
            relative_to_dir_of(Path::new("/a/c/sparge.h5"), Path::new("/a/b/settle.h5")),
            Path::new("../b/settle.h5")
        );
    }

    #[test]
    fn a_run_resumed_into_another_directory_still_names_its_parent() {
        let stored = Provenance {
            parent_path: Some("../phi045/settle.h5".into()),
            ..Default::default()
        };
        let (from, beside, elsewhere) = (
            Path::new("/a/run/sparge.periodic.h5"),
            Path::new("/a/run/sparge.h5"),
            Path::new("/a/run/to-1.2s/sparge.h5"),
        );
        let parent = |p: Provenance| p.parent_path.unwrap();
        assert_eq!(
            parent(resumed_provenance(&stored, from, beside)),
            "../phi045/settle.h5"
        );
        assert_eq!(
            parent(resumed_provenance(&stored, from, elsewhere)),
            "../../phi045/settle.h5"
        );
    }
}
