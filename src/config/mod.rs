//! Configuration: the YAML schema (`schema`), loading (`load`) with `--set`
//! overrides (`overrides`) over a line-tracked YAML tree (`tree`) on which keys
//! of earlier schemas are moved to their current names (`renamed`), strict
//! validation (`validate`) and the errors of all of them (`error`). Errors are one line naming the
//! file and line (or the `--set` argument), the key and what is allowed. The
//! engine never sees these types; stages turn a validated `Config` into a `Scene`.

mod describe;
mod error;
mod load;
mod overrides;
mod renamed;
mod schema;
mod tree;
mod validate;

pub use describe::annotate;
pub use error::{ConfigError, ErrorOrigin};
pub(crate) use load::parse_typed;
pub use load::{key_error, load, load_str, load_with_source, to_yaml, ConfigSource};
pub use overrides::{set_writes, TAG_KEYS};
pub use renamed::RENAMED;
pub use schema::*;
pub use tree::Node;
pub(crate) use tree::{node_yaml, Value};
pub use validate::validate;
