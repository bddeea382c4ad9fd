//! The `done` marker: written last into a results folder, it says what the folder holds.
//!
//! ```text
//! 3f2a9c0d1e4b5a67      the hash that identifies the results (hex, 16 digits as written)
//! config.toml           then every file of the results, one per line
//! trials.csv
//! …
//! ```
//!
//! The hash is the resolved config's for a `dad run` folder (and a sweep point), the
//! manifest's for a sweep's merged files, and that of the files' names and contents for
//! `dad fit` and `dad eval --out`. A folder is complete exactly when its `done` lists every
//! file that was asked for and each of them is there. A marker of one line (written before
//! markers listed their files) stands for the four files every `dad run` writes
//! ([`super::RUN_FILES`]), which such versions wrote before it.

use std::path::Path;

use crate::config::validate::fnv1a;

/// The marker's file name.
pub const DONE: &str = "done";

/// A `done` file that cannot be read or is not a marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BadMarker;

/// A parsed `done` marker.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Marker {
    /// The hash that identifies the results.
    pub hash: u64,
    /// The files it vouches for, in the order written (empty for a one-line marker).
    pub files: Vec<String>,
}

impl Marker {
    /// The marker for `hash` and `files`.
    pub fn new(hash: u64, files: &[&str]) -> Marker {
        Marker {
            hash,
            files: files.iter().map(|f| f.to_string()).collect(),
        }
    }

    /// The file's text.
    pub fn text(&self) -> String {
        let mut s = format!("{:016x}\n", self.hash);
        for f in &self.files {
            s.push_str(f);
            s.push('\n');
        }
        s
    }

    /// Parses a marker's text; `None` when it is not one.
    pub fn parse(text: &str) -> Option<Marker> {
        let mut lines = text.lines();
        let first = lines.next()?;
        if first.is_empty() || first.len() > 16 || !text.ends_with('\n') {
            return None;
        }
        let hash = u64::from_str_radix(first, 16).ok()?;
        let files: Vec<String> = lines.map(str::to_string).collect();
        let plain = |f: &String| !f.is_empty() && !f.contains(['/', '\\']) && f != DONE;
        files.iter().all(plain).then_some(Marker { hash, files })
    }

    /// Reads `dir/done`: `Ok(None)` when there is no marker.
    ///
    /// # Errors
    /// [`BadMarker`] when the file is there but cannot be read or is not a marker.
    pub fn read(dir: &Path) -> Result<Option<Marker>, BadMarker> {
        match std::fs::read_to_string(dir.join(DONE)) {
            Ok(text) => Marker::parse(&text).map(Some).ok_or(BadMarker),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(_) => Err(BadMarker),
        }
    }

    /// Whether every file of `wanted` is listed (`implied` stands in for the list of a
    /// one-line marker) and every listed file is in `dir`.
    pub fn covers(&self, dir: &Path, wanted: &[&str], implied: &[&str]) -> bool {
        let listed: Vec<&str> = if self.files.is_empty() {
            implied.to_vec()
        } else {
            self.files.iter().map(String::as_str).collect()
        };
        wanted.iter().all(|w| listed.contains(w)) && listed.iter().all(|f| dir.join(f).is_file())
    }
}

/// The hash of a set of files: their names and contents, in order.
pub fn content_hash(files: &[(&str, &[u8])]) -> u64 {
    let mut all = Vec::new();
    for (name, bytes) in files {
        all.extend_from_slice(name.as_bytes());
        all.push(0);
        all.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        all.extend_from_slice(bytes);
    }
    fnv1a(&all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marker_text_round_trips_and_bad_markers_are_refused() {
        let m = Marker::new(0x0123_4567_89ab_cdef, &["config.toml", "trials.csv"]);
        assert_eq!(m.text(), "0123456789abcdef\nconfig.toml\ntrials.csv\n");
        assert_eq!(Marker::parse(&m.text()), Some(m));
        let legacy = Marker::parse("00000000000000ff\n").unwrap();
        assert_eq!((legacy.hash, legacy.files.len()), (255, 0));
        for bad in [
            "",
            "0123456789abcdef0\n",
            "0123456789abcdeg\n",
            "0123456789abcdef",
            "0123456789abcdef\n\n",
            "0123456789abcdef\n../x\n",
            "0123456789abcdef\ndone\n",
        ] {
            assert_eq!(Marker::parse(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn covers_needs_every_wanted_file_listed_and_every_listed_file_present() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("a"), "1").unwrap();
        let m = Marker::new(1, &["a", "b"]);
        assert!(!m.covers(d, &["a"], &[]), "b is listed but missing");
        std::fs::write(d.join("b"), "2").unwrap();
        assert!(m.covers(d, &["a"], &[]));
        assert!(m.covers(d, &["a", "b"], &[]));
        assert!(!m.covers(d, &["a", "c"], &[]), "c is not listed");
        let legacy = Marker::new(1, &[]);
        assert!(legacy.covers(d, &["a"], &["a", "b"]));
        assert!(!legacy.covers(d, &["c"], &["a", "b"]));
    }

    #[test]
    fn content_hash_depends_on_names_contents_and_boundaries() {
        let h = content_hash(&[("a", b"xy"), ("b", b"z")]);
        assert_ne!(h, content_hash(&[("a", b"x"), ("b", b"yz")]));
        assert_ne!(h, content_hash(&[("a", b"xy"), ("c", b"z")]));
        assert_eq!(h, content_hash(&[("a", b"xy"), ("b", b"z")]));
    }
}
