//! Native finite elements (MODEL.md §1–4, §8): the structured left/right mesh, P2 vector and P1
//! scalar Lagrange elements, the 7-point degree-5 rule, energy densities over dual numbers,
//! assembly into a fixed CSC pattern, Newton (no state assembled or factorized twice), and the
//! linear systems with faer sparse factorizations, kept for reuse as preconditioners.
// Element kernels index several arrays by the same local dof or variable number; the loops say
// so. `!(a > b)` is deliberate wherever a NaN must fail the check.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod assembly;
pub mod dofs;
pub mod dual;
pub mod element;
pub mod error;
pub mod linsolve;
pub mod material;
pub mod mesh;
pub mod newton;
pub mod observables;
pub mod quadrature;
