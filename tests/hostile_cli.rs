//! Hostile command-line values (issue 15, catalogue part 1): durations that are not
//! durations, analysis options the data cannot honour, soils whose pack would not
//! fit in memory. Each case is one line: arguments and the exact outcome; none may
//! panic or abort (`tests/support/hostile.rs` checks the exit status and stderr).

mod support;

use support::hostile::Expect::*;
use support::hostile::{fixtures, run_table, run_table_env, Case};

/// Durations, thread counts and intervals given on the command line.
const CLI_VALUES: &[Case] = &[
    (
        "wall-nan",
        &["settle", "pack.h5", "-o", "{out}", "--wall-time-limit-s", "nan"],
        Usage("expected a finite number of seconds in [0, 1e9], got nan"),
    ),
    (
        "wall-inf",
        &["settle", "pack.h5", "-o", "{out}", "--wall-time-limit-s", "inf"],
        Usage("got inf"),
    ),
    (
        "wall-negative",
        &["settle", "pack.h5", "-o", "{out}", "--wall-time-limit-s=-5"],
        Usage("got -5"),
    ),
    (
        "wall-huge",
        &["settle", "pack.h5", "-o", "{out}", "--wall-time-limit-s", "1e300"],
        Usage("got 1e300"),
    ),
    (
        "wall-text",
        &["settle", "pack.h5", "-o", "{out}", "--wall-time-limit-s", "soon"],
        Usage("expected a number of seconds"),
    ),
    (
        "sparge-wall-nan",
        &["sparge", "settle.h5", "-o", "{out}", "--wall-time-limit-s", "NaN"],
        Usage("got NaN"),
    ),
    (
        "sparge-wall-negative",
        &["sparge", "settle.h5", "-o", "{out}", "--wall-time-limit-s=-1e-3"],
        Usage("got -1e-3"),
    ),
    (
        "study-wall-inf",
        &["study", "run", "none.yaml", "--wall-time-limit-s", "inf"],
        Usage("got inf"),
    ),
    (
        "study-wall-negative",
        &["study", "run", "none.yaml", "--wall-time-limit-s=-5"],
        Usage("got -5"),
    ),
    (
        "log-interval-nan",
        &["--log-interval-s", "nan", "inspect", "pack.h5"],
        Fails("--log-interval-s NaN: expected a number of seconds >= 0"),
    ),
    (
        "log-interval-negative",
        &["--log-interval-s=-1", "inspect", "pack.h5"],
        Fails("--log-interval-s -1"),
    ),
    (
        "stop-at-step-negative",
        &["settle", "pack.h5", "-o", "{out}", "--stop-at-step=-1"],
        Usage("invalid value '-1'"),
    ),
    (
        "stop-at-step-float",
        &["settle", "pack.h5", "-o", "{out}", "--stop-at-step", "1.5"],
        Usage("invalid value '1.5'"),
    ),
    (
        "threads-text",
        &["--threads", "many", "inspect", "pack.h5"],
        Usage("invalid value 'many'"),
    ),
    (
        "wall-zero-pauses",
        &["settle", "pack.h5", "-o", "{out}", "--wall-time-limit-s", "0"],
        Pauses("paused at step"),
    ),
    (
        "unknown-subcommand",
        &["brew"],
        Usage("unrecognized subcommand 'brew'"),
    ),
    (
        "settle-no-input",
        &["settle"],
        Fails("give the packed sample, or --resume PERIODIC_CHECKPOINT"),
    ),
    (
        "sparge-no-input",
        &["sparge"],
        Fails("give the settled sample, or --resume PERIODIC_CHECKPOINT"),
    ),
    (
        "settle-input-and-resume",
        &["settle", "pack.h5", "--resume", "pack.h5"],
        Usage("cannot be used with"),
    ),
    (
        "resume-with-config",
        &["settle", "--resume", "pack.h5", "-c", "scene.yaml"],
        Fails("drop --config"),
    ),
];

#[test]
fn command_line_values_are_refused_with_what_is_allowed() {
    run_table(fixtures(), CLI_VALUES);
}

/// `analyze` options against a synthetic result (`plume.h5`: 2 s, a 0.6 m wide box).
const ANALYZE: &[Case] = &[
    ("bin-width-tiny", &["analyze", "plume.h5", "-o", "a1", "--bin-width-m", "1e-12"], Fails("--bin-width-m 0.000000000001: 6.000e11 bins across the box width 0.6 m of plume.h5; at most 100000")),
    ("bin-width-zero", &["analyze", "plume.h5", "-o", "a2", "--bin-width-m", "0"], Fails("--bin-width-m must be positive (got 0)")),
    ("bin-width-nan", &["analyze", "plume.h5", "-o", "a3", "--bin-width-m", "nan"], Fails("--bin-width-m must be positive (got NaN)")),
    ("bin-width-negative", &["analyze", "plume.h5", "-o", "a4", "--bin-width-m=-0.004"], Fails("--bin-width-m must be positive")),
    ("planes-huge", &["analyze", "plume.h5", "-o", "a5", "--planes", "100000000"], Fails("--planes 100000000: expected 1 to 10000 planes")),
    ("planes-zero", &["analyze", "plume.h5", "-o", "a6", "--planes", "0"], Fails("--planes 0: expected 1 to 10000 planes")),
    ("planes-float", &["analyze", "plume.h5", "-o", "a7", "--planes", "1e8"], Usage("invalid value '1e8'")),
    ("rate-bins-zero", &["analyze", "plume.h5", "-o", "a8", "--rate-bins", "0"], Fails("--rate-bins 0: expected 4 to 100000 bins")),
    ("rate-bins-three", &["analyze", "plume.h5", "-o", "a9", "--rate-bins", "3"], Fails("--rate-bins 3: expected 4 to 100000 bins")),
    ("rate-bins-huge", &["analyze", "plume.h5", "-o", "a10", "--rate-bins", "1000000000"], Fails("--rate-bins 1000000000")),
    ("steady-nan", &["analyze", "plume.h5", "-o", "a11", "--steady-from-s", "nan"], Fails("--steady-from-s NaN: expected a finite time >= 0 s")),
    ("steady-inf", &["analyze", "plume.h5", "-o", "a12", "--steady-from-s", "inf"], Fails("--steady-from-s inf: expected a finite time >= 0 s")),
    ("steady-negative", &["analyze", "plume.h5", "-o", "a13", "--steady-from-s=-1"], Fails("--steady-from-s -1: expected a finite time >= 0 s")),
    ("steady-after-end", &["analyze", "plume.h5", "-o", "a14", "--steady-from-s", "5"], Fails("--steady-from-s 5: at or after the end of the run of plume.h5")),
    ("steady-at-end", &["analyze", "plume.h5", "-o", "a15", "--steady-from-s", "2"], Fails("at or after the end of the run")),
    ("steady-in-sweep", &["analyze", "plume.h5", "plume.h5", "-o", "a16", "--steady-from-s", "9"], Fails("--steady-from-s 9: at or after the end")),
    ("bins-in-sweep", &["analyze", "plume.h5", "plume.h5", "-o", "a17", "--bin-width-m", "1e-9"], Fails("bins across the box width")),
    ("share-one", &["analyze", "plume.h5", "-o", "a18", "--share", "1"], Fails("--share must lie strictly between 0 and 1 (got 1)")),
    ("share-nan", &["analyze", "plume.h5", "-o", "a19", "--share", "nan"], Fails("--share must lie strictly between 0 and 1 (got NaN)")),
    ("bootstrap-huge", &["analyze", "plume.h5", "-o", "a20", "--bootstrap", "1000000000000"], Fails("--bootstrap 1000000000000: expected at most 1000000 replicates")),
    ("beam-height-nan", &["analyze", "plume.h5", "-o", "a21", "--beam-height-m", "nan"], Fails("--beam-height-m NaN: expected a finite height >= 0 m")),
    ("figure-size-bad", &["analyze", "plume.h5", "-o", "a22", "--figure-size", "0x0"], Fails("")),
    ("analyze-pack", &["analyze", "pack.h5", "-o", "a23"], Fails("expected \"sparge\" (analyze reads sparge results)")),
    ("analyze-missing", &["analyze", "nothing.h5", "-o", "a24"], Fails("nothing.h5")),
    ("analyze-not-hdf5", &["analyze", "scene.yaml", "-o", "a25"], Fails("cannot open as HDF5")),
    ("steady-inside-ok", &["analyze", "plume.h5", "-o", "a26", "--steady-from-s", "0.5", "--no-svg"], Ok("outputs in a26")),
];

#[test]
fn analyze_options_outside_the_data_are_refused() {
    let dir = fixtures();
    if !dir.join("plume.h5").exists() {
        support::synthetic::plume(3, 0.1, "").write(&dir.join("plume.h5"));
    }
    run_table(dir, ANALYZE);
}

/// Fine soils whose pack grid or grain count would not fit in memory: refused
/// with the estimate before allocating, or packed in memory that follows the
/// grains (a sparse grid) when the count is small.
const FINE_SOILS: &[Case] = &[
    (
        "radius-2e-4-porosity",
        &[
            "pack",
            "--set",
            "soil.size.radius_m=2e-4",
            "--set",
            "pack.amount={porosity: 0.65}",
            "-o",
            "{out}",
        ],
        Fails("pack: packing 6.0161e8 grains needs about 175.6 GB of memory"),
    ),
    (
        "radius-1e-5-porosity",
        &[
            "pack",
            "--set",
            "soil.size.radius_m=1e-5",
            "--set",
            "pack.amount={porosity: 0.65}",
            "-o",
            "{out}",
        ],
        Fails("refusing before allocating"),
    ),
    (
        "radius-1e-9-porosity",
        &[
            "pack",
            "--set",
            "soil.size.radius_m=1e-9",
            "--set",
            "pack.amount={porosity: 0.65}",
            "-o",
            "{out}",
        ],
        Fails("pack: packing 4.8128e24 grains"),
    ),
    (
        "radius-2e-4-jammed",
        &[
            "pack",
            "--set",
            "soil.size.radius_m=2e-4",
            "--set",
            "pack.amount={porosity: 0.4}",
            "-o",
            "{out}",
        ],
        Fails("above what random sequential addition can reach"),
    ),
    (
        "radius-1e-5-count",
        &[
            "pack",
            "--set",
            "soil.size.radius_m=1e-5",
            "--set",
            "pack.amount.count=500",
            "-o",
            "{out}",
        ],
        Ok("packed 500 grains"),
    ),
    (
        "radius-1e-9-count",
        &[
            "pack",
            "--set",
            "soil.size.radius_m=1e-9",
            "--set",
            "pack.amount.count=500",
            "-o",
            "{out}",
        ],
        Ok("packed 500 grains"),
    ),
    (
        "radius-zero",
        &["pack", "--set", "soil.size.radius_m=0", "-o", "{out}"],
        Fails("soil.size.radius_m"),
    ),
    (
        "radius-nan",
        &["pack", "--set", "soil.size.radius_m=.nan", "-o", "{out}"],
        Fails("soil.size.radius_m"),
    ),
    (
        "count-1e9",
        &["pack", "--set", "pack.amount.count=1000000000", "-o", "{out}"],
        Fails("above what random sequential addition can reach"),
    ),
];

#[test]
fn fine_soils_are_refused_with_an_estimate_or_packed_sparsely() {
    run_table(fixtures(), FINE_SOILS);
}

/// With the free memory set low, the same refusal for an ordinary scene.
#[test]
fn a_pack_larger_than_free_memory_is_refused() {
    let cases: &[Case] = &[(
        "count-low-memory",
        &["pack", "-c", "scene.yaml", "-o", "{out}"],
        Fails(
            "pack: packing 2.0000e2 grains needs about 60.4 kB of memory, but this machine has 10.0 kB free",
        ),
    )];
    run_table_env(fixtures(), cases, &[("SPARGE_MEMORY_LIMIT_BYTES", "10000")]);
}

/// With the free memory set low, settle and sparge refuse before building the
/// engine, with their estimate: 600 B per particle (a settle measured 589 B at 1e6
/// grains) and, for sparge, the bubbles at once (the run's injections, or as many
/// as fill the water, whichever is fewer).
#[test]
fn a_settle_or_sparge_larger_than_free_memory_is_refused() {
    let cases: &[Case] = &[
        (
            "settle-low-memory",
            &["settle", "pack.h5", "-o", "{out}"],
            Fails("settling 2.0000e2 particles needs about 120.0 kB of memory, but this machine has 10.0 kB free"),
        ),
        (
            "sparge-low-memory",
            &["sparge", "settle.h5", "-o", "{out}"],
            Fails("bubbles at once (over 2.0100e2 injections) needs about"),
        ),
    ];
    run_table_env(fixtures(), cases, &[("SPARGE_MEMORY_LIMIT_BYTES", "10000")]);
}
