//! The probes of [`super::probe`] in the `linear` solver mode with `start = "base"` and one
//! implicit Euler step per probe, by sparse solves (the native backend's linear response,
//! [`crate::backend::native::Native::linear_response`]).
//!
//! A cell a with dipole ends p⁻, p⁺ and unit axis e = d/|d| (MODEL.md §5) has the loads
//! f_a = t_a Σ_c e_c w_{a,c}, w_{a,c} = e_c(p⁻) − e_c(p⁺) the difference of the c-components of u
//! at its ends (c over the components with e_c ≠ 0: x for a horizontal cell, y for a vertical
//! one, both for the diagonals), and def(a) of eq. 26 is |D_{a,x}|, |D_{a,y}| or the norm of
//! (D_{a,x}, D_{a,y}) with D_{a,c} = w_{a,c}ᵀ u. For the loads of the probed cell a and, for a
//! pair, the fixed cell b, the linear step gives
//!
//!   D_{a,c} = w_{a,c}ᵀ x₀ + Σ_{k ∈ {a, b}} t_k Σ_{c'} e_{k,c'} w_{a,c}ᵀ J⁻¹ w_{k,c'},
//!
//! every term a form of two forward solves L⁻¹ Pᵀ w: one per component of the probed cell (one
//! or two per probe) and those of the fixed cell, solved once. def₂* is D_{b,c} alike. A cell
//! whose end leaves the lattice has no loads and def 0 (as [`crate::abm::Lattice::deformation`]).
//! The values equal those of the full `linear` step ([`super::probe::run_probes`]) to roundoff
//! for a Cholesky factor (tests/probe.rs); the full step's det F check is not made.

use super::probe::{ProbeError, ProbePlan, ProbeValue};
use crate::abm::{Cell, Lattice};
use crate::backend::native::{LinearResponse, Reach, VertexEntry};
use std::sync::atomic::{AtomicBool, Ordering};

/// One component of a cell: e_c, w_c, w_cᵀ x₀ and the forward solve of w_c.
#[derive(Debug, Clone)]
struct Part {
    e: f64,
    base: f64,
    y: Reach,
}

/// A cell's parts (x before y) and traction.
#[derive(Debug, Clone)]
pub struct CellForm {
    parts: Vec<Part>,
    traction: f64,
}

/// The parts of `cell` with `traction`, solves into `buffers` (reused; one per component);
/// `None` if an end leaves the lattice.
fn form_of(
    lat: &Lattice,
    resp: &LinearResponse,
    cell: &Cell,
    traction: f64,
    buffers: &mut Vec<Reach>,
) -> Option<CellForm> {
    let (minus, plus) = lat.ends(cell)?;
    let (di, dj) = cell.orient.offset();
    let len = ((di * di + dj * dj) as f64).sqrt();
    let e = [di as f64 / len, dj as f64 / len];
    let mut parts = Vec::with_capacity(2);
    for (c, &ec) in e.iter().enumerate() {
        if ec == 0.0 {
            continue;
        }
        let entry = |(i, j): (usize, usize), value| VertexEntry {
            vertex: lat.index(i, j),
            component: c,
            value,
        };
        let w = [entry(minus, 1.0), entry(plus, -1.0)];
        let mut y = buffers.pop().unwrap_or_else(|| resp.reach());
        resp.forward(&w, &mut y);
        parts.push(Part {
            e: ec,
            base: resp.base(&w),
            y,
        });
    }
    Some(CellForm { parts, traction })
}

/// def of the cell of `of` under the loads of `loads` (module docs).
fn deformation(resp: &LinearResponse, of: &CellForm, loads: &[&CellForm]) -> f64 {
    let d: Vec<f64> = of
        .parts
        .iter()
        .map(|p| {
            let mut v = p.base;
            for k in loads {
                for q in &k.parts {
                    v += k.traction * q.e * resp.form(&p.y, &q.y);
                }
            }
            v
        })
        .collect();
    match d.as_slice() {
        [a] => a.abs(),
        [a, b] => a.hypot(*b),
        _ => 0.0,
    }
}

/// The fixed cell's parts of a pair plan (solved once for all probes).
pub fn fixed_form(plan: &ProbePlan, resp: &LinearResponse) -> Option<CellForm> {
    let lat = Lattice::new(plan.n);
    let (cell, traction) = plan.fixed?;
    form_of(&lat, resp, &cell, traction, &mut Vec::new())
}

/// The probes of `cells` by the linear response `resp` of the base state (module docs), in
/// order; `fixed` the fixed cell's parts of a pair plan ([`fixed_form`]). Each value goes to
/// `on_probe`; the stop flag is checked after each probe.
pub fn run_linear_probes(
    plan: &ProbePlan,
    resp: &LinearResponse,
    fixed: Option<&CellForm>,
    cells: &[Cell],
    on_probe: &mut dyn FnMut(&ProbeValue),
    stop: &AtomicBool,
) -> Result<Vec<ProbeValue>, ProbeError> {
    let lat = Lattice::new(plan.n);
    let mut out = Vec::with_capacity(cells.len());
    let mut buffers = Vec::new();
    for cell in cells {
        let probed = form_of(&lat, resp, cell, plan.traction, &mut buffers);
        let loads: Vec<&CellForm> = probed.iter().chain(fixed).collect();
        let def = probed
            .as_ref()
            .map_or(0.0, |p| deformation(resp, p, &loads));
        let def_fixed = plan
            .fixed
            .map(|_| fixed.map_or(0.0, |f| deformation(resp, f, &loads)));
        if !def.is_finite() || def_fixed.is_some_and(|d| !d.is_finite()) {
            return Err(ProbeError::NonFinite {
                x: cell.i as f64 / plan.n as f64,
                y: cell.j as f64 / plan.n as f64,
                orientation: cell.orient.code(),
            });
        }
        if let Some(p) = probed {
            buffers.extend(p.parts.into_iter().map(|p| p.y));
        }
        let value = ProbeValue {
            cell: *cell,
            def,
            def_fixed,
            iterations: 1,
        };
        on_probe(&value);
        out.push(value);
        if stop.load(Ordering::Relaxed) {
            break;
        }
    }
    Ok(out)
}
