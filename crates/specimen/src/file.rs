//! Versioned specimen files: a packing saved once and loaded by every run that names it, so
//! that those runs skip genesis.
//!
//! Format (JSON, `float_roundtrip`: the numbers read back are the bits written):
//!
//! ```text
//! { "format": "hfdem-specimen", "version": 1,
//!   "genesis": { ...GenesisParams... },   // what made it: a scenario asking for other
//!                                          // parameters gets a mismatch error
//!   "packing": { ...Packing... } }
//! ```

use crate::genesis::{generate, GenesisError, GenesisParams, GenesisPhase, Packing, StressInstall};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` tag of a specimen file.
pub const SPECIMEN_FORMAT: &str = "hfdem-specimen";
/// The version this build writes and reads. (Raise it when genesis makes other packings from
/// the same parameters, so that an old file asks to be regenerated.) Version 2 added
/// `StressInstall::ShrinkDirect` (`hfdem_specimen::genesis` docs); `Servo` and `Shrink`
/// packings did not change, so their version-1 files are still read ([`reads_version`]).
pub const SPECIMEN_VERSION: u32 = 2;

/// Whether this build reads a file of `version` whose packing was made with `install`: the
/// current version, or version 1 for `StressInstall::Servo` and `Shrink` (whose packings
/// version 2 left bit for bit as they were; `ShrinkDirect` has no version-1 files).
pub fn reads_version(version: u64, install: StressInstall) -> bool {
    version == SPECIMEN_VERSION as u64 || (version == 1 && install != StressInstall::ShrinkDirect)
}

/// The file's content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecimenFile {
    /// Always [`SPECIMEN_FORMAT`].
    pub format: String,
    /// [`SPECIMEN_VERSION`] when written by this build.
    pub version: u32,
    /// The genesis parameters that made the packing.
    pub genesis: GenesisParams,
    /// The packing.
    pub packing: Packing,
}

/// Errors of reading, checking and writing specimen files.
#[derive(Debug, thiserror::Error)]
pub enum SpecimenError {
    /// The file could not be read or written.
    #[error("specimen file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid JSON of the specimen format.
    #[error("specimen file {path}:{line}:{column}: {message}; delete it to regenerate it")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Line of the error.
        line: usize,
        /// Column of the error.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// Another format or version.
    #[error("specimen file {path}: {what}; this build reads {SPECIMEN_FORMAT} version {SPECIMEN_VERSION} (and version 1 of Servo genesis): delete the file to regenerate it")]
    Version {
        /// The file.
        path: PathBuf,
        /// What was found.
        what: String,
    },
    /// The file was made with other genesis parameters than the scenario asks for.
    #[error("specimen file {path} was made with genesis.{field} = {in_file}, the scenario asks for {asked}; delete the file (or name another) to regenerate it, or set the scenario's genesis to match")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// Dotted field path.
        field: String,
        /// Value in the file.
        in_file: String,
        /// Value asked for.
        asked: String,
    },
    /// The packing in the file is not usable.
    #[error("specimen file {path}: {what}; delete it to regenerate it")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// Genesis failed.
    #[error(transparent)]
    Genesis(#[from] GenesisError),
}

/// Where a packing came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpecimenSource {
    /// Read from the file.
    Loaded,
    /// Made by genesis (and written to the file).
    Generated,
}

/// The first field whose value differs between two JSON values, as a dotted path.
fn first_difference(
    a: &serde_json::Value,
    b: &serde_json::Value,
    path: &str,
) -> Option<(String, String, String)> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => {
                        if let Some(d) = first_difference(u, v, &p) {
                            return Some(d);
                        }
                    }
                    (u, v) => {
                        let show = |o: Option<&Value>| {
                            o.map_or("(missing)".to_string(), |v| v.to_string())
                        };
                        return Some((p, show(u), show(v)));
                    }
                }
            }
            None
        }
        _ if a == b => None,
        _ => Some((path.to_string(), a.to_string(), b.to_string())),
    }
}

impl SpecimenFile {
    /// Reads and checks a specimen file (format, version, a usable packing).
    pub fn read(path: &Path) -> Result<Self, SpecimenError> {
        let text = std::fs::read_to_string(path).map_err(|source| SpecimenError::Io {
            path: path.into(),
            source,
        })?;
        // format and version first, so that an old file gets the version message
        let head: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| SpecimenError::Parse {
                path: path.into(),
                line: e.line(),
                column: e.column(),
                message: e.to_string(),
            })?;
        let format = head.get("format").and_then(|v| v.as_str()).unwrap_or("");
        let version = head.get("version").and_then(|v| v.as_u64());
        // the install of a file that names none is the default, as its genesis reads back
        let install = head
            .get("genesis")
            .and_then(|g| g.get("stress_install"))
            .map_or(Some(StressInstall::default()), |v| {
                serde_json::from_value(v.clone()).ok()
            });
        let readable = matches!((version, install), (Some(v), Some(i)) if reads_version(v, i));
        if format != SPECIMEN_FORMAT || !readable {
            return Err(SpecimenError::Version {
                path: path.into(),
                what: format!(
                    "format {:?} version {}",
                    format,
                    version.map_or("(none)".to_string(), |v| v.to_string())
                ),
            });
        }
        let file: SpecimenFile = serde_json::from_str(&text).map_err(|e| SpecimenError::Parse {
            path: path.into(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        file.check(path)?;
        Ok(file)
    }

    fn check(&self, path: &Path) -> Result<(), SpecimenError> {
        let bad = |what: String| SpecimenError::Invalid {
            path: path.into(),
            what,
        };
        let pk = &self.packing;
        if pk.disks.is_empty() {
            return Err(bad("the packing has no disks".into()));
        }
        for (k, d) in pk.disks.iter().enumerate() {
            if !(d.x.is_finite() && d.y.is_finite() && d.r > 0.0 && d.r.is_finite()) {
                return Err(bad(format!(
                    "disk {k} has x = {}, y = {}, r = {} (finite centre and r > 0 needed)",
                    d.x, d.y, d.r
                )));
            }
        }
        if !(pk.box_size_m.x > 0.0 && pk.box_size_m.y > 0.0) {
            return Err(bad(format!(
                "box_size_m = {:?}, both > 0 needed",
                pk.box_size_m
            )));
        }
        Ok(())
    }

    /// Writes the file (creating its directory).
    pub fn write(&self, path: &Path) -> Result<(), SpecimenError> {
        let io = |source| SpecimenError::Io {
            path: path.into(),
            source,
        };
        if let Some(dir) = path.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir).map_err(io)?;
            }
        }
        let text = serde_json::to_string(self).expect("a specimen serialises");
        // write then rename, so that an interrupted write never leaves half a file
        let tmp = path.with_extension("json.part");
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Checks that the file was made with `genesis`.
    pub fn check_genesis(&self, path: &Path, genesis: &GenesisParams) -> Result<(), SpecimenError> {
        let a = serde_json::to_value(self.genesis).expect("serialises");
        let b = serde_json::to_value(genesis).expect("serialises");
        match first_difference(&a, &b, "") {
            None => Ok(()),
            Some((field, in_file, asked)) => Err(SpecimenError::Mismatch {
                path: path.into(),
                field,
                in_file,
                asked,
            }),
        }
    }
}

/// Loads the packing of `path` when the file exists (checking that it was made with `genesis`),
/// or runs genesis and writes it there.
pub fn load_or_generate(
    path: &Path,
    genesis: &GenesisParams,
    progress: impl FnMut(GenesisPhase, f64),
) -> Result<(Packing, SpecimenSource), SpecimenError> {
    genesis.validate()?;
    if path.exists() {
        let file = SpecimenFile::read(path)?;
        file.check_genesis(path, genesis)?;
        return Ok((file.packing, SpecimenSource::Loaded));
    }
    let packing = generate(genesis, progress)?;
    let file = SpecimenFile {
        format: SPECIMEN_FORMAT.into(),
        version: SPECIMEN_VERSION,
        genesis: *genesis,
        packing,
    };
    file.write(path)?;
    Ok((file.packing, SpecimenSource::Generated))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Version 2 changed the `Shrink` genesis only: version-1 files of `Servo` genesis are still
    /// read, version-1 `Shrink` files and any other version are not.
    #[test]
    fn version_1_is_read_for_servo_files_only() {
        assert_eq!(SPECIMEN_VERSION, 2);
        for install in [
            StressInstall::Servo,
            StressInstall::Shrink,
            StressInstall::ShrinkDirect,
        ] {
            assert!(reads_version(2, install));
            assert!(!reads_version(0, install));
            assert!(!reads_version(3, install));
        }
        assert!(reads_version(1, StressInstall::Servo));
        assert!(reads_version(1, StressInstall::Shrink));
        assert!(!reads_version(1, StressInstall::ShrinkDirect));
    }
}
