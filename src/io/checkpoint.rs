//! `checkpoint.bin`: what a run needs to continue after its last recorded row
//! (`abm-fenicsx resume DIR`).
//!
//! After every row the run replaces the file (through a rename, so it is never half written)
//! with the row's step, the backend's solved state of that row (before the predictor of
//! MODEL.md §6 step 5, in the backend's own dof order), the ordered cell list and the state of
//! the random stream after the step (MODEL.md §7). Everything else a step needs follows from
//! these: def_k from the state and the cells, the predictor from the scene's ramp.
//!
//! With the state goes, when the solver keeps a factorization that later solves start from (the
//! `converged` and `linear` modes), where it was computed ([`KeptBase`]): a resume rebuilds it
//! there, so the resumed run takes the uninterrupted run's iterates bit for bit.
//!
//! Layout (format version 3): one line of JSON (the header below, `state_len` and `base_len`
//! included), a newline, the state as `state_len` little-endian f64 (exact bits, no decimal
//! round trip), then the kept base's state and q_old as `base_len` f64 each (none when
//! `base_len` = 0), and last the CRC-32 (IEEE, little-endian u32) of every byte before it,
//! header included. Version 2 files are version 3 without a base (they are read, and resume
//! with the factorization rebuilt at the resumed state). Version 1 files had no checksum; they,
//! and any other version's, are refused with a line that names the versions. A file that is
//! truncated anywhere or has any byte altered is an error naming the file: a damaged
//! checkpoint is never resumed. The header's version is read first,
//! then the length and the checksum, then the header as a whole.
use super::{write_atomically, IoError, LatticeCell};
use crate::model::KeptBase;
use std::path::Path;

const FORMAT: &str = "abm-fenicsx checkpoint";
const VERSION: u32 = 3;
/// The earlier version this build still reads (no kept base).
const READS_ALSO: u32 = 2;
/// Bytes of the CRC-32 trailer.
const CRC_LEN: usize = 4;

/// A run's state after one recorded row.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The row (step) this is the state of.
    pub step: usize,
    /// `Backend::name()` of the backend that wrote the state.
    pub backend: String,
    pub n: usize,
    /// The scene as run (`scene.toml`'s text), to check that a resume uses the same scene.
    pub scene_toml: String,
    pub state: Vec<f64>,
    /// Cells in list order (empty without cells).
    pub cells: Vec<LatticeCell>,
    /// The random stream after the step: 624 words and the position (None without cells).
    pub rng: Option<(Vec<u32>, usize)>,
    /// Where the solver's kept factorization was computed (None: it keeps none).
    pub base: Option<KeptBase>,
}

/// The fields of the header that are read before the checksum is checked (any version's).
#[derive(serde::Deserialize)]
struct Tag {
    format: String,
    version: u32,
    #[serde(default)]
    state_len: usize,
    #[serde(default)]
    base_len: usize,
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: String,
    version: u32,
    step: usize,
    backend: String,
    n: usize,
    scene_toml: String,
    state_len: usize,
    cells: Vec<LatticeCell>,
    rng_words: Option<Vec<u32>>,
    rng_index: Option<usize>,
    #[serde(default)]
    base_len: usize,
    #[serde(default)]
    base_top: Option<f64>,
    #[serde(default)]
    base_dt: Option<f64>,
}

impl Checkpoint {
    /// Replace `path` with this checkpoint (temporary file and rename).
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        let (rng_words, rng_index) = match &self.rng {
            Some((w, i)) => (Some(w.clone()), Some(*i)),
            None => (None, None),
        };
        let header = Header {
            format: FORMAT.to_string(),
            version: VERSION,
            step: self.step,
            backend: self.backend.clone(),
            n: self.n,
            scene_toml: self.scene_toml.clone(),
            state_len: self.state.len(),
            cells: self.cells.clone(),
            rng_words,
            rng_index,
            base_len: self.base.as_ref().map_or(0, |b| b.x.len()),
            base_top: self.base.as_ref().map(|b| b.top),
            base_dt: self.base.as_ref().map(|b| b.dt),
        };
        if let Some(b) = &self.base {
            if b.x_old.len() != b.x.len() {
                return Err(IoError::Data(format!(
                    "checkpoint: kept base of {} and {} values",
                    b.x.len(),
                    b.x_old.len()
                )));
            }
        }
        let mut bytes = serde_json::to_vec(&header)
            .map_err(|e| IoError::Data(format!("checkpoint header: {e}")))?;
        bytes.push(b'\n');
        bytes.reserve(8 * (self.state.len() + 2 * header.base_len) + CRC_LEN);
        let base = self.base.iter().flat_map(|b| b.x.iter().chain(&b.x_old));
        for x in self.state.iter().chain(base) {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
        let crc = crc32fast::hash(&bytes);
        bytes.extend_from_slice(&crc.to_le_bytes());
        write_atomically(path, &bytes)
    }

    /// Read a checkpoint written by [`Checkpoint::write`] of this format version; a truncated,
    /// altered or foreign file or another version's is an [`IoError::Checkpoint`] naming the file.
    pub fn read(path: &Path) -> Result<Checkpoint, IoError> {
        let bytes = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
        Checkpoint::from_bytes(path, &bytes)
    }

    /// [`Checkpoint::read`] of `bytes` already read from `path` (named in the errors).
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Checkpoint, IoError> {
        let bad = |reason: String| IoError::Checkpoint {
            path: path.to_path_buf(),
            reason,
        };
        let nl = bytes
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| bad("not a checkpoint (no header line): truncated or foreign".into()))?;
        let head = bytes.get(..nl).unwrap_or_default();
        let tag: Tag = serde_json::from_slice(head)
            .map_err(|e| bad(format!("not a checkpoint header (damaged or foreign): {e}")))?;
        if tag.format != FORMAT {
            return Err(bad(format!(
                "not a checkpoint: format \"{}\", expected \"{FORMAT}\"",
                tag.format
            )));
        }
        if tag.version != VERSION && tag.version != READS_ALSO {
            return Err(bad(format!(
                "written by format version {}, this build reads {READS_ALSO} and {VERSION}",
                tag.version
            )));
        }
        let rest = bytes.get(nl + 1..).unwrap_or_default();
        let expected = tag
            .base_len
            .checked_mul(2)
            .and_then(|b| b.checked_add(tag.state_len))
            .and_then(|v| v.checked_mul(8))
            .and_then(|b| b.checked_add(CRC_LEN));
        if expected != Some(rest.len()) {
            return Err(bad(format!(
                "{} bytes after the header, expected {} (state_len = {}, base_len = {}, then the checksum): the file is truncated or damaged",
                rest.len(),
                expected.map_or_else(|| "more than can exist".to_string(), |b| b.to_string()),
                tag.state_len,
                tag.base_len
            )));
        }
        let (covered, trailer) = bytes.split_at(bytes.len() - CRC_LEN);
        let stored = <[u8; CRC_LEN]>::try_from(trailer)
            .map(u32::from_le_bytes)
            .map_err(|_| bad("no checksum: the file is truncated".into()))?;
        let crc = crc32fast::hash(covered);
        if crc != stored {
            return Err(bad(format!(
                "checksum {crc:08x} of the contents, the file says {stored:08x}: the file is damaged"
            )));
        }
        let h: Header = serde_json::from_slice(head)
            .map_err(|e| bad(format!("not a checkpoint header: {e}")))?;
        if (h.state_len, h.base_len) != (tag.state_len, tag.base_len) {
            return Err(bad(
                "the lengths differ between two readings of the header".into()
            ));
        }
        let values = |from: usize, len: usize| -> Vec<f64> {
            rest.get(from * 8..(from + len) * 8)
                .unwrap_or_default()
                .chunks_exact(8)
                .map(|c| {
                    let mut b = [0u8; 8];
                    b.copy_from_slice(c);
                    f64::from_le_bytes(b)
                })
                .collect()
        };
        let state = values(0, h.state_len);
        let base = match (h.base_len, h.base_top, h.base_dt) {
            (0, None, None) => None,
            (len, Some(top), Some(dt)) if len > 0 => Some(KeptBase {
                x: values(h.state_len, len),
                x_old: values(h.state_len + len, len),
                top,
                dt,
            }),
            _ => {
                return Err(bad(
                    "kept base: base_len, base_top and base_dt must come together".into(),
                ))
            }
        };
        let rng = match (h.rng_words, h.rng_index) {
            (Some(w), Some(i)) => Some((w, i)),
            (None, None) => None,
            _ => {
                return Err(bad(
                    "random stream: words and index must come together".into()
                ))
            }
        };
        Ok(Checkpoint {
            step: h.step,
            backend: h.backend,
            n: h.n,
            scene_toml: h.scene_toml,
            state,
            cells: h.cells,
            rng,
            base,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::test_util::temp_dir;

    fn sample() -> Checkpoint {
        Checkpoint {
            step: 17,
            backend: "native".into(),
            n: 4,
            scene_toml: "name = \"x\"\n".into(),
            // values whose decimal forms would not round trip through a short format
            state: vec![0.1 + 0.2, -0.0, 1e-300, f64::MIN_POSITIVE / 3.0, 1.0 / 3.0],
            cells: vec![(1, 2, 3), (0, 1, 1)],
            rng: Some(((0..624).map(|k| k * 7919).collect(), 5)),
            base: Some(KeptBase {
                x: vec![1.0 / 7.0, -2.5, 0.0, 3e-17, 1e300],
                x_old: vec![0.5, 0.25, -0.125, 1.0 / 3.0, -0.0],
                top: 0.05 + 0.01,
                dt: 1e-3,
            }),
        }
    }

    /// Every bit of the state and every field come back.
    #[test]
    fn round_trip_is_exact() {
        let dir = temp_dir("ckpt");
        let path = dir.join("checkpoint.bin");
        let ck = sample();
        ck.write(&path).unwrap();
        let back = Checkpoint::read(&path).unwrap();
        assert_eq!(back.state.len(), ck.state.len());
        for (a, b) in back.state.iter().zip(&ck.state) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(back, ck);
        let none = Checkpoint {
            rng: None,
            ..sample()
        };
        none.write(&path).unwrap();
        assert_eq!(Checkpoint::read(&path).unwrap().rng, None);
        let no_base = Checkpoint {
            base: None,
            ..sample()
        };
        no_base.write(&path).unwrap();
        assert_eq!(Checkpoint::read(&path).unwrap(), no_base);
        let _ = std::fs::remove_dir_all(dir);
    }

    /// A truncated file, a flipped bit, a foreign file, a version 1 file and a missing one are
    /// errors naming the file (every length and every bit: tests/fuzz_checkpoint.rs).
    #[test]
    fn damaged_files_are_errors() {
        let dir = temp_dir("ckpt_bad");
        let path = dir.join("checkpoint.bin");
        sample().write(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let read_err = |b: &[u8]| {
            std::fs::write(&path, b).unwrap();
            Checkpoint::read(&path).unwrap_err().to_string()
        };
        let e = read_err(&bytes[..bytes.len() - 3]);
        assert!(
            e.starts_with("checkpoint ") && e.contains("truncated") && e.contains("checkpoint.bin"),
            "{e}"
        );
        // one bit of the state's middle: only the checksum sees it
        let mut flipped = bytes.clone();
        let mid = bytes.len() - CRC_LEN - 20;
        flipped[mid] ^= 0x10;
        assert!(read_err(&flipped).contains("damaged"));
        let e = read_err(b"step,t\n1,2\n");
        assert!(e.contains("not a checkpoint header"), "{e}");
        // a version 1 file: the header without a checksum after the state
        let nl = bytes.iter().position(|&b| b == b'\n').unwrap();
        let head = String::from_utf8(bytes[..nl].to_vec()).unwrap();
        let v1 = head.replace("\"version\":3", "\"version\":1");
        assert_ne!(v1, head);
        let mut old = v1.into_bytes();
        old.extend_from_slice(&bytes[nl..bytes.len() - CRC_LEN]);
        let e = read_err(&old);
        assert!(
            e.ends_with("checkpoint.bin: written by format version 1, this build reads 2 and 3"),
            "{e}"
        );
        // a version 2 file (version 3 without a kept base) is read
        let plain = Checkpoint {
            base: None,
            ..sample()
        };
        plain.write(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let nl = bytes.iter().position(|&b| b == b'\n').unwrap();
        let head = String::from_utf8(bytes[..nl].to_vec()).unwrap();
        let mut v2 = head.replace("\"version\":3", "\"version\":2").into_bytes();
        v2.extend_from_slice(&bytes[nl..bytes.len() - CRC_LEN]);
        let crc = crc32fast::hash(&v2);
        v2.extend_from_slice(&crc.to_le_bytes());
        assert_eq!(Checkpoint::from_bytes(&path, &v2).unwrap(), plain);
        let e = Checkpoint::read(&dir.join("missing.bin"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.bin"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
