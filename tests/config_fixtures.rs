//! Configuration fixtures in the lumol-input style: every `tests/config/good/*.yaml`
//! and `pipelines/*.yaml` must load (`pipelines/*-study.yaml` as study files, every
//! case's configuration), every `tests/config/bad/*.yaml` must fail with the
//! message its `# error:` comment gives (see `tests/config/README.md`).

use sparge_pipe::config::{load, load_str, to_yaml};
use std::path::{Path, PathBuf};

/// The `.yaml` files of a folder under the crate root, sorted.
fn yaml_files(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no fixtures in {}", dir.display());
    files
}

/// The values of the leading `# NAME: value` comment lines.
fn directives(path: &Path, name: &str) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let prefix = format!("# {name}:");
    text.lines()
        .take_while(|l| l.starts_with('#'))
        .filter_map(|l| l.strip_prefix(&prefix))
        .map(|v| v.trim().to_string())
        .collect()
}

/// A path relative to the crate root, as messages show it.
fn relative(path: &Path) -> PathBuf {
    path.strip_prefix(env!("CARGO_MANIFEST_DIR"))
        .unwrap()
        .to_path_buf()
}

fn check_good(path: &Path) {
    let sets = directives(path, "set");
    let config = load(path, &sets).unwrap_or_else(|e| panic!("{} should load: {e}", path.display()));
    let back = load_str(&to_yaml(&config), "resolved", &[])
        .unwrap_or_else(|e| panic!("{}: resolved config does not load: {e}", path.display()));
    assert_eq!(back, config, "{}: to_yaml round trip", path.display());
}

#[test]
fn good_fixtures_load_and_round_trip() {
    for path in yaml_files("tests/config/good") {
        check_good(&path);
    }
}

#[test]
fn pipelines_load_and_round_trip() {
    for path in yaml_files("pipelines") {
        if path
            .file_stem()
            .is_some_and(|s| s.to_string_lossy().ends_with("-study"))
        {
            let study = sparge_pipe::study::load_study(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
            assert!(!study.cases.is_empty(), "{}", path.display());
            for case in &study.cases {
                let back = load_str(&to_yaml(&case.config), "resolved", &[]).unwrap();
                assert_eq!(back, case.config, "{}: {}", path.display(), case.name);
            }
        } else {
            check_good(&path);
        }
    }
}

/// The shipped porosity study is the source's "as published" reading: the counts
/// 6,074, 5,454, 5,035 and 4,616 for the nominal porosities 0.30 to 0.45, in the
/// full box, each case packed, settled, sparged and analysed; the nozzle study
/// shares one sample among the nozzles of a seed.
#[test]
fn the_shipped_studies_are_the_documented_ones() {
    use sparge_pipe::config::{PackAmount, StageName};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = sparge_pipe::study::load_study(&root.join("pipelines/porosity-study.yaml"), &[]).unwrap();
    let rows: Vec<(&str, PackAmount)> = s
        .cases
        .iter()
        .map(|c| (c.name.as_str(), c.config.pack.amount.clone()))
        .collect();
    assert_eq!(
        rows,
        [
            ("phi0.30", PackAmount::Count(6074)),
            ("phi0.35", PackAmount::Count(5454)),
            ("phi0.40", PackAmount::Count(5035)),
            ("phi0.45", PackAmount::Count(4616)),
        ]
    );
    for c in &s.cases {
        assert_eq!(
            [c.config.r#box.x_m, c.config.r#box.y_m, c.config.r#box.z_m],
            [0.6, 0.12, 0.8]
        );
        assert_eq!(c.config.soil.size.max_radius_m(), 0.01);
        assert_eq!(
            c.config.output.stages,
            [
                StageName::Pack,
                StageName::Settle,
                StageName::Sparge,
                StageName::Analyze
            ]
        );
    }
    let n = sparge_pipe::study::load_study(&root.join("pipelines/nozzle-study.yaml"), &[]).unwrap();
    let keys: std::collections::BTreeSet<String> = n
        .cases
        .iter()
        .map(|c| sparge_pipe::study::sample::sample_key(&c.config))
        .collect();
    assert_eq!((n.cases.len(), keys.len()), (6, 2));
}

#[test]
fn bad_fixtures_fail_with_their_message() {
    let mut failures = Vec::new();
    for path in yaml_files("tests/config/bad") {
        let name = relative(&path);
        let expected = directives(&path, "error");
        assert_eq!(
            expected.len(),
            1,
            "{}: needs exactly one `# error:` line",
            name.display()
        );
        let sets = directives(&path, "set");
        // Load by the relative path so the message is the one a user would see.
        let absolute = Path::new(env!("CARGO_MANIFEST_DIR")).join(&name);
        let message = match load(&absolute, &sets) {
            Ok(_) => {
                failures.push(format!(
                    "{}: loaded, expected error `{}`",
                    name.display(),
                    expected[0]
                ));
                continue;
            }
            Err(e) => e
                .to_string()
                .replace(&format!("{}/", env!("CARGO_MANIFEST_DIR")), ""),
        };
        if !message.contains(&expected[0]) {
            failures.push(format!(
                "{}:\n  expected `{}`\n  got      `{message}`",
                name.display(),
                expected[0]
            ));
        }
        if message.contains('\n') {
            failures.push(format!("{}: message is not one line: {message}", name.display()));
        }
        // A file error starts with the file (and line); an override error with the argument.
        let origin = if sets.is_empty() {
            name.display().to_string()
        } else {
            "--set ".into()
        };
        if !message.starts_with(&origin) {
            failures.push(format!(
                "{}: message should start with `{origin}`: {message}",
                name.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_missing_file_is_named() {
    let err = load(Path::new("no/such/file.yaml"), &[]).unwrap_err().to_string();
    assert!(
        err.starts_with("no/such/file.yaml: cannot read configuration:"),
        "{err}"
    );
}

#[test]
fn validate_alone_names_key_value_and_rule() {
    let mut config = sparge_pipe::config::Config::default();
    config.pack.amount = sparge_pipe::config::PackAmount::Porosity(1.2);
    let err = sparge_pipe::config::validate(&config).unwrap_err().to_string();
    assert!(
        err.starts_with("pack.amount.porosity = 1.2: must be in (0, 1)"),
        "{err}"
    );
}
