//! Hostile configurations (issue 15, catalogue part 4): every bad fixture of
//! `tests/config/bad` through the binary (`pack -c FILE`), hostile `--set` values,
//! and the physical sense checks made before a stage runs (a bubble larger than
//! the nozzle, walls inside the bed, an empty file). Each case is one line with its
//! exact outcome; none may panic.

mod support;

use std::path::Path;
use support::binary::*;
use support::hostile::Expect::*;
use support::hostile::*;

/// The bad fixtures, each with the message of its `# error:` line, and their
/// `# set:` lines as `--set` arguments.
#[test]
fn every_bad_fixture_is_refused_by_the_binary_with_its_message() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = tempdir();
    let mut files: Vec<_> = std::fs::read_dir(root.join("tests/config/bad"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 40, "the fixtures of tests/config/bad");
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let directive = |name: &str| -> Vec<String> {
            text.lines()
                .take_while(|l| l.starts_with('#'))
                .filter_map(|l| l.strip_prefix(&format!("# {name}:")))
                .map(|v| v.trim().to_string())
                .collect()
        };
        let rel = path.strip_prefix(root).unwrap().display().to_string();
        let output = out.path().join("p.h5").display().to_string();
        let mut args = vec!["pack".to_string(), "-c".into(), rel.clone(), "-o".into(), output];
        for s in directive("set") {
            args.push("--set".into());
            args.push(s);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = run_in(root, &args, &[]);
        let expected = directive("error").pop().expect("an # error: line");
        let expect = Fails(Box::leak(expected.into_boxed_str()));
        if let Some(why) = mismatch(&run, expect) {
            failures.push(format!("{rel}: {why}\n  stderr: {}", run.stderr.trim()));
        }
        assert!(
            !out.path().join("p.h5").exists(),
            "{rel}: a refused pack wrote its output"
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Hostile `--set` values and configuration files (in the fixture directory:
/// `scene.yaml` and the files written by [`write_files`]).
const SETS: &[Case] = &[
    (
        "set-no-equals",
        &["pack", "-c", "scene.yaml", "--set", "seed", "-o", "{out}"],
        Fails("--set seed"),
    ),
    (
        "set-empty-key",
        &["pack", "-c", "scene.yaml", "--set", "=3", "-o", "{out}"],
        Fails("--set =3"),
    ),
    (
        "set-unknown-key",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "soil.colour=red",
            "-o",
            "{out}",
        ],
        Fails("soil.colour"),
    ),
    (
        "set-seed-negative",
        &["pack", "-c", "scene.yaml", "--set", "seed=-1", "-o", "{out}"],
        Fails("seed"),
    ),
    (
        "set-seed-float",
        &["pack", "-c", "scene.yaml", "--set", "seed=1.5", "-o", "{out}"],
        Fails("seed"),
    ),
    (
        "set-seed-huge",
        &["pack", "-c", "scene.yaml", "--set", "seed=1e30", "-o", "{out}"],
        Fails("seed"),
    ),
    (
        "set-box-nan",
        &["pack", "-c", "scene.yaml", "--set", "box.x_m=.nan", "-o", "{out}"],
        Fails("box.x_m"),
    ),
    (
        "set-box-inf",
        &["pack", "-c", "scene.yaml", "--set", "box.x_m=.inf", "-o", "{out}"],
        Fails("box.x_m"),
    ),
    (
        "set-box-zero",
        &["pack", "-c", "scene.yaml", "--set", "box.z_m=0", "-o", "{out}"],
        Fails("box.z_m"),
    ),
    (
        "set-box-text",
        &["pack", "-c", "scene.yaml", "--set", "box.x_m=wide", "-o", "{out}"],
        Fails("box.x_m"),
    ),
    (
        "set-gravity-nan",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "gravity_m_s2=.nan",
            "-o",
            "{out}",
        ],
        Fails("gravity_m_s2"),
    ),
    (
        "set-density-negative",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "soil.density_kg_m3=-2650",
            "-o",
            "{out}",
        ],
        Fails("soil.density_kg_m3"),
    ),
    (
        "set-viscosity-nan",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "water.viscosity_pa_s=.nan",
            "-o",
            "{out}",
        ],
        Fails("water.viscosity_pa_s"),
    ),
    (
        "set-surface-negative",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "water.surface_z_m=-1",
            "-o",
            "{out}",
        ],
        Fails("water.surface_z_m"),
    ),
    (
        "set-modulus-zero",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "contacts.soil_soil.effective_modulus_pa=0",
            "-o",
            "{out}",
        ],
        Fails("contacts.soil_soil.effective_modulus_pa"),
    ),
    (
        "set-friction-inf",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "contacts.soil_wall.friction=.inf",
            "-o",
            "{out}",
        ],
        Fails("contacts.soil_wall.friction"),
    ),
    (
        "set-damping-two",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "contacts.bubble_bubble.normal_damping_ratio=2",
            "-o",
            "{out}",
        ],
        Fails("contacts.bubble_bubble.normal_damping_ratio"),
    ),
    (
        "set-settle-time-negative",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "settle.max_time_s=-1",
            "-o",
            "{out}",
        ],
        Fails("settle.max_time_s"),
    ),
    (
        "set-sparge-time-zero",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "sparge.max_time_s=0",
            "-o",
            "{out}",
        ],
        Fails("sparge.max_time_s"),
    ),
    (
        "set-interval-zero",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "sparge.injection_interval_s=0",
            "-o",
            "{out}",
        ],
        Fails("sparge.injection_interval_s"),
    ),
    (
        "set-counters-zero",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "sparge.counters_every_steps=0",
            "-o",
            "{out}",
        ],
        Fails("sparge.counters_every_steps"),
    ),
    (
        "set-attempts-zero",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "sparge.injection_attempts=0",
            "-o",
            "{out}",
        ],
        Fails("sparge.injection_attempts"),
    ),
    (
        "set-max-vented-zero",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "sparge.max_vented=0",
            "-o",
            "{out}",
        ],
        Fails("sparge.max_vented"),
    ),
    (
        "set-nozzle-negative",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "nozzle.size_m=[0.01, -0.01, 0.01]",
            "-o",
            "{out}",
        ],
        Fails("nozzle.size_m = [0.01, -0.01, 0.01]: each edge must be > 0 (m)"),
    ),
    (
        "set-nozzle-outside",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "nozzle.center_xy_m=[1.0, 0.0]",
            "-o",
            "{out}",
        ],
        Fails("nozzle.center_xy_m"),
    ),
    (
        // The key's old name is set at its new place; the error names both.
        "set-nozzle-outside-by-old-name",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "sparge.nozzle_center_xy_m=[1.0, 0.0]",
            "-o",
            "{out}",
        ],
        Fails("--set sparge.nozzle_center_xy_m=[1.0, 0.0]: nozzle.center_xy_m = "),
    ),
    (
        "set-nozzle-short-list",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "nozzle.size_m=[0.01]",
            "-o",
            "{out}",
        ],
        Fails("nozzle.size_m"),
    ),
    (
        "set-time-step-fixed-zero",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "numerics.time_step={mode: fixed, dt_s: 0}",
            "-o",
            "{out}",
        ],
        Fails("numerics.time_step.dt_s"),
    ),
    (
        "set-skin-negative",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "numerics.skin_fraction=-1",
            "-o",
            "{out}",
        ],
        Fails("numerics.skin_fraction"),
    ),
    (
        "set-region-outside",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "pack.region.x_min_m=-5",
            "-o",
            "{out}",
        ],
        Fails("pack.region.x_min_m"),
    ),
    (
        "set-porosity-one",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "pack.amount={porosity: 1.0}",
            "-o",
            "{out}",
        ],
        Fails("pack.amount.porosity"),
    ),
    (
        "set-count-zero",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "pack.amount.count=0",
            "-o",
            "{out}",
        ],
        Fails("pack.amount.count"),
    ),
    (
        "set-count-negative",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "pack.amount.count=-3",
            "-o",
            "{out}",
        ],
        Fails("pack.amount.count"),
    ),
    (
        "set-version-2",
        &["pack", "-c", "scene.yaml", "--set", "version=2", "-o", "{out}"],
        Fails("version = 2"),
    ),
    (
        "set-unclosed-flow",
        &[
            "pack",
            "-c",
            "scene.yaml",
            "--set",
            "soil.size={kind: monosize",
            "-o",
            "{out}",
        ],
        Fails("--set soil.size={kind: monosize"),
    ),
    (
        "file-empty-warns",
        &[
            "pack",
            "-c",
            "empty.yaml",
            "--set",
            "pack.amount.count=20",
            "-o",
            "{out}",
        ],
        Warns("empty.yaml: the configuration is empty (no keys): running with every default"),
    ),
    (
        "file-comments-warns",
        &[
            "pack",
            "-c",
            "comments.yaml",
            "--set",
            "pack.amount.count=20",
            "-o",
            "{out}",
        ],
        Warns("comments.yaml: the configuration is empty"),
    ),
    (
        "file-braces-ok",
        &[
            "pack",
            "-c",
            "braces.yaml",
            "--set",
            "pack.amount.count=20",
            "-o",
            "{out}",
        ],
        Ok("packed 20 grains"),
    ),
    (
        "file-not-utf8",
        &["pack", "-c", "binary.yaml", "-o", "{out}"],
        Fails("binary.yaml: cannot read configuration"),
    ),
    (
        "file-yaml-bomb",
        &["pack", "-c", "bomb.yaml", "-o", "{out}"],
        Fails("bomb.yaml"),
    ),
    (
        "file-huge-number",
        &["pack", "-c", "huge.yaml", "-o", "{out}"],
        Fails("soil.size.radius_m"),
    ),
    (
        "file-list-top",
        &["pack", "-c", "list.yaml", "-o", "{out}"],
        Fails("list.yaml"),
    ),
    (
        "file-deep-nesting",
        &["pack", "-c", "deep.yaml", "-o", "{out}"],
        Fails("deep.yaml"),
    ),
    (
        "file-tab-indent",
        &["pack", "-c", "tabs.yaml", "-o", "{out}"],
        Fails("tabs.yaml"),
    ),
];

/// Physical sense checked before a stage runs (docs in README "Refusals").
const SENSE: &[Case] = &[
    ("bubble-larger-than-nozzle", &["sparge", "settle.h5", "-o", "{out}", "--set", "bubble.size.radius_m=0.01"], Fails("--set bubble.size.radius_m=0.01: bubble.size.radius_m = 0.01: a bubble of this radius does not fit the nozzle box (nozzle.size_m, smallest edge 0.01 m): must be <= 0.005 (m, half the smallest edge)")),
    ("bubble-uniform-too-large", &["sparge", "settle.h5", "-o", "{out}", "--set", "bubble.size={kind: uniform, min_radius_m: 0.001, max_radius_m: 0.006}"], Fails("bubble.size.max_radius_m = 0.006: a bubble of this radius does not fit the nozzle box")),
    ("nozzle-flatter-than-bubble", &["sparge", "settle.h5", "-o", "{out}", "--set", "nozzle.size_m=[0.01, 0.01, 0.001]"], Fails("smallest edge 0.001 m")),
    ("bubble-too-large-in-pack", &["pack", "-c", "scene.yaml", "--set", "bubble.size.radius_m=0.02", "-o", "{out}"], Fails("does not fit the nozzle box")),
    ("walls-inside-bed-sparge", &["sparge", "settle.h5", "-o", "{out}", "--set", "box.x_m=0.05"], Fails("box: the walls of this configuration (box.x_m = 0.05, box.y_m = 0.04) cut the bed of settle.h5: /particles/position_m row")),
    ("walls-inside-bed-y", &["sparge", "settle.h5", "-o", "{out}", "--set", "box.y_m=0.03"], Fails("beyond wall y_")),
    ("walls-inside-bed-settle", &["settle", "pack.h5", "-o", "{out}", "--set", "box.x_m=0.04"], Fails("cut the bed of pack.h5")),
    ("walls-inside-bed-config", &["settle", "pack.h5", "-o", "{out}", "-c", "narrow.yaml"], Fails("box: the walls of this configuration (box.x_m = 0.03")),
    ("wider-box-runs", &["sparge", "settle.h5", "-o", "{out}", "--set", "box.x_m=0.08", "--stop-at-step", "2"], Pauses("paused at step 2")),
    ("plain-sparge-pauses", &["sparge", "settle.h5", "-o", "{out}", "--stop-at-step", "2"], Pauses("paused at step 2")),
];

fn write_files(dir: &Path) {
    let scene = std::fs::read_to_string(dir.join("scene.yaml")).unwrap();
    let files: [(&str, Vec<u8>); 10] = [
        ("empty.yaml", b"".to_vec()),
        ("comments.yaml", b"# nothing here\n\n# at all\n".to_vec()),
        ("braces.yaml", b"{}\n".to_vec()),
        ("binary.yaml", vec![0xff, 0xfe, 0x00, 0x80, 0x81]),
        ("bomb.yaml", b"a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\nc: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]\ne: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]\ng: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]\nh: [*g, *g, *g, *g, *g, *g, *g, *g, *g]\n".to_vec()),
        ("huge.yaml", b"soil:\n  size: {kind: monosize, radius_m: 1e400}\n".to_vec()),
        ("list.yaml", b"- 1\n- 2\n".to_vec()),
        ("deep.yaml", format!("box: {}1{}\n", "[".repeat(10_000), "]".repeat(10_000)).into_bytes()),
        ("tabs.yaml", b"box:\n\tx_m: 0.1\n".to_vec()),
        ("narrow.yaml", scene.replace("x_m: 0.06", "x_m: 0.03").into_bytes()),
    ];
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
}

#[test]
fn hostile_settings_are_refused_naming_the_key() {
    let dir = tempdir();
    for f in ["scene.yaml", "pack.h5", "settle.h5"] {
        std::fs::copy(fixtures().join(f), dir.path().join(f)).unwrap();
    }
    write_files(dir.path());
    run_table(dir.path(), SETS);
}

#[test]
fn physical_sense_is_checked_before_running() {
    let dir = tempdir();
    for f in ["scene.yaml", "pack.h5", "settle.h5"] {
        std::fs::copy(fixtures().join(f), dir.path().join(f)).unwrap();
    }
    write_files(dir.path());
    run_table(dir.path(), SENSE);
}
