//! The SLURM job scripts for real: a single-node SLURM on localhost
//! (`scripts/slurm/local-cluster`, which installs Debian's slurmctld, slurmd,
//! slurm-client and munge when they are missing), the demo study submitted by
//! `scripts/slurm/submit` as a job array of 4 tasks plus the dependent collect
//! job; every case's outputs and the collected table are checked, then the
//! daemons are stopped by their pid files. Skipped, with a notice, where SLURM
//! cannot be installed (not root, no apt-get or no network); `SPARGE_SKIP_SLURM=1`
//! skips it too.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts/slurm")
        .join(name)
}

/// Stops the local cluster when dropped (also when the test fails).
struct Cluster {
    dir: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(script("local-cluster"))
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
}

#[test]
fn a_study_runs_as_a_slurm_job_array_with_a_dependent_collect_job() {
    if std::env::var_os("SPARGE_SKIP_SLURM").is_some() {
        eprintln!("SPARGE_SKIP_SLURM set: the SLURM test is skipped");
        return;
    }
    let tmp = support::tempdir();
    let dir = tmp.path();
    let cluster_dir = dir.join("slurm");
    // A port of this process's own, so that another cluster on the machine does not answer.
    let port = (20_000 + std::process::id() % 20_000).to_string();
    let started = Command::new(script("local-cluster"))
        .arg("start")
        .arg(&cluster_dir)
        .env("LOCAL_SLURM_PORT", &port)
        .output()
        .expect("running local-cluster");
    let _cluster = Cluster {
        dir: cluster_dir.clone(),
    };
    if started.status.code() == Some(3) {
        eprintln!(
            "NOTICE: the SLURM test is skipped: {}",
            String::from_utf8_lossy(&started.stderr).trim()
        );
        return;
    }
    assert!(
        started.status.success(),
        "local-cluster start: {}\n{}",
        String::from_utf8_lossy(&started.stdout),
        String::from_utf8_lossy(&started.stderr)
    );
    let conf = cluster_dir.join("slurm.conf");
    std::fs::write(
        dir.join("study.yaml"),
        include_str!("../pipelines/demo-study.yaml"),
    )
    .unwrap();
    let submit = Command::new(script("submit"))
        .arg("study.yaml")
        .current_dir(dir)
        .env("SLURM_CONF", &conf)
        .env("SPARGE_PIPE", support::BIN)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .expect("submit");
    let said = String::from_utf8_lossy(&submit.stdout).to_string();
    assert!(
        submit.status.success() && said.contains("4 tasks in job array"),
        "submit: {said}\n{}",
        String::from_utf8_lossy(&submit.stderr)
    );

    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let queue = Command::new("squeue")
            .arg("-h")
            .env("SLURM_CONF", &conf)
            .output()
            .unwrap();
        let queue = String::from_utf8_lossy(&queue.stdout).to_string();
        if queue.trim().is_empty() {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "jobs still queued after 300 s:\n{queue}"
        );
        std::thread::sleep(Duration::from_millis(250));
    }

    let logs: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("slurm-"))
        .collect();
    let log = |suffix: &str| {
        let name = logs
            .iter()
            .find(|n| n.ends_with(suffix))
            .unwrap_or_else(|| panic!("no log *{suffix} in {logs:?}"));
        std::fs::read_to_string(dir.join(name)).unwrap()
    };
    for task in 0..4 {
        let out = log(&format!("_{task}.out"));
        assert!(out.contains("1 cases: 1 simulated"), "task {task}:\n{out}");
    }
    let collect = log("-collect.out");
    assert!(
        collect.contains("4 cases: 4 done, 0 paused, 0 running, 0 failed, 0 changed, 0 missing"),
        "{collect}"
    );
    let study = dir.join("out/demo-study");
    for case in [
        "nozzle0.01x0.01x0.01-seed1",
        "nozzle0.01x0.01x0.01-seed2",
        "nozzle0.02x0.01x0.01-seed1",
        "nozzle0.02x0.01x0.01-seed2",
    ] {
        for file in [
            "config.yaml",
            "sparge.h5",
            "analysis/summary.csv",
            "sample/settle.h5",
        ] {
            assert!(study.join(case).join(file).exists(), "{case}/{file} missing");
        }
    }
    let table = std::fs::read_to_string(study.join("collect/study.csv")).unwrap();
    assert_eq!(table.lines().count(), 5, "{table}");
    assert_eq!(
        table.lines().skip(1).filter(|l| l.contains(",done,")).count(),
        4,
        "{table}"
    );
}
