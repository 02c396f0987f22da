//! The dolfinx backend: `fem_py.Hydrogel` (dolfinx 0.5.2, UFL) embedded through PyO3.
//!
//! This is the only module that touches Python. One interpreter per process (PyO3's
//! `auto-initialize`, the libpython that `PYO3_PYTHON=/usr/bin/python3` linked against); MPI is
//! initialised once, by the first `import mpi4py` (the `Hydrogel` runs on `MPI.COMM_SELF`).
//! Several [`Fenicsx`] values may live in one process; every call attaches to the interpreter
//! with [`Python::attach`], so calls from several threads serialise on the GIL (tests that use
//! this backend belong in one test binary, run serially).
//!
//! Where the `fem_py` package is looked for (the first directory that holds
//! `fem_py/__init__.py` is put at the front of `sys.path`):
//! 1. the environment variable `ABM_FENICSX_PYTHONPATH` (a directory containing `fem_py/`;
//!    several directories separated by `:` are all searched, in order);
//! 2. the project root this crate was compiled from (`env!("CARGO_MANIFEST_DIR")`);
//! 3. next to the executable: its directory and up to three parent directories (so a binary
//!    in `target/release/` of a checkout, or an installed `bin/` beside a `fem_py/`, works).
//!
//! If none holds it, `import fem_py` is attempted anyway (an installed package). If
//! `import dolfinx` fails, or finds a version other than 0.5.x, [`Fenicsx::new`] fails with the
//! one-line [`DOLFINX_MISSING`] message.
//!
//! Only plain arrays cross the boundary (numpy arrays of f64 / i64). Python exceptions become
//! [`SolveError`] variants by class (see [`Fenicsx::step`]); anything unexpected becomes
//! `SolveError::Backend("{type}: {message}\n{traceback}")`. Methods of the [`Backend`] trait
//! that cannot return an error (`reset`, `set_loads`, `add_predictor`) keep a failure and
//! return it from the next `step`/`restore`; `vertex_u`/`vertex_fields` return NaN-filled
//! arrays of the right length on a Python error, `energy`/`stress` return NaN (like native).

use super::{Backend, FemError, SolveError, StepReport, VertexFields, VertexLoad};
use crate::config::{Dynamics, Kinematics, Law, Scene};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The error when dolfinx cannot be imported.
pub const DOLFINX_MISSING: &str =
    "the fenicsx backend needs dolfinx 0.5.2: apt-get install python3-dolfinx (Debian 12)";

/// Environment variable naming the directory that contains `fem_py/`.
pub const PYTHONPATH_ENV: &str = "ABM_FENICSX_PYTHONPATH";

/// The dolfinx hydrogel behind the [`Backend`] trait.
pub struct Fenicsx {
    /// The `fem_py.solver.Hydrogel` instance.
    obj: Py<PyAny>,
    /// The `fem_py.solver` module (exception classes).
    solver: Py<PyAny>,
    /// `numpy`.
    np: Py<PyAny>,
    n: usize,
    /// A failure of a method that cannot report one, returned by the next `step`/`restore`.
    pending: Mutex<Option<SolveError>>,
    /// Where `fem_py` was found (None: from the default sys.path).
    pub fem_py_dir: Option<PathBuf>,
    /// Seconds spent importing and building the forms in [`Fenicsx::new`].
    pub setup_seconds: f64,
}

fn has_fem_py(dir: &Path) -> bool {
    dir.join("fem_py").join("__init__.py").is_file()
}

/// The prefix of the Python this crate was built against (`PYO3_PYTHON`, set to
/// `/usr/bin/python3` in `.cargo/config.toml`): `/usr`.
pub fn built_python_home() -> Option<PathBuf> {
    let exe = PathBuf::from(option_env!("PYO3_PYTHON")?);
    let exe = exe.canonicalize().unwrap_or(exe);
    Some(exe.parent()?.parent()?.to_path_buf())
}

/// Pin the embedded interpreter to the Python this crate was built against. Without it, an
/// embedded interpreter takes its prefix from the first `python3` on PATH, so with a pyenv or
/// virtualenv Python first on PATH it looks for dolfinx in the wrong site-packages. Sets
/// `PYTHONHOME` unless the user set it; call it at program start, before any thread exists and
/// before the interpreter starts.
pub fn pin_python_home() {
    if std::env::var_os("PYTHONHOME").is_none() {
        if let Some(home) = built_python_home() {
            std::env::set_var("PYTHONHOME", home);
        }
    }
}

/// The directory holding `fem_py/`, by the rules of the module documentation.
pub fn locate_fem_py() -> Option<PathBuf> {
    if let Some(v) = std::env::var_os(PYTHONPATH_ENV) {
        for d in std::env::split_paths(&v) {
            if has_fem_py(&d) {
                return Some(d);
            }
        }
    }
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if has_fem_py(&manifest) {
        return Some(manifest);
    }
    if let Ok(exe) = std::env::current_exe() {
        let mut dir = exe.parent().map(Path::to_path_buf);
        for _ in 0..4 {
            match dir {
                Some(d) => {
                    if has_fem_py(&d) {
                        return Some(d);
                    }
                    dir = d.parent().map(Path::to_path_buf);
                }
                None => break,
            }
        }
    }
    None
}

/// A Python exception as [`SolveError::Python`]: its type, message and traceback.
fn describe(py: Python<'_>, err: &PyErr) -> SolveError {
    let kind = err
        .get_type(py)
        .name()
        .map(|s| s.to_string())
        .unwrap_or_else(|_| "Exception".into());
    let message = err
        .value(py)
        .str()
        .map(|s| s.to_string())
        .unwrap_or_default();
    let traceback = err
        .traceback(py)
        .and_then(|t| t.format().ok())
        .unwrap_or_default()
        .trim_end()
        .to_string();
    SolveError::Python {
        kind,
        message,
        traceback,
    }
}

fn attr_f64(v: &Bound<'_, PyAny>, name: &str) -> Option<f64> {
    v.getattr(name).ok()?.extract::<f64>().ok()
}

fn attr_usize(v: &Bound<'_, PyAny>, name: &str) -> Option<usize> {
    v.getattr(name).ok()?.extract::<usize>().ok()
}

/// `what` of NonFinite is a `&'static str` in [`SolveError`]: map the Python strings we know.
fn static_what(what: &str) -> &'static str {
    match what {
        "state" => "state",
        "residual" => "residual",
        "Newton update" => "Newton update",
        "quadrature values" => "quadrature values",
        "restored state" => "restored state",
        _ => "fenicsx state",
    }
}

impl Fenicsx {
    /// Embed Python, import `fem_py` and dolfinx, and build the `Hydrogel` of the scene
    /// (mesh.n, material, solvent, solver.atol/rtol/max_iterations).
    pub fn new(scene: &Scene) -> Result<Fenicsx, SolveError> {
        let t0 = std::time::Instant::now();
        let dir = locate_fem_py();
        let mut me = Python::attach(|py| -> Result<Fenicsx, SolveError> {
            let backend = |e: PyErr| describe(py, &e);
            if let Some(d) = &dir {
                let sys = py.import("sys").map_err(backend)?;
                let path = sys.getattr("path").map_err(backend)?;
                let path = path
                    .cast_into::<PyList>()
                    .map_err(|e| SolveError::Python {
                        kind: "TypeError".into(),
                        message: format!("sys.path is not a list: {e}"),
                        traceback: String::new(),
                    })?;
                let s = d.to_string_lossy().to_string();
                let present = path
                    .iter()
                    .any(|p| p.extract::<String>().map(|p| p == s).unwrap_or(false));
                if !present {
                    path.insert(0, s).map_err(backend)?;
                }
            }
            match py.import("dolfinx") {
                Ok(m) => {
                    let v = m
                        .getattr("__version__")
                        .and_then(|v| v.extract::<String>())
                        .unwrap_or_default();
                    if !v.starts_with("0.5.") {
                        return Err(SolveError::DolfinxMissing {
                            detail: format!("found dolfinx {v}"),
                        });
                    }
                }
                Err(e) => {
                    let ty = e
                        .get_type(py)
                        .name()
                        .map(|s| s.to_string())
                        .unwrap_or_default();
                    let msg = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
                    return Err(SolveError::DolfinxMissing {
                        detail: format!("import dolfinx: {ty}: {msg}"),
                    });
                }
            }
            let np = py.import("numpy").map_err(backend)?;
            let solver = py.import("fem_py.solver").map_err(backend)?;
            let kw = PyDict::new(py);
            let m = &scene.material;
            let law = match m.law {
                Law::NeoHooke => "neo-hooke",
                Law::Gent => "gent",
            };
            let kin = match m.kinematics {
                Kinematics::PlaneStress => "plane-stress",
                Kinematics::PlaneStrain => "plane-strain",
            };
            if let Some(s) = &scene.solvent {
                let d = PyDict::new(py);
                let dyn_ = match s.dynamics {
                    Dynamics::AllenCahn => "allen-cahn",
                    Dynamics::CahnHilliard => "cahn-hilliard",
                };
                (|| -> PyResult<()> {
                    d.set_item("dynamics", dyn_)?;
                    d.set_item("c0", s.c0)?;
                    d.set_item("alpha", s.alpha)?;
                    d.set_item("c_bar", s.c_bar)?;
                    d.set_item("gamma", s.gamma)?;
                    d.set_item("mobility", s.mobility)?;
                    d.set_item("n_mono", s.n_mono)?;
                    Ok(())
                })()
                .map_err(backend)?;
                kw.set_item("solvent", d).map_err(backend)?;
            }
            (|| -> PyResult<()> {
                kw.set_item("mu", m.mu)?;
                kw.set_item("jm", m.jm)?;
                kw.set_item("atol", scene.solver.atol)?;
                kw.set_item("rtol", scene.solver.rtol)?;
                kw.set_item("max_iterations", scene.solver.max_iterations)?;
                Ok(())
            })()
            .map_err(backend)?;
            let cls = solver.getattr("Hydrogel").map_err(backend)?;
            let obj = cls
                .call((scene.mesh.n, law, kin), Some(&kw))
                .map_err(backend)?;
            Ok(Fenicsx {
                obj: obj.unbind(),
                solver: solver.into_any().unbind(),
                np: np.into_any().unbind(),
                n: scene.mesh.n,
                pending: Mutex::new(None),
                fem_py_dir: dir.clone(),
                setup_seconds: 0.0,
            })
        })?;
        me.setup_seconds = t0.elapsed().as_secs_f64();
        Ok(me)
    }

    fn num_vertices(&self) -> usize {
        (self.n + 1) * (self.n + 1)
    }

    fn set_pending(&self, e: SolveError) {
        if let Ok(mut p) = self.pending.lock() {
            if p.is_none() {
                *p = Some(e);
            }
        }
    }

    fn take_pending(&self) -> Option<SolveError> {
        self.pending.lock().ok().and_then(|mut p| p.take())
    }

    /// Map a Python exception to a [`SolveError`] by the class of `fem_py.solver`.
    fn map_err(&self, py: Python<'_>, err: PyErr) -> SolveError {
        let solver = self.solver.bind(py);
        let is = |name: &str| -> bool {
            solver
                .getattr(name)
                .map(|cls| err.is_instance(py, &cls))
                .unwrap_or(false)
        };
        let v = err.value(py).as_any().clone();
        let f = |name: &str| attr_f64(&v, name).unwrap_or(f64::NAN);
        if is("NewtonDivergence") {
            SolveError::Fem(FemError::NotConverged {
                iterations: attr_usize(&v, "iterations").unwrap_or(0),
                residual: f("residual"),
                initial: f("initial"),
            })
        } else if is("GentLimit") {
            SolveError::Fem(FemError::GentLimit {
                trc: f("trc"),
                jm: f("jm"),
                x: f("x"),
                y: f("y"),
            })
        } else if is("NonPositiveJacobian") {
            SolveError::Fem(FemError::NonPositiveDetF {
                det: f("det"),
                x: f("x"),
                y: f("y"),
            })
        } else if is("PhiOutOfRange") {
            SolveError::Fem(FemError::PhiOutOfRange {
                phi: f("phi"),
                x: f("x"),
                y: f("y"),
            })
        } else if is("NonFinite") {
            let what = v
                .getattr("what")
                .and_then(|w| w.extract::<String>())
                .unwrap_or_default();
            SolveError::Fem(FemError::NonFinite {
                what: static_what(&what),
            })
        } else if is("LinearSolverError") {
            let msg = err
                .value(py)
                .str()
                .map(|s| s.to_string())
                .unwrap_or_default();
            SolveError::Petsc(msg)
        } else {
            describe(py, &err)
        }
    }

    /// `np.ascontiguousarray(obj, dtype=float64).ravel()` as a Vec.
    fn to_vec(&self, py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let np = self.np.bind(py);
        let a = np
            .call_method1("ascontiguousarray", (obj, "float64"))?
            .call_method0("ravel")?;
        let r: PyReadonlyArray1<'_, f64> = a.extract()?;
        Ok(r.as_array().to_vec())
    }

    fn to_pairs(&self, py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 2]>> {
        let v = self.to_vec(py, obj)?;
        if v.len() != 2 * self.num_vertices() {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "vertex_u has {} values, expected {}",
                v.len(),
                2 * self.num_vertices()
            )));
        }
        Ok(v.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
    }

    fn optional_field(
        &self,
        py: Python<'_>,
        d: &Bound<'_, PyAny>,
        key: &str,
    ) -> PyResult<Option<Vec<f64>>> {
        let v = d.get_item(key)?;
        if v.is_none() {
            Ok(None)
        } else {
            Ok(Some(self.to_vec(py, &v)?))
        }
    }

    fn scalar(&self, method: &str) -> f64 {
        Python::attach(|py| {
            self.obj
                .bind(py)
                .call_method0(method)
                .and_then(|v| v.extract::<f64>())
                .unwrap_or(f64::NAN)
        })
    }

    /// Number of dofs of the dolfinx state vector.
    pub fn num_dofs(&self) -> Result<usize, SolveError> {
        Python::attach(|py| {
            self.obj
                .bind(py)
                .getattr("num_dofs")
                .and_then(|v| v.extract::<usize>())
                .map_err(|e| self.map_err(py, e))
        })
    }

    /// The cumulative wall-time counters of `Hydrogel.timings()` (seconds inside `step`:
    /// `residual`, `jacobian`, `solve`, `checks`, `other`, `step`, and the call count `steps`),
    /// sorted by name; None if the call fails (e.g. an older `fem_py`).
    pub fn python_timings(&self) -> Option<Vec<(String, f64)>> {
        Python::attach(|py| {
            let d = self.obj.bind(py).call_method0("timings").ok()?;
            let d = d.cast::<PyDict>().ok()?;
            let mut v: Vec<(String, f64)> = d
                .iter()
                .map(|(k, x)| Some((k.extract::<String>().ok()?, x.extract::<f64>().ok()?)))
                .collect::<Option<_>>()?;
            v.sort_by(|a, b| a.0.cmp(&b.0));
            Some(v)
        })
    }

    /// Zero the counters of [`Fenicsx::python_timings`].
    pub fn reset_python_timings(&self) -> Result<(), SolveError> {
        Python::attach(|py| {
            self.obj
                .bind(py)
                .call_method0("reset_timings")
                .map(|_| ())
                .map_err(|e| self.map_err(py, e))
        })
    }

    /// Call an argument-less method of the `Hydrogel` returning a float (diagnostics, tests).
    pub fn call_f64(&self, method: &str) -> Result<f64, SolveError> {
        Python::attach(|py| {
            self.obj
                .bind(py)
                .call_method0(method)
                .and_then(|v| v.extract::<f64>())
                .map_err(|e| self.map_err(py, e))
        })
    }
}

impl Backend for Fenicsx {
    fn name(&self) -> &'static str {
        crate::config::BackendKind::Fenicsx.name()
    }

    fn n(&self) -> usize {
        self.n
    }

    fn reset(&mut self) {
        let r = Python::attach(|py| {
            self.obj
                .bind(py)
                .call_method0("reset")
                .map(|_| ())
                .map_err(|e| self.map_err(py, e))
        });
        if let Err(e) = r {
            self.set_pending(e);
        }
    }

    fn save(&self) -> Vec<f64> {
        Python::attach(|py| {
            let r = self
                .obj
                .bind(py)
                .call_method0("save")
                .and_then(|a| self.to_vec(py, &a));
            match r {
                Ok(v) => v,
                Err(e) => {
                    // An empty state cannot be restored: restore() will report the failure.
                    self.set_pending(self.map_err(py, e));
                    Vec::new()
                }
            }
        })
    }

    fn restore(&mut self, state: &[f64]) -> Result<(), SolveError> {
        if let Some(e) = self.take_pending() {
            return Err(e);
        }
        Python::attach(|py| {
            let a = PyArray1::from_slice(py, state);
            self.obj
                .bind(py)
                .call_method1("restore", (a,))
                .map(|_| ())
                .map_err(|e| self.map_err(py, e))
        })
    }

    fn set_loads(&mut self, loads: &[VertexLoad]) {
        // Loads off the vertex lattice are ignored (as in the native backend).
        let nv = self.n + 1;
        let loads: Vec<&VertexLoad> = loads.iter().filter(|l| l.i < nv && l.j < nv).collect();
        let i: Vec<i64> = loads.iter().map(|l| l.i as i64).collect();
        let j: Vec<i64> = loads.iter().map(|l| l.j as i64).collect();
        let fx: Vec<f64> = loads.iter().map(|l| l.f[0]).collect();
        let fy: Vec<f64> = loads.iter().map(|l| l.f[1]).collect();
        let r = Python::attach(|py| {
            let args = (
                PyArray1::from_vec(py, i),
                PyArray1::from_vec(py, j),
                PyArray1::from_vec(py, fx),
                PyArray1::from_vec(py, fy),
            );
            self.obj
                .bind(py)
                .call_method1("set_loads", args)
                .map(|_| ())
                .map_err(|e| self.map_err(py, e))
        });
        if let Err(e) = r {
            self.set_pending(e);
        }
    }

    /// One implicit Euler step (`Hydrogel.step`). Exceptions by class: `NewtonDivergence` →
    /// `NotConverged`, `GentLimit` → `GentLimit`, `NonPositiveJacobian` → `NonPositiveDetF`,
    /// `PhiOutOfRange` → `PhiOutOfRange`, `NonFinite` → `NonFinite`, `LinearSolverError` →
    /// `Linear`, anything else → `Backend` with type, message and traceback.
    fn step(&mut self, top: f64, dt: f64) -> Result<StepReport, SolveError> {
        if let Some(e) = self.take_pending() {
            return Err(e);
        }
        Python::attach(|py| {
            let r = self
                .obj
                .bind(py)
                .call_method1("step", (top, dt))
                .map_err(|e| self.map_err(py, e))?;
            let (its, r0, rf): (usize, f64, f64) = r.extract().map_err(|e: PyErr| {
                let mut d = describe(py, &e);
                if let SolveError::Python { message, .. } = &mut d {
                    *message = format!("Hydrogel.step returned an unexpected value: {message}");
                }
                d
            })?;
            Ok(StepReport {
                newton_iterations: its,
                initial_residual: r0,
                final_residual: rf,
            })
        })
    }

    fn add_predictor(&mut self, slope: f64) {
        let r = Python::attach(|py| {
            self.obj
                .bind(py)
                .call_method1("add_predictor", (slope,))
                .map(|_| ())
                .map_err(|e| self.map_err(py, e))
        });
        if let Err(e) = r {
            self.set_pending(e);
        }
    }

    fn vertex_u(&self) -> Vec<[f64; 2]> {
        Python::attach(|py| {
            self.obj
                .bind(py)
                .call_method0("vertex_u")
                .and_then(|a| self.to_pairs(py, &a))
                .unwrap_or_else(|_| vec![[f64::NAN; 2]; self.num_vertices()])
        })
    }

    fn vertex_fields(&self) -> VertexFields {
        let nv = self.num_vertices();
        Python::attach(|py| {
            let r = (|| -> PyResult<VertexFields> {
                let d = self.obj.bind(py).call_method0("vertex_fields")?;
                Ok(VertexFields {
                    u: self.to_pairs(py, &d.get_item("u")?)?,
                    c: self.optional_field(py, &d, "c")?,
                    eta: self.optional_field(py, &d, "eta")?,
                    p: self.optional_field(py, &d, "p")?,
                    trc: self.to_vec(py, &d.get_item("trc")?)?,
                })
            })();
            r.unwrap_or_else(|_| VertexFields {
                u: vec![[f64::NAN; 2]; nv],
                c: None,
                eta: None,
                p: None,
                trc: vec![f64::NAN; nv],
            })
        })
    }

    fn energy(&self) -> f64 {
        self.scalar("energy")
    }

    fn stress(&self) -> f64 {
        self.scalar("stress")
    }
}
