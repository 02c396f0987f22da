//! Scene file (INTERFACE.md, "Scene file"): serde + TOML with defaults, unknown keys rejected by
//! name, and [`Scene::validate`] that range-checks every value before any work starts.
//!
//! Loading: [`Scene::from_toml_str`] / [`Scene::load`]. The top-level `output` key is accepted
//! either as a string (the output directory) or as the `[output]` table (`fields_every`,
//! `trajectory_every` and an optional `dir`); the output directory defaults to `out/<name>` and
//! the name to the file's stem. [`Scene::to_toml`] writes the scene with every default filled in
//! (always in the table form, with `dir`); loading that text gives back an equal [`Scene`].
//!
//! Every error is a [`ConfigError`] whose `Display` is one line naming the key (with its table
//! path, e.g. `unknown key 'solver.maxiter'`), the allowed values or range, and why.
//! Loading does not range-check; call [`Scene::validate`] (after command-line overrides).

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub use crate::model::{Dynamics, Kinematics, Law};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BackendKind {
    #[serde(rename = "native")]
    Native,
    #[serde(rename = "fenicsx")]
    Fenicsx,
}

impl BackendKind {
    /// The name in scene files (and `Backend::name()` of the backend it selects).
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Native => "native",
            BackendKind::Fenicsx => "fenicsx",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunCfg {
    pub steps: usize,
    pub dt: f64,
    pub seed: u64,
    pub substeps: usize,
    pub backend: BackendKind,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshCfg {
    pub n: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialCfg {
    pub law: Law,
    pub kinematics: Kinematics,
    pub mu: f64,
    pub jm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolventCfg {
    pub dynamics: Dynamics,
    pub c0: f64,
    pub alpha: f64,
    pub c_bar: f64,
    pub gamma: f64,
    pub mobility: f64,
    pub n_mono: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StretchCfg {
    pub strain_max: f64,
    pub ramp_time: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CellsCfg {
    pub count: usize,
    pub traction: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverCfg {
    pub atol: f64,
    pub rtol: f64,
    pub max_iterations: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputCfg {
    pub fields_every: usize,
    pub trajectory_every: usize,
}

/// A whole scene, every default filled in after loading.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub name: String,
    /// Output directory (top-level `output = "..."`; default `out/<name>`).
    pub output_dir: PathBuf,
    pub run: RunCfg,
    pub mesh: MeshCfg,
    pub material: MaterialCfg,
    /// `None`: a purely elastic sheet (no solvent unknowns at all).
    pub solvent: Option<SolventCfg>,
    pub stretch: StretchCfg,
    pub cells: CellsCfg,
    pub solver: SolverCfg,
    pub output: OutputCfg,
}

impl Default for RunCfg {
    fn default() -> Self {
        RunCfg {
            steps: 5000,
            dt: 1e-3,
            seed: 30,
            substeps: 2,
            backend: BackendKind::Native,
        }
    }
}
impl Default for MeshCfg {
    fn default() -> Self {
        MeshCfg { n: 100 }
    }
}
impl Default for MaterialCfg {
    fn default() -> Self {
        MaterialCfg {
            law: Law::NeoHooke,
            kinematics: Kinematics::PlaneStress,
            mu: 1.0,
            jm: 2.0,
        }
    }
}
impl Default for SolventCfg {
    fn default() -> Self {
        SolventCfg {
            dynamics: Dynamics::AllenCahn,
            c0: 1.0,
            alpha: 4.0,
            c_bar: 0.2,
            gamma: 5e-4,
            mobility: 1e5,
            n_mono: 1.0,
        }
    }
}
impl Default for StretchCfg {
    fn default() -> Self {
        StretchCfg {
            strain_max: 0.0,
            ramp_time: 1.0,
        }
    }
}
impl Default for CellsCfg {
    fn default() -> Self {
        CellsCfg {
            count: 500,
            traction: 1e-3,
        }
    }
}
impl Default for SolverCfg {
    fn default() -> Self {
        SolverCfg {
            atol: 1e-10,
            rtol: 1e-10,
            max_iterations: 25,
        }
    }
}
impl Default for OutputCfg {
    fn default() -> Self {
        OutputCfg {
            fields_every: 100,
            trajectory_every: 1,
        }
    }
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            name: "scene".into(),
            output_dir: PathBuf::from("out/scene"),
            run: RunCfg::default(),
            mesh: MeshCfg::default(),
            material: MaterialCfg::default(),
            solvent: None,
            stretch: StretchCfg::default(),
            cells: CellsCfg::default(),
            solver: SolverCfg::default(),
            output: OutputCfg::default(),
        }
    }
}

/// Why a scene could not be loaded or is invalid. `Display` is always one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read scene file {}: {reason}", path.display())]
    Read { path: PathBuf, reason: String },
    /// The text is not valid TOML.
    #[error("TOML syntax error at line {line}, column {column}: {reason}")]
    Syntax {
        line: usize,
        column: usize,
        reason: String,
    },
    /// A key that the scene format does not know (`key` carries its table path).
    #[error("unknown key '{key}' (allowed: {allowed})")]
    UnknownKey { key: String, allowed: String },
    /// A string value outside an enumeration (law, kinematics, dynamics, backend).
    #[error("{key}: unknown value '{value}' (allowed: {allowed})")]
    UnknownValue {
        key: String,
        value: String,
        allowed: String,
    },
    /// A value of the wrong type (or otherwise unparsable).
    #[error("{key}: {reason}")]
    Invalid { key: String, reason: String },
    /// A NaN or infinite float (TOML allows `nan` and `inf`).
    #[error("{key} must be a finite number, got {value}")]
    NonFinite { key: String, value: f64 },
    /// A value outside its allowed range.
    #[error("{key} must be {range}, got {value} ({why})")]
    OutOfRange {
        key: String,
        range: String,
        value: String,
        why: String,
    },
    /// The scene cannot be written as TOML (e.g. a seed above i64::MAX).
    #[error("cannot write the scene as TOML: {reason}")]
    Serialize { reason: String },
}

const TOP_KEYS: &[&str] = &[
    "name", "output", "run", "mesh", "material", "solvent", "stretch", "cells", "solver",
];

/// The top-level table without `output`, which is handled by hand (string or table).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: Option<String>,
    #[serde(default)]
    run: RunCfg,
    #[serde(default)]
    mesh: MeshCfg,
    #[serde(default)]
    material: MaterialCfg,
    solvent: Option<SolventCfg>,
    #[serde(default)]
    stretch: StretchCfg,
    #[serde(default)]
    cells: CellsCfg,
    #[serde(default)]
    solver: SolverCfg,
}

#[derive(Serialize)]
struct SceneOut<'a> {
    name: &'a str,
    run: &'a RunCfg,
    mesh: &'a MeshCfg,
    material: &'a MaterialCfg,
    #[serde(skip_serializing_if = "Option::is_none")]
    solvent: Option<&'a SolventCfg>,
    stretch: &'a StretchCfg,
    cells: &'a CellsCfg,
    solver: &'a SolverCfg,
    output: OutputOut,
}

#[derive(Serialize)]
struct OutputOut {
    dir: String,
    fields_every: usize,
    trajectory_every: usize,
}

/// The backticked names in a serde message, e.g. "unknown field `a`, expected `b` or `c`".
fn backticked(msg: &str) -> Vec<String> {
    msg.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

fn join_path(prefix: &str, path: &str) -> String {
    match (prefix.is_empty(), path.is_empty() || path == ".") {
        (true, _) => path.to_string(),
        (false, true) => prefix.to_string(),
        (false, false) => format!("{prefix}.{path}"),
    }
}

fn quoted_alternatives(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Deserialize `value` into `T`, translating serde/toml errors into one-line [`ConfigError`]s
/// that name the key with its table path (`prefix` is the path of `value` itself).
fn deserialize_at<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    prefix: &str,
) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize::<_, T>(value).map_err(|err| {
        let path = err.path().to_string();
        let msg = err.inner().message().to_string();
        let msg = msg.lines().next().unwrap_or("").trim().to_string();
        let names = backticked(&msg);
        if msg.starts_with("unknown field") && !names.is_empty() {
            let field = &names[0];
            // serde_path_to_error may or may not already include the unknown key itself
            let parent = match path.rsplit_once('.') {
                Some((p, last)) if last == field => p.to_string(),
                None if path == *field => String::new(),
                _ => path.clone(),
            };
            let parent = join_path(prefix, &parent);
            let key = join_path(&parent, field);
            let allowed = if names.len() > 1 {
                names[1..].join(", ")
            } else {
                "no keys".to_string()
            };
            ConfigError::UnknownKey { key, allowed }
        } else if msg.starts_with("unknown variant") && !names.is_empty() {
            ConfigError::UnknownValue {
                key: join_path(prefix, &path),
                value: names[0].clone(),
                allowed: quoted_alternatives(&names[1..]),
            }
        } else {
            // "expected struct RunCfg" says nothing to a user: it is a table
            let reason = match msg.find("expected struct ") {
                Some(i) => format!("{}expected a table", &msg[..i]),
                None => msg,
            };
            ConfigError::Invalid {
                key: join_path(prefix, &path),
                reason,
            }
        }
    })
}

fn with_article(noun: &str) -> String {
    match noun.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => format!("an {noun}"),
        _ => format!("a {noun}"),
    }
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn check_finite(key: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::NonFinite {
            key: key.to_string(),
            value,
        })
    }
}

fn out_of_range(key: &str, range: &str, value: impl std::fmt::Display, why: &str) -> ConfigError {
    ConfigError::OutOfRange {
        key: key.to_string(),
        range: range.to_string(),
        value: value.to_string(),
        why: why.to_string(),
    }
}

fn positive(key: &str, value: f64, why: &str) -> Result<(), ConfigError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(out_of_range(key, "> 0", value, why))
    }
}

fn non_negative(key: &str, value: f64, why: &str) -> Result<(), ConfigError> {
    if value >= 0.0 {
        Ok(())
    } else {
        Err(out_of_range(key, ">= 0", value, why))
    }
}

fn at_least(key: &str, value: usize, min: usize, why: &str) -> Result<(), ConfigError> {
    if value >= min {
        Ok(())
    } else {
        Err(out_of_range(key, &format!(">= {min}"), value, why))
    }
}

impl Scene {
    /// Parse a scene from TOML text. `stem_default_name` is the name used when the file has no
    /// `name` key (normally the file's stem). Does not range-check: see [`Scene::validate`].
    pub fn from_toml_str(text: &str, stem_default_name: &str) -> Result<Scene, ConfigError> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let (line, column) = e.span().map_or((0, 0), |s| line_col(text, s.start));
            ConfigError::Syntax {
                line,
                column,
                reason: e.message().lines().next().unwrap_or("").trim().to_string(),
            }
        })?;
        if let Some(key) = table.keys().find(|k| !TOP_KEYS.contains(&k.as_str())) {
            return Err(ConfigError::UnknownKey {
                key: key.clone(),
                allowed: TOP_KEYS.join(", "),
            });
        }
        let output_value = table.remove("output");
        let raw: RawScene = deserialize_at(toml::Value::Table(table), "")?;
        let name = raw.name.unwrap_or_else(|| stem_default_name.to_string());

        let mut output_dir = None;
        let output = match output_value {
            None => OutputCfg::default(),
            Some(toml::Value::String(dir)) => {
                output_dir = Some(PathBuf::from(dir));
                OutputCfg::default()
            }
            Some(toml::Value::Table(mut t)) => {
                match t.remove("dir") {
                    None => {}
                    Some(toml::Value::String(dir)) => output_dir = Some(PathBuf::from(dir)),
                    Some(other) => {
                        return Err(ConfigError::Invalid {
                            key: "output.dir".into(),
                            reason: format!(
                                "expected a string (the output directory), got {}",
                                with_article(other.type_str())
                            ),
                        })
                    }
                }
                deserialize_at::<OutputCfg>(toml::Value::Table(t), "output").map_err(
                    |e| match e {
                        ConfigError::UnknownKey { key, allowed } => ConfigError::UnknownKey {
                            key,
                            allowed: format!("dir, {allowed}"),
                        },
                        other => other,
                    },
                )?
            }
            Some(other) => {
                return Err(ConfigError::Invalid {
                    key: "output".into(),
                    reason: format!(
                        "expected a string (the output directory) or a table, got {}",
                        with_article(other.type_str())
                    ),
                })
            }
        };
        let output_dir = output_dir.unwrap_or_else(|| Path::new("out").join(&name));
        Ok(Scene {
            name,
            output_dir,
            run: raw.run,
            mesh: raw.mesh,
            material: raw.material,
            solvent: raw.solvent,
            stretch: raw.stretch,
            cells: raw.cells,
            solver: raw.solver,
            output,
        })
    }

    /// Read and parse a scene file; the name defaults to the file's stem.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let stem = path
            .file_stem()
            .map_or_else(|| "scene".into(), |s| s.to_string_lossy());
        Scene::from_toml_str(&text, &stem)
    }

    /// The scene as TOML with every default filled in (the output directory as `output.dir`).
    /// [`Scene::from_toml_str`] of the result gives back an equal scene.
    pub fn to_toml(&self) -> Result<String, ConfigError> {
        let out = SceneOut {
            name: &self.name,
            run: &self.run,
            mesh: &self.mesh,
            material: &self.material,
            solvent: self.solvent.as_ref(),
            stretch: &self.stretch,
            cells: &self.cells,
            solver: &self.solver,
            output: OutputOut {
                dir: self.output_dir.to_string_lossy().into_owned(),
                fields_every: self.output.fields_every,
                trajectory_every: self.output.trajectory_every,
            },
        };
        toml::to_string(&out).map_err(|e| ConfigError::Serialize {
            reason: e.to_string(),
        })
    }

    /// Number of lattice positions a cell can occupy: the (n+1)² vertices without the 4 corners.
    pub fn free_lattice_positions(&self) -> usize {
        (self.mesh.n + 1)
            .saturating_mul(self.mesh.n + 1)
            .saturating_sub(4)
    }

    /// Range-check every value (MODEL.md §3–§5); the first violation is returned.
    /// Non-finite floats are reported before any range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        // finiteness of every float
        check_finite("run.dt", self.run.dt)?;
        check_finite("material.mu", self.material.mu)?;
        check_finite("material.jm", self.material.jm)?;
        if let Some(s) = &self.solvent {
            check_finite("solvent.c0", s.c0)?;
            check_finite("solvent.alpha", s.alpha)?;
            check_finite("solvent.c_bar", s.c_bar)?;
            check_finite("solvent.gamma", s.gamma)?;
            check_finite("solvent.mobility", s.mobility)?;
            check_finite("solvent.n_mono", s.n_mono)?;
        }
        check_finite("stretch.strain_max", self.stretch.strain_max)?;
        check_finite("stretch.ramp_time", self.stretch.ramp_time)?;
        check_finite("cells.traction", self.cells.traction)?;
        check_finite("solver.atol", self.solver.atol)?;
        check_finite("solver.rtol", self.solver.rtol)?;

        positive("run.dt", self.run.dt, "the implicit Euler time step tau")?;
        at_least(
            "run.substeps",
            self.run.substeps,
            1,
            "implicit Euler steps per hydrogel solve",
        )?;
        at_least(
            "mesh.n",
            self.mesh.n,
            2,
            "squares per side; n = 1 leaves no lattice position besides the corners",
        )?;
        positive("material.mu", self.material.mu, "the shear modulus")?;
        positive(
            "material.jm",
            self.material.jm,
            "the Gent limit: W is defined only while tr(C - I) < jm",
        )?;
        if let Some(s) = &self.solvent {
            non_negative(
                "solvent.c0",
                s.c0,
                "the Flory-Huggins prefactor (paper k = c0/2)",
            )?;
            positive(
                "solvent.c_bar",
                s.c_bar,
                "the reference solvent concentration",
            )?;
            let phi = s.alpha * s.c_bar;
            if !(phi > 0.0 && phi < 1.0) {
                return Err(out_of_range(
                    "solvent.alpha * solvent.c_bar",
                    "in (0,1)",
                    phi,
                    "the reference volume fraction phi of the Flory-Huggins energy, ln(phi) and ln(1 - phi)",
                ));
            }
            non_negative("solvent.gamma", s.gamma, "the gradient-energy coefficient")?;
            non_negative("solvent.mobility", s.mobility, "the solvent mobility")?;
            positive(
                "solvent.n_mono",
                s.n_mono,
                "the monomer count N in phi/N ln(phi)",
            )?;
        }
        positive(
            "stretch.ramp_time",
            self.stretch.ramp_time,
            "the strain ramp eps(t) = strain_max min(t, ramp_time)/ramp_time divides by it",
        )?;
        let free = self.free_lattice_positions();
        if self.cells.count > free {
            return Err(out_of_range(
                "cells.count",
                &format!("<= {free}"),
                self.cells.count,
                &format!(
                    "the free lattice positions (n+1)^2 - 4 at mesh.n = {}",
                    self.mesh.n
                ),
            ));
        }
        non_negative(
            "cells.traction",
            self.cells.traction,
            "the traction magnitude f_trac",
        )?;
        non_negative(
            "solver.atol",
            self.solver.atol,
            "the absolute Newton tolerance on |R|",
        )?;
        non_negative(
            "solver.rtol",
            self.solver.rtol,
            "the relative Newton tolerance on |R|/|R0|",
        )?;
        at_least(
            "solver.max_iterations",
            self.solver.max_iterations,
            1,
            "Newton iterations per solve",
        )?;
        at_least(
            "output.fields_every",
            self.output.fields_every,
            1,
            "a VTK snapshot every k-th step",
        )?;
        at_least(
            "output.trajectory_every",
            self.output.trajectory_every,
            1,
            "a cell list every k-th step",
        )?;
        Ok(())
    }
}
