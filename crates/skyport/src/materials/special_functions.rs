//! The error function and its inverse, for Beckmann visible-normal sampling.

/// `erf(x)` to about 1e-7 absolute (Abramowitz & Stegun 7.1.26 is too coarse here; this is
/// the complementary-error-function fit of Numerical Recipes, 3rd ed., §6.2.2, `erfc` with
/// fractional error below 1.2e-7, evaluated in f64).
pub(crate) fn erf(x: f32) -> f32 {
    let z = f64::from(x).abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07 + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    let r = 1.0 - erfc;
    (if x >= 0.0 { r } else { -r }) as f32
}

/// `erf⁻¹(x)` for `x` in (-1, 1) (Giles 2010, "Approximating the erfinv function", the
/// single-precision rational fit, relative error below 4e-7 away from ±1).
pub(crate) fn erfinv(x: f32) -> f32 {
    let x = x.clamp(-1.0 + f32::EPSILON, 1.0 - f32::EPSILON);
    let w = -((1.0 - x) * (1.0 + x)).ln();
    let p = if w < 5.0 {
        let w = w - 2.5;
        let mut p = 2.810_226_4e-8_f32;
        for c in [3.432_739_4e-7, -3.523_387_7e-6, -4.391_506_5e-6, 0.000_218_580_87, -0.001_253_725, -0.004_177_681_6, 0.246_640_72, 1.501_409_4] {
            p = c + p * w;
        }
        p
    } else {
        let w = w.sqrt() - 3.0;
        let mut p = -0.000_200_214_26_f32;
        for c in [0.000_100_950_56, 0.001_349_343_2, -0.003_673_428_4, 0.005_739_507_7, -0.007_622_461_3, 0.009_438_870_5, 1.001_674_1, 2.832_976_8] {
            p = c + p * w;
        }
        p
    };
    p * x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_known_values_and_inverse() {
        // erf(0.5) = 0.520499877813, erf(1) = 0.842700792950, erf(2) = 0.995322265019.
        for (x, e) in [(0.5f32, 0.520_499_877_813_f64), (1.0, 0.842_700_792_950), (2.0, 0.995_322_265_019), (-1.0, -0.842_700_792_950)] {
            assert!((f64::from(erf(x)) - e).abs() < 2e-7, "erf({x}) = {}", erf(x));
        }
        for i in -99..=99 {
            let x = i as f32 / 100.0;
            let y = erfinv(x);
            assert!((erf(y) - x).abs() < 2e-6, "erf(erfinv({x})) = {}", erf(y));
        }
    }
}
