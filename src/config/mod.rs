//! Configuration: the YAML schema (`schema`), loading with `--set` overrides
//! (`load`) and strict validation (`validate`). Errors are one line naming the
//! file and line (or the `--set` argument), the key and what is allowed. The
//! engine never sees these types; stages turn a validated `Config` into a `Scene`.

mod describe;
mod load;
mod schema;
mod validate;

pub use describe::annotate;
pub use load::{
    key_error, load, load_str, load_with_source, to_yaml, ConfigError, ConfigSource, ErrorOrigin, TAG_KEYS,
};
pub(crate) use load::{node_yaml, parse_typed, Node, Value};
pub use schema::*;
pub use validate::validate;
