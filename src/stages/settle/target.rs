//! A settled sample asked for by its measured bed porosity
//! (`settle.target_porosity`, docs/STUDIES.md).
//!
//! Owns the trials: each is a whole settle run of the packed sample (`NAME.trialK.h5`
//! beside the result) with one setting of the method; the first whose porosity,
//! measured in the sampling box, is within the tolerance becomes the result, with
//! the target, the method's setting and the trial count added to its measurements
//! and the requested configuration (target included) as its own. Finished trials
//! are kept until then, and a paused one has its periodic checkpoint, so a rerun
//! continues the search where it stopped; the trials are deterministic, so it
//! finds the same ones.
//!
//! Methods: `preparation_friction`, bisection on s in [0, 1], the scale of the
//! table's soil friction used while preparing (lower packs denser). To add one: a
//! variant of `TargetMethod` in the schema and its trial configuration here.

use super::{settle, SettleEnd, SettleOptions, SettleReport};
use crate::checkpoint::{self, Status};
use crate::config::{self, Config, PreparationFriction, StageName, TargetMethod};
use crate::engine::PhaseTimers;
use crate::stages::{periodic_path, refuse_overwrite, remove_periodic, StageEnd, StageOptions};
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Measurement key of the target porosity.
pub const TARGET_KEY: &str = "target_porosity";
/// Measurement key of the method's setting that reached it (preparation_friction: s).
pub const SETTING_KEY: &str = "target_setting";

/// The file of trial `k` of a target settle writing `output`.
pub fn trial_path(output: &Path, k: u32) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    output.with_file_name(format!("{stem}.trial{k}.h5"))
}

/// The configuration of one trial: the method's setting `s` applied, no target.
fn trial_config(config: &Config, s: f64) -> Config {
    let mut trial = config.clone();
    trial.settle.target_porosity = None;
    let table = &config.contacts.soil_soil;
    trial.settle.preparation = Some(PreparationFriction::new(
        s * table.friction,
        s * table.rolling_friction,
    ));
    trial
}

/// Whether `path` is a finished trial of `trial` made from `input`.
fn finished_trial(
    path: &Path,
    trial: &Config,
    input: &Path,
) -> anyhow::Result<Option<checkpoint::Checkpoint>> {
    if !path.exists() {
        return Ok(None);
    }
    let c = checkpoint::read(path).with_context(|| format!("reading {}", path.display()))?;
    let stored = config::load_str(&c.config_yaml, &path.display().to_string(), &[])?;
    let same = c.status == Status::Final
        && crate::stages::fingerprint::fingerprint(&stored, StageName::Settle)
            == crate::stages::fingerprint::fingerprint(trial, StageName::Settle)
        && c.provenance.parent_sha256.as_deref() == Some(&checkpoint::file_sha256(input)?);
    Ok(same.then_some(c))
}

/// Whether the periodic checkpoint of a trial continues `trial`.
fn resumable_trial(periodic: &Path, trial: &Config) -> bool {
    periodic.exists()
        && checkpoint::read(periodic).is_ok_and(|c| {
            config::load_str(&c.config_yaml, "periodic", &[]).is_ok_and(|stored| {
                crate::stages::fingerprint::fingerprint(&stored, StageName::Settle)
                    == crate::stages::fingerprint::fingerprint(trial, StageName::Settle)
            })
        })
}

/// A report of a trial found finished on disk.
fn report_of(path: &Path, c: &checkpoint::Checkpoint) -> SettleReport {
    let m = &c.measurements;
    SettleReport {
        output: path.to_path_buf(),
        converged: crate::checkpoint::settle_state::converged(m),
        ratio: m.get("mechanical_ratio").copied().unwrap_or(f64::NAN),
        steps: c.state.step,
        time_s: c.state.time_s,
        dt_s: c.state.dt_s,
        measurements: m.clone(),
        wall_time: Duration::ZERO,
        timers: PhaseTimers::default(),
        particles: c.state.particles.moving_count(),
        steps_this_run: 0,
    }
}

/// Settles `options.input` to `config.settle.target_porosity` (which must be set).
pub fn settle_to_target(options: &SettleOptions, config: &Config) -> anyhow::Result<SettleEnd> {
    refuse_overwrite(&options.output, options.force)?;
    let Some(target) = config.settle.target_porosity.clone() else {
        bail!("settle_to_target needs settle.target_porosity")
    };
    let TargetMethod::PreparationFriction = target.method;
    let started = Instant::now();
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut tried: Vec<(f64, f64)> = Vec::new();
    for k in 0..target.max_trials {
        let s = 0.5 * (lo + hi);
        let trial = trial_config(config, s);
        let out = trial_path(&options.output, k);
        let report = match finished_trial(&out, &trial, &options.input)? {
            Some(c) => report_of(&out, &c),
            None => {
                let periodic = periodic_path(&out);
                let resume = resumable_trial(&periodic, &trial);
                let trial_options = StageOptions {
                    input: if resume { periodic } else { options.input.clone() },
                    resume,
                    config: Some(trial.clone()),
                    output: out.clone(),
                    force: true,
                    stop_at_step: options.stop_at_step,
                    wall_time_limit: options
                        .wall_time_limit
                        .map(|l| l.saturating_sub(started.elapsed())),
                };
                match settle(&trial_options)? {
                    StageEnd::Finished(report) => report,
                    paused @ StageEnd::Paused { .. } => return Ok(paused),
                }
            }
        };
        let Some(&porosity) = report.measurements.get("porosity") else {
            bail!(
                "settle.target_porosity: trial {k} measured no porosity (the bed is too shallow for \
                 settle.sampling_margin_radii); nothing to aim at"
            );
        };
        tried.push((s, porosity));
        if (porosity - target.porosity).abs() <= target.tolerance {
            return finish(options, config, &out, report, s, k + 1).map(StageEnd::Finished);
        }
        // Lower friction packs denser: too loose, lower s; too dense, raise it.
        if porosity > target.porosity {
            hi = s;
        } else {
            lo = s;
        }
    }
    let list: Vec<String> = tried.iter().map(|(s, p)| format!("s {s:.4}: {p:.4}")).collect();
    bail!(
        "settle.target_porosity = {}: not reached within ±{} in {} trials (preparation friction scale s: \
         measured porosity: {}); the trials are kept beside {} (raise max_trials or the tolerance)",
        target.porosity,
        target.tolerance,
        target.max_trials,
        list.join(", "),
        options.output.display()
    )
}

/// Makes the trial that reached the target the result and removes the others.
fn finish(
    options: &SettleOptions,
    config: &Config,
    trial: &Path,
    mut report: SettleReport,
    s: f64,
    trials: u32,
) -> anyhow::Result<SettleReport> {
    let target = config
        .settle
        .target_porosity
        .as_ref()
        .expect("checked by the caller");
    let mut c = checkpoint::read(trial).with_context(|| format!("reading {}", trial.display()))?;
    c.config_yaml = config::to_yaml(config);
    c.models = crate::checkpoint::Models::of(config);
    let extra = [
        (TARGET_KEY, target.porosity),
        ("target_tolerance", target.tolerance),
        (SETTING_KEY, s),
        ("target_trials", trials as f64),
    ];
    for (k, v) in extra {
        c.measurements.insert(k.to_string(), v);
    }
    checkpoint::write(&options.output, &c, options.force)
        .with_context(|| format!("writing {}", options.output.display()))?;
    crate::xdmf::write_xdmf_sidecar(&options.output)?;
    for k in 0..target.max_trials {
        let t = trial_path(&options.output, k);
        remove_periodic(&t)?;
        remove_periodic(&periodic_path(&t))?;
    }
    report.output = options.output.clone();
    report.measurements = c.measurements;
    Ok(report)
}
