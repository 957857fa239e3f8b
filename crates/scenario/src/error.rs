//! Errors of loading and running a scenario, each naming the file, line, column and field.

/// Where a value came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// A position in a scenario file (1-based line and column).
    File {
        /// The file.
        path: String,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        col: usize,
    },
    /// A `--set KEY=VALUE` override.
    Override(String),
    /// The file, position unknown (the field took its default).
    FileDefault(String),
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::File { path, line, col } => write!(f, "{path}:{line}:{col}"),
            Origin::Override(s) => write!(f, "--set {s}"),
            Origin::FileDefault(p) => write!(f, "{p} (default value)"),
        }
    }
}

/// A scenario error. [`ScenarioError::exit_code`] maps it to the runner's exit code.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read the scenario file: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        reason: String,
    },
    /// The RON text does not parse or does not match the format.
    #[error("{origin}: {message}")]
    Syntax {
        /// Where.
        origin: Origin,
        /// What the parser said.
        message: String,
    },
    /// A field is out of range.
    #[error("{origin}: field `{path}` = {value} is out of range; valid: {valid}")]
    Range {
        /// Where.
        origin: Origin,
        /// Dotted path.
        path: String,
        /// The value.
        value: String,
        /// Valid range.
        valid: String,
    },
    /// A setting the case does not use was given a value other than its default.
    #[error("{origin}: {message}")]
    Unused {
        /// Where.
        origin: Origin,
        /// Dotted path of the setting (`contact`, `seed`).
        path: String,
        /// What the case does instead and what to set, starting with the path.
        message: String,
    },
    /// `--set` names a path that does not exist.
    #[error("--set {key}: no such field; nearest valid paths: {suggestions}")]
    UnknownPath {
        /// The path given.
        key: String,
        /// Nearest valid paths, comma separated.
        suggestions: String,
    },
    /// `--set` has a value of the wrong type or no `=`.
    #[error("--set {assignment}: {message}")]
    BadOverride {
        /// The whole assignment.
        assignment: String,
        /// What is wrong.
        message: String,
    },
    /// No scenario of that name.
    #[error("no case named `{name}` in {dir}; available: {available}")]
    UnknownCase {
        /// The name given.
        name: String,
        /// Scenario folder.
        dir: String,
        /// Available cases.
        available: String,
    },
    /// The pipeline rejected the set-up (a stage's validation).
    #[error("{0}")]
    Setup(String),
    /// The run went unstable.
    #[error("{0}")]
    Unstable(String),
    /// The run was interrupted (Ctrl-C); the recording, if any, was closed cleanly.
    #[error("{0}")]
    Interrupted(String),
    /// The recording could not be written.
    #[error("recording: {0}")]
    Record(String),
}

impl ScenarioError {
    /// Exit code of `cargo xtask run`: 2 for bad input, 1 for a run that went unstable (it did
    /// not complete, so its metrics fail), 130 for a run interrupted by Ctrl-C.
    pub fn exit_code(&self) -> i32 {
        match self {
            ScenarioError::Unstable(_) => 1,
            ScenarioError::Interrupted(_) => 130,
            _ => 2,
        }
    }
}

/// Finds the line and column of the field at dotted `path` in RON `source`, following the path
/// segment by segment (each key searched after the previous one). Returns 1-based positions.
pub fn locate(source: &str, path: &str) -> Option<(usize, usize)> {
    let mut from = 0usize;
    let mut found = None;
    for seg in path.split('.') {
        let key = seg.split('[').next().unwrap_or(seg);
        if key.is_empty() || key.chars().all(|c| c.is_ascii_digit()) {
            continue;
        }
        let mut search = from;
        loop {
            let rel = source[search..].find(key)?;
            let at = search + rel;
            let before_ok = at == 0 || !is_ident(source.as_bytes()[at - 1]);
            let after = &source[at + key.len()..];
            let after_ok =
                after.trim_start().starts_with(':') || after.trim_start().starts_with('(');
            let next_ok = after.as_bytes().first().is_none_or(|&b| !is_ident(b));
            if before_ok && after_ok && next_ok && !in_comment(source, at) {
                found = Some(at);
                from = at + key.len();
                break;
            }
            search = at + key.len();
        }
    }
    let at = found?;
    let line = source[..at].matches('\n').count() + 1;
    let col = at - source[..at].rfind('\n').map_or(0, |p| p + 1) + 1;
    Some((line, col))
}

fn is_ident(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

fn in_comment(source: &str, at: usize) -> bool {
    let line_start = source[..at].rfind('\n').map_or(0, |p| p + 1);
    source[line_start..at].contains("//")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_follows_nested_path() {
        let src = "(\n  // radius_m in comment\n  material: (radius_m: 1),\n  setup: Foo((\n    radius_m: -1.0,\n  )),\n)";
        assert_eq!(locate(src, "setup.radius_m"), Some((5, 5)));
        assert_eq!(locate(src, "material.radius_m"), Some((3, 14)));
        assert_eq!(locate(src, "nothing.here"), None);
    }
}
