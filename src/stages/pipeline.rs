//! `run`: a whole pipeline file, stage after stage, restartable.
//!
//! Owns the file names of a pipeline's outputs (`DIR/pack.h5`, `DIR/settle.h5`, …)
//! and the rule for skipping a stage: its output exists, was made from the same
//! configuration sections the stage depends on, and from the current parent file
//! (checksum). A stage whose output exists but differs is an error unless `--force`;
//! a settle or sparge interrupted after a periodic checkpoint is resumed, and a
//! finished sparge whose configuration now only runs it longer (a later
//! `sparge.max_time_s`, a larger `sparge.max_vented`) is extended: either gives the
//! bits of one run with the configuration now.

use super::fingerprint::fingerprint;
use super::pack::pack_to_file;
use super::{periodic_path, settle, sparge, StageEnd, StageOptions};
use crate::checkpoint::{self, Status};
use crate::config::{self, Config, StageName};
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `run` did with one stage.
#[derive(Clone, Debug)]
pub enum StageRun {
    /// The stage ran and wrote its output.
    Ran {
        /// Stage.
        stage: StageName,
        /// Output file.
        output: PathBuf,
        /// One-paragraph summary.
        summary: String,
    },
    /// The output was up to date.
    UpToDate {
        /// Stage.
        stage: StageName,
        /// Output file.
        output: PathBuf,
    },
    /// The stage paused (wall-time limit) and can be continued by running again.
    Paused {
        /// Stage.
        stage: StageName,
        /// Periodic checkpoint.
        periodic: PathBuf,
    },
}

/// Output file of a stage in a pipeline directory.
pub fn stage_output(dir: &Path, stage: StageName) -> PathBuf {
    dir.join(match stage {
        StageName::Pack => "pack.h5",
        StageName::Settle => "settle.h5",
        StageName::Sparge => "sparge.h5",
        StageName::Analyze => "analysis",
    })
}

/// Whether `output` is an up-to-date result of `stage` for `config` and `parent`.
fn up_to_date(
    output: &Path,
    stage: StageName,
    config: &Config,
    parent: Option<&Path>,
) -> anyhow::Result<bool> {
    if !output.exists() {
        return Ok(false);
    }
    let existing = checkpoint::read(output).with_context(|| format!("reading {}", output.display()))?;
    let stored = config::load_str(&existing.config_yaml, &output.display().to_string(), &[])?;
    if existing.status != Status::Final || fingerprint(&stored, stage) != fingerprint(config, stage) {
        return Ok(false);
    }
    match parent {
        None => Ok(true),
        Some(parent) => {
            Ok(existing.provenance.parent_sha256.as_deref() == Some(&checkpoint::file_sha256(parent)?))
        }
    }
}

/// Whether the run in the checkpoint at `path` can go on to `config`'s end with the
/// bits of one run made with `config`: made with this configuration, or with one
/// that differs only in the keys a resumed run may change
/// ([`super::with_resume_keys_of`]: stop criteria, skin) and short of `config`'s
/// stop (an earlier time; for sparge fewer vented).
fn continuable(path: &Path, config: &Config, stage: StageName) -> bool {
    path.exists() && checkpoint::read(path).is_ok_and(|c| goes_on_to(&c, config, stage))
}

/// [`continuable`] of a checkpoint read.
fn goes_on_to(c: &checkpoint::Checkpoint, config: &Config, stage: StageName) -> bool {
    config::load_str(&c.config_yaml, "checkpoint", &[]).is_ok_and(|stored| {
        if fingerprint(&stored, stage) == fingerprint(config, stage) {
            return true;
        }
        let vented = c.measurements.get("vented").copied().unwrap_or(0.0);
        let short_of_stop = match stage {
            StageName::Sparge => {
                c.state.time_s < config.sparge.max_time_s
                    && config.sparge.max_vented.is_none_or(|n| vented < n as f64)
            }
            _ => c.state.time_s < config.settle.max_time_s,
        };
        short_of_stop
            && fingerprint(&super::with_resume_keys_of(stored, config), stage) == fingerprint(config, stage)
    })
}

/// Whether `output` is a finished sparge result, from `parent` as it is now, that
/// `config` only runs longer.
fn extendable(output: &Path, config: &Config, parent: &Path) -> anyhow::Result<bool> {
    if !output.exists() {
        return Ok(false);
    }
    let existing = checkpoint::read(output).with_context(|| format!("reading {}", output.display()))?;
    Ok(existing.status == Status::Final
        && goes_on_to(&existing, config, StageName::Sparge)
        && existing.provenance.parent_sha256.as_deref() == Some(&checkpoint::file_sha256(parent)?))
}

/// Runs the stages of `config.output.stages` into `dir`, telling `report` about
/// each stage as soon as it is done.
pub fn run_pipeline(
    config: &Config,
    dir: &Path,
    force: bool,
    report: &mut dyn FnMut(&StageRun),
) -> anyhow::Result<Vec<StageRun>> {
    run_pipeline_from(config, dir, None, force, None, report)
}

/// Like [`run_pipeline`], with `input` as the parent of the first stage (a study
/// runs its cases' sparge stages on a shared settled sample made elsewhere), and a
/// dynamic stage still running at `deadline` paused with a periodic checkpoint.
pub fn run_pipeline_from(
    config: &Config,
    dir: &Path,
    input: Option<&Path>,
    force: bool,
    deadline: Option<Instant>,
    report: &mut dyn FnMut(&StageRun),
) -> anyhow::Result<Vec<StageRun>> {
    let mut runs = Reported {
        runs: Vec::new(),
        report,
    };
    let mut parent: Option<PathBuf> = input.map(Path::to_path_buf);
    for &stage in &config.output.stages {
        let output = stage_output(dir, stage);
        if stage == StageName::Analyze {
            // Cheap and derived only from its input: always made again.
            let Some(input) = parent.clone() else {
                bail!("analyze needs a sparge stage before it in output.stages")
            };
            let analysis =
                crate::analyze::analyze_file(&input, &output, &crate::analyze::AnalyzeOptions::default())?;
            let summary = crate::analyze::output::terminal_summary(&analysis);
            runs.push(StageRun::Ran {
                stage,
                output: output.clone(),
                summary,
            });
            continue;
        }
        if up_to_date(&output, stage, config, parent.as_deref())? {
            runs.push(StageRun::UpToDate {
                stage,
                output: output.clone(),
            });
            parent = Some(output);
            continue;
        }
        // Later stages are made again too: their parent changes.
        let redo = force || !output.exists();
        if !redo {
            bail!(
                "{} exists but was made from another configuration or parent; pass --force to make it again",
                output.display()
            );
        }
        match stage {
            StageName::Pack => {
                let outcome = pack_to_file(config, &output, true)?;
                let summary = format!(
                    "packed {} grains by random sequential addition (region solid fraction {:.3})",
                    outcome.particles.len(),
                    outcome.solid_fraction
                );
                runs.push(StageRun::Ran {
                    stage,
                    output: output.clone(),
                    summary,
                });
            }
            StageName::Settle | StageName::Sparge => {
                let Some(input) = parent.clone() else {
                    bail!("{stage:?} needs the stage that makes its input before it in output.stages")
                };
                let periodic = periodic_path(&output);
                let mut resume = continuable(&periodic, config, stage);
                if !resume && stage == StageName::Sparge && extendable(&output, config, &input)? {
                    // The finished run goes on as a paused one (a stage never
                    // replaces what it reads), so an interruption leaves it resumable.
                    std::fs::rename(&output, &periodic)
                        .with_context(|| format!("moving {} to {}", output.display(), periodic.display()))?;
                    let sidecar = output.with_extension("xdmf");
                    if sidecar.exists() {
                        std::fs::remove_file(&sidecar)
                            .with_context(|| format!("removing {}", sidecar.display()))?;
                    }
                    resume = true;
                }
                let options = StageOptions {
                    input: if resume { periodic.clone() } else { input },
                    resume,
                    config: Some(config.clone()),
                    output: output.clone(),
                    force: true,
                    stop_at_step: None,
                    wall_time_limit: deadline.map(|d| d.saturating_duration_since(Instant::now())),
                };
                let end = if stage == StageName::Settle {
                    summarise(settle::settle(&options)?, settle::describe)
                } else {
                    summarise(sparge::sparge(&options)?, sparge::describe)
                };
                match end {
                    StageEnd::Finished(summary) => runs.push(StageRun::Ran {
                        stage,
                        output: output.clone(),
                        summary,
                    }),
                    StageEnd::Paused { periodic, .. } => {
                        runs.push(StageRun::Paused { stage, periodic });
                        return Ok(runs.runs);
                    }
                }
            }
            StageName::Analyze => unreachable!("handled above"),
        }
        parent = Some(output);
    }
    Ok(runs.runs)
}

/// A stage's end with its report turned into the one-paragraph summary.
fn summarise<R>(end: StageEnd<R>, describe: fn(&R) -> String) -> StageEnd<String> {
    match end {
        StageEnd::Finished(report) => StageEnd::Finished(describe(&report)),
        StageEnd::Paused {
            step,
            periodic,
            report,
        } => StageEnd::Paused {
            step,
            periodic,
            report: describe(&report),
        },
    }
}

/// The stage runs so far, each reported when pushed.
struct Reported<'a> {
    runs: Vec<StageRun>,
    report: &'a mut dyn FnMut(&StageRun),
}

impl Reported<'_> {
    fn push(&mut self, run: StageRun) {
        (self.report)(&run);
        self.runs.push(run);
    }
}
