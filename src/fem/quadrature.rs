//! Quadrature of degree 5 (MODEL.md §1): the symmetric 7-point Radon rule on triangles (the rule
//! FIAT and basix give for degree 5; centroid weight 9/80 on the reference triangle of area 1/2)
//! and 3-point Gauss–Legendre on facets.

/// Barycentric points and weights relative to the triangle area (weights sum to 1).
pub(crate) fn triangle7() -> [([f64; 3], f64); 7] {
    let s = 15f64.sqrt();
    let a1 = (6.0 - s) / 21.0;
    let b1 = (9.0 + 2.0 * s) / 21.0;
    let a2 = (6.0 + s) / 21.0;
    let b2 = (9.0 - 2.0 * s) / 21.0;
    let w1 = (155.0 - s) / 1200.0;
    let w2 = (155.0 + s) / 1200.0;
    [
        ([1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0], 9.0 / 40.0),
        ([a1, a1, b1], w1),
        ([a1, b1, a1], w1),
        ([b1, a1, a1], w1),
        ([a2, a2, b2], w2),
        ([a2, b2, a2], w2),
        ([b2, a2, a2], w2),
    ]
}

/// Gauss–Legendre points on [0, 1] and weights summing to 1 (exact to degree 5).
pub(crate) fn line3() -> [(f64, f64); 3] {
    let r = (0.6f64).sqrt() / 2.0;
    [
        (0.5 - r, 5.0 / 18.0),
        (0.5, 8.0 / 18.0),
        (0.5 + r, 5.0 / 18.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rule integrates every monomial x^a y^b, a + b ≤ 5, exactly on the unit right triangle
    /// (∫ x^a y^b = a! b! / (a + b + 2)!).
    #[test]
    fn triangle_rule_is_exact_to_degree_5() {
        let fact = |k: u32| (1..=k).map(|v| v as f64).product::<f64>();
        for a in 0..=5u32 {
            for b in 0..=(5 - a) {
                let exact = fact(a) * fact(b) / fact(a + b + 2);
                let q: f64 = triangle7()
                    .iter()
                    .map(|(l, w)| 0.5 * w * l[1].powi(a as i32) * l[2].powi(b as i32))
                    .sum();
                assert!((q - exact).abs() < 1e-15, "x^{a} y^{b}: {q} vs {exact}");
            }
        }
    }

    #[test]
    fn line_rule_is_exact_to_degree_5() {
        for a in 0..=5 {
            let q: f64 = line3().iter().map(|(x, w)| w * x.powi(a)).sum();
            assert!((q - 1.0 / (a as f64 + 1.0)).abs() < 1e-15);
        }
    }
}
