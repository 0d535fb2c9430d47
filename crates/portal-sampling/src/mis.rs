//! Multiple importance sampling weights (Veach 1997, thesis sec. 9.2).
//!
//! Both heuristics return the weight of strategy `f` for a sample that strategies `f`
//! (taking `n_f` samples with density `pdf_f`) and `g` could both have produced.
//! Robustness rules, chosen so that the weights of `f` and `g` always sum to one whenever
//! either strategy can produce the sample:
//! * NaN or negative products `n·pdf` count as 0 (a strategy that cannot produce the sample);
//! * an infinite product is a delta strategy: weight 1 against a finite one, 0.5 against
//!   another infinite one;
//! * `0 / 0` (neither strategy can produce the sample) returns 0: the sample carries no energy.

/// Balance heuristic `n_f p_f / (n_f p_f + n_g p_g)` (Veach 1997, eq. 9.10).
#[inline]
pub fn balance_heuristic(n_f: f32, pdf_f: f32, n_g: f32, pdf_g: f32) -> f32 {
    relative_weight(n_f * pdf_f, n_g * pdf_g, |r| r)
}

/// Power heuristic with β = 2: `(n_f p_f)^2 / ((n_f p_f)^2 + (n_g p_g)^2)` (Veach 1997, eq. 9.13).
#[inline]
pub fn power_heuristic(n_f: f32, pdf_f: f32, n_g: f32, pdf_g: f32) -> f32 {
    relative_weight(n_f * pdf_f, n_g * pdf_g, |r| r * r)
}

/// `power(f) / (power(f) + power(g))` evaluated through the ratio of the smaller to the
/// larger value, so it neither overflows nor divides infinity by infinity.
#[inline]
fn relative_weight(f: f32, g: f32, power: impl Fn(f32) -> f32) -> f32 {
    // `max` maps NaN to 0.
    let f = f.max(0.0);
    let g = g.max(0.0);
    if f == 0.0 {
        return 0.0;
    }
    match (f.is_infinite(), g.is_infinite()) {
        (true, true) => 0.5,
        (true, false) => 1.0,
        (false, true) => 0.0,
        (false, false) if f >= g => 1.0 / (1.0 + power(g / f)),
        (false, false) => {
            let r = power(f / g);
            r / (1.0 + r)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_match_definitions() {
        assert!((balance_heuristic(1.0, 2.0, 1.0, 6.0) - 0.25).abs() < 1e-7);
        assert!((power_heuristic(1.0, 2.0, 1.0, 6.0) - 0.1).abs() < 1e-7);
        assert!((power_heuristic(2.0, 3.0, 1.0, 6.0) - 0.5).abs() < 1e-7);
        assert!((power_heuristic(1.0, 6.0, 1.0, 2.0) - 0.9).abs() < 1e-7);
    }

    #[test]
    fn weights_sum_to_one() {
        let pdfs = [0.0, 1e-30, 0.3, 1.0, 7.0, 1e30, f32::MAX, f32::INFINITY];
        for &a in &pdfs {
            for &b in &pdfs {
                if a == 0.0 && b == 0.0 {
                    continue;
                }
                for h in [balance_heuristic, power_heuristic] {
                    let sum = h(1.0, a, 1.0, b) + h(1.0, b, 1.0, a);
                    assert!((sum - 1.0).abs() < 1e-6, "{a} {b}: {sum}");
                }
            }
        }
    }

    #[test]
    fn degenerate_inputs() {
        for h in [balance_heuristic, power_heuristic] {
            assert_eq!(h(1.0, 0.0, 1.0, 0.0), 0.0);
            assert_eq!(h(1.0, f32::INFINITY, 1.0, 5.0), 1.0);
            assert_eq!(h(1.0, 5.0, 1.0, f32::INFINITY), 0.0);
            assert_eq!(h(1.0, f32::INFINITY, 1.0, f32::INFINITY), 0.5);
            assert_eq!(h(1.0, f32::NAN, 1.0, 1.0), 0.0);
            assert_eq!(h(1.0, 1.0, 1.0, f32::NAN), 1.0);
            assert_eq!(h(0.0, f32::INFINITY, 1.0, 1.0), 0.0);
            assert_eq!(h(1.0, -1.0, 1.0, 1.0), 0.0);
            assert_eq!(h(1.0, f32::MAX, 1.0, f32::MAX), 0.5);
        }
    }
}
