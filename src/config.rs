//! Scene file (INTERFACE.md, "Scene file"): serde + TOML with defaults, unknown keys rejected by
//! name, and `Scene::validate` that range-checks every value before any work starts.
//!
//! NOTE for implementers: the struct layout below is the shared interface; `validate()` and the
//! loading helpers are filled in by the config work.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Law {
    #[serde(rename = "neo-hooke")]
    NeoHooke,
    #[serde(rename = "gent")]
    Gent,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kinematics {
    #[serde(rename = "plane-stress")]
    PlaneStress,
    #[serde(rename = "plane-strain")]
    PlaneStrain,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Dynamics {
    #[serde(rename = "allen-cahn")]
    AllenCahn,
    #[serde(rename = "cahn-hilliard")]
    CahnHilliard,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BackendKind {
    #[serde(rename = "native")]
    Native,
    #[serde(rename = "fenicsx")]
    Fenicsx,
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
