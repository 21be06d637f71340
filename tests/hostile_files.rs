//! Hostile file-system situations (issue 15, catalogue part 3): an output that is
//! the input, a directory or a link to the input; two writers of one output; stale
//! temporary files of dead processes; a periodic checkpoint removed or replaced
//! while the run that wrote it goes on; a full disk (a small tmpfs, mounted by the
//! test where that is allowed, else skipped with a notice).

mod support;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use support::binary::*;
use support::hostile::Expect::*;
use support::hostile::*;

/// Outputs that would destroy the input, or are not files.
const OUTPUTS: &[Case] = &[
    (
        "settle-onto-input",
        &["settle", "pack.h5", "-o", "pack.h5"],
        Fails("-o pack.h5 is the input itself; a stage never replaces what it reads (not even with --force)"),
    ),
    (
        "settle-onto-input-force",
        &["settle", "pack.h5", "-o", "pack.h5", "--force"],
        Fails("-o pack.h5 is the input itself"),
    ),
    (
        "settle-onto-input-dotted",
        &["settle", "pack.h5", "-o", "./pack.h5", "--force"],
        Fails("is the input itself"),
    ),
    (
        "settle-onto-link",
        &["settle", "pack.h5", "-o", "link.h5", "--force"],
        Fails("-o link.h5 is the input itself"),
    ),
    (
        "sparge-onto-input-force",
        &["sparge", "settle.h5", "-o", "settle.h5", "--force"],
        Fails("-o settle.h5 is the input itself"),
    ),
    (
        "settle-onto-dir",
        &["settle", "pack.h5", "-o", "adir"],
        Fails("adir is a directory; give the output as a file name"),
    ),
    (
        "settle-onto-dir-force",
        &["settle", "pack.h5", "-o", "adir", "--force"],
        Fails("adir is a directory"),
    ),
    (
        "sparge-onto-dir",
        &["sparge", "settle.h5", "-o", "adir", "--force"],
        Fails("adir is a directory"),
    ),
    (
        "pack-onto-dir",
        &["pack", "-c", "scene.yaml", "-o", "adir", "--force"],
        Fails("adir is a directory"),
    ),
    (
        "settle-from-dir",
        &["settle", "adir", "-o", "{out}"],
        Fails("adir"),
    ),
    (
        "settle-from-missing",
        &["settle", "missing.h5", "-o", "{out}"],
        Fails("missing.h5: opening: No such file or directory"),
    ),
    (
        "pack-config-missing",
        &["pack", "-c", "missing.yaml", "-o", "{out}"],
        Fails("missing.yaml: cannot read configuration"),
    ),
    (
        "pack-config-dir",
        &["pack", "-c", "adir", "-o", "{out}"],
        Fails("adir: cannot read configuration"),
    ),
    (
        "pack-into-missing-dir",
        &["pack", "-c", "scene.yaml", "-o", "new/sub/p.h5"],
        Ok("packed 200 grains"),
    ),
    (
        "settle-no-force",
        &["settle", "pack.h5", "-o", "settle.h5"],
        Fails("settle.h5 exists; pass --force to overwrite it"),
    ),
];

/// A fresh directory holding copies of these fixture files.
fn with_fixtures(files: &[&str]) -> tempfile::TempDir {
    let tmp = tempdir();
    for f in files {
        std::fs::copy(fixtures().join(f), tmp.path().join(f)).unwrap();
    }
    tmp
}

#[test]
fn outputs_that_are_the_input_or_a_directory_are_refused() {
    let tmp = with_fixtures(&["scene.yaml", "pack.h5", "settle.h5"]);
    let d = tmp.path();
    std::fs::create_dir(d.join("adir")).unwrap();
    std::os::unix::fs::symlink("pack.h5", d.join("link.h5")).unwrap();
    let before = std::fs::read(d.join("pack.h5")).unwrap();
    run_table(d, OUTPUTS);
    assert_eq!(
        std::fs::read(d.join("pack.h5")).unwrap(),
        before,
        "the input must be unchanged"
    );
}

/// A settle run long enough to be caught running (0.5 s of settling).
fn start_long_settle(dir: &Path, output: &str) -> Child {
    start(
        dir,
        &[
            "settle",
            "pack.h5",
            "-o",
            output,
            "--set",
            "settle.max_time_s=0.5",
            "--set",
            "settle.min_time_s=0.5",
        ],
    )
}

/// The binary started in `dir` with `args`, its stderr kept for the outcome.
fn start(dir: &Path, args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ok() {
        assert!(start.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Stops a child started by this test (SIGTERM pauses it) and waits for it.
fn stop(mut child: Child) -> std::process::Output {
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let _ = child.try_wait();
    child.wait_with_output().unwrap()
}

/// A second writer of an output being written is refused at start, naming the
/// holder's pid; the first run is not disturbed. After it ends, the lock is gone.
#[test]
fn a_second_writer_of_one_output_is_refused_naming_the_holder() {
    let tmp = with_fixtures(&["pack.h5", "scene.yaml"]);
    let d = tmp.path();
    let first = start_long_settle(d, "out.h5");
    let pid = first.id();
    wait_for("the lock file", Duration::from_secs(60), || {
        std::fs::read_to_string(d.join(".out.h5.lock")).is_ok_and(|t| t.trim() == pid.to_string())
    });
    for args in [
        &["settle", "pack.h5", "-o", "out.h5", "--force"][..],
        &["pack", "-c", "scene.yaml", "-o", "out.h5", "--force"],
    ] {
        let second = run_in(d, args, &[]);
        assert_eq!(second.code, Some(1), "{second:?}");
        assert!(
            second.stderr.contains(&format!(
                "out.h5 is being written by another process (pid {pid}; lock "
            )),
            "{}",
            second.stderr
        );
    }
    let out = stop(first);
    assert_eq!(
        out.status.code(),
        Some(75),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        !d.join(".out.h5.lock").exists(),
        "the lock file is removed at the end"
    );
    // A lock file left by a killed process (no holder) does not block.
    std::fs::write(d.join(".out.h5.lock"), "999999999").unwrap();
    let again = run_in(
        d,
        &[
            "settle",
            "--resume",
            "out.periodic.h5",
            "-o",
            "out.h5",
            "--wall-time-limit-s",
            "0",
        ],
        &[],
    );
    assert_eq!(again.code, Some(75), "{again:?}");
    assert!(!again.stderr.contains("being written"), "{again:?}");
}

/// Temporary files of dead processes beside an output are removed at the next
/// start (with a line saying so); those of live processes and other names are kept.
#[test]
fn stale_temporary_files_of_dead_processes_are_removed() {
    let tmp = with_fixtures(&["scene.yaml"]);
    let d = tmp.path();
    let me = std::process::id();
    let dead = ".p.h5.tmp-999999999-0";
    let dead_periodic = ".p.periodic.h5.tmp-999999998-3";
    let alive = format!(".p.h5.tmp-{me}-0");
    let other = ".q.h5.tmp-999999999-0";
    for f in [dead, dead_periodic, alive.as_str(), other] {
        std::fs::write(d.join(f), vec![0u8; 1000]).unwrap();
    }
    let run = run_in(d, &["pack", "-c", "scene.yaml", "-o", "p.h5"], &[]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert!(
        run.stderr
            .contains("removed ./.p.h5.tmp-999999999-0, left by process 999999999 (no longer running)")
            || run
                .stderr
                .contains(".p.h5.tmp-999999999-0, left by process 999999999"),
        "{}",
        run.stderr
    );
    assert!(!d.join(dead).exists() && !d.join(dead_periodic).exists());
    assert!(d.join(&alive).exists(), "a live process's temporary file is kept");
    assert!(d.join(other).exists(), "another output's temporary file is kept");
}

/// A sparge run whose periodic checkpoint is removed, then replaced by another
/// file (renamed over its name), while it runs, finishes with the snapshots it wrote
/// itself: the same result as the run left alone (the fixture).
#[test]
fn a_periodic_checkpoint_removed_or_replaced_during_a_run_is_rewritten_from_what_the_run_wrote() {
    let tmp = with_fixtures(&["settle.h5", "pack.h5"]);
    let d = tmp.path();
    let args = [
        "sparge",
        "settle.h5",
        "-o",
        "s.h5",
        "--set",
        "sparge.checkpoint_interval_s=0.001",
    ];
    let reference = run_in(
        d,
        &[
            "sparge",
            "settle.h5",
            "-o",
            "ref.h5",
            "--set",
            "sparge.checkpoint_interval_s=0.001",
        ],
        &[],
    );
    assert_eq!(reference.code, Some(0), "{reference:?}");
    let child = start(d, &args);
    let periodic = d.join("s.periodic.h5");
    let mut meddled = 0;
    let start = Instant::now();
    while !d.join("s.h5").exists() && start.elapsed() < Duration::from_secs(120) {
        if periodic.exists() {
            if meddled % 2 == 0 {
                let _ = std::fs::remove_file(&periodic);
            } else {
                // Replaced as tools replace files (a new file renamed over the name);
                // (Writing into the file in place: the next test.)
                let other = d.join("other.h5.part");
                if std::fs::copy(d.join("pack.h5"), &other).is_ok() {
                    let _ = std::fs::rename(&other, &periodic);
                }
            }
            meddled += 1;
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(meddled >= 1, "the periodic checkpoint was never seen to remove");
    let verify = run_in(d, &["inspect", "--verify", "s.h5"], &[]);
    assert_eq!(verify.code, Some(0), "{verify:?}");
    let (a, b) = (
        hdf5::File::open(d.join("s.h5")).unwrap(),
        hdf5::File::open(d.join("ref.h5")).unwrap(),
    );
    let names = |f: &hdf5::File| f.group("snapshots").unwrap().member_names().unwrap();
    assert_eq!(names(&a), names(&b), "the same snapshots");
    for n in names(&b) {
        let pos = |f: &hdf5::File| {
            f.dataset(&format!("snapshots/{n}/position_m"))
                .unwrap()
                .read_raw::<f64>()
                .unwrap()
        };
        let bits = |v: Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(pos(&a)),
            bits(pos(&b)),
            "snapshot {n} differs from the undisturbed run"
        );
    }
}

/// A tmpfs of `kib` KiB mounted at a fresh directory, unmounted on drop; `None`
/// (with a notice) where mounting is not allowed.
struct SmallDisk {
    dir: tempfile::TempDir,
}

impl SmallDisk {
    fn mount(kib: u64) -> Option<SmallDisk> {
        let dir = tempdir();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"])
            .arg(dir.path())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("notice: cannot mount a tmpfs here (not root?); skipping the full-disk test");
            return None;
        }
        Some(SmallDisk { dir })
    }
    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

/// A full disk ended `what` with one line naming the device and `last_good` as the
/// last good checkpoint, no HDF5 dump or panic, and no temporary file left in `dir`.
fn assert_one_full_disk_line(what: &str, stderr: &str, last_good: &str, dir: &Path) {
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("no space left on tmpfs"))
        .collect();
    assert_eq!(errors.len(), 1, "{what}: one line: {stderr}");
    assert!(
        errors[0].contains(&format!("the last good checkpoint is {last_good}")),
        "{what}: {stderr}"
    );
    assert!(
        !stderr.contains("HDF5") && !stderr.contains("panicked"),
        "{what}: {stderr}"
    );
    assert!(
        leftovers(dir).is_empty(),
        "{what}: temporary files left: {:?}",
        leftovers(dir)
    );
}

/// Every stage on a disk too small for its result ends with one line naming the
/// device, the file and the last good checkpoint, leaves no temporary file, and
/// a sparge run that filled the disk mid-way resumes once space is free.
#[test]
fn a_full_disk_ends_each_stage_with_one_line_and_resumes_after() {
    let Some(disk) = SmallDisk::mount(64) else { return };
    let small = disk.path().to_path_buf();
    let f = fixtures();
    let cases: [(&str, Vec<String>); 3] = [
        (
            "pack",
            vec![
                "pack".into(),
                "-c".into(),
                f.join("scene.yaml").display().to_string(),
                "-o".into(),
                small.join("p.h5").display().to_string(),
            ],
        ),
        (
            "settle",
            vec![
                "settle".into(),
                f.join("pack.h5").display().to_string(),
                "-o".into(),
                small.join("s.h5").display().to_string(),
            ],
        ),
        (
            "sparge",
            vec![
                "sparge".into(),
                f.join("settle.h5").display().to_string(),
                "-o".into(),
                small.join("g.h5").display().to_string(),
            ],
        ),
    ];
    // Fill the small disk but for a few KiB.
    let filler = small.join("filler");
    let free = sparge_free(&small);
    std::fs::write(&filler, vec![1u8; free.saturating_sub(8 * 1024) as usize]).unwrap();
    for (stage, args) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = run_in(f, &args, &[]);
        assert_eq!(run.code, Some(1), "{stage}: {run:?}");
        assert_one_full_disk_line(stage, &run.stderr, "none", &small);
    }
    std::fs::remove_file(&filler).unwrap();
    drop(disk);

    // Mid-run: room for the first periodic checkpoints, then the disk fills.
    let Some(disk) = SmallDisk::mount(4096) else {
        return;
    };
    let small = disk.path().to_path_buf();
    std::fs::copy(f.join("settle.h5"), small.join("settle.h5")).unwrap();
    let mut child = start(
        &small,
        &[
            "sparge",
            "settle.h5",
            "-o",
            "g.h5",
            "--set",
            "sparge.checkpoint_interval_s=0.001",
        ],
    );
    wait_for("the first periodic checkpoint", Duration::from_secs(120), || {
        small.join("g.periodic.h5").exists()
    });
    let free = sparge_free(&small);
    let _ = std::fs::write(
        filler_path(&small),
        vec![1u8; free.saturating_sub(4 * 1024) as usize],
    );
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    if status.code() == Some(0) {
        eprintln!("notice: the sparge run finished before the disk filled; mid-run part not exercised");
        return;
    }
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no space left on tmpfs"), "{stderr}");
    assert!(
        stderr.contains("the last good checkpoint is ") && stderr.contains("g.periodic.h5"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("panicked") && !stderr.contains("HDF5-DIAG"),
        "{stderr}"
    );
    assert!(
        leftovers(&small).is_empty(),
        "temporary files left: {:?}",
        leftovers(&small)
    );
    std::fs::remove_file(filler_path(&small)).unwrap();
    let resumed = run_in(
        &small,
        &["sparge", "--resume", "g.periodic.h5", "-o", "g.h5"],
        &[],
    );
    assert_eq!(resumed.code, Some(0), "{resumed:?}");
    let verify = run_in(&small, &["inspect", "--verify", "g.h5"], &[]);
    assert_eq!(verify.code, Some(0), "{verify:?}");
}

/// A disk that fills while a sparge checkpoint copies the earlier snapshots into
/// itself (libhdf5's H5Ocopy crashed there, issue 15) ends the run with one line
/// naming the last good checkpoint and leaves no temporary file; once space is
/// free, the same resume writes the checkpoint with every snapshot. Deterministic:
/// the run resumes a periodic checkpoint holding 50 snapshots into a disk with room
/// for its state but not for the snapshots (sizes from the files), and pauses at
/// its first step, writing one checkpoint.
#[test]
fn a_full_disk_while_snapshots_are_copied_ends_with_one_line_and_resumes_after() {
    let tmp = with_fixtures(&["settle.h5"]);
    let d = tmp.path();
    // The same state at step 900, with a snapshot every 0.00002 s and with none.
    for (output, interval) in [("full.h5", "0.00002"), ("bare.h5", "1")] {
        let interval = format!("sparge.checkpoint_interval_s={interval}");
        let args = [
            "sparge",
            "settle.h5",
            "-o",
            output,
            "--set",
            &interval,
            "--stop-at-step",
            "900",
        ];
        let run = run_in(d, &args, &[]);
        assert_eq!(run.code, Some(75), "{run:?}");
    }
    let source = d.join("full.periodic.h5");
    let snapshots = |f: &Path| {
        hdf5::File::open(f)
            .unwrap()
            .group("snapshots")
            .unwrap()
            .member_names()
            .unwrap()
    };
    assert!(snapshots(&source).len() >= 40, "{:?}", snapshots(&source));
    assert!(snapshots(&d.join("bare.periodic.h5")).is_empty());
    let len = |f: &str| std::fs::metadata(d.join(f)).unwrap().len();
    let (state, whole) = (len("bare.periodic.h5"), len("full.periodic.h5"));
    let room = (state + whole) / 2;
    assert!(whole - state > 100 * 1024, "snapshots of {} bytes", whole - state);

    let Some(disk) = SmallDisk::mount(1024) else {
        return;
    };
    let small = disk.path().to_path_buf();
    let free = sparge_free(&small);
    std::fs::write(filler_path(&small), vec![1u8; (free - room) as usize]).unwrap();
    let resume = [
        "sparge",
        "--resume",
        source.to_str().unwrap(),
        "-o",
        "g.h5",
        "--wall-time-limit-s",
        "0",
    ];
    let run = run_in(&small, &resume, &[]);
    assert_eq!(run.code, Some(1), "{run:?}");
    assert_one_full_disk_line("resume", &run.stderr, &source.display().to_string(), &small);
    // The need quoted is what the write had reached when the disk filled (the
    // estimate before the write knew nothing of the snapshots to copy).
    let quoted = quoted_need_bytes(&run.stderr);
    assert!(
        quoted + 64 * 1024 >= room,
        "quoted {quoted} bytes needed, the disk had {room}: {}",
        run.stderr
    );
    assert!(!small.join("g.periodic.h5").exists());

    std::fs::remove_file(filler_path(&small)).unwrap();
    let run = run_in(&small, &resume, &[]);
    assert_eq!(run.code, Some(75), "{run:?}");
    let written = small.join("g.periodic.h5");
    let verify = run_in(&small, &["inspect", "--verify", "g.periodic.h5"], &[]);
    assert_eq!(verify.code, Some(0), "{verify:?}");
    assert_eq!(snapshots(&written), snapshots(&source));
    let (a, b) = (
        hdf5::File::open(&written).unwrap(),
        hdf5::File::open(&source).unwrap(),
    );
    for n in snapshots(&source) {
        let g = |f: &hdf5::File| f.group(&format!("snapshots/{n}")).unwrap();
        let bits = |f: &hdf5::File, name: &str| {
            let ds = g(f).dataset(name).unwrap();
            match name {
                "id" => ds.read_raw::<u64>().unwrap(),
                "kind" => ds.read_raw::<u8>().unwrap().into_iter().map(u64::from).collect(),
                _ => ds
                    .read_raw::<f64>()
                    .unwrap()
                    .into_iter()
                    .map(f64::to_bits)
                    .collect(),
            }
        };
        for name in g(&b).member_names().unwrap() {
            assert_eq!(bits(&a, &name), bits(&b, &name), "snapshot {n}: {name}");
        }
    }
}

/// The bytes the "no space left" line says the file needs.
fn quoted_need_bytes(stderr: &str) -> u64 {
    let line = stderr.lines().find(|l| l.contains("no space left on")).unwrap();
    let after = line.split(" bytes free, needs ").nth(1).unwrap();
    let number = after.split_whitespace().find_map(|w| w.parse::<u64>().ok());
    number.unwrap_or_else(|| panic!("no byte count in {line}"))
}

fn filler_path(dir: &Path) -> std::path::PathBuf {
    dir.join("filler")
}

/// Free bytes of the file system at `dir` (from `df`).
fn sparge_free(dir: &Path) -> u64 {
    let out = Command::new("df")
        .args(["-B1", "--output=avail"])
        .arg(dir)
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .nth(1)
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

/// A periodic checkpoint overwritten in place while the run holds it (another
/// file copied onto its name: the same file, new bytes) ends the run at its next
/// checkpoint with one line naming the file, writing nothing: its earlier
/// snapshots are not held anywhere else, and the foreign file's are never mixed
/// in. The run is stopped (SIGSTOP) while no write is under way and its periodic
/// checkpoint holds snapshots, so the overwrite falls between two checkpoints.
#[test]
fn a_periodic_checkpoint_overwritten_in_place_ends_the_run_naming_it() {
    let tmp = with_fixtures(&["settle.h5", "pack.h5"]);
    let d = tmp.path();
    let mut child = start(
        d,
        &[
            "sparge",
            "settle.h5",
            "-o",
            "s.h5",
            "--set",
            "sparge.checkpoint_interval_s=0.0005",
            "--set",
            "sparge.max_time_s=0.04",
        ],
    );
    let pid = child.id().to_string();
    let signal = |name: &str| {
        let ok = Command::new("kill")
            .args([name, &pid])
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill {name} {pid}");
    };
    let periodic = d.join("s.periodic.h5");
    let writing = || leftovers(d).iter().any(|n| n.starts_with(".s.periodic.h5.tmp-"));
    let snapshots = || {
        hdf5::File::open(&periodic)
            .and_then(|f| f.group("snapshots")?.member_names())
            .map_or(0, |n| n.len())
    };
    let start = Instant::now();
    loop {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its periodic checkpoint held a snapshot"
        );
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no periodic checkpoint with snapshots"
        );
        if periodic.exists() {
            signal("-STOP");
            if !writing() && snapshots() > 0 {
                break;
            }
            signal("-CONT");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    // In place: `std::fs::copy` truncates and rewrites the existing file.
    std::fs::copy(d.join("pack.h5"), &periodic).unwrap();
    signal("-CONT");
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(1), "{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(
        errors[0].contains("error: s.periodic.h5: written into while this run held it")
            && errors[0].contains("nothing was written and the file is left as it is"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("panicked") && !stderr.contains("HDF5-DIAG"),
        "{stderr}"
    );
    assert!(
        !d.join("s.h5").exists(),
        "no result from a run that lost its snapshots"
    );
    assert_eq!(
        std::fs::read(&periodic).unwrap(),
        std::fs::read(d.join("pack.h5")).unwrap(),
        "the overwritten file is left as it is"
    );
    assert!(
        leftovers(d).is_empty(),
        "temporary files left: {:?}",
        leftovers(d)
    );
}
