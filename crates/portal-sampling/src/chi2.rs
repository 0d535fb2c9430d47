//! Chi-square goodness-of-fit tests for samplers, after Mitsuba 3's `ChiSquareTest`
//! (Jakob et al., `mitsuba/python/chi2.py`).
//!
//! A test draws samples, histograms them over a 2D parametrisation of the domain,
//! integrates the claimed density over every bin (adaptive Gauss–Legendre, `f64`) to get
//! expected counts, pools cells with expected count below 5, and returns the p-value of
//! Pearson's statistic (regularised incomplete gamma function). Usable from any crate's
//! tests:
//!
//! ```
//! use portal_sampling::chi2::ChiSquareTest;
//! use portal_sampling::warp::{sample_cosine_hemisphere, cosine_hemisphere_pdf};
//!
//! let result = ChiSquareTest::sphere(16, 32).run(
//!     100_000,
//!     1,
//!     |u, _| Some(sample_cosine_hemisphere(u)),
//!     |v| f64::from(cosine_hemisphere_pdf(v)),
//! );
//! assert!(result.passes(0.01), "{result}");
//! ```

mod domain;
mod gamma;
mod integrate;

pub use domain::{Domain, GnomonicDomain, Location, SphereDomain, SquareDomain};
pub use gamma::{chi_square_survival, ln_gamma, regularized_gamma_p, regularized_gamma_q};

use crate::rng::Pcg32;
use glam::{Vec2, Vec3};
use integrate::{adaptive_gauss, Depth};
use std::cell::Cell;
use std::fmt::{self, Debug, Write as _};

/// Cells whose expected count is below this are pooled (the usual validity rule for
/// Pearson's statistic; Mitsuba uses the same).
const MIN_EXPECTED_COUNT: f64 = 5.0;

/// If the density integrates to within this of 1 over the binned region, the region is
/// taken to hold the whole support: the outside cell then expects nothing, rather than the
/// quadrature error times the sample count.
const OUTSIDE_MASS_THRESHOLD: f64 = 1e-3;

/// Default absolute error allowed in the total integral of the density (mass units).
const DEFAULT_TOTAL_TOLERANCE: f64 = 1e-5;

/// Default number of times a bin may be split in quarters while integrating.
const DEFAULT_MAX_DEPTH: u32 = 6;

/// Bins whose squared deviation exceeds this many expected counts (3σ) are integrated
/// again with [`REFINE_EXTRA_DEPTH`] more splits.
const REFINE_THRESHOLD: f64 = 9.0;
const REFINE_EXTRA_DEPTH: u32 = 4;

/// Unconditional splits of every bin for expected counts and for
/// [`ChiSquareTest::integrate`]. The refinement test (Gauss on a cell vs. on its quarters
/// vs. Simpson, whose nodes lie on the cell border) finds support boundaries on its own;
/// one forced split for `integrate` guards its tighter accuracy against features hiding
/// between the nodes of a whole bin.
const CHI2_MIN_DEPTH: u32 = 0;
const INTEGRATE_MIN_DEPTH: u32 = 1;

/// Outcome of a chi-square test.
#[derive(Clone, Debug, PartialEq)]
pub struct Chi2Result {
    /// Probability of a statistic at least this large if the samples follow the density;
    /// 0 on a hard failure (see `message`).
    pub p_value: f64,
    /// Pearson's statistic over the pooled cells.
    pub statistic: f64,
    /// Degrees of freedom (pooled cells − 1).
    pub dof: usize,
    /// Integral of the density over the binned region.
    pub pdf_integral: f64,
    /// Samples for which the sampler returned `None`.
    pub samples_none: usize,
    /// Valid samples outside the binned region.
    pub samples_outside: usize,
    /// Samples that were not points of the domain.
    pub samples_invalid: usize,
    /// Human-readable summary, including the worst bins when the fit is poor.
    pub message: String,
}

impl Chi2Result {
    /// Whether the null hypothesis (samples follow the density) survives at this significance.
    pub fn passes(&self, significance: f64) -> bool {
        self.p_value > significance
    }

    /// [`passes`](Self::passes) with Šidák's correction for `test_count` independent tests:
    /// per-test significance `1 − (1 − α)^(1/m)`.
    pub fn passes_sidak(&self, significance: f64, test_count: usize) -> bool {
        self.passes(sidak_significance(significance, test_count))
    }
}

impl fmt::Display for Chi2Result {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// Per-test significance that keeps the family-wise significance at `significance` over
/// `test_count` independent tests (Šidák 1967).
pub fn sidak_significance(significance: f64, test_count: usize) -> f64 {
    1.0 - (1.0 - significance).powf(1.0 / test_count.max(1) as f64)
}

/// A chi-square test over a domain `D` with a fixed bin resolution.
#[derive(Clone, Debug, PartialEq)]
pub struct ChiSquareTest<D: Domain> {
    domain: D,
    resolution: [usize; 2],
    max_depth: u32,
}

impl ChiSquareTest<SphereDomain> {
    /// Directions on the sphere in `res_theta` bins of `cos θ` × `res_phi` bins of φ
    /// (all bins have equal solid angle).
    pub fn sphere(res_theta: usize, res_phi: usize) -> Self {
        Self::new(SphereDomain, [res_theta, res_phi])
    }
}

impl ChiSquareTest<SquareDomain> {
    /// Points of `[0, 1]^2` in `res_x × res_y` bins.
    pub fn square(res_x: usize, res_y: usize) -> Self {
        Self::new(SquareDomain, [res_x, res_y])
    }
}

impl ChiSquareTest<GnomonicDomain> {
    /// Directions within a gnomonic chart around `axis` (see [`GnomonicDomain`]).
    pub fn gnomonic(axis: Vec3, half_extent: f32, res_x: usize, res_y: usize) -> Self {
        Self::new(GnomonicDomain::new(axis, half_extent), [res_x, res_y])
    }
}

impl<D: Domain> ChiSquareTest<D> {
    /// Test over any domain with `resolution[0] × resolution[1]` bins (at least 1 each).
    pub fn new(domain: D, resolution: [usize; 2]) -> Self {
        Self {
            domain,
            resolution: [resolution[0].max(1), resolution[1].max(1)],
            max_depth: DEFAULT_MAX_DEPTH,
        }
    }

    /// Sets how often a bin may be split while integrating the density (default 6);
    /// raise it for densities with sharp features.
    pub fn with_max_depth(mut self, max_depth: u32) -> Self {
        self.max_depth = max_depth;
        self
    }

    fn bin_count(&self) -> usize {
        self.resolution[0] * self.resolution[1]
    }

    fn bin_of(&self, [x, y]: [f64; 2]) -> usize {
        let [[x0, x1], [y0, y1]] = self.domain.bounds();
        let [nx, ny] = self.resolution;
        let ix = (((x - x0) / (x1 - x0) * nx as f64) as usize).min(nx - 1);
        let iy = (((y - y0) / (y1 - y0) * ny as f64) as usize).min(ny - 1);
        iy * nx + ix
    }

    /// `pdf × jacobian` in coordinates; negative or non-finite densities set `bad` and count as 0.
    fn integrand<'a>(
        &'a self,
        pdf: &'a impl Fn(D::Point) -> f64,
        bad: &'a Cell<bool>,
    ) -> impl Fn(f64, f64) -> f64 + 'a {
        move |x, y| {
            let value = pdf(self.domain.point([x, y]));
            if value >= 0.0 && value.is_finite() {
                value * self.domain.jacobian([x, y])
            } else {
                bad.set(true);
                0.0
            }
        }
    }

    /// Integral of `integrand` over bin `bin` (row-major, `x` fastest).
    fn integrate_bin(
        &self,
        integrand: &impl Fn(f64, f64) -> f64,
        bin: usize,
        tolerance: f64,
        depth: Depth,
    ) -> f64 {
        let [[x0, x1], [y0, y1]] = self.domain.bounds();
        let [nx, ny] = self.resolution;
        let (dx, dy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
        let (ix, iy) = ((bin % nx) as f64, (bin / nx) as f64);
        let xr = [x0 + ix * dx, x0 + (ix + 1.0) * dx];
        let yr = [y0 + iy * dy, y0 + (iy + 1.0) * dy];
        adaptive_gauss(integrand, xr, yr, tolerance, depth)
    }

    /// Integral of `pdf` over the binned region (the resolution sets the initial grid).
    pub fn integrate(&self, pdf: impl Fn(D::Point) -> f64) -> f64 {
        let depth = Depth {
            min: INTEGRATE_MIN_DEPTH,
            max: self.max_depth + 2,
        };
        let bad = Cell::new(false);
        let integrand = self.integrand(&pdf, &bad);
        let tolerance = 0.1 * DEFAULT_TOTAL_TOLERANCE / self.bin_count() as f64;
        let integral = (0..self.bin_count())
            .map(|bin| self.integrate_bin(&integrand, bin, tolerance, depth))
            .sum();
        if bad.get() {
            f64::NAN
        } else {
            integral
        }
    }

    /// Draws `sample_count` samples with `sample(u, u1)` (`u ∈ [0,1)^2`, `u1 ∈ [0,1)` from
    /// a [`Pcg32`] seeded with `seed`) and tests them against `pdf`. `None` samples and
    /// samples outside a partial domain's region (a [`GnomonicDomain`]) form one extra
    /// cell expecting `1 − ∫ pdf` of the samples, or none if that is below 1e-3: a sampler
    /// that fails with probability `q` needs a density integrating to `1 − q`, and a chart
    /// whose density integrates to 1 must receive every sample.
    pub fn run(
        &self,
        sample_count: usize,
        seed: u64,
        mut sample: impl FnMut(Vec2, f32) -> Option<D::Point>,
        pdf: impl Fn(D::Point) -> f64,
    ) -> Chi2Result {
        let mut observed = vec![0.0f64; self.bin_count() + 1];
        let outside_cell = self.bin_count();
        let (mut none, mut invalid) = (0, 0);
        let mut first_invalid = None;
        let mut rng = Pcg32::new(seed, 0xc2);
        for _ in 0..sample_count {
            let u = rng.next_vec2();
            let u1 = rng.next_f32();
            match sample(u, u1).map(|p| (p, self.domain.locate(p))) {
                None => {
                    none += 1;
                    observed[outside_cell] += 1.0;
                }
                Some((_, Location::Inside(coords))) => observed[self.bin_of(coords)] += 1.0,
                Some((_, Location::Outside)) => observed[outside_cell] += 1.0,
                Some((p, Location::Invalid)) => {
                    invalid += 1;
                    first_invalid.get_or_insert(format!("{p:?}"));
                }
            }
        }
        let n = sample_count as f64;
        let bad = Cell::new(false);
        let integrand = self.integrand(&pdf, &bad);
        let tolerance = DEFAULT_TOTAL_TOLERANCE / self.bin_count() as f64;
        let depth = Depth {
            min: CHI2_MIN_DEPTH,
            max: self.max_depth,
        };
        let mut integrals: Vec<f64> = (0..self.bin_count())
            .map(|bin| self.integrate_bin(&integrand, bin, tolerance, depth))
            .collect();
        // Thin slivers of support (a portal seen at a grazing angle) can slip between the
        // quadrature nodes; where the histogram disagrees with the integral, integrate again
        // on a much finer grid before judging. Extra accuracy never favours a wrong density.
        let fine = Depth {
            min: CHI2_MIN_DEPTH + REFINE_EXTRA_DEPTH,
            max: self.max_depth + REFINE_EXTRA_DEPTH,
        };
        for (bin, integral) in integrals.iter_mut().enumerate() {
            let (e, o) = (*integral * n, observed[bin]);
            let suspicious = if e > 0.0 {
                (o - e) * (o - e) > REFINE_THRESHOLD * e
            } else {
                o > 0.0
            };
            if suspicious {
                *integral = self.integrate_bin(&integrand, bin, tolerance, fine);
            }
        }
        let bad_pdf = bad.get();
        let pdf_integral: f64 = integrals.iter().sum();
        let mut expected: Vec<f64> = integrals.iter().map(|i| i * n).collect();
        let outside_mass = 1.0 - pdf_integral;
        expected.push(if outside_mass > OUTSIDE_MASS_THRESHOLD {
            outside_mass * n
        } else {
            0.0
        });

        let mut result = Chi2Result {
            p_value: 0.0,
            statistic: f64::INFINITY,
            dof: 0,
            pdf_integral,
            samples_none: none,
            samples_outside: observed[outside_cell] as usize - none,
            samples_invalid: invalid,
            message: String::new(),
        };
        let summary = format!(
            "{sample_count} samples ({none} none, {} outside, {invalid} invalid), pdf integral {pdf_integral:.6}",
            result.samples_outside
        );
        if invalid > 0 {
            result.message = format!(
                "chi2 failed: invalid samples, first {}; {summary}",
                first_invalid.unwrap_or_default()
            );
            return result;
        }
        if bad_pdf || !pdf_integral.is_finite() {
            result.message =
                format!("chi2 failed: pdf returned negative or non-finite values; {summary}");
            return result;
        }
        let cells = match pool_cells(&expected, &observed) {
            Ok(cells) => cells,
            Err(cell) => {
                result.message = format!(
                    "chi2 failed: {} samples in {} whose expected count is 0; {summary}",
                    observed[cell],
                    self.describe_cell(cell)
                );
                return result;
            }
        };
        result.statistic = cells.iter().map(|&(e, o)| (o - e) * (o - e) / e).sum();
        result.dof = cells.len().saturating_sub(1);
        result.p_value = if result.dof == 0 {
            1.0
        } else {
            chi_square_survival(result.statistic, result.dof)
        };
        result.message = format!(
            "chi2 statistic {:.2}, dof {}, p-value {:.3e}; {summary}",
            result.statistic, result.dof, result.p_value
        );
        self.describe_worst_cells(&expected, &observed, &mut result.message);
        result
    }

    fn describe_cell(&self, cell: usize) -> String {
        if cell == self.bin_count() {
            return "the outside cell".into();
        }
        let [[x0, x1], [y0, y1]] = self.domain.bounds();
        let [nx, ny] = self.resolution;
        let (ix, iy) = (cell % nx, cell / nx);
        let x = x0 + (ix as f64 + 0.5) * (x1 - x0) / nx as f64;
        let y = y0 + (iy as f64 + 0.5) * (y1 - y0) / ny as f64;
        format!("bin ({ix}, {iy}) centred at coords ({x:.4}, {y:.4})")
    }

    fn describe_worst_cells(&self, expected: &[f64], observed: &[f64], message: &mut String) {
        let mut cells: Vec<(f64, usize)> = (0..expected.len())
            .filter(|&i| expected[i] >= MIN_EXPECTED_COUNT)
            .map(|i| ((observed[i] - expected[i]).powi(2) / expected[i], i))
            .collect();
        cells.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(contribution, i) in cells.iter().take(4) {
            let _ = write!(
                message,
                "\n  {}: observed {}, expected {:.1} (+{contribution:.1})",
                self.describe_cell(i),
                observed[i],
                expected[i]
            );
        }
    }
}

/// Pools cells with expected count below [`MIN_EXPECTED_COUNT`] (in order of increasing
/// expectation) into merged cells of at least that count; returns `(expected, observed)`
/// pairs, or the index of a cell with samples but zero expectation.
fn pool_cells(expected: &[f64], observed: &[f64]) -> Result<Vec<(f64, f64)>, usize> {
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let mut cells = Vec::new();
    let (mut pooled_expected, mut pooled_observed) = (0.0, 0.0);
    for i in order {
        let (e, o) = (expected[i], observed[i]);
        if e <= 0.0 {
            if o > 0.0 {
                return Err(i);
            }
        } else if e < MIN_EXPECTED_COUNT {
            pooled_expected += e;
            pooled_observed += o;
            if pooled_expected >= MIN_EXPECTED_COUNT {
                cells.push((pooled_expected, pooled_observed));
                (pooled_expected, pooled_observed) = (0.0, 0.0);
            }
        } else {
            cells.push((e, o));
        }
    }
    if pooled_expected > 0.0 || pooled_observed > 0.0 {
        // Leftover below the threshold: merge into the smallest cell, or keep it alone.
        match cells.first_mut() {
            Some(first) => {
                first.0 += pooled_expected;
                first.1 += pooled_observed;
            }
            None => cells.push((pooled_expected, pooled_observed)),
        }
    }
    Ok(cells)
}

/// Integral of a density over the sphere of directions (`res × 2res` bins, adaptive Gauss–Legendre).
pub fn integrate_over_sphere(pdf: impl Fn(Vec3) -> f64, res: usize) -> f64 {
    ChiSquareTest::sphere(res, 2 * res).integrate(pdf)
}

/// Integral of a density over `[0, 1]^2` (`res × res` bins, adaptive Gauss–Legendre).
pub fn integrate_over_square(pdf: impl Fn(Vec2) -> f64, res: usize) -> f64 {
    ChiSquareTest::square(res, res).integrate(pdf)
}

/// How well the pdfs returned by a sampler match a separate pdf evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct PdfConsistency {
    /// Samples compared (the sampler returned `Some`).
    pub checked: usize,
    /// Samples whose returned pdf was not positive and finite, or differed from the
    /// evaluated one beyond the tolerance.
    pub mismatches: usize,
    /// Largest relative difference seen.
    pub max_relative_error: f64,
    /// Description of the first mismatch.
    pub first_mismatch: Option<String>,
}

impl PdfConsistency {
    /// No mismatches and at least one sample checked.
    pub fn passes(&self) -> bool {
        self.mismatches == 0 && self.checked > 0
    }
}

/// Checks that `sample(u, u1) = Some((point, pdf))` returns `pdf ≈ evaluate(point)` to
/// `relative_tolerance`, for `sample_count` draws from a [`Pcg32`] seeded with `seed`.
pub fn check_pdf_consistency<P: Debug>(
    sample_count: usize,
    seed: u64,
    relative_tolerance: f64,
    mut sample: impl FnMut(Vec2, f32) -> Option<(P, f32)>,
    evaluate: impl Fn(&P) -> f64,
) -> PdfConsistency {
    let mut rng = Pcg32::new(seed, 0x9df);
    let mut report = PdfConsistency {
        checked: 0,
        mismatches: 0,
        max_relative_error: 0.0,
        first_mismatch: None,
    };
    for _ in 0..sample_count {
        let u = rng.next_vec2();
        let u1 = rng.next_f32();
        let Some((point, returned)) = sample(u, u1) else {
            continue;
        };
        report.checked += 1;
        let returned = f64::from(returned);
        let evaluated = evaluate(&point);
        let relative = (returned - evaluated).abs() / returned.abs().max(evaluated.abs());
        let relative = if relative.is_nan() { 0.0 } else { relative };
        let bad = !(returned > 0.0 && returned.is_finite()) || relative > relative_tolerance;
        if relative.is_finite() {
            report.max_relative_error = report.max_relative_error.max(relative);
        }
        if bad {
            report.mismatches += 1;
            report.first_mismatch.get_or_insert_with(|| {
                format!("u = {u:?}, u1 = {u1}: {point:?} returned pdf {returned}, evaluated {evaluated}")
            });
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooling_merges_small_cells() {
        let cells = pool_cells(&[1.0, 2.0, 3.0, 10.0, 0.0], &[0.0, 2.0, 4.0, 11.0, 0.0]).unwrap();
        assert_eq!(cells, vec![(6.0, 6.0), (10.0, 11.0)]);
        assert_eq!(pool_cells(&[1.0, 0.0], &[1.0, 3.0]), Err(1));
        assert_eq!(
            pool_cells(&[1.0, 2.0], &[1.0, 2.0]).unwrap(),
            vec![(3.0, 3.0)]
        );
    }

    #[test]
    fn sidak_is_stricter_for_more_tests() {
        assert!((sidak_significance(0.01, 1) - 0.01).abs() < 1e-15);
        let s = sidak_significance(0.01, 10);
        assert!(s < 0.01 && s > 0.001);
    }
}
