//! `DIR/sweep.toml`: what a sweep is (its keys, and each point's folder, swept values and
//! config hash), written before any point runs. Every shard writes the same manifest, a
//! different sweep into the same folder is refused by comparing it, and `dad merge` reads
//! it to know which points to combine and in what order.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::validate::fnv1a;

/// The manifest's file name.
pub const FILE: &str = "sweep.toml";

/// Why `DIR/sweep.toml` could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ManifestError {
    /// The file exists but cannot be read.
    #[error("{path}: cannot read: {msg}")]
    Io {
        /// The manifest's path.
        path: String,
        /// The OS error.
        msg: String,
    },
    /// The file is not a manifest: bad TOML, a missing or unknown key, or a point whose
    /// values do not match the keys.
    #[error("{path}: not a dad sweep manifest: {reason}")]
    Malformed {
        /// The manifest's path.
        path: String,
        /// The parser's first line, or what does not match.
        reason: String,
    },
}

/// A sweep's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Hash of the keys and every point's folder and config hash (16 hex digits).
    pub hash: String,
    /// The swept keys: `seed`, then the grid keys in canonical order.
    pub keys: Vec<String>,
    /// The points in canonical order.
    pub points: Vec<PointEntry>,
}

/// One point of the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointEntry {
    /// Folder name under the sweep folder.
    pub dir: String,
    /// One value per key (the seed first), as given on the command line.
    pub values: Vec<String>,
    /// Hash of the point's resolved config (16 hex digits), as in its `done` marker.
    pub hash: String,
}

impl Manifest {
    /// A manifest for `keys` and `points`, with its hash computed.
    pub fn new(keys: Vec<String>, points: Vec<PointEntry>) -> Manifest {
        let mut text = keys.join("\n");
        for p in &points {
            text.push_str(&format!("\n{}\t{}\t{}", p.dir, p.values.join("\t"), p.hash));
        }
        Manifest {
            hash: format!("{:016x}", fnv1a(text.as_bytes())),
            keys,
            points,
        }
    }

    /// The manifest as TOML, with a comment line.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).unwrap_or_default();
        format!("# dad sweep: the points of this sweep; `dad merge` reads this file\n{body}")
    }

    /// Reads `dir/sweep.toml`; `Ok(None)` when there is none.
    ///
    /// # Errors
    /// [`ManifestError::Io`] for an unreadable manifest, [`ManifestError::Malformed`] for one
    /// that is not a manifest.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, ManifestError> {
        let path = dir.join(FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => {
                return Err(ManifestError::Io {
                    path: path.display().to_string(),
                    msg: e.to_string(),
                })
            }
        };
        let malformed = |reason: &str| ManifestError::Malformed {
            path: path.display().to_string(),
            reason: reason.to_string(),
        };
        let m: Manifest = toml::from_str(&text)
            .map_err(|e| malformed(e.message().lines().next().unwrap_or("invalid").trim()))?;
        if m.points.iter().any(|p| p.values.len() != m.keys.len()) {
            return Err(malformed("a point's values do not match the keys"));
        }
        Ok(Some(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifest_round_trips_and_its_hash_covers_the_points() {
        let p = |dir: &str, h: &str| PointEntry {
            dir: dir.into(),
            values: vec!["0".into(), "[1, 2]".into()],
            hash: h.into(),
        };
        let keys = vec!["seed".to_string(), "task.r".to_string()];
        let m = Manifest::new(keys.clone(), vec![p("a", "01"), p("b", "02")]);
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(FILE), m.to_toml()).unwrap();
        assert_eq!(Manifest::read(dir.path()).unwrap(), Some(m.clone()));
        let other = Manifest::new(keys, vec![p("a", "01"), p("b", "03")]);
        assert_ne!(m.hash, other.hash);
        std::fs::write(dir.path().join(FILE), "hash = 3\n").unwrap();
        let e = Manifest::read(dir.path()).unwrap_err().to_string();
        assert!(e.contains("not a dad sweep manifest"), "{e}");
    }
}
