//! Piecewise-constant distributions for sampling tabulated functions (pbrt-v4 sec. A.4.2
//! and A.4.7), e.g. an environment map's luminance.
//!
//! CDFs are kept in `f64` so that, even for 1024×512 maps with a bright sun, every cell
//! with positive weight keeps a CDF interval of positive width.

use crate::cache::prefetch;
use crate::float::{next_down, next_up, unit_interval, ONE_MINUS_EPSILON};
use glam::Vec2;
use std::fmt;

/// Why a distribution could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DistributionError {
    /// No values were given (or a 2D size was zero).
    Empty,
    /// The value at this index is negative.
    NegativeValue {
        /// Row-major index of the offending value.
        index: usize,
    },
    /// The value at this index is NaN or infinite.
    NonFiniteValue {
        /// Row-major index of the offending value.
        index: usize,
    },
    /// The number of values does not equal `width * height`.
    SizeMismatch {
        /// `width * height` (saturating).
        expected: usize,
        /// Number of values given.
        actual: usize,
    },
}

impl fmt::Display for DistributionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "distribution has no cells"),
            Self::NegativeValue { index } => write!(f, "value {index} is negative"),
            Self::NonFiniteValue { index } => write!(f, "value {index} is NaN or infinite"),
            Self::SizeMismatch { expected, actual } => {
                write!(
                    f,
                    "expected {expected} values (width × height), got {actual}"
                )
            }
        }
    }
}

impl std::error::Error for DistributionError {}

fn validate(values: &[f32]) -> Result<(), DistributionError> {
    if values.is_empty() {
        return Err(DistributionError::Empty);
    }
    for (index, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(DistributionError::NonFiniteValue { index });
        }
        if v < 0.0 {
            return Err(DistributionError::NegativeValue { index });
        }
    }
    Ok(())
}

/// Index of the cell of `[0, 1]` (split into `n` cells) containing `x ≥ 0`; 1.0 maps to the last.
#[inline]
fn cell_of(x: f32, n: usize) -> usize {
    ((x * n as f32) as usize).min(n - 1)
}

/// Piecewise-constant density on `[0, 1)` with `n` equal cells, proportional to the
/// given non-negative values.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution1D {
    /// `n + 1` entries, interleaved so that a sample touches few cache lines: in a row of
    /// a large environment map, the guide entry of `u` and the CDF entries it points to are
    /// usually in the same line.
    entries: Vec<Entry>,
    total: f64,
    inv_integral: f64,
    inv_total: f64,
}

/// Entry `k` of a [`Distribution1D`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    /// Probability of the cells `< k`: `cdf[0] = 0`, `cdf[n] = 1` (all zero if the total is 0).
    cdf: f64,
    /// Cell `k`'s value (0 for `k = n`).
    value: f64,
    /// Guide table (Chen and Asau 1974, "On generating random variates from an empirical
    /// distribution"): the cell holding `u = k / n`, so the cell of any `u` lies between two
    /// neighbouring entries and the search touches a few cache lines, not a binary search's
    /// worth of a large map's rows.
    guide: u32,
}

impl Distribution1D {
    /// Builds the distribution. Errors on no values, negative, NaN or infinite values.
    /// All-zero values are allowed: then [`integral`](Self::integral) is 0 and sampling
    /// returns `None`.
    pub fn new(values: &[f32]) -> Result<Self, DistributionError> {
        validate(values)?;
        Ok(Self::from_validated(values))
    }

    /// Builds from finite, non-negative, non-empty values.
    fn from_validated(values: &[f32]) -> Self {
        Self::from_values(values.iter().map(|&v| f64::from(v)).collect())
    }

    /// Builds from finite, non-negative, non-empty values.
    fn from_values(values: Vec<f64>) -> Self {
        let n = values.len();
        let mut cdf = Vec::with_capacity(n + 1);
        let mut running = 0.0f64;
        cdf.push(0.0);
        for &v in &values {
            running += v;
            cdf.push(running);
        }
        let total = running;
        let (inv_integral, inv_total) = if total > 0.0 {
            for c in &mut cdf {
                *c /= total;
            }
            cdf[n] = 1.0;
            (n as f64 / total, 1.0 / total)
        } else {
            (0.0, 0.0)
        };
        let mut guide = Vec::with_capacity(n + 1);
        let mut i = 0;
        for j in 0..=n {
            let u = j as f64 / n as f64;
            while i + 1 < n && cdf[i + 1] <= u {
                i += 1;
            }
            guide.push(i as u32);
        }
        let entries = (0..=n)
            .map(|k| Entry { cdf: cdf[k], value: values.get(k).copied().unwrap_or(0.0), guide: guide[k] })
            .collect();
        Self {
            entries,
            total,
            inv_integral,
            inv_total,
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.entries.len() - 1
    }

    /// Always false: construction rejects empty input.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `cdf[k]`.
    #[inline]
    fn cdf(&self, k: usize) -> f64 {
        self.entries[k].cdf
    }

    /// Cell `i`'s value.
    #[inline]
    fn value(&self, i: usize) -> f64 {
        self.entries[i].value
    }

    /// Integral over `[0, 1]` of the piecewise-constant function (the mean value).
    pub fn integral(&self) -> f64 {
        self.total / self.len() as f64
    }

    /// Probability of cell `i` (0 out of range or when the integral is 0).
    pub fn pmf(&self, i: usize) -> f32 {
        if i >= self.len() {
            return 0.0;
        }
        (self.value(i) * self.inv_total) as f32
    }

    /// Density at `x ∈ [0, 1]` (0 outside, or when the integral is 0).
    pub fn pdf(&self, x: f32) -> f32 {
        if !(0.0..=1.0).contains(&x) {
            return 0.0;
        }
        self.density(cell_of(x, self.len()))
    }

    /// Density inside cell `i` (in range).
    #[inline]
    fn density(&self, i: usize) -> f32 {
        (self.value(i) * self.inv_integral) as f32
    }

    /// Largest `i` with `cdf[i] <= u` (for `u ∈ [0, 1)`): as `cdf[n] = 1 > u`, also
    /// `cdf[i + 1] > u`, so the cell is not empty. Searches between the guide entries
    /// around `u`, and the whole CDF where rounding put `u` outside them.
    #[inline]
    fn cell_of_u(&self, u: f64) -> usize {
        let n = self.len();
        let (lo, hi) = self.guide_cells(u);
        if self.cdf(lo) <= u && u < self.cdf(hi + 1) {
            lo + self.entries[lo + 1..=hi].partition_point(|e| e.cdf <= u)
        } else {
            (self.entries.partition_point(|e| e.cdf <= u) - 1).min(n - 1)
        }
    }

    /// The guide slot of `u ∈ [0, 1)`: its cell lies between the cells that entries `j`
    /// and `j + 1` guide to.
    #[inline]
    fn guide_slot(&self, u: f64) -> usize {
        ((u * self.len() as f64) as usize).min(self.len() - 1)
    }

    /// The first and last cell that the search for `u ∈ [0, 1)` considers.
    #[inline]
    fn guide_cells(&self, u: f64) -> (usize, usize) {
        let j = self.guide_slot(u);
        (self.entries[j].guide as usize, self.entries[j + 1].guide as usize)
    }

    /// Starts loading the guide entries that sampling with `u` reads first into the cache
    /// (a hint: no effect on any result), so that the miss overlaps the caller's work
    /// before the sample.
    #[inline]
    pub fn prefetch(&self, u: f32) {
        let j = self.guide_slot(f64::from(unit_interval(u)));
        prefetch(self.entries.as_ptr().wrapping_add(j));
        prefetch(self.entries.as_ptr().wrapping_add(j + 1));
    }

    /// The second step of [`prefetch`](Self::prefetch), once the guide entries have
    /// arrived: starts loading the CDF entries that the search for `u` reads after them.
    #[inline]
    pub fn prefetch_cells(&self, u: f32) {
        let (lo, hi) = self.guide_cells(f64::from(unit_interval(u)));
        prefetch(self.entries.as_ptr().wrapping_add(lo));
        prefetch(self.entries.as_ptr().wrapping_add(hi + 1));
    }

    /// Cell whose CDF interval contains `u` and `u`'s position inside that interval.
    /// Zero-probability cells have empty intervals and are never returned.
    #[inline]
    fn find(&self, u: f32) -> Option<(usize, f64)> {
        if self.total <= 0.0 {
            return None;
        }
        let u = f64::from(unit_interval(u));
        let i = self.cell_of_u(u);
        let width = self.cdf(i + 1) - self.cdf(i);
        let offset = if width > 0.0 {
            (u - self.cdf(i)) / width
        } else {
            0.0
        };
        Some((i, offset))
    }

    /// Samples `x ∈ [0, 1)` with density [`pdf`](Self::pdf) by inverting the CDF.
    /// Returns `(x, pdf(x), cell index)`, or `None` if the integral is 0.
    pub fn sample_continuous(&self, u: f32) -> Option<(f32, f32, usize)> {
        let (i, offset) = self.find(u)?;
        let n = self.len();
        let mut x = ((i as f64 + offset) / n as f64) as f32;
        // Rounding to f32 may cross into a neighbour cell; step back so pdf(x) agrees.
        while x > 0.0 && cell_of(x, n) > i {
            x = next_down(x);
        }
        while cell_of(x, n) < i {
            x = next_up(x);
        }
        Some((x, self.density(i), i))
    }

    /// Samples a cell index with probability [`pmf`](Self::pmf). Returns
    /// `(index, pmf, u_remapped)` where `u_remapped ∈ [0, 1)` is `u`'s relative position in
    /// the cell's CDF interval (a fresh uniform sample), or `None` if the integral is 0.
    pub fn sample_discrete(&self, u: f32) -> Option<(usize, f32, f32)> {
        let (i, offset) = self.find(u)?;
        Some((i, self.pmf(i), (offset as f32).min(ONE_MINUS_EPSILON)))
    }

    /// Inverse of [`sample_continuous`](Self::sample_continuous): the `u` that maps to `x`,
    /// or `None` if `x` is outside `[0, 1]` or in a zero-probability cell.
    pub fn invert(&self, x: f32) -> Option<f32> {
        if !(0.0..=1.0).contains(&x) || self.total <= 0.0 {
            return None;
        }
        let n = self.len();
        let i = cell_of(x, n);
        if self.value(i) == 0.0 {
            return None;
        }
        let offset = (f64::from(x) * n as f64 - i as f64).clamp(0.0, 1.0);
        let u = self.cdf(i) + offset * (self.cdf(i + 1) - self.cdf(i));
        Some((u as f32).min(ONE_MINUS_EPSILON))
    }
}

/// Piecewise-constant density on `[0, 1]^2` over a `width × height` grid: a marginal
/// distribution over rows (`v`) and a conditional distribution per row (`u`)
/// (pbrt-v4 sec. A.4.7).
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution2D {
    rows: Vec<Distribution1D>,
    marginal: Distribution1D,
    inv_integral: f64,
}

impl Distribution2D {
    /// Builds the distribution from `width * height` row-major values (row `j` holds the
    /// cells with `v ∈ [j/height, (j+1)/height)`). Same value rules as
    /// [`Distribution1D::new`]; error indices are row-major.
    pub fn new(values: &[f32], width: usize, height: usize) -> Result<Self, DistributionError> {
        if width == 0 || height == 0 {
            return Err(DistributionError::Empty);
        }
        let expected = width.saturating_mul(height);
        if values.len() != expected {
            return Err(DistributionError::SizeMismatch {
                expected,
                actual: values.len(),
            });
        }
        validate(values)?;
        let rows: Vec<Distribution1D> = values
            .chunks_exact(width)
            .map(Distribution1D::from_validated)
            .collect();
        let marginal = Distribution1D::from_values(rows.iter().map(|r| r.integral()).collect());
        let integral = marginal.integral();
        let inv_integral = if integral > 0.0 { 1.0 / integral } else { 0.0 };
        Ok(Self {
            rows,
            marginal,
            inv_integral,
        })
    }

    /// The distribution over rows (the marginal of `v`).
    pub fn marginal(&self) -> &Distribution1D {
        &self.marginal
    }

    /// The distribution within row `y` (over `u`, given the row).
    pub fn row(&self, y: usize) -> Option<&Distribution1D> {
        self.rows.get(y)
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.rows[0].len()
    }

    /// Number of rows.
    pub fn height(&self) -> usize {
        self.rows.len()
    }

    /// Integral over `[0, 1]^2` (the mean value).
    pub fn integral(&self) -> f64 {
        self.marginal.integral()
    }

    /// Samples `uv ∈ [0, 1)^2`: `u.y` picks the row, `u.x` the column. Returns
    /// `(uv, pdf(uv))`, or `None` if the integral is 0.
    pub fn sample(&self, u: Vec2) -> Option<(Vec2, f32)> {
        let (v, _, row) = self.marginal.sample_continuous(u.y)?;
        let (x, _, column) = self.rows[row].sample_continuous(u.x)?;
        Some((Vec2::new(x, v), self.density(row, column)))
    }

    /// Starts loading what [`sample`](Self::sample) with `u` reads from the row it picks
    /// into the cache (a hint, as [`Distribution1D::prefetch`]); the marginal, one entry
    /// per row, is small enough to stay cached.
    #[inline]
    pub fn prefetch(&self, u: Vec2) {
        if let Some((row, _)) = self.marginal.find(u.y) {
            self.rows[row].prefetch(u.x);
        }
    }

    /// The second step of [`prefetch`](Self::prefetch), once its loads have arrived (as
    /// [`Distribution1D::prefetch_cells`]).
    #[inline]
    pub fn prefetch_cells(&self, u: Vec2) {
        if let Some((row, _)) = self.marginal.find(u.y) {
            self.rows[row].prefetch_cells(u.x);
        }
    }

    /// Starts loading what [`pdf`](Self::pdf) at `uv` reads into the cache (a hint, as
    /// [`prefetch`](Self::prefetch): no effect on any result).
    #[inline]
    pub fn prefetch_pdf(&self, uv: Vec2) {
        if let Some((row, column)) = self.cell(uv) {
            prefetch(self.rows[row].entries.as_ptr().wrapping_add(column));
        }
    }

    /// Density at `uv` (0 outside `[0, 1]^2`).
    pub fn pdf(&self, uv: Vec2) -> f32 {
        self.cell(uv).map_or(0.0, |(row, column)| self.density(row, column))
    }

    /// The cell `(row, column)` holding `uv`; `None` outside `[0, 1]^2`.
    #[inline]
    fn cell(&self, uv: Vec2) -> Option<(usize, usize)> {
        ((0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y)).then(|| (cell_of(uv.y, self.height()), cell_of(uv.x, self.width())))
    }

    /// Density inside cell `(row, column)` (in range).
    #[inline]
    fn density(&self, row: usize, column: usize) -> f32 {
        (self.rows[row].value(column) * self.inv_integral) as f32
    }

    /// Inverse of [`sample`](Self::sample), or `None` if `uv` is outside `[0, 1]^2` or in a
    /// zero-probability cell.
    pub fn invert(&self, uv: Vec2) -> Option<Vec2> {
        let v = self.marginal.invert(uv.y)?;
        let row = &self.rows[cell_of(uv.y, self.height())];
        Some(Vec2::new(row.invert(uv.x)?, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The guided search finds the cell a search of the whole CDF finds, for every `u`
    /// (on a grid, at the CDF's own values and their neighbours), with empty cells,
    /// a hot spot and cells too faint to hold a guide entry.
    #[test]
    fn the_guided_search_agrees_with_a_full_search() {
        let mut values = vec![0.0f32; 1000];
        for (i, v) in values.iter_mut().enumerate() {
            *v = match i % 7 {
                0 | 3 => 0.0,
                1 => 1e-6,
                _ => (i % 13) as f32,
            };
        }
        values[500] = 1e7;
        let d = Distribution1D::new(&values).unwrap();
        let cdf: Vec<f64> = (0..=d.len()).map(|k| d.cdf(k)).collect();
        let full = |u: f64| (cdf.partition_point(|&c| c <= u) - 1).min(d.len() - 1);
        let mut us: Vec<f64> = (0..100_000).map(|k| k as f64 / 100_000.0).collect();
        for &c in &cdf {
            for u in [c, f64::from(next_down(c as f32)), f64::from(next_up(c as f32))] {
                if (0.0..1.0).contains(&u) {
                    us.push(u);
                }
            }
        }
        for u in us {
            assert_eq!(d.cell_of_u(u), full(u), "u = {u}");
        }
    }
}
