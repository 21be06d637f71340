//! sparge-pipe: a discrete element simulator of air sparging in saturated granular
//! soil. The physical model is specified in `MODEL.md` (shared with this repository's
//! developers; summarised in `docs/`).
//!
//! Units: SI throughout (m, kg, s, N, Pa); names carry the unit where it matters.
//!
//! Layout: `config` (YAML schema and validation) → `scene` (typed run description) →
//! `engine` (the step loop over `particles`, with its neighbour lists, and the
//! `physics` laws) ← `stages` (pack, settle, …, thin over the engine) ↔ `checkpoint` (HDF5).
#![warn(missing_docs)]

pub mod analyze;
pub mod checkpoint;
pub mod config;
pub mod engine;
pub mod math;
pub mod measure;
pub mod particles;
pub mod physics;
pub mod run_env;
pub mod scene;
pub mod stages;
pub mod study;
pub mod xdmf;
