//! Studies: one YAML file describing a set of pipeline runs (a base configuration
//! and sweep axes), run case by case with `run`'s pipeline, sharing settled samples
//! between cases that need the same soil, and collected into one table.
//!
//! Submodules: `file` (the study file's schema and its expansion into cases),
//! `sample` (content keys and locks of the shared samples), `run` (running a case,
//! its state on disk), `collect` (the table), `figure` (the study figures). The file format and the
//! directory layout are documented in `docs/STUDIES.md`.

pub mod collect;
pub mod figure;
pub mod file;
pub mod run;
pub mod sample;

pub use file::{load_study, load_study_str, Assignment, Case, Study};
pub use run::{case_state, run_case, CaseEnd, CaseState};
