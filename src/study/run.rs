//! Running a study's cases and telling their state.
//!
//! Owns a case directory's files: `config.yaml` (the resolved configuration),
//! `sample` (a symbolic link to the shared sample it sparges), the outputs of its
//! own stages (`sparge.h5`, `analysis/`, made by `run`'s pipeline with its
//! skip-if-up-to-date and resume rules), `.lock` (held while a process runs the
//! case) and `FAILED` (the error of the last attempt, removed by a success).

use super::file::{Case, Study};
use super::sample::{ensure_sample, is_locked, is_sample_stage, sample_dir, try_lock, write_atomically};
use crate::config::{self, StageName};
use crate::stages::periodic_path;
use crate::stages::pipeline::{run_pipeline_from, stage_output, StageRun};
use anyhow::Context;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How one case's run ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CaseEnd {
    /// Every stage is done; `simulated` tells whether any pack, settle or sparge
    /// stage did work in this run (false: all were up to date).
    Done {
        /// Whether simulation work was done.
        simulated: bool,
    },
    /// A stage paused (signal or wall-time limit): run again to continue.
    Paused,
    /// Another process holds the case: skipped.
    Busy,
}

/// The state of a case on disk, for `study plan` and `study status`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaseState {
    /// Every stage's output exists, made from the case's current configuration.
    Done,
    /// A stage has a periodic checkpoint: `study run` continues it.
    Paused,
    /// Another process holds the case's lock.
    Running,
    /// The last attempt failed (`FAILED` holds its error).
    Failed,
    /// Outputs exist but the configuration changed since: `study run` redoes
    /// what the change touches.
    Changed,
    /// Not (completely) made yet.
    Missing,
}

impl CaseState {
    /// The word shown by `plan` and `status`.
    pub fn as_str(self) -> &'static str {
        match self {
            CaseState::Done => "done",
            CaseState::Paused => "paused",
            CaseState::Running => "running",
            CaseState::Failed => "failed",
            CaseState::Changed => "changed",
            CaseState::Missing => "missing",
        }
    }
}

fn is_simulation(run: &StageRun) -> bool {
    matches!(run, StageRun::Ran { stage, .. } if *stage != StageName::Analyze)
}

/// Runs one case: its shared sample (under the sample's lock), then its own
/// stages on it; a stage still running at `deadline` pauses. `report` hears every
/// stage; `note` every other event.
pub fn run_case(
    study: &Study,
    case: &Case,
    deadline: Option<Instant>,
    report: &mut dyn FnMut(&StageRun),
    note: &mut dyn FnMut(&str),
) -> anyhow::Result<CaseEnd> {
    let dir = study.case_dir(case);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let Some(_lock) = try_lock(&dir.join(".lock"))? else {
        note(&format!(
            "{}: another process is running this case; skipped",
            case.name
        ));
        return Ok(CaseEnd::Busy);
    };
    let failed = dir.join("FAILED");
    let result = run_locked(study, case, &dir, deadline, report, note);
    match &result {
        Err(e) => write_atomically(&failed, &format!("{e:#}\n"))?,
        Ok(_) if failed.exists() => std::fs::remove_file(&failed)?,
        Ok(_) => {}
    }
    result
}

fn run_locked(
    study: &Study,
    case: &Case,
    dir: &Path,
    deadline: Option<Instant>,
    report: &mut dyn FnMut(&StageRun),
    note: &mut dyn FnMut(&str),
) -> anyhow::Result<CaseEnd> {
    let yaml = config::to_yaml(&case.config);
    let config_path = dir.join("config.yaml");
    if std::fs::read_to_string(&config_path).ok().as_deref() != Some(yaml.as_str()) {
        write_atomically(&config_path, &yaml)?;
    }
    let stages = &case.config.output.stages;
    if stages.first().is_some_and(|&s| !is_sample_stage(s)) {
        anyhow::bail!(
            "{}: a study's output.stages start with pack (its cases make their samples), got {stages:?}",
            study.path.display()
        );
    }
    let mut simulated = false;
    let (sample, runs) = ensure_sample(&study.output_dir, &case.config, deadline, report, &mut |d| {
        note(&format!(
            "{}: waiting for sample {} (another process is making it)",
            case.name,
            d.display()
        ))
    })?;
    simulated |= runs.iter().any(is_simulation);
    if runs.iter().any(|r| matches!(r, StageRun::Paused { .. })) {
        return Ok(CaseEnd::Paused);
    }
    link_sample(dir, &sample)?;
    let mut own = case.config.clone();
    own.output.stages.retain(|&s| !is_sample_stage(s));
    if !own.output.stages.is_empty() {
        let last = case
            .config
            .output
            .stages
            .iter()
            .rev()
            .find(|&&s| is_sample_stage(s));
        let parent = last.map(|&s| stage_output(&sample, s));
        let runs = run_pipeline_from(&own, dir, parent.as_deref(), true, deadline, report)?;
        simulated |= runs.iter().any(is_simulation);
        if runs.iter().any(|r| matches!(r, StageRun::Paused { .. })) {
            return Ok(CaseEnd::Paused);
        }
    }
    Ok(CaseEnd::Done { simulated })
}

/// Points `DIR/sample` at the shared sample (relative, so a study moves whole).
fn link_sample(dir: &Path, sample: &Path) -> anyhow::Result<()> {
    let link = dir.join("sample");
    let target = crate::stages::relative_to_dir_of(&link, sample);
    if std::fs::read_link(&link).ok().as_deref() == Some(target.as_path()) {
        return Ok(());
    }
    if link.symlink_metadata().is_ok() {
        std::fs::remove_file(&link)?;
    }
    #[cfg(unix)]
    std::os::unix::fs::symlink(&target, &link).with_context(|| format!("linking {}", link.display()))?;
    #[cfg(not(unix))]
    std::fs::write(&link, target.display().to_string())?;
    Ok(())
}

/// The files a case's state is read from.
pub struct CaseFiles {
    /// The case directory.
    pub dir: PathBuf,
    /// The shared sample's directory.
    pub sample: PathBuf,
}

/// Where a case's files are.
pub fn case_files(study: &Study, case: &Case) -> CaseFiles {
    CaseFiles {
        dir: study.case_dir(case),
        sample: sample_dir(&study.output_dir, &case.config),
    }
}

/// The output of each stage of a case (sample stages in the sample directory).
pub fn stage_outputs(study: &Study, case: &Case) -> Vec<(StageName, PathBuf)> {
    let f = case_files(study, case);
    case.config
        .output
        .stages
        .iter()
        .map(|&s| {
            let dir = if is_sample_stage(s) { &f.sample } else { &f.dir };
            let out = stage_output(dir, s);
            (
                s,
                if s == StageName::Analyze {
                    out.join("summary.csv")
                } else {
                    out
                },
            )
        })
        .collect()
}

/// The state of a case, from its files (no checkpoint is read).
pub fn case_state(study: &Study, case: &Case) -> CaseState {
    let f = case_files(study, case);
    if is_locked(&f.dir.join(".lock")) {
        return CaseState::Running;
    }
    if f.dir.join("FAILED").exists() {
        return CaseState::Failed;
    }
    let outputs = stage_outputs(study, case);
    if outputs.iter().any(|(_, o)| periodic_path(o).exists()) {
        return CaseState::Paused;
    }
    if !outputs.iter().all(|(_, o)| o.exists()) {
        return CaseState::Missing;
    }
    let stored = std::fs::read_to_string(f.dir.join("config.yaml")).ok();
    if stored.as_deref() != Some(config::to_yaml(&case.config).as_str()) {
        return CaseState::Changed;
    }
    CaseState::Done
}
