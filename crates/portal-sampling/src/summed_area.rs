//! Summed-area tables (Crow 1984, "Summed-Area Tables for Texture Mapping") and sampling of
//! a piecewise-constant function restricted to an axis-aligned window of `[0, 1]^2`
//! (pbrt-v4 `SummedAreaTable`, `WindowedPiecewiseConstant2D`, `src/pbrt/util/sampling.h`).
//!
//! Coordinates are those of the unit square, split into `width × height` equal cells
//! (row `j` holds the cells with `y ∈ [j/height, (j+1)/height)`, as in
//! [`Distribution2D`](crate::Distribution2D)). Windows need not align with cell edges:
//! partial cells count with the fraction of their area inside the window.

use crate::distribution::DistributionError;
use crate::float::{next_down, next_up, unit_interval};
use glam::Vec2;

/// Index of the cell of `[0, 1]` (split into `n`) containing `x ≥ 0`; 1.0 maps to the last.
#[inline]
fn cell_of(x: f32, n: usize) -> usize {
    ((x * n as f32) as usize).min(n - 1)
}

/// `x` clamped into `[0, 1]`; NaN maps to 0.
#[inline]
fn clamp_unit(x: f32) -> f32 {
    if x >= 0.0 {
        x.min(1.0)
    } else {
        0.0
    }
}

/// An axis-aligned rectangle `[min.x, max.x] × [min.y, max.y]` inside `[0, 1]^2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    min: Vec2,
    max: Vec2,
}

impl Window {
    /// The whole unit square.
    pub const FULL: Self = Self {
        min: Vec2::ZERO,
        max: Vec2::ONE,
    };

    /// The window between `min` and `max`, clamped into `[0, 1]^2` (NaN to 0); where
    /// `max < min` the window is empty in that coordinate (`max` is raised to `min`).
    pub fn new(min: Vec2, max: Vec2) -> Self {
        let min = Vec2::new(clamp_unit(min.x), clamp_unit(min.y));
        let max = Vec2::new(clamp_unit(max.x), clamp_unit(max.y)).max(min);
        Self { min, max }
    }

    /// Lower corner.
    pub fn min(&self) -> Vec2 {
        self.min
    }

    /// Upper corner.
    pub fn max(&self) -> Vec2 {
        self.max
    }

    /// Area of the window.
    pub fn area(&self) -> f32 {
        (self.max - self.min).element_product()
    }

    /// Whether the window has zero area.
    pub fn is_empty(&self) -> bool {
        !(self.max.x > self.min.x && self.max.y > self.min.y)
    }

    /// Whether `point` lies in the (closed) window.
    pub fn contains(&self, point: Vec2) -> bool {
        (self.min.x..=self.max.x).contains(&point.x) && (self.min.y..=self.max.y).contains(&point.y)
    }

    /// Nearest point of the window (NaN coordinates map to the lower corner).
    pub fn clamp(&self, point: Vec2) -> Vec2 {
        let clamp = |x: f32, lo: f32, hi: f32| if x >= lo { x.min(hi) } else { lo };
        Vec2::new(
            clamp(point.x, self.min.x, self.max.x),
            clamp(point.y, self.min.y, self.max.y),
        )
    }

    /// Cells `first..=last` of a grid of `n` cells over `[0, 1]` that overlap
    /// `[lo, hi]` with positive length (just `cell_of(lo)` for an empty interval).
    #[inline]
    fn cells(lo: f32, hi: f32, n: usize) -> (usize, usize) {
        let first = cell_of(lo, n);
        // The cell left of `hi`: a bound on a cell edge does not reach into the next cell.
        let last = ((f64::from(hi) * n as f64).ceil() as usize).saturating_sub(1);
        (first, last.clamp(first, n - 1))
    }
}

/// Prefix sums of a `width × height` grid of non-negative values, in `f64`: the integral of
/// the piecewise-constant function over any axis-aligned window in O(1).
#[derive(Clone, Debug, PartialEq)]
pub struct SummedAreaTable {
    width: usize,
    height: usize,
    /// `sums[j * (width + 1) + i]` = sum of the values of the cells left of column `i`
    /// and below row `j`.
    sums: Vec<f64>,
}

impl SummedAreaTable {
    /// Builds the table from `width * height` row-major values. Errors on an empty grid,
    /// a size mismatch, or negative, NaN or infinite values.
    pub fn new(values: &[f64], width: usize, height: usize) -> Result<Self, DistributionError> {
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
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(DistributionError::NonFiniteValue { index });
        }
        if let Some(index) = values.iter().position(|&v| v < 0.0) {
            return Err(DistributionError::NegativeValue { index });
        }
        let stride = width + 1;
        let mut sums = vec![0.0; stride * (height + 1)];
        for (j, row) in values.chunks_exact(width).enumerate() {
            let mut row_sum = 0.0;
            for (i, &v) in row.iter().enumerate() {
                row_sum += v;
                sums[(j + 1) * stride + i + 1] = sums[j * stride + i + 1] + row_sum;
            }
        }
        Ok(Self {
            width,
            height,
            sums,
        })
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of rows.
    pub fn height(&self) -> usize {
        self.height
    }

    #[inline]
    fn sum(&self, column: usize, row: usize) -> f64 {
        self.sums[row * (self.width + 1) + column]
    }

    /// Grid coordinate `x·n` split into a cell index and the fraction into it.
    #[inline]
    fn split(x: f64, n: usize) -> (usize, f64) {
        let scaled = x * n as f64;
        let i = (scaled as usize).min(n - 1);
        (i, scaled - i as f64)
    }

    /// Sum of the values in column edge `column`'s prefix up to height `y`: the table
    /// interpolated linearly between rows, exact for a piecewise-constant function.
    #[inline]
    fn cumulative_at_column(&self, column: usize, y: f64) -> f64 {
        let (j, fy) = Self::split(y, self.height);
        let (below, above) = (self.sum(column, j), self.sum(column, j + 1));
        below + (above - below) * fy
    }

    /// Integral over `[0, x] × [0, y]` in cell units (value × cells): the bilinear
    /// interpolation of the table, exact because that integral is bilinear inside a cell.
    #[inline]
    fn cumulative(&self, x: f64, y: f64) -> f64 {
        let (i, fx) = Self::split(x, self.width);
        let left = self.cumulative_at_column(i, y);
        let right = self.cumulative_at_column(i + 1, y);
        left + (right - left) * fx
    }

    /// Integral over `[0, x] × [y0, y1]` in cell units; `x`'s marginal within a window.
    #[inline]
    fn strip(&self, x: f64, y0: f64, y1: f64) -> f64 {
        self.cumulative(x, y1) - self.cumulative(x, y0)
    }

    /// Integral over `window` in cell units.
    #[inline]
    fn cell_integral(&self, window: &Window) -> f64 {
        let (y0, y1) = (f64::from(window.min.y), f64::from(window.max.y));
        let integral = self.strip(f64::from(window.max.x), y0, y1)
            - self.strip(f64::from(window.min.x), y0, y1);
        integral.max(0.0)
    }

    /// Integral over `window` of the piecewise-constant function (per unit area of the square).
    pub fn integral(&self, window: &Window) -> f64 {
        self.cell_integral(window) / (self.width * self.height) as f64
    }

    /// Integral over `[0, 1]^2`.
    pub fn total(&self) -> f64 {
        self.integral(&Window::FULL)
    }
}

/// Piecewise-constant density on `[0, 1]^2` proportional to tabulated values, restricted to
/// a window given per query (Bitterli et al. 2015; pbrt-v4
/// `WindowedPiecewiseConstant2D`): inside window `W` the density is `f(x) / ∫_W f`.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowedDistribution {
    values: Vec<f64>,
    table: SummedAreaTable,
}

/// Solves `mass(x) = target` for `x ∈ [lo, hi]`, where `mass` is the cumulative mass from
/// `lo` of a piecewise-constant density on the cells `first..=last` of an `n`-cell grid
/// (so continuous, non-decreasing and linear inside each cell), and `total = mass(hi)`:
/// binary search over the cell edges inside the interval, then the linear solve in the
/// cell found. Returns that cell and `x`.
fn invert_cumulative(
    (lo, hi): (f64, f64),
    (first, last): (usize, usize),
    n: usize,
    target: f64,
    total: f64,
    mass_at_edge: impl Fn(usize) -> f64,
) -> (usize, f64) {
    let edge = |cell: usize| cell as f64 / n as f64;
    let mass = |cell: usize| mass_at_edge(cell);
    // Smallest cell whose upper edge holds more mass than the target (the last one does).
    let (mut low, mut high) = (first, last);
    while low < high {
        let mid = low + (high - low) / 2;
        if mass(mid + 1) <= target {
            low = mid + 1;
        } else {
            high = mid;
        }
    }
    let cell = low;
    let (left, left_mass) = if cell == first {
        (lo, 0.0)
    } else {
        (edge(cell), mass(cell))
    };
    let (right, right_mass) = if cell == last {
        (hi, total)
    } else {
        (edge(cell + 1), mass(cell + 1))
    };
    let fraction = if right_mass > left_mass {
        ((target - left_mass) / (right_mass - left_mass)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    (cell, left + (right - left) * fraction)
}

/// `x` rounded to `f32`, clamped to cell `cell` of an `n`-cell grid and to `[lo, hi]`,
/// then moved by ulps until `f32` arithmetic puts it in that cell (rounding may cross an
/// edge) without leaving `[lo, hi]`.
#[inline]
fn into_cell(x: f64, cell: usize, n: usize, lo: f32, hi: f32) -> f32 {
    let edge = |k: usize| (k as f64 / n as f64) as f32;
    let mut v = (x as f32).clamp(edge(cell), edge(cell + 1)).clamp(lo, hi);
    while v > lo && cell_of(v, n) > cell {
        v = next_down(v);
    }
    while v < hi && cell_of(v, n) < cell {
        v = next_up(v);
    }
    v
}

impl WindowedDistribution {
    /// Builds the distribution from `width * height` row-major values (same rules as
    /// [`SummedAreaTable::new`]).
    pub fn new(values: &[f64], width: usize, height: usize) -> Result<Self, DistributionError> {
        Ok(Self {
            table: SummedAreaTable::new(values, width, height)?,
            values: values.to_vec(),
        })
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.table.width
    }

    /// Number of rows.
    pub fn height(&self) -> usize {
        self.table.height
    }

    /// The summed-area table.
    pub fn table(&self) -> &SummedAreaTable {
        &self.table
    }

    /// Value of cell `(column, row)` (0 out of range).
    pub fn value(&self, column: usize, row: usize) -> f64 {
        if column < self.width() && row < self.height() {
            self.values[row * self.width() + column]
        } else {
            0.0
        }
    }

    /// Integral over `window` (per unit area): the normalisation of the windowed density.
    pub fn integral(&self, window: &Window) -> f64 {
        self.table.integral(window)
    }

    /// Samples a point of `window` with density [`pdf`](Self::pdf): `u.x` picks `x` from
    /// the window's marginal, `u.y` picks `y` from the chosen column's conditional, both
    /// by exact inversion of their piecewise-linear cumulative masses. Returns
    /// `(point, pdf)`, or `None` if the window holds no mass. `u` is clamped into `[0, 1)^2`.
    pub fn sample(&self, window: &Window, u: Vec2) -> Option<(Vec2, f32)> {
        let total = self.table.cell_integral(window);
        if total <= 0.0 {
            return None;
        }
        let u = Vec2::new(unit_interval(u.x), unit_interval(u.y));
        let (w, h) = (self.width(), self.height());
        let (min, max) = (window.min.as_dvec2(), window.max.as_dvec2());
        let columns = Window::cells(window.min.x, window.max.x, w);
        let rows = Window::cells(window.min.y, window.max.y, h);

        // Marginal in x: mass of [min.x, x] × [min.y, max.y], evaluated (in the search) at
        // column edges only, where it is four table entries interpolated between two rows.
        let strip_min = self.table.strip(min.x, min.y, max.y);
        let (j0, fy0) = SummedAreaTable::split(min.y, h);
        let (j1, fy1) = SummedAreaTable::split(max.y, h);
        let at_column = |k: usize| {
            let lerp = |j: usize, f: f64| {
                let below = self.table.sum(k, j);
                below + (self.table.sum(k, j + 1) - below) * f
            };
            lerp(j1, fy1) - lerp(j0, fy0)
        };
        let (column, x) = invert_cumulative(
            (min.x, max.x),
            columns,
            w,
            f64::from(u.x) * total,
            total,
            |k| at_column(k) - strip_min,
        );
        // Conditional in y: mass of column `column` over [min.y, y]; at row edges, two
        // table entries.
        let prefix = |y: f64| {
            self.table.cumulative_at_column(column + 1, y)
                - self.table.cumulative_at_column(column, y)
        };
        let prefix_min = prefix(min.y);
        let column_total = prefix(max.y) - prefix_min;
        if column_total <= 0.0 {
            return None;
        }
        let (row, y) = invert_cumulative(
            (min.y, max.y),
            rows,
            h,
            f64::from(u.y) * column_total,
            column_total,
            |r| self.table.sum(column + 1, r) - self.table.sum(column, r) - prefix_min,
        );
        let point = Vec2::new(
            into_cell(x, column, w, window.min.x, window.max.x),
            into_cell(y, row, h, window.min.y, window.max.y),
        );
        let pdf = self.density(window, point, total / (w * h) as f64);
        (pdf > 0.0).then_some((point, pdf))
    }

    /// Density at `point` with respect to area in the square: `f(point) / ∫_window f`;
    /// 0 outside the window or if it holds no mass.
    pub fn pdf(&self, window: &Window, point: Vec2) -> f32 {
        if !window.contains(point) {
            return 0.0;
        }
        self.density(window, point, self.integral(window))
    }

    /// Density at the nearest point of `window` to `point`, for points known to belong to
    /// the window up to rounding, given [`integral`](Self::integral)`(window)`.
    #[inline]
    pub(crate) fn clamped_pdf(&self, window: &Window, point: Vec2, integral: f64) -> f32 {
        self.density(window, window.clamp(point), integral)
    }

    /// `f(point) / ∫_window f` for a point of the window, given that integral; the cell is
    /// taken among those the window overlaps, so a point on the window's upper edge uses
    /// the cell inside.
    #[inline]
    fn density(&self, window: &Window, point: Vec2, integral: f64) -> f32 {
        if integral <= 0.0 || integral.is_nan() {
            return 0.0;
        }
        let (w, h) = (self.width(), self.height());
        let pick = |x: f32, (first, last): (usize, usize), n| cell_of(x, n).clamp(first, last);
        let column = pick(point.x, Window::cells(window.min.x, window.max.x, w), w);
        let row = pick(point.y, Window::cells(window.min.y, window.max.y, h), h);
        (self.values[row * w + column] / integral) as f32
    }
}
