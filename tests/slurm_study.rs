//! The SLURM job scripts for real: a single-node SLURM on localhost
//! (`scripts/slurm/local-cluster`, which installs Debian's slurmctld, slurmd,
//! slurm-client and munge when they are missing), the demo study submitted by
//! `scripts/slurm/submit` as a job array of 4 tasks plus the dependent collect
//! job. Task 0 gets SIGTERM while it sparges (as `--signal` sends it before the
//! time limit): it pauses, exits 75 and is requeued, and its second run finishes
//! the case. Every case's outputs and the collected table are checked, then the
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

/// The pid of the batch shell of array task `task`: the parent of the sparge-pipe
/// process running `study run ... --task TASK` in `dir`.
fn batch_shell_of_task(dir: &Path, task: &str) -> Option<u32> {
    for entry in std::fs::read_dir("/proc").ok()?.filter_map(|e| e.ok()) {
        if entry.file_name().to_string_lossy().parse::<u32>().is_err() {
            continue;
        }
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let args: Vec<String> = cmdline
            .split(|&b| b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        let ours = args.first().is_some_and(|a| a == support::binary::BIN)
            && args.windows(2).any(|w| w[0] == "--task" && w[1] == task)
            && std::fs::read_link(entry.path().join("cwd")).ok().as_deref() == Some(dir);
        if ours {
            let stat = std::fs::read_to_string(entry.path().join("stat")).ok()?;
            // pid (comm) state ppid ...: the comm may hold spaces, so split after ')'.
            let ppid = stat.rsplit_once(')')?.1.split_whitespace().nth(1)?.parse().ok()?;
            return Some(ppid);
        }
    }
    None
}

#[test]
fn a_study_runs_as_a_slurm_job_array_with_a_dependent_collect_job() {
    if std::env::var_os("SPARGE_SKIP_SLURM").is_some() {
        eprintln!("SPARGE_SKIP_SLURM set: the SLURM test is skipped");
        return;
    }
    let tmp = support::binary::tempdir();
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
    // Sparged for 0.02 s (about a second per case), so that task 0 is still
    // sparging when its signal comes; set by `submit --set`, which must reach the
    // tasks and the collect job alike (else collect finds the cases changed).
    let study = include_str!("../pipelines/demo-study.yaml");
    assert!(study.contains("max_time_s: 0.01\n    checkpoint_interval_s: 0.005"));
    std::fs::write(dir.join("study.yaml"), study).unwrap();
    let submit = Command::new(script("submit"))
        .args(["study.yaml", "--set", "sparge.max_time_s=0.02"])
        .current_dir(dir)
        .env("SLURM_CONF", &conf)
        .env("SPARGE_PIPE", support::binary::BIN)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .expect("submit");
    let said = String::from_utf8_lossy(&submit.stdout).to_string();
    assert!(
        submit.status.success() && said.contains("4 tasks in job array"),
        "submit: {said}\n{}",
        String::from_utf8_lossy(&submit.stderr)
    );

    let array = said
        .split("job array ")
        .nth(1)
        .and_then(|r| r.split(';').next())
        .expect("the array's job id")
        .to_string();
    let slurm = |args: &[&str]| {
        Command::new(args[0])
            .args(&args[1..])
            .env("SLURM_CONF", &conf)
            .output()
            .unwrap()
    };

    // Task 0 (case nozzle0.01x0.01x0.01-seed1) is signalled once it sparges.
    let periodic = dir.join("out/demo-study/nozzle0.01x0.01x0.01-seed1/sparge.periodic.h5");
    let deadline = Instant::now() + Duration::from_secs(120);
    while !periodic.exists() {
        assert!(
            Instant::now() < deadline,
            "task 0 did not start sparging in 120 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let task0 = format!("{array}_0");
    let task0_log = dir.join(format!("slurm-{task0}.out"));
    let read_log = || std::fs::read_to_string(&task0_log).unwrap_or_default();
    // The signal SLURM's `--signal=B:TERM@300` sends: SIGTERM to the task's batch
    // shell, the parent of its sparge-pipe (`scancel --signal=TERM --batch` does the
    // same but may wait a minute and more before it is let through).
    let shell = batch_shell_of_task(dir, "0").expect("task 0's sparge-pipe process");
    let kill = Command::new("kill")
        .args(["-TERM", &shell.to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let deadline = Instant::now() + Duration::from_secs(60);
    while !read_log().contains("stop requested") {
        assert!(
            Instant::now() < deadline,
            "task 0 did not hear its signal:\n{}",
            read_log()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // SLURM holds a requeued job back for a while (BeginTime): let it start now.
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let log = read_log();
        if log.contains("requeueing") {
            let queue = slurm(&["squeue", "-h", "-j", &task0, "-o", "%r"]);
            if String::from_utf8_lossy(&queue.stdout).contains("BeginTime")
                && slurm(&["scontrol", "update", &format!("JobId={task0}"), "StartTime=now"])
                    .status
                    .success()
            {
                break;
            }
        }
        assert!(
            Instant::now() < deadline,
            "task 0 was not requeued within 120 s of its signal:\n{log}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }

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
    let first = log("_0.out");
    assert!(
        first.contains("stop requested")
            && first.contains("paused (status 75): requeueing")
            && !first.contains("Sparge: up to date")
            && first.matches("Settle: up to date").count() == 1,
        "task 0 paused on its signal, was requeued and resumed (its sample up to date):\n{first}"
    );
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
