//! Gauss-Legendre quadrature, for the integrals that BSDFs tabulate at construction.

/// Nodes and weights of the `n`-point Gauss-Legendre rule on [-1, 1] (Abramowitz & Stegun
/// 25.4.29): the nodes are the roots of the Legendre polynomial `P_n`, found by Newton's
/// method from Tricomi's initial guesses, the weights `2 / ((1 - x²) P_n'(x)²)`.
pub(crate) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut rule = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut derivative = 1.0;
        for _ in 0..100 {
            // P_n(x) and P_n'(x) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else if n == 1 { x } else { p1 };
            let pn_1 = if n == 1 { 1.0 } else { p0 };
            derivative = n as f64 * (x * pn - pn_1) / (x * x - 1.0);
            let dx = pn / derivative;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        rule.push((x, 2.0 / ((1.0 - x * x) * derivative * derivative)));
    }
    rule
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_polynomials_exactly() {
        for n in [1usize, 2, 5, 32, 128] {
            let rule = gauss_legendre(n);
            assert_eq!(rule.len(), n);
            // Exact for degree 2n - 1: ∫ x^k over [-1, 1] = 2 / (k + 1) for even k, 0 for odd.
            for k in 0..(2 * n).min(40) {
                let q: f64 = rule.iter().map(|&(x, w)| w * x.powi(k as i32)).sum();
                let exact = if k % 2 == 0 { 2.0 / (k as f64 + 1.0) } else { 0.0 };
                assert!((q - exact).abs() < 1e-12, "n {n} k {k}: {q} vs {exact}");
            }
        }
    }
}
