//! `sparge-pipe study` through the built binary, on `pipelines/demo-study.yaml`
//! (4 cases of a 200-grain sample, about a second in all): the plan, a run that
//! shares one settled sample between the cases that need the same soil, a second
//! run that does no simulation work, a changed sparging key that reruns sparging
//! only, one task alone, two tasks started together on one missing sample (it is
//! made once), a paused run's exit status 75, and the collected table.

mod support;

use std::path::Path;
use std::process::{Command, Stdio};
use support::{binary::*, bits::*};

const DEMO: &str = include_str!("../pipelines/demo-study.yaml");

/// The demo study written into `dir` as `study.yaml`, with `edit` applied to its text.
fn write_study(dir: &Path, edit: impl Fn(&str) -> String) {
    std::fs::write(dir.join("study.yaml"), edit(DEMO)).unwrap();
}

fn count(haystack: &str, needle: &str) -> usize {
    haystack.matches(needle).count()
}

/// The plan lists the four cases (2 nozzles × 2 seeds) by task index with
/// directory names from their parameters; a run makes two samples (one per seed),
/// not four; a second run does nothing and says so; `status` says all done; a
/// changed sparging key reruns sparging only; the table has one row per case.
#[test]
fn a_study_runs_shares_samples_skips_what_is_done_and_collects() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_study(dir, str::to_string);
    let plan = sparge(dir, &["study", "plan", "study.yaml"]).expect_ok("plan");
    assert!(plan.stdout.contains("4 cases"), "{}", plan.stdout);
    for (i, name) in [
        "nozzle0.01x0.01x0.01-seed1",
        "nozzle0.01x0.01x0.01-seed2",
        "nozzle0.02x0.01x0.01-seed1",
        "nozzle0.02x0.01x0.01-seed2",
    ]
    .iter()
    .enumerate()
    {
        let line = plan
            .stdout
            .lines()
            .find(|l| l.contains(name))
            .unwrap_or_else(|| panic!("{name}: {}", plan.stdout));
        assert!(
            line.trim_start().starts_with(&format!("{i} ")) && line.contains("missing"),
            "{line}"
        );
    }

    let first = sparge(dir, &["study", "run", "study.yaml", "--threads", "1"]).expect_ok("first study run");
    assert_eq!(
        count(&first.stdout, "Pack: packed"),
        2,
        "one sample per seed:\n{}",
        first.stdout
    );
    assert_eq!(count(&first.stdout, "Sparge: sparged"), 4, "{}", first.stdout);
    let case = dir.join("out/demo-study/nozzle0.02x0.01x0.01-seed2");
    assert!(case.join("config.yaml").exists() && case.join("sparge.h5").exists());
    let sparged = read(&case.join("sparge.h5"));
    assert!(
        sparged.config_yaml.contains("0.02"),
        "the case's nozzle is in its result"
    );
    let resolved = std::fs::read_to_string(case.join("config.yaml")).unwrap();
    let resolved = sparge_pipe::config::load_str(&resolved, "config.yaml", &[]).unwrap();
    assert_eq!(resolved.seed, 2);
    assert_eq!(resolved.nozzle.size_m, [0.02, 0.01, 0.01]);
    let same_soil = std::fs::read_link(case.join("sample")).unwrap();
    let other = std::fs::read_link(dir.join("out/demo-study/nozzle0.01x0.01x0.01-seed2/sample")).unwrap();
    assert_eq!(
        same_soil, other,
        "cases differing in a sparge key share their sample"
    );

    let second = sparge(dir, &["study", "run", "study.yaml"]).expect_ok("second study run");
    assert!(second.stdout.contains("no simulation work"), "{}", second.stdout);
    assert!(!second.stdout.contains("Sparge: sparged") && !second.stdout.contains("Settle: settled"));
    let status = sparge(dir, &["study", "status", "study.yaml"]).expect_ok("status");
    assert!(status.stdout.starts_with("4 cases: 4 done"), "{}", status.stdout);

    // One sparging key changed: every case sparges again, no sample is remade.
    write_study(dir, |t| {
        t.replace("injection_interval_s: 2.0e-5", "injection_interval_s: 2.5e-5")
    });
    let status = sparge(dir, &["study", "status", "study.yaml"]).expect_ok("status after the change");
    assert!(status.stdout.starts_with("4 cases: 0 done"), "{}", status.stdout);
    assert!(status.stdout.contains("4 changed"), "{}", status.stdout);
    let third = sparge(dir, &["study", "run", "study.yaml"]).expect_ok("run after a sparge change");
    assert_eq!(
        count(&third.stdout, "Sparge: sparged 0.0100 s"),
        4,
        "{}",
        third.stdout
    );
    assert_eq!(count(&third.stdout, "Settle: up to date"), 4, "{}", third.stdout);
    assert_eq!(count(&third.stdout, "Pack: up to date"), 4, "{}", third.stdout);

    let collect = sparge(dir, &["study", "collect", "study.yaml"]).expect_ok("collect");
    assert!(
        collect.stdout.contains("4 with an analysed sparge result"),
        "{}",
        collect.stdout
    );
    let table = std::fs::read_to_string(dir.join("out/demo-study/collect/study.csv")).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 5, "{table}");
    let header: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "case",
        "nozzle.size_m",
        "seed",
        "porosity",
        "bed_height_m",
        "requested",
        "injected",
        "dropped",
        "vented",
        "alpha_deg",
        "alpha_deg_err",
        "width_50pct_m",
        "steady_reached",
    ] {
        assert!(header.contains(&col), "{col} missing from {header:?}");
    }
    let row: Vec<&str> = lines[4].split(',').collect();
    let cell = |c: &str| row[header.iter().position(|h| *h == c).unwrap()];
    assert_eq!(cell("case"), "nozzle0.02x0.01x0.01-seed2");
    assert_eq!(cell("seed"), "2");
    assert_eq!(cell("state"), "done");
    let porosity: f64 = cell("porosity").parse().unwrap();
    let settled = read(&case.join(&same_soil).join("settle.h5"));
    let measured = support::bits::measurement(&settled, "porosity");
    assert!(
        (porosity - measured).abs() < 1e-9 * measured,
        "the measured porosity {measured}, not a requested one"
    );
    assert_eq!(
        cell("requested"),
        format!(
            "{}",
            support::bits::measurement(&read(&case.join("sparge.h5")), "requested")
        )
    );
    for figure in ["sweep_alpha.png", "study_alpha.png", "study_width50.png"] {
        assert!(
            dir.join("out/demo-study/collect").join(figure).exists(),
            "{figure}"
        );
    }

    // What each case cost: its checkpoints' wall time, steps and threads.
    let cost = std::fs::read_to_string(dir.join("out/demo-study/collect/cost.csv")).unwrap();
    let lines: Vec<&str> = cost.lines().collect();
    assert_eq!(lines.len(), 5, "{cost}");
    let header: Vec<&str> = lines[0].split(',').collect();
    for line in &lines[1..] {
        let row: Vec<&str> = line.split(',').collect();
        let cell = |c: &str| {
            row[header
                .iter()
                .position(|h| *h == c)
                .unwrap_or_else(|| panic!("{c} in {cost}"))]
        };
        let sparged = read(&dir.join("out/demo-study").join(cell("case")).join("sparge.h5"));
        let pv = &sparged.provenance;
        assert_eq!(cell("sparge_steps"), sparged.state.step.to_string(), "{cost}");
        assert_eq!(cell("sparge_threads"), pv.threads.unwrap().to_string(), "{cost}");
        let wall_s: f64 = cell("sparge_wall_s").parse().unwrap();
        assert!(
            wall_s > 0.0 && (wall_s - pv.wall_time_s.unwrap()).abs() <= 1e-6 * wall_s,
            "{cost}"
        );
        let sample_wall_s: f64 = cell("sample_wall_s").parse().unwrap();
        assert!(sample_wall_s > 0.0, "{cost}");
    }
}

/// A study run to a shorter stop (`--set sparge.max_time_s=0.01`) and then to a
/// later one goes on from where the case stopped (its result extended, its sample
/// and its first 0.01 s not made again) and ends with the bits of a study run to
/// the later stop at once.
#[test]
fn a_later_stop_extends_a_finished_case_with_the_bits_of_one_run() {
    let (stepwise, at_once) = (support::binary::tempdir(), support::binary::tempdir());
    for d in [stepwise.path(), at_once.path()] {
        write_study(d, str::to_string);
    }
    let run = |dir: &Path, max_time: &str| {
        let set = format!("sparge.max_time_s={max_time}");
        sparge(
            dir,
            &[
                "study",
                "run",
                "study.yaml",
                "--threads",
                "1",
                "--task",
                "0",
                "--set",
                &set,
            ],
        )
    };
    run(stepwise.path(), "0.01").expect_ok("run to 0.01 s");
    let longer = run(stepwise.path(), "0.02").expect_ok("run on to 0.02 s");
    assert!(
        longer.stdout.contains("Settle: up to date") && longer.stdout.contains("Sparge: sparged 0.0200 s"),
        "{}",
        longer.stdout
    );
    let again = run(stepwise.path(), "0.02").expect_ok("a third run");
    assert!(again.stdout.contains("no simulation work"), "{}", again.stdout);
    run(at_once.path(), "0.02").expect_ok("run to 0.02 s at once");
    let case = "out/demo-study/nozzle0.01x0.01x0.01-seed1/sparge.h5";
    let (a, b) = (
        read(&stepwise.path().join(case)),
        read(&at_once.path().join(case)),
    );
    assert_eq!(a.provenance.resumed_by.len(), 1, "extended, not made again");
    assert_same_state(&a, &b, "extended against one run");
    assert_eq!(a.measurements, b.measurements);
    let (a, b) = (
        sparge_pipe::analyze::SpargeResult::open(&stepwise.path().join(case)).unwrap(),
        sparge_pipe::analyze::SpargeResult::open(&at_once.path().join(case)).unwrap(),
    );
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(a.exits.len() >= 10, "{} exits only", a.exits.len());
    assert_eq!(a.exits.id, b.exits.id);
    assert_eq!(bits(&a.exits.x_m), bits(&b.exits.x_m));
    assert_eq!(bits(&a.exits.time_s), bits(&b.exits.time_s));
    assert_eq!(bits(&a.counters.time_s), bits(&b.counters.time_s));
    assert_eq!(a.counters.in_box, b.counters.in_box);
}

/// Cases made elsewhere come in as rows of that place's collect: with the last two
/// cases' directories gone, `collect --merge` of the full collect gives the full
/// collect's tables byte for byte (and says how many rows it took); the cases done
/// in both are compared, a differing cell named and the row here kept; a table of
/// another study's columns is refused naming the column.
#[test]
fn cases_collected_elsewhere_merge_into_one_table() {
    use sparge_pipe::analyze::output::{csv_field, parse_csv};
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_study(dir, str::to_string);
    sparge(dir, &["study", "run", "study.yaml", "--threads", "1"]).expect_ok("study run");
    sparge(dir, &["study", "collect", "study.yaml"]).expect_ok("full collect");
    let collect = dir.join("out/demo-study/collect");
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    for table in ["study.csv", "cost.csv"] {
        std::fs::copy(collect.join(table), elsewhere.join(table)).unwrap();
    }
    for case in ["nozzle0.02x0.01x0.01-seed1", "nozzle0.02x0.01x0.01-seed2"] {
        std::fs::remove_dir_all(dir.join("out/demo-study").join(case)).unwrap();
    }
    let here = sparge(dir, &["study", "collect", "study.yaml"]).expect_ok("collect of what is here");
    assert!(
        here.stdout.contains("2 with an analysed sparge result;"),
        "{}",
        here.stdout
    );

    let merged =
        sparge(dir, &["study", "collect", "study.yaml", "--merge", "elsewhere"]).expect_ok("merged collect");
    assert!(
        merged
            .stdout
            .contains("4 with an analysed sparge result (2 of them rows of the merged collects"),
        "{}",
        merged.stdout
    );
    for table in ["study.csv", "cost.csv"] {
        assert_eq!(
            std::fs::read_to_string(collect.join(table)).unwrap(),
            std::fs::read_to_string(elsewhere.join(table)).unwrap(),
            "{table}"
        );
    }
    assert_eq!(
        count(&merged.stderr, "done here, the same row as in"),
        2,
        "{}",
        merged.stderr
    );

    // Another machine's value in a case done here: named, and the one here kept.
    let full = std::fs::read_to_string(elsewhere.join("study.csv")).unwrap();
    let mut rows = parse_csv(&full);
    let vented = rows[0].iter().position(|h| h == "vented").unwrap();
    rows[1][vented] = "12345".into();
    let write = |rows: &[Vec<String>]| {
        let text: String = rows
            .iter()
            .map(|r| r.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        std::fs::write(elsewhere.join("study.csv"), text).unwrap();
    };
    write(&rows);
    let differing = sparge(dir, &["study", "collect", "study.yaml", "--merge", "elsewhere"])
        .expect_ok("collect with a differing row");
    assert!(
        differing
            .stderr
            .contains("nozzle0.01x0.01x0.01-seed1: done here, the row here differs from")
            && differing.stderr.contains("in vented (the one here is kept)"),
        "{}",
        differing.stderr
    );
    assert_eq!(std::fs::read_to_string(collect.join("study.csv")).unwrap(), full);

    // A row whose swept value is not this study's case: refused, naming both.
    let nozzle = rows[0].iter().position(|h| h == "nozzle.size_m").unwrap();
    assert_eq!(rows[3][nozzle], "0.02x0.01x0.01", "{full}");
    rows[3][nozzle] = "0.03x0.01x0.01".into();
    write(&rows);
    let other = sparge(dir, &["study", "collect", "study.yaml", "--merge", "elsewhere"])
        .expect_failure("collect of a row of another case");
    assert!(
        other.stderr.contains(
            "case nozzle0.02x0.01x0.01-seed1 has nozzle.size_m = 0.03x0.01x0.01, this study has 0.02x0.01x0.01"
        ),
        "{}",
        other.stderr
    );

    rows[0][vented] = "vented_count".into();
    write(&rows);
    let refused = sparge(dir, &["study", "collect", "study.yaml", "--merge", "elsewhere"])
        .expect_failure("collect of another study's table");
    assert!(
        refused.stderr.contains(&format!(
            "column {} is \"vented_count\", a collect of this study has \"vented\"",
            vented + 1
        )),
        "{}",
        refused.stderr
    );
}

/// `--task N` runs case N alone; two tasks that need the same missing sample,
/// started together, make it once (one packs and settles, the other waits and
/// finds it up to date), and both sparge it.
#[test]
fn two_tasks_started_together_make_their_shared_sample_once() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_study(dir, str::to_string);
    // Tasks 0 and 2: the two nozzles of seed 1, one soil.
    let start = |task: &str| {
        Command::new(BIN)
            .args(["study", "run", "study.yaml", "--threads", "1", "--task", task])
            .current_dir(dir)
            .env("HDF5_USE_FILE_LOCKING", "FALSE")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (start("0"), start("2"));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success() && b.status.success(), "{a:?}\n{b:?}");
    let out = format!(
        "{}{}",
        String::from_utf8_lossy(&a.stdout),
        String::from_utf8_lossy(&b.stdout)
    );
    assert_eq!(count(&out, "Pack: packed"), 1, "{out}");
    assert_eq!(
        count(&out, "Settle: settled") + count(&out, "Settle: did NOT settle"),
        1,
        "{out}"
    );
    assert_eq!(count(&out, "Settle: up to date"), 1, "{out}");
    assert_eq!(count(&out, "Sparge: sparged"), 2, "{out}");
    let samples: Vec<_> = std::fs::read_dir(dir.join("out/demo-study/samples"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .collect();
    assert_eq!(samples.len(), 1, "one soil, one sample");
    assert!(
        !dir.join("out/demo-study/nozzle0.01x0.01x0.01-seed2").exists(),
        "task 1 was not run"
    );

    let bad = sparge(dir, &["study", "run", "study.yaml", "--task", "4"]).expect_failure("task out of range");
    assert!(bad.stderr.contains("has 4 cases (tasks 0..3)"), "{}", bad.stderr);
}

/// A study run that pauses (here at once, `--wall-time-limit-s 0`) exits with 75
/// (EX_TEMPFAIL, for job scripts to requeue), `status` reports the case paused
/// (and case 3, which shares its paused sample), and running again finishes it
/// with exit 0.
#[test]
fn a_paused_study_run_exits_75_and_the_next_run_finishes_it() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_study(dir, str::to_string);
    let paused = sparge(
        dir,
        &[
            "study",
            "run",
            "study.yaml",
            "--task",
            "1",
            "--wall-time-limit-s",
            "0",
        ],
    );
    assert_eq!(paused.code, Some(75), "{paused:?}");
    assert!(
        paused.stderr.contains("paused: 1 of 1 cases paused"),
        "{}",
        paused.stderr
    );
    let status = sparge(dir, &["study", "status", "study.yaml"]).expect_ok("status");
    assert!(status.stdout.contains("2 paused"), "{}", status.stdout);
    let done = sparge(dir, &["study", "run", "study.yaml", "--task", "1"]).expect_ok("continued");
    assert!(done.stdout.contains("Sparge: sparged"), "{}", done.stdout);
}

/// Mistakes in a study file are one line naming the file, the line and the key.
#[test]
fn a_study_file_mistake_names_file_line_and_key() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_study(dir, |t| t.replace("key: nozzle.size_m", "key: nozzle.size"));
    let line = DEMO
        .lines()
        .position(|l| l.contains("key: nozzle.size_m"))
        .unwrap()
        + 1;
    let e = sparge(dir, &["study", "plan", "study.yaml"]).expect_failure("bad key");
    assert!(
        e.stderr
            .contains(&format!("study.yaml:{line}: nozzle.size: unknown field `size`")),
        "{}",
        e.stderr
    );
}

/// With stderr not a terminal (a batch log), a running stage writes plain progress
/// lines (here every step check, `--log-interval-s 0`): simulated time, steps, its
/// counts, the rate and an ETA.
#[test]
fn batch_logs_get_plain_progress_lines() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_study(dir, str::to_string);
    let run = sparge(
        dir,
        &[
            "--log-interval-s",
            "0",
            "study",
            "run",
            "study.yaml",
            "--task",
            "1",
        ],
    )
    .expect_ok("run");
    let settle = run
        .stderr
        .lines()
        .find(|l| l.starts_with("settle: t "))
        .unwrap_or_else(|| panic!("{}", run.stderr));
    assert!(
        settle.contains("mechanical ratio") && settle.contains("steps/s") && settle.contains("ETA"),
        "{settle}"
    );
    let sparge = run
        .stderr
        .lines()
        .find(|l| l.starts_with("sparge: t "))
        .unwrap_or_else(|| panic!("{}", run.stderr));
    assert!(
        sparge.contains("in the box") && sparge.contains("vented"),
        "{sparge}"
    );
}

/// `kill -9` of `study run` at a moment in its work, then `study run` again: the
/// study completes with every case's exits (ids, positions, times) identical, bit
/// for bit, to an uninterrupted study's, and the same collected table, byte for
/// byte; a case or sample finished before the kill is not computed again. Sparged
/// for 0.02 s here (about 30 exits per case, 1 s of work each); killed early in
/// the first sample, in the first cases' sparging, later, and at a moment drawn
/// from the clock (100–3000 ms).
#[test]
fn a_study_killed_at_any_moment_completes_with_the_bits_of_an_uninterrupted_one() {
    let longer = |t: &str| {
        t.replace(
            "max_time_s: 0.01\n    checkpoint_interval_s: 0.005",
            "max_time_s: 0.02\n    checkpoint_interval_s: 0.005",
        )
    };
    let reference = support::binary::tempdir();
    write_study(reference.path(), longer);
    sparge(
        reference.path(),
        &["study", "run", "study.yaml", "--threads", "1"],
    )
    .expect_ok("reference");
    sparge(reference.path(), &["study", "collect", "study.yaml"]).expect_ok("reference collect");
    let cases = [
        "nozzle0.01x0.01x0.01-seed1",
        "nozzle0.01x0.01x0.01-seed2",
        "nozzle0.02x0.01x0.01-seed1",
        "nozzle0.02x0.01x0.01-seed2",
    ];
    // Three fixed moments and one drawn from the clock, so that CI runs try others;
    // a failure names its delay, which reproduces it.
    let random_ms = 100
        + std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .subsec_nanos() as u64
            % 2900;
    for delay_ms in [200u64, 1300, 2900, random_ms] {
        let tmp = support::binary::tempdir();
        let dir = tmp.path();
        write_study(dir, longer);
        let mut child = Command::new(BIN)
            .args(["study", "run", "study.yaml", "--threads", "1"])
            .current_dir(dir)
            .env("HDF5_USE_FILE_LOCKING", "FALSE")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let study = dir.join("out/demo-study");
        let done_before: Vec<&str> = cases
            .iter()
            .copied()
            .filter(|c| study.join(c).join("sparge.h5").exists())
            .collect();
        let rerun =
            sparge(dir, &["study", "run", "study.yaml", "--threads", "1"]).expect_ok("rerun after kill -9");
        for c in &done_before {
            assert!(
                rerun.stdout.contains(&format!("[{c}] Sparge: up to date")),
                "{c} was finished before the kill ({delay_ms} ms) and must not be sparged again:\n{}",
                rerun.stdout
            );
        }
        for c in cases {
            let a = sparge_pipe::analyze::SpargeResult::open(
                &reference.path().join("out/demo-study").join(c).join("sparge.h5"),
            )
            .unwrap();
            let b = sparge_pipe::analyze::SpargeResult::open(&study.join(c).join("sparge.h5")).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert!(a.exits.len() >= 10, "{c}: {} exits only", a.exits.len());
            assert_eq!(a.exits.id, b.exits.id, "{c} after a kill at {delay_ms} ms");
            assert_eq!(bits(&a.exits.x_m), bits(&b.exits.x_m), "{c}");
            assert_eq!(bits(&a.exits.y_m), bits(&b.exits.y_m), "{c}");
            assert_eq!(bits(&a.exits.time_s), bits(&b.exits.time_s), "{c}");
            assert_eq!(bits(&a.counters.time_s), bits(&b.counters.time_s), "{c}");
            assert_eq!(a.counters.in_box, b.counters.in_box, "{c}");
        }
        sparge(dir, &["study", "collect", "study.yaml"]).expect_ok("collect");
        let table = |d: &Path| std::fs::read(d.join("out/demo-study/collect/study.csv")).unwrap();
        assert!(
            table(reference.path()) == table(dir),
            "collected tables differ after a kill at {delay_ms} ms"
        );
    }
}

/// A case that fails (here a fixed time step above the stable limit, found when
/// its settle starts) does not stop the others: `study run` runs them, exits 1
/// naming it, the case's FAILED file says why and `status` counts it failed.
#[test]
fn a_failing_case_is_reported_and_the_others_still_run() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_study(dir, |t| {
        t.replace(
            "seeds: [1, 2]",
            "  - cases:\n      - {name: unstable, set: {numerics.time_step: {mode: fixed, dt_s: 1.0}}}\n      - {name: ok}\nseeds: [1]",
        )
    });
    let run = sparge(dir, &["study", "run", "study.yaml", "--threads", "1"]).expect_failure("a failing case");
    assert!(
        run.stderr
            .contains("error: [nozzle0.01x0.01x0.01-unstable-seed1]"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("2 of 4 cases failed"), "{}", run.stderr);
    let failed =
        std::fs::read_to_string(dir.join("out/demo-study/nozzle0.01x0.01x0.01-unstable-seed1/FAILED"))
            .unwrap();
    assert!(failed.contains("stable limit"), "{failed}");
    assert!(dir
        .join("out/demo-study/nozzle0.02x0.01x0.01-ok-seed1/sparge.h5")
        .exists());
    let status = sparge(dir, &["study", "status", "study.yaml"]).expect_ok("status");
    assert!(
        status
            .stdout
            .starts_with("4 cases: 2 done, 0 paused, 0 running, 2 failed"),
        "{}",
        status.stdout
    );
}

/// SIGTERM (a scheduler's warning) to a `study run` of every case, once its first
/// case is done: the run stops with status 75 (the running stage pauses, or, between
/// two stages, the next one does) and a second `study run` finishes the study.
#[test]
fn a_signalled_study_run_exits_75_and_the_next_run_finishes() {
    let tmp = support::binary::tempdir();
    let dir = tmp.path();
    write_study(dir, str::to_string);
    let child = Command::new(BIN)
        .args(["study", "run", "study.yaml", "--threads", "1"])
        .current_dir(dir)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let first = dir.join("out/demo-study/nozzle0.01x0.01x0.01-seed1/sparge.h5");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !first.exists() {
        assert!(
            std::time::Instant::now() < deadline,
            "the first case did not finish in 60 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "{stderr}");
    assert!(stderr.contains("paused:"), "{stderr}");
    let rest = sparge(dir, &["study", "run", "study.yaml"]).expect_ok("the rest");
    assert!(
        rest.stdout
            .contains("[nozzle0.01x0.01x0.01-seed1] Sparge: up to date"),
        "{}",
        rest.stdout
    );
    let status = sparge(dir, &["study", "status", "study.yaml"]).expect_ok("status");
    assert!(status.stdout.starts_with("4 cases: 4 done"), "{}", status.stdout);
}
