//! Configuration errors: [`ConfigError`], one line naming where the offending text
//! came from ([`ErrorOrigin`]: a file and line, or a `--set` argument), the key, the
//! value and what is allowed; and the wording of the YAML library's messages in it.
//!
//! To word another library message, add its case to `plain_message`.

/// Where the offending text of a [`ConfigError`] came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ErrorOrigin {
    /// A configuration file (or text given a name), with the line when known.
    File {
        /// The file path or the name given to `load_str`.
        source_name: String,
        /// 1-based line of the key, when the key is written in the file.
        line: Option<u64>,
    },
    /// A `--set KEY=VALUE` argument (as given on the command line).
    Set {
        /// The argument, e.g. `soil.size.radius_m=-1`.
        arg: String,
    },
    /// No source known (e.g. [`validate`](super::validate) on a built `Config`).
    Unknown,
}

/// A configuration error. `Display` is one line:
/// `FILE:LINE: KEY = VALUE: WHAT IS ALLOWED`, or `--set ARG: KEY ...: ...`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", render(self))]
pub struct ConfigError {
    /// Where the offending text came from.
    pub origin: ErrorOrigin,
    /// Dotted key path (`soil.size.radius_m`), when known.
    pub key: Option<String>,
    /// The offending value as text, when known.
    pub value: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

fn render(e: &ConfigError) -> String {
    let mut out = String::new();
    match &e.origin {
        ErrorOrigin::File {
            source_name,
            line: Some(line),
        } => out.push_str(&format!("{source_name}:{line}: ")),
        ErrorOrigin::File {
            source_name,
            line: None,
        } => out.push_str(&format!("{source_name}: ")),
        ErrorOrigin::Set { arg } => out.push_str(&format!("--set {arg}: ")),
        ErrorOrigin::Unknown => {}
    }
    match (&e.key, &e.value) {
        (Some(k), Some(v)) => out.push_str(&format!("{k} = {v}: ")),
        (Some(k), None) => out.push_str(&format!("{k}: ")),
        _ => {}
    }
    out.push_str(&e.message);
    // One line, whatever a library message holds.
    out.replace(['\n', '\r'], " ")
}

/// The library message without its trailing " at line L, column C".
pub(super) fn bare_message(err: &serde_saphyr::Error) -> String {
    let text = err.without_snippet().to_string();
    // The position (and, through aliases, "defined at ..." / "used at ...") follows.
    match text.find(" at line ") {
        Some(i) if err.location().is_some() => text[..i].to_string(),
        _ => text,
    }
}

/// The library message, with its terse type errors said in words and its advice
/// to Rust programmers left out.
pub(super) fn plain_message(err: &serde_saphyr::Error) -> String {
    let bare = bare_message(err);
    match bare.as_str() {
        "invalid floating point" => return "expected a number".into(),
        "invalid u64" | "invalid u32" | "invalid usize" => return "expected a whole number >= 0".into(),
        "invalid i64" | "invalid i32" => return "expected a whole number".into(),
        "expected mapping start" => return "expected a mapping of keys (a section)".into(),
        "expected sequence start" => return "expected a list, e.g. [pack, settle]".into(),
        "expected end of mapping after enum variant value" => {
            return "expected exactly one variant key in this section".into()
        }
        _ => {}
    }
    if let Some(rest) = bare.strip_prefix("non-finite float ") {
        let value = rest.split(' ').next().unwrap_or(rest);
        return format!("expected a finite number, got {value}");
    }
    if bare.starts_with("cannot deserialize null into string") {
        return "expected a string, got null".into();
    }
    if bare.starts_with("multiple YAML documents detected") {
        return "expected a single YAML document (found a second one, after `---`)".into();
    }
    if let Some(key) = bare.strip_prefix("duplicate mapping key: ") {
        let key = key.split(',').next().unwrap_or(key);
        return format!("key `{key}` is given twice");
    }
    bare
}
