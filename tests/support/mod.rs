//! What the integration tests share, one submodule per kind of helper (each test
//! file declares `mod support;` and uses the parts it needs):
//!
//! - [`engine`]: small engine scenes built through the library API only, for the
//!   physics verification tests (`physics_*.rs`, `liggghts_compare`);
//! - [`pipeline`]: pipeline configurations as YAML text, for the tests that run the
//!   binary on a pack-then-settle scene;
//! - [`sparge`]: the tiny settled scene of the `sparge` stage tests, made and run
//!   through the library, and its result file read back;
//! - [`binary`]: runs of the built binary and the temporary directories they use;
//! - [`bits`]: checkpoints read back and compared bit for bit;
//! - [`h5`]: HDF5 files scanned (non-finite floats) and tampered with;
//! - [`synthetic`]: synthetic sparge result files for the `analyze` tests;
//! - [`hostile`]: the table runner and fixtures of the hostile-input catalogue.
//!
//! Every helper works in SI units.

#![allow(dead_code, reason = "each test binary uses a different part of the helpers")]

pub mod binary;
pub mod bits;
pub mod engine;
pub mod h5;
pub mod hostile;
pub mod pipeline;
pub mod sparge;
pub mod synthetic;
