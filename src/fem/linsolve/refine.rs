//! Iterative refinement, x ← x + P⁻¹(b − J x) from x = 0, with a factorization P of J or of a
//! nearby J: against the unregularized J after a fresh LDLᵀ (whose pivots were regularized), and
//! with a kept factorization instead of a new one ([`super::Reuse::First`]). Residuals are
//! measured after the row scaling of [`super::ldlt::Scaling`], and a solution is accepted only at
//! the thresholds below, so that the Newton iterates are those of exact solves to roundoff.

use super::sparsity::Pattern;
use crate::fem::error::LinearError;

/// Relative residual a refined solve must reach (fresh LDLᵀ, or a reused factorization): a fresh
/// LDLᵀ of the hydrogel systems gives 4e-12 without refinement (docs/performance.md, "Kept
/// factorizations as refinement preconditioners") ...
pub(crate) const EXACT: f64 = 1e-11;

/// ... or stagnate at, when roundoff in J x limits it (the row-scaled hydrogel systems stop near
/// 2e-12): far below what Newton's iterates feel.
pub(crate) const FLOOR: f64 = 1e-9;

/// A sweep below [`FLOOR`] that gains less than this factor (rn > STAGNATION·last) has reached
/// the roundoff floor of the residual: the solution is accepted. No measurement behind the value
/// is recorded.
pub(crate) const STAGNATION: f64 = 0.1;

/// A reused factorization gives up after a sweep that gains less than this factor
/// (rn > REUSED_MIN_GAIN·last): it would not reach [`EXACT`] within its budget. No measurement
/// behind the value is recorded; a kept factorization at the first solve of a step contracts by
/// 1e-5 to 1e-8 per sweep (docs/performance.md).
pub(crate) const REUSED_MIN_GAIN: f64 = 0.5;

/// Refinement sweeps of a fresh LDLᵀ against the unregularized J before it counts as failed (the
/// solver then falls back to LU). No measurement behind the value is recorded.
pub(crate) const FRESH_LDLT_SWEEPS: usize = 20;

/// Sweeps to reach [`EXACT`] at a contraction `rho` per sweep.
fn predicted_sweeps(rho: f64) -> usize {
    if !(rho < 1.0) {
        return usize::MAX;
    }
    if rho <= 0.0 {
        return 1;
    }
    (EXACT.ln() / rho.ln()).ceil() as usize
}

/// Refines J x = b, J with values `vals` in `pattern`, `apply` the preconditioner d ← P⁻¹ d and
/// `rows` the row scaling of the residual norms. `Some(x)` once ‖b − J x‖ ≤ [`EXACT`]·‖b‖, or once
/// a sweep below [`FLOOR`]·‖b‖ stagnates ([`STAGNATION`]); `None` after [`FRESH_LDLT_SWEEPS`].
/// A reused factorization (`budget`: the sweeps a new factorization costs) gives up (`None`)
/// when the contraction of its first sweep predicts more sweeps than that, or a later sweep gains
/// less than [`REUSED_MIN_GAIN`].
pub(crate) fn refine(
    pattern: &Pattern,
    vals: &[f64],
    rows: &[f64],
    b: &[f64],
    budget: Option<usize>,
    apply: impl Fn(&mut [f64]) -> Result<(), LinearError>,
) -> Result<Option<Vec<f64>>, LinearError> {
    let scaled_norm = |v: &[f64]| {
        v.iter()
            .zip(rows)
            .map(|(x, s)| (x * s) * (x * s))
            .sum::<f64>()
            .sqrt()
    };
    let bnorm = scaled_norm(b);
    let mut x = vec![0.0; pattern.ndof()];
    let mut r = b.to_vec();
    let mut last = f64::INFINITY;
    let reused = budget.is_some();
    let sweeps = budget.unwrap_or(FRESH_LDLT_SWEEPS);
    for sweep in 0..sweeps {
        let mut d = r.clone();
        apply(&mut d)?;
        for (xi, di) in x.iter_mut().zip(&d) {
            *xi += di;
        }
        r.copy_from_slice(b);
        pattern.sub_mul(vals, &x, &mut r);
        let rn = scaled_norm(&r);
        if rn <= EXACT * bnorm {
            return Ok(Some(x));
        }
        // Stagnating at the roundoff floor of the residual itself.
        if rn <= FLOOR * bnorm && rn > STAGNATION * last {
            return Ok(Some(x));
        }
        let slow = !(rn <= REUSED_MIN_GAIN * last);
        if reused && (slow || (sweep == 0 && predicted_sweeps(rn / bnorm) > sweeps)) {
            return Ok(None);
        }
        last = rn;
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1e-11 takes 4 sweeps at a contraction of 1e-3, 2 at 1e-6, one at 0; none converges at 1.
    #[test]
    fn sweeps_predicted_from_the_contraction() {
        assert_eq!(predicted_sweeps(1e-3), 4);
        assert_eq!(predicted_sweeps(1e-6), 2);
        assert_eq!(predicted_sweeps(0.0), 1);
        assert_eq!(predicted_sweeps(1.0), usize::MAX);
        assert_eq!(predicted_sweeps(f64::NAN), usize::MAX);
    }
}
