//! `DIR/parts/`: the finished pieces of an `abm-fenicsx precision` benchmark, so that a
//! benchmark stopped part-way (a killed job, a shared machine's time limit) continues where it
//! stopped when the same command is run again. Each piece is written through a rename once it
//! is complete; a piece that is absent is computed again, one that is present is read.
//!
//! ```text
//! parts/plan.json                  what the pieces belong to: the scene as the benchmark runs
//!                                  it (TOML, output directory blanked), steps, field samples,
//!                                  the given trajectory (or none)
//! parts/reference/state-K.bin      solved state q_K of the reference run (checkpoint format)
//! parts/reference/trajectory.jsonl the reference run's cell lists (written last: its presence
//!                                  means the reference is complete)
//! parts/field-KEY.json             one variant's field errors and decision agreement
//! parts/seed-S-KEY.json            one variant's run of seed S: seconds per step, peak memory,
//!                                  final counts
//! ```
//! Floats are written so that they read back bit for bit (serde_json's `float_roundtrip`).

use super::{write_atomically, Checkpoint, IoError, LatticeCell};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a set of parts belongs to; parts of a different plan are never mixed in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartsPlan {
    pub scene_toml: String,
    pub steps: usize,
    pub field_samples: usize,
    pub trajectory: Option<Vec<Vec<LatticeCell>>>,
}

/// One variant's field errors on identical states and its decision agreement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldPart {
    pub field_error_u: f64,
    pub field_error_def: f64,
    pub agree: usize,
    pub non_tie: usize,
}

/// One variant's ensemble run of one seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedPart {
    pub seconds: Vec<f64>,
    pub peak_bytes: Option<u64>,
    /// Vertical, horizontal, diagonal, N_dipole at the last step (absent when the run had no row).
    pub finals: Option<[f64; 4]>,
}

/// The reference run's cell lists and its first solved states.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferencePart {
    pub cells: Vec<Vec<LatticeCell>>,
    pub states: Vec<Vec<f64>>,
}

/// The `parts/` directory of one benchmark.
#[derive(Debug, Clone)]
pub struct PrecisionParts {
    dir: PathBuf,
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Option<T>, IoError> {
    match std::fs::read(path) {
        Ok(bytes) => serde_json::from_slice(&bytes)
            .map(Some)
            .map_err(|e| IoError::Parse {
                path: path.to_path_buf(),
                line: e.line(),
                reason: format!("{e} (a damaged part: delete it and run the benchmark again)"),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(IoError::io(path, e)),
    }
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), IoError> {
    let bytes =
        serde_json::to_vec(value).map_err(|e| IoError::Data(format!("{}: {e}", path.display())))?;
    write_atomically(path, &bytes)
}

impl PrecisionParts {
    /// Open (create) `dir/parts` for `plan`: a directory whose `plan.json` is another plan's is
    /// an error naming what differs.
    pub fn open(dir: &Path, plan: &PartsPlan) -> Result<PrecisionParts, IoError> {
        let parts = dir.join("parts");
        std::fs::create_dir_all(parts.join("reference")).map_err(|e| IoError::io(&parts, e))?;
        let path = parts.join("plan.json");
        match read_json::<PartsPlan>(&path)? {
            None => write_json(&path, plan)?,
            Some(old) if old == *plan => {}
            Some(old) => {
                let what = if old.steps != plan.steps {
                    "--steps"
                } else if old.field_samples != plan.field_samples {
                    "--field-steps"
                } else if old.trajectory != plan.trajectory {
                    "--trajectory"
                } else {
                    "the scene"
                };
                return Err(IoError::Parts {
                    path: parts.clone(),
                    reason: format!(
                        "holds the parts of another benchmark ({what} differs): choose another output directory or delete it"
                    ),
                });
            }
        }
        Ok(PrecisionParts { dir: parts })
    }

    fn field_path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("field-{key}.json"))
    }

    fn seed_path(&self, seed: u64, key: &str) -> PathBuf {
        self.dir.join(format!("seed-{seed}-{key}.json"))
    }

    fn state_path(&self, k: usize) -> PathBuf {
        self.dir.join("reference").join(format!("state-{k}.bin"))
    }

    fn trajectory_path(&self) -> PathBuf {
        self.dir.join("reference").join("trajectory.jsonl")
    }

    pub fn field(&self, key: &str) -> Result<Option<FieldPart>, IoError> {
        read_json(&self.field_path(key))
    }

    pub fn write_field(&self, key: &str, part: &FieldPart) -> Result<(), IoError> {
        write_json(&self.field_path(key), part)
    }

    pub fn seed(&self, seed: u64, key: &str) -> Result<Option<SeedPart>, IoError> {
        read_json(&self.seed_path(seed, key))
    }

    pub fn write_seed(&self, seed: u64, key: &str, part: &SeedPart) -> Result<(), IoError> {
        write_json(&self.seed_path(seed, key), part)
    }

    /// The reference part, when complete: its trajectory and `samples` states.
    pub fn reference(&self, samples: usize) -> Result<Option<ReferencePart>, IoError> {
        let path = self.trajectory_path();
        if !path.exists() {
            return Ok(None);
        }
        let records = super::read_trajectory(&path)?;
        let cells: Vec<Vec<LatticeCell>> = records.into_iter().map(|(_, c)| c).collect();
        let mut states = Vec::new();
        for k in 0..samples.min(cells.len()) {
            states.push(Checkpoint::read(&self.state_path(k))?.state);
        }
        Ok(Some(ReferencePart { cells, states }))
    }

    /// Write the reference part: the states first, the trajectory last.
    pub fn write_reference(&self, n: usize, part: &ReferencePart) -> Result<(), IoError> {
        for (k, state) in part.states.iter().enumerate() {
            Checkpoint {
                step: k,
                backend: "native".into(),
                n,
                scene_toml: String::new(),
                state: state.clone(),
                // the cells are the trajectory's
                cells: Vec::new(),
                rng: None,
                base: None,
            }
            .write(&self.state_path(k))?;
        }
        let text = super::trajectory::trajectory_text(
            part.cells
                .iter()
                .enumerate()
                .map(|(k, c)| (k, c.as_slice())),
        );
        write_atomically(&self.trajectory_path(), text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> PartsPlan {
        PartsPlan {
            scene_toml: "name = \"a\"\n".into(),
            steps: 3,
            field_samples: 1,
            trajectory: None,
        }
    }

    /// Parts read back bit for bit, a missing part is `None`, and a directory of another plan
    /// is refused with the differing option named.
    #[test]
    fn parts_round_trip() {
        let dir = std::env::temp_dir().join(format!("abm-parts-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let parts = PrecisionParts::open(&dir, &plan()).unwrap();
        assert_eq!(parts.field("linear").unwrap(), None);
        let f = FieldPart {
            field_error_u: 0.1 + 0.2,
            field_error_def: 1.0 / 3.0,
            agree: 7,
            non_tie: 9,
        };
        parts.write_field("linear", &f).unwrap();
        let back = parts.field("linear").unwrap().unwrap();
        assert_eq!(back.field_error_u.to_bits(), f.field_error_u.to_bits());
        assert_eq!(back.field_error_def.to_bits(), f.field_error_def.to_bits());
        let s = SeedPart {
            seconds: vec![std::f64::consts::PI, 1e-300, 0.7],
            peak_bytes: Some(123),
            finals: Some([1.0, 2.0, 3.0, 1.0 / 7.0]),
        };
        parts.write_seed(4, "converged-1e-6", &s).unwrap();
        assert_eq!(parts.seed(4, "converged-1e-6").unwrap().unwrap(), s);
        assert_eq!(parts.reference(1).unwrap(), None);
        let r = ReferencePart {
            cells: vec![vec![(1, 2, 3)], vec![(2, 2, 4)]],
            states: vec![vec![0.1, -2.5e-7]],
        };
        parts.write_reference(10, &r).unwrap();
        assert_eq!(parts.reference(1).unwrap().unwrap(), r);
        // The same plan opens again; another plan's is refused, naming the option.
        PrecisionParts::open(&dir, &plan()).unwrap();
        let mut other = plan();
        other.steps = 4;
        let e = PrecisionParts::open(&dir, &other).unwrap_err().to_string();
        assert!(e.contains("--steps differs"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
