//! `checkpoint.bin`: what a run needs to continue after its last recorded row
//! (`abm-fenicsx resume DIR`).
//!
//! After every row the run replaces the file (through a rename, so it is never half written)
//! with the row's step, the backend's solved state of that row (before the predictor of
//! MODEL.md §6 step 5, in the backend's own dof order), the ordered cell list and the state of
//! the random stream after the step (MODEL.md §7). Everything else a step needs follows from
//! these: def_k from the state and the cells, the predictor from the scene's ramp.
//!
//! Layout: one line of JSON (the header below, `state_len` included), a newline, then the state
//! as `state_len` little-endian f64 — exact bits, no decimal round trip.

use super::{write_atomically, IoError, LatticeCell};
use std::path::Path;

const FORMAT: &str = "abm-fenicsx checkpoint";
const VERSION: u32 = 1;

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
        };
        let mut bytes = serde_json::to_vec(&header)
            .map_err(|e| IoError::Data(format!("checkpoint header: {e}")))?;
        bytes.push(b'\n');
        bytes.reserve(8 * self.state.len());
        for x in &self.state {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
        write_atomically(path, &bytes)
    }

    /// Read a checkpoint written by [`Checkpoint::write`]; a truncated or foreign file is a
    /// [`IoError::Parse`] naming the file.
    pub fn read(path: &Path) -> Result<Checkpoint, IoError> {
        let bytes = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
        let bad = |reason: String| IoError::Parse {
            path: path.to_path_buf(),
            line: 1,
            reason,
        };
        let nl = bytes
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| bad("not a checkpoint (no header line)".into()))?;
        let h: Header = serde_json::from_slice(&bytes[..nl])
            .map_err(|e| bad(format!("not a checkpoint header: {e}")))?;
        if h.format != FORMAT || h.version != VERSION {
            return Err(bad(format!(
                "format \"{}\" version {}, expected \"{FORMAT}\" version {VERSION}",
                h.format, h.version
            )));
        }
        let body = &bytes[nl + 1..];
        if body.len() != 8 * h.state_len {
            return Err(bad(format!(
                "state of {} bytes, expected {} (state_len = {}): the file is truncated",
                body.len(),
                8 * h.state_len,
                h.state_len
            )));
        }
        let state = body
            .chunks_exact(8)
            .map(|c| {
                let mut b = [0u8; 8];
                b.copy_from_slice(c);
                f64::from_le_bytes(b)
            })
            .collect();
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
        let _ = std::fs::remove_dir_all(dir);
    }

    /// A truncated file, a foreign file and a missing one are errors naming the file.
    #[test]
    fn damaged_files_are_errors() {
        let dir = temp_dir("ckpt_bad");
        let path = dir.join("checkpoint.bin");
        sample().write(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        let e = Checkpoint::read(&path).unwrap_err().to_string();
        assert!(
            e.contains("truncated") && e.contains("checkpoint.bin"),
            "{e}"
        );
        std::fs::write(&path, b"step,t\n1,2\n").unwrap();
        let e = Checkpoint::read(&path).unwrap_err().to_string();
        assert!(e.contains("not a checkpoint header"), "{e}");
        let e = Checkpoint::read(&dir.join("missing.bin"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.bin"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
