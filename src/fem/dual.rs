//! Second-order forward-mode dual numbers (value, gradient, Hessian) over `N` variables.
//!
//! The Hessian is symmetric, so only its upper triangle `h[i][j]`, `j ≥ i`, is computed (the
//! lower one stays 0): read it with `Dual2::hess` (in tests).
//!
//! Each energy density of MODEL.md §3 is written once, generically over this type; its gradient
//! gives the residual integrand and its Hessian the tangent. `N = 0` evaluates the value alone.

use std::ops::{Add, Div, Mul, Neg, Sub};

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dual2<const N: usize> {
    pub(crate) v: f64,
    pub(crate) g: [f64; N],
    pub(crate) h: [[f64; N]; N],
}

impl<const N: usize> Dual2<N> {
    /// A constant (no dependence on the variables).
    #[inline]
    pub(crate) fn cst(v: f64) -> Self {
        Dual2 {
            v,
            g: [0.0; N],
            h: [[0.0; N]; N],
        }
    }

    /// The variable number `i` with value `v`; `i >= N` gives a constant.
    #[inline]
    pub(crate) fn var(v: f64, i: usize) -> Self {
        let mut d = Self::cst(v);
        if i < N {
            d.g[i] = 1.0;
        }
        d
    }

    /// ∂²/∂zᵢ∂zⱼ (from the upper triangle).
    #[cfg(test)]
    pub(crate) fn hess(&self, i: usize, j: usize) -> f64 {
        if i <= j {
            self.h[i][j]
        } else {
            self.h[j][i]
        }
    }

    /// f(self) from f, f', f'' at self.v (the chain rule to second order).
    #[inline]
    pub(crate) fn chain(self, f: f64, df: f64, ddf: f64) -> Self {
        let mut r = Dual2 {
            v: f,
            g: [0.0; N],
            h: [[0.0; N]; N],
        };
        for i in 0..N {
            r.g[i] = df * self.g[i];
            for j in i..N {
                r.h[i][j] = df * self.h[i][j] + ddf * self.g[i] * self.g[j];
            }
        }
        r
    }

    #[inline]
    pub(crate) fn ln(self) -> Self {
        let x = self.v;
        self.chain(x.ln(), 1.0 / x, -1.0 / (x * x))
    }

    #[inline]
    pub(crate) fn recip(self) -> Self {
        let x = self.v;
        self.chain(1.0 / x, -1.0 / (x * x), 2.0 / (x * x * x))
    }

    #[inline]
    pub(crate) fn sq(self) -> Self {
        self * self
    }

    #[inline]
    pub(crate) fn scale(self, s: f64) -> Self {
        let mut r = self;
        r.v *= s;
        for i in 0..N {
            r.g[i] *= s;
            for j in i..N {
                r.h[i][j] *= s;
            }
        }
        r
    }
}

impl<const N: usize> Add for Dual2<N> {
    type Output = Self;
    #[inline]
    fn add(self, b: Self) -> Self {
        let mut r = self;
        r.v += b.v;
        for i in 0..N {
            r.g[i] += b.g[i];
            for j in i..N {
                r.h[i][j] += b.h[i][j];
            }
        }
        r
    }
}

impl<const N: usize> Sub for Dual2<N> {
    type Output = Self;
    #[inline]
    fn sub(self, b: Self) -> Self {
        self + (-b)
    }
}

impl<const N: usize> Neg for Dual2<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.scale(-1.0)
    }
}

impl<const N: usize> Mul for Dual2<N> {
    type Output = Self;
    #[inline]
    fn mul(self, b: Self) -> Self {
        let a = self;
        let mut r = Dual2 {
            v: a.v * b.v,
            g: [0.0; N],
            h: [[0.0; N]; N],
        };
        for i in 0..N {
            r.g[i] = a.v * b.g[i] + b.v * a.g[i];
            for j in i..N {
                r.h[i][j] = a.v * b.h[i][j] + b.v * a.h[i][j] + a.g[i] * b.g[j] + b.g[i] * a.g[j];
            }
        }
        r
    }
}

impl<const N: usize> Div for Dual2<N> {
    type Output = Self;
    #[inline]
    // a / b = a · (1/b): the chain rule of `recip`, then the product rule.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, b: Self) -> Self {
        self * b.recip()
    }
}

impl<const N: usize> Add<f64> for Dual2<N> {
    type Output = Self;
    #[inline]
    fn add(self, b: f64) -> Self {
        let mut r = self;
        r.v += b;
        r
    }
}

impl<const N: usize> Sub<f64> for Dual2<N> {
    type Output = Self;
    #[inline]
    fn sub(self, b: f64) -> Self {
        self + (-b)
    }
}

impl<const N: usize> Mul<f64> for Dual2<N> {
    type Output = Self;
    #[inline]
    fn mul(self, s: f64) -> Self {
        self.scale(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f(x, y) = ln(x y) / (1 + x²) against hand derivatives at (0.7, 1.3).
    #[test]
    fn second_derivatives_match_finite_differences() {
        let f = |x: Dual2<2>, y: Dual2<2>| (x * y).ln() / (x.sq() + 1.0);
        let fv = |x: f64, y: f64| (x * y).ln() / (1.0 + x * x);
        let (x0, y0) = (0.7, 1.3);
        let d = f(Dual2::var(x0, 0), Dual2::var(y0, 1));
        let h = 1e-4;
        let gx = (fv(x0 + h, y0) - fv(x0 - h, y0)) / (2.0 * h);
        let gy = (fv(x0, y0 + h) - fv(x0, y0 - h)) / (2.0 * h);
        assert!((d.g[0] - gx).abs() < 1e-7 && (d.g[1] - gy).abs() < 1e-7);
        let hxx = (fv(x0 + h, y0) - 2.0 * fv(x0, y0) + fv(x0 - h, y0)) / (h * h);
        let hxy = (fv(x0 + h, y0 + h) - fv(x0 + h, y0 - h) - fv(x0 - h, y0 + h)
            + fv(x0 - h, y0 - h))
            / (4.0 * h * h);
        assert!(
            (d.hess(0, 0) - hxx).abs() < 1e-5,
            "{} {}",
            d.hess(0, 0),
            hxx
        );
        assert!((d.hess(0, 1) - hxy).abs() < 1e-5 && (d.hess(1, 0) - hxy).abs() < 1e-5);
    }
}
