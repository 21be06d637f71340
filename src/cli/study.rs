//! `sparge-pipe study plan|run|status|collect STUDY.yaml`: a whole study from one
//! file (docs/STUDIES.md).

use sparge_pipe::stages::pipeline::StageRun;
use sparge_pipe::stages::Paused;
use sparge_pipe::study::{self, CaseEnd, CaseState, Study};
use std::path::PathBuf;

/// Arguments of `study`.
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    action: Action,
}

#[derive(Debug, clap::Subcommand)]
enum Action {
    /// List the cases (task index, directory, swept values) with their state.
    Plan(FileArg),
    /// Run every case, or one with --task; up-to-date stages are skipped, paused
    /// ones continued. Exits 75 when a case paused (run again to continue), 1 when
    /// one failed (the others still run).
    Run(RunStudyArgs),
    /// Count the cases by state (done, paused, running, failed, changed, missing).
    Status(FileArg),
    /// Write OUTPUT_DIR/collect/study.csv and the sweep figures.
    Collect(CollectArgs),
}

#[derive(Debug, clap::Args)]
struct CollectArgs {
    #[command(flatten)]
    file: FileArg,
    /// A collect directory of this study made elsewhere (its study.csv, and
    /// cost.csv where it exists): the cases not done here take their rows from it
    /// (repeatable; the first that has a case done wins).
    #[arg(long, value_name = "DIR")]
    merge: Vec<PathBuf>,
}

#[derive(Debug, clap::Args)]
struct FileArg {
    /// The study file.
    study: PathBuf,
    /// Set a key in every case, over the file's `set` (not an axis key), e.g.
    /// --set sparge.max_vented=10000 (repeatable; give the same to every command).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

impl FileArg {
    fn load(&self) -> anyhow::Result<Study> {
        Ok(study::load_study(&self.study, &self.sets)?)
    }
}

#[derive(Debug, clap::Args)]
struct RunStudyArgs {
    #[command(flatten)]
    file: FileArg,
    /// Run only the case with this task index (0-based; a job array's task id).
    #[arg(long)]
    task: Option<usize>,
    /// Pause after this many seconds of wall time (the running stage writes its
    /// periodic checkpoint; the exit status is then 75).
    #[arg(long, value_parser = super::values::wall_time_s)]
    wall_time_limit_s: Option<f64>,
}

/// Runs `study`.
pub fn run(args: StudyArgs) -> anyhow::Result<()> {
    match args.action {
        Action::Plan(a) => plan(&a.load()?),
        Action::Status(a) => status(&a.load()?),
        Action::Run(a) => {
            let deadline = a
                .wall_time_limit_s
                .map(|s| std::time::Instant::now() + std::time::Duration::from_secs_f64(s.max(0.0)));
            run_study(&a.file.load()?, a.task, deadline)
        }
        Action::Collect(a) => {
            let s = a.file.load()?;
            let c = study::collect::collect(&s, &a.merge)?;
            for line in &c.comparisons {
                eprintln!("{line}");
            }
            let merged = match c.merged {
                0 => String::new(),
                n => {
                    format!(" ({n} of them rows of the merged collects; the sweep_* figures show the others)")
                }
            };
            println!(
                "{} cases: {} with a settled sample, {} with an analysed sparge result{merged}; table {}, wall time per case {}",
                s.cases.len(),
                c.measured,
                c.analysed,
                c.table.display(),
                c.cost_table.display()
            );
            Ok(())
        }
    }
}

fn plan(s: &Study) -> anyhow::Result<()> {
    println!(
        "{} cases in {} (tasks 0..{})",
        s.cases.len(),
        s.output_dir.display(),
        s.cases.len().saturating_sub(1)
    );
    for c in &s.cases {
        let values: Vec<String> = c
            .assignments
            .iter()
            .map(|a| format!("{}={}", a.key, a.value_text))
            .collect();
        println!(
            "{:>4}  {:<8} {:<32} {}",
            c.index,
            study::case_state(s, c).as_str(),
            c.name,
            values.join(" ")
        );
    }
    Ok(())
}

fn status(s: &Study) -> anyhow::Result<()> {
    let states = [
        CaseState::Done,
        CaseState::Paused,
        CaseState::Running,
        CaseState::Failed,
        CaseState::Changed,
        CaseState::Missing,
    ];
    let per_case: Vec<CaseState> = s.cases.iter().map(|c| study::case_state(s, c)).collect();
    let counts: Vec<String> = states
        .iter()
        .map(|st| {
            format!(
                "{} {}",
                per_case.iter().filter(|&&x| x == *st).count(),
                st.as_str()
            )
        })
        .collect();
    println!("{} cases: {}", s.cases.len(), counts.join(", "));
    for (c, st) in s.cases.iter().zip(&per_case) {
        if *st != CaseState::Done {
            println!("{:>4}  {:<8} {}", c.index, st.as_str(), c.name);
        }
    }
    Ok(())
}

fn run_study(s: &Study, task: Option<usize>, deadline: Option<std::time::Instant>) -> anyhow::Result<()> {
    let cases: Vec<_> = match task {
        Some(t) => match s.cases.get(t) {
            Some(c) => vec![c],
            None => anyhow::bail!(
                "--task {t}: {} has {} cases (tasks 0..{})",
                s.path.display(),
                s.cases.len(),
                s.cases.len().saturating_sub(1)
            ),
        },
        None => s.cases.iter().collect(),
    };
    // From here on a signal (SIGTERM of a scheduler, Ctrl-C) pauses the running
    // stage, or the next one, and ends the study run after that case, instead of
    // ending the process at once between two stages.
    let _listening = sparge_pipe::stages::interrupt::listen();
    let (mut simulated, mut paused, mut busy) = (0, 0, 0);
    let mut failed: Vec<&str> = Vec::new();
    let (mut stopped, mut processed) = (false, 0);
    for case in &cases {
        processed += 1;
        let mut report = |r: &StageRun| match r {
            StageRun::Ran {
                stage,
                output,
                summary,
            } => println!("[{}] {stage:?}: {summary}\n  -> {}", case.name, output.display()),
            StageRun::UpToDate { stage, output } => {
                println!("[{}] {stage:?}: up to date, {}", case.name, output.display())
            }
            StageRun::Paused { stage, periodic } => {
                println!("[{}] {stage:?}: paused at {}", case.name, periodic.display())
            }
        };
        let end = match study::run_case(s, case, deadline, &mut report, &mut |n| {
            println!("[{}] {n}", case.name)
        }) {
            Ok(end) => end,
            Err(e) if cases.len() > 1 => {
                // The other cases still run; the case's FAILED file keeps the error.
                eprintln!("error: [{}] {e:#}", case.name);
                failed.push(case.name.as_str());
                continue;
            }
            Err(e) => return Err(e),
        };
        match end {
            CaseEnd::Done { simulated: true } => simulated += 1,
            CaseEnd::Done { simulated: false } => {}
            CaseEnd::Paused => {
                paused += 1;
                // A pause (signal, wall-time limit) ends the study run, not just this case.
                if sparge_pipe::stages::interrupt::stop_requested() || deadline.is_some() {
                    break;
                }
            }
            CaseEnd::Busy => busy += 1,
        }
        if sparge_pipe::stages::interrupt::stop_requested() {
            stopped = true;
            break;
        }
    }
    if !failed.is_empty() {
        anyhow::bail!(
            "{} of {} cases failed ({}); each case's FAILED file holds its error",
            failed.len(),
            cases.len(),
            failed.join(", ")
        );
    }
    if stopped && paused == 0 && processed < cases.len() {
        return Err(Paused(format!(
            "stopped by a signal after {processed} of {} cases; run `{}` again to continue",
            cases.len(),
            s.command("run")
        ))
        .into());
    }
    if paused > 0 {
        return Err(Paused(format!(
            "{paused} of {} cases paused; run `{}` again to continue",
            cases.len(),
            s.command("run")
        ))
        .into());
    }
    if simulated == 0 && busy == 0 {
        println!(
            "nothing to do: all {} cases are up to date (no simulation work done)",
            cases.len()
        );
    } else {
        println!(
            "{} cases: {simulated} simulated, {} up to date, {busy} run by another process",
            cases.len(),
            cases.len() - simulated - busy
        );
    }
    Ok(())
}
