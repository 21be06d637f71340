//! The README's examples run: each fenced `sh` block of "Using it" and "Parameter
//! studies" runs as a bash script (`set -e`) with the real binary, on the small
//! scene of `tests/support/sparge.rs` in place of the pipeline files. Only sizes are
//! changed for speed (the substitutions below); every command, option and key is the
//! README's.

mod support;

use sparge_pipe::config::{self, StageName};
use std::path::Path;
use std::process::Command;

/// Size substitutions: (README text, small-scene text).
const SMALLER: [(&str, &str); 2] = [
    // The porosity row's grain count does not fit the small scene's region.
    ("pack.amount.count=5454", "pack.amount.count=150"),
    ("sparge.max_time_s=0.2", "sparge.max_time_s=0.012"),
];

/// The `sh` blocks of the README's sections `heading`.
fn blocks(readme: &str, heading: &str) -> Vec<String> {
    let section = readme
        .split("\n## ")
        .find(|s| s.starts_with(heading))
        .unwrap_or_else(|| panic!("README has no section {heading:?}"));
    section
        .split("```sh\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap().to_string())
        .collect()
}

#[test]
fn the_readme_examples_run_on_a_small_scene() {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let mut scripts = blocks(&readme, "Using it");
    scripts.extend(blocks(&readme, "Parameter studies"));
    assert!(
        scripts.len() >= 2 && scripts.iter().all(|s| s.contains("sparge-pipe ")),
        "{scripts:?}"
    );

    let dir = tempfile::tempdir().unwrap();
    let mut c = support::sparge::scene_config();
    // Long enough a settle that `--stop-at-step 500` pauses it.
    c.settle.min_time_s = 0.012;
    c.settle.max_time_s = 0.015;
    c.output.dir = "out/demo".into();
    c.output.stages = vec![
        StageName::Pack,
        StageName::Settle,
        StageName::Sparge,
        StageName::Analyze,
    ];
    let yaml = config::to_yaml(&support::sparge::checked(c));
    std::fs::create_dir_all(dir.path().join("pipelines")).unwrap();
    for name in ["demo.yaml", "porosity-sample.yaml"] {
        std::fs::write(dir.path().join("pipelines").join(name), &yaml).unwrap();
    }
    let bin = dir.path().join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_sparge-pipe"), bin.join("sparge-pipe")).unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());

    for script in scripts {
        let mut s = script.clone();
        for (from, to) in SMALLER {
            s = s.replace(from, to);
        }
        let out = Command::new("bash")
            .args(["-euo", "pipefail", "-c", &s])
            .current_dir(dir.path())
            .env("PATH", &path)
            .env("SLURM_ARRAY_TASK_ID", "0")
            .env("SPARGE_MIN_SHARE_WORK", "1")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README example failed:\n{script}\n--- stdout\n{}\n--- stderr\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for made in [
        "out/settle.h5",
        "out/sparge.h5",
        "out/analysis/summary.csv",
        "out/phi035/sparge.h5",
        // One file matches each glob here (one porosity row, one array task):
        // analyze writes that file's outputs.
        "out/sweep/summary.csv",
        "out/bubble-0.0005/sparge.h5",
        "out/bubble-sweep/summary.csv",
        // `run`'s analyze writes SVG as well as PNG, as `analyze` does.
        "out/phi040/analysis/plume_side.svg",
        "out/phi040/analysis/plume_side.png",
    ] {
        assert!(dir.path().join(made).exists(), "{made} not made");
    }
    assert!(
        !dir.path().join("out/settle.periodic.h5").exists(),
        "the resumed settle finished"
    );
}

/// One spelling of the output option, `-o/--output`, in every subcommand's help;
/// the old spellings (`run --output-dir`, `analyze --out`) still work, unlisted.
#[test]
fn every_subcommand_spells_the_output_option_the_same() {
    let help = |args: &[&str]| -> String {
        let out = Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
            .args(args)
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    for sub in ["pack", "settle", "sparge", "run", "analyze"] {
        let h = help(&[sub, "--help"]);
        assert!(h.contains("-o, --output <"), "{sub}: {h}");
        assert!(
            !h.contains("--output-dir") && !h.contains("--out <"),
            "{sub}: {h}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
        .args(["analyze", "missing.h5", "--out"])
        .arg(dir.path().join("a"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("unexpected argument"),
        "--out is still accepted: {err}"
    );
}

/// `config defaults` prints the resolved configuration of a file with --set
/// applied, each key under its doc; the text is a configuration file again.
#[test]
fn config_defaults_prints_every_key_with_its_meaning() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines/demo.yaml");
    let out = Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
        .args(["config", "defaults", "--config"])
        .arg(&file)
        .args(["--set", "seed=7"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("# Seed of every random draw"), "{text}");
    assert!(text.contains("\nseed: 7\n"), "{text}");
    // demo.yaml's grains and a default it does not set, with their units.
    assert!(text.contains("    # Radius, m.\n    radius_m: 0.01\n"), "{text}");
    assert!(text.contains("m/s²") && text.contains("Default 9.81"), "{text}");
    let back = config::load_str(&text, "printed", &[]).unwrap();
    assert_eq!(back, config::load(&file, &["seed=7".to_string()]).unwrap());
}

/// `inspect --config` prints a checkpoint's resolved configuration with the docs.
#[test]
fn inspect_config_prints_the_files_configuration_with_its_docs() {
    let dir = tempfile::tempdir().unwrap();
    let c = support::sparge::scene_config();
    let packed = dir.path().join("pack.h5");
    // Packed by the binary, not in this process: a child spawned meanwhile by another
    // test of this file would inherit the open HDF5 file, and its lock with it.
    let file = dir.path().join("scene.yaml");
    std::fs::write(&file, config::to_yaml(&c)).unwrap();
    let pack = Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
        .args(["pack", "-c"])
        .arg(&file)
        .arg("-o")
        .arg(&packed)
        .output()
        .unwrap();
    assert!(pack.status.success(), "{}", String::from_utf8_lossy(&pack.stderr));
    let out = Command::new(env!("CARGO_BIN_EXE_sparge-pipe"))
        .args(["inspect", "--config"])
        .arg(&packed)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("# Seed of every random draw") && text.contains("\nseed: 7\n"),
        "{text}"
    );
    assert_eq!(config::load_str(&text, "printed", &[]).unwrap(), c);
}
