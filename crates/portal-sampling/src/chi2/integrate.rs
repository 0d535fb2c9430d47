//! Adaptive 2D Gauss–Legendre quadrature, used to turn densities into expected bin counts.

/// Nodes (on `[-1, 1]`) and weights of the 3-point Gauss–Legendre rule.
const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// Nodes and weights of Simpson's rule on `[-1, 1]`: it samples the cell border, where
/// the interior Gauss nodes are blind (a support boundary tangent to a cell edge).
const SIMPSON: [(f64, f64); 3] = [(-1.0, 1.0 / 3.0), (0.0, 4.0 / 3.0), (1.0, 1.0 / 3.0)];

/// Error accepted per cell relative to its integral, on top of the absolute tolerance, so
/// that smooth but steep densities (area sampling at grazing angles) are not refined to
/// the maximum depth everywhere.
const RELATIVE_TOLERANCE: f64 = 1e-6;

/// Subdivision limits for [`adaptive_gauss`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Depth {
    /// Splits applied unconditionally, so that features smaller than a cell, which no
    /// node may see, are still found.
    pub(crate) min: u32,
    /// Splits allowed in total.
    pub(crate) max: u32,
}

impl Depth {
    fn child(self) -> Self {
        Self {
            min: self.min.saturating_sub(1),
            max: self.max.saturating_sub(1),
        }
    }
}

type Cell = ([f64; 2], [f64; 2]);

/// 3×3 Gauss–Legendre product rule over a cell (exact up to degree 5 in each axis).
#[inline]
fn gauss(f: &impl Fn(f64, f64) -> f64, cell: Cell) -> f64 {
    product_rule(f, &GAUSS3, cell)
}

#[inline]
fn product_rule(f: &impl Fn(f64, f64) -> f64, rule: &[(f64, f64); 3], (x, y): Cell) -> f64 {
    let (cx, hx) = (0.5 * (x[0] + x[1]), 0.5 * (x[1] - x[0]));
    let (cy, hy) = (0.5 * (y[0] + y[1]), 0.5 * (y[1] - y[0]));
    let mut sum = 0.0;
    for &(nx, wx) in rule {
        for &(ny, wy) in rule {
            sum += wx * wy * f(cx + hx * nx, cy + hy * ny);
        }
    }
    sum * hx * hy
}

fn quarters((x, y): Cell) -> [Cell; 4] {
    let xm = 0.5 * (x[0] + x[1]);
    let ym = 0.5 * (y[0] + y[1]);
    [
        ([x[0], xm], [y[0], ym]),
        ([xm, x[1]], [y[0], ym]),
        ([x[0], xm], [ym, y[1]]),
        ([xm, x[1]], [ym, y[1]]),
    ]
}

/// Integrates `f` over `[x0, x1] × [y0, y1]`: the 3×3 Gauss–Legendre rule on the cell is
/// compared with the sum of the rule on its quarters and with Simpson's rule on the cell,
/// and quarters are refined recursively while either differs by more than `tolerance`
/// (split among the quarters) plus 1e-6 of the cell's integral, always `depth.min` times and at most `depth.max` times.
/// The returned Gauss estimates use interior nodes only, so a discontinuity lying on a
/// cell border (tables aligned with the bins, the `z = 0` edge of a hemisphere) is
/// integrated without bias; one crossing a cell is resolved by subdivision.
pub(crate) fn adaptive_gauss(
    f: &impl Fn(f64, f64) -> f64,
    x: [f64; 2],
    y: [f64; 2],
    tolerance: f64,
    depth: Depth,
) -> f64 {
    refine(f, (x, y), gauss(f, (x, y)), tolerance, depth)
}

fn refine(
    f: &impl Fn(f64, f64) -> f64,
    cell: Cell,
    whole: f64,
    tolerance: f64,
    depth: Depth,
) -> f64 {
    let parts = quarters(cell);
    let estimates = parts.map(|part| gauss(f, part));
    let sum: f64 = estimates.iter().sum();
    let allowed = tolerance + RELATIVE_TOLERANCE * sum.abs();
    let converged = || {
        (sum - whole).abs() <= allowed && (product_rule(f, &SIMPSON, cell) - sum).abs() <= allowed
    };
    if depth.min == 0 && (depth.max == 0 || converged()) {
        return sum;
    }
    parts
        .iter()
        .zip(estimates)
        .map(|(&part, estimate)| refine(f, part, estimate, 0.25 * tolerance, depth.child()))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_smooth_and_discontinuous_functions() {
        let smooth = adaptive_gauss(
            &|x, y| x * x * y + y.cos(),
            [0.0, 1.0],
            [0.0, 2.0],
            1e-12,
            Depth { min: 0, max: 6 },
        );
        let exact = 2.0 / 3.0 + 2f64.sin();
        assert!((smooth - exact).abs() < 1e-10, "{smooth} vs {exact}");
        let disk = |x: f64, y: f64| if x * x + y * y <= 1.0 { 1.0 } else { 0.0 };
        // Inscribed, so tangent to the cell border at four points.
        for min in [0, 1, 2, 3] {
            let area = adaptive_gauss(
                &disk,
                [-1.0, 1.0],
                [-1.0, 1.0],
                1e-7,
                Depth { min, max: 11 },
            );
            assert!((area - std::f64::consts::PI).abs() < 1e-5, "{min}: {area}");
        }
        let step = |x: f64, _: f64| if x >= 0.5 { 1.0 } else { 0.0 };
        assert!(
            (adaptive_gauss(
                &step,
                [0.0, 0.5],
                [0.0, 1.0],
                1e-9,
                Depth { min: 0, max: 0 }
            ))
            .abs()
                < 1e-15
        );
    }
}
