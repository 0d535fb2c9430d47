//! Special functions for the chi-square distribution.

/// `ln Γ(x)` for `x > 0`: Lanczos approximation with g = 7, 9 terms (Godfrey's
/// coefficients; relative error ~1e-15), with the reflection formula below ½.
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEFFICIENTS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin().abs()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let series = COEFFICIENTS[1..]
        .iter()
        .enumerate()
        .fold(COEFFICIENTS[0], |sum, (i, c)| {
            sum + c / (x + i as f64 + 1.0)
        });
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + series.ln()
}

const MAX_ITERATIONS: usize = 10_000;
const RELATIVE_EPSILON: f64 = 1e-15;

/// `ln(x^a e^-x / Γ(a))`, the common prefactor of both expansions.
fn log_prefactor(a: f64, x: f64) -> f64 {
    a * x.ln() - x - ln_gamma(a)
}

/// Lower regularised incomplete gamma `P(a, x)` by its power series, for `x < a + 1`
/// (Numerical Recipes 3rd ed., eq. 6.2.5).
fn lower_series(a: f64, x: f64) -> f64 {
    let mut term = 1.0 / a;
    let mut sum = term;
    let mut denominator = a;
    for _ in 0..MAX_ITERATIONS {
        denominator += 1.0;
        term *= x / denominator;
        sum += term;
        if term.abs() < sum.abs() * RELATIVE_EPSILON {
            break;
        }
    }
    sum * log_prefactor(a, x).exp()
}

/// Upper regularised incomplete gamma `Q(a, x)` by its continued fraction with the
/// modified Lentz method, for `x ≥ a + 1` (Numerical Recipes 3rd ed., eq. 6.2.7).
fn upper_continued_fraction(a: f64, x: f64) -> f64 {
    let tiny = f64::MIN_POSITIVE / f64::EPSILON;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / tiny;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..MAX_ITERATIONS {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < tiny {
            d = tiny;
        }
        c = b + an / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < RELATIVE_EPSILON {
            break;
        }
    }
    log_prefactor(a, x).exp() * h
}

/// Lower regularised incomplete gamma function `P(a, x) = γ(a, x) / Γ(a)`; NaN for
/// `a ≤ 0` or `x < 0`.
pub fn regularized_gamma_p(a: f64, x: f64) -> f64 {
    if !(a > 0.0 && x >= 0.0) {
        return f64::NAN;
    }
    if x == 0.0 {
        0.0
    } else if x < a + 1.0 {
        lower_series(a, x)
    } else {
        1.0 - upper_continued_fraction(a, x)
    }
}

/// Upper regularised incomplete gamma function `Q(a, x) = 1 − P(a, x)`, accurate also
/// when it is tiny; NaN for `a ≤ 0` or `x < 0`.
pub fn regularized_gamma_q(a: f64, x: f64) -> f64 {
    if !(a > 0.0 && x >= 0.0) {
        return f64::NAN;
    }
    if x == 0.0 {
        1.0
    } else if x < a + 1.0 {
        1.0 - lower_series(a, x)
    } else {
        upper_continued_fraction(a, x)
    }
}

/// Probability that a chi-square variable with `dof` degrees of freedom exceeds
/// `statistic`: `Q(dof / 2, statistic / 2)`.
pub fn chi_square_survival(statistic: f64, dof: usize) -> f64 {
    regularized_gamma_q(0.5 * dof as f64, 0.5 * statistic.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials() {
        let mut factorial = 1.0f64;
        for n in 1..30 {
            assert!(
                (ln_gamma(n as f64) - factorial.ln()).abs() < 1e-12 * factorial.ln().max(1.0),
                "{n}"
            );
            factorial *= n as f64;
        }
        // Γ(1/2) = √π
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-13);
        assert!((ln_gamma(0.25) - 3.625_609_908_221_908_f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn incomplete_gamma_closed_forms() {
        for x in [1e-3f64, 0.1, 0.7, 1.0, 2.5, 10.0, 40.0, 200.0] {
            // Q(1, x) = e^-x and Q(2, x) = (1 + x) e^-x.
            let q1 = (-x).exp();
            assert!(
                (regularized_gamma_q(1.0, x) - q1).abs() <= 1e-13 * q1.max(1e-300) + 1e-300,
                "{x}"
            );
            let q2 = (1.0 + x) * (-x).exp();
            assert!(
                (regularized_gamma_q(2.0, x) - q2).abs() <= 1e-12 * q2 + 1e-300,
                "{x}"
            );
            assert!(
                (regularized_gamma_p(3.0, x) + regularized_gamma_q(3.0, x) - 1.0).abs() < 1e-13
            );
        }
    }

    #[test]
    fn chi_square_quantiles() {
        // Tabulated upper 5% and 1% points.
        assert!((chi_square_survival(3.841_458_820_694_124, 1) - 0.05).abs() < 1e-9);
        assert!((chi_square_survival(18.307_038_053_275_146, 10) - 0.05).abs() < 1e-9);
        assert!((chi_square_survival(135.806_723_382_9, 100) - 0.01).abs() < 1e-8);
        assert!((chi_square_survival(1_106.969_340_1, 1000) - 0.01).abs() < 1e-6);
        assert_eq!(chi_square_survival(0.0, 5), 1.0);
    }
}
