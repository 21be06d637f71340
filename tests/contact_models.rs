//! The models a checkpoint records (root attributes `contact_model`, `drag_model`,
//! docs/CHECKPOINT.md): a file naming a model this build does not have is refused
//! with one line naming the attribute, and a file written before they were recorded
//! reads as the defaults, the only models there were.

mod support;

use std::path::Path;
use support::hostile::Expect::*;
use support::hostile::*;
use support::{binary::*, h5::*};

/// A pack result of the demo pipeline in `dir` (a second or so).
fn pack(dir: &Path) -> std::path::PathBuf {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines/demo.yaml");
    let config = config.display().to_string();
    let run = run_in(dir, &["pack", "-c", &config, "-o", "pack.h5"], &[]);
    assert_eq!(run.code, Some(0), "pack: {}", run.stderr);
    dir.join("pack.h5")
}

#[test]
fn a_checkpoint_of_a_model_this_build_lacks_is_refused_naming_the_attribute() {
    let dir = tempdir();
    let pack = pack(dir.path());
    set_root_str_attr(&pack, "contact_model", "hertz_mindlin");
    let run = run_in(dir.path(), &["settle", "pack.h5", "-o", "settle.h5"], &[]);
    let expect = Fails(
        "root attribute `contact_model` is \"hertz_mindlin\", a model this sparge-pipe does not have \
         (it has: rolling_resistance_linear)",
    );
    assert_eq!(mismatch(&run, expect), None, "{}", run.stderr);
    assert!(!dir.path().join("settle.h5").exists());

    set_root_str_attr(&pack, "contact_model", "rolling_resistance_linear");
    set_root_str_attr(&pack, "drag_model", "schiller_naumann");
    let run = run_in(dir.path(), &["inspect", "pack.h5"], &[]);
    let expect = Fails("root attribute `drag_model` is \"schiller_naumann\"");
    assert_eq!(mismatch(&run, expect), None, "{}", run.stderr);
}

#[test]
fn a_checkpoint_written_before_the_models_were_recorded_reads_as_the_defaults() {
    let dir = tempdir();
    let pack = pack(dir.path());
    delete_root_attr(&pack, "contact_model");
    delete_root_attr(&pack, "drag_model");
    let run = run_in(dir.path(), &["inspect", "pack.h5"], &[]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
}
