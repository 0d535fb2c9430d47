//! Textures: constants and bitmaps (bilinear, repeat), evaluated at surface uv.

use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::{Arc, Weak};

use glam::Vec2;

use crate::spectrum::luminance;
use crate::Rgb;

/// A decoded image in linear RGB, row 0 at the top.
#[derive(Clone, Debug)]
pub struct Bitmap {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major texels, `width * height` of them, linear RGB.
    pub texels: Vec<Rgb>,
}

impl Bitmap {
    /// The texel at column `x`, row `y` (row 0 at the top), with wrap-around.
    #[inline]
    pub fn texel(&self, x: i64, y: i64) -> Rgb {
        let w = self.width as i64;
        let h = self.height as i64;
        let xi = x.rem_euclid(w) as usize;
        let yi = y.rem_euclid(h) as usize;
        self.texels[yi * self.width as usize + xi]
    }

    /// Bilinear lookup at uv with the OBJ convention (v = 0 at the bottom row), repeating.
    pub fn eval_bilinear(&self, uv: Vec2) -> Rgb {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (1.0 - uv.y) * self.height as f32 - 0.5;
        if !x.is_finite() || !y.is_finite() {
            return self.texel(0, 0);
        }
        let x0 = x.floor();
        let y0 = y.floor();
        let fx = x - x0;
        let fy = y - y0;
        let (x0, y0) = (x0 as i64, y0 as i64);
        let (w, h) = (self.width as i64, self.height as i64);
        // The four texels; the wrap-around (a division) only where the square crosses an edge.
        let [t00, t10, t01, t11] = if x0 >= 0 && y0 >= 0 && x0 + 1 < w && y0 + 1 < h {
            let i = y0 as usize * self.width as usize + x0 as usize;
            let row = self.width as usize;
            [self.texels[i], self.texels[i + 1], self.texels[i + row], self.texels[i + row + 1]]
        } else {
            [self.texel(x0, y0), self.texel(x0 + 1, y0), self.texel(x0, y0 + 1), self.texel(x0 + 1, y0 + 1)]
        };
        let a = t00.lerp(t10, fx);
        let b = t01.lerp(t11, fx);
        a.lerp(b, fy)
    }

    /// The uv gradient of the bilinear interpolant of the first channel at `uv`, as
    /// Mitsuba 3's `bitmap` `eval_1_grad` (the derivative of the bilinear weights, times the
    /// resolution), with d/dv for our bottom-up v.
    pub fn gradient_bilinear(&self, uv: Vec2) -> Vec2 {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (1.0 - uv.y) * self.height as f32 - 0.5;
        if !x.is_finite() || !y.is_finite() {
            return Vec2::ZERO;
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let f00 = self.texel(x0, y0).x;
        let f10 = self.texel(x0 + 1, y0).x;
        let f01 = self.texel(x0, y0 + 1).x;
        let f11 = self.texel(x0 + 1, y0 + 1).x;
        // ∂/∂x and ∂/∂y (texel units, y down the rows) of the bilinear interpolant.
        let dx = (1.0 - fy) * (f10 - f00) + fy * (f11 - f01);
        let dy = (1.0 - fx) * (f01 - f00) + fx * (f11 - f10);
        Vec2::new(dx * self.width as f32, -dy * self.height as f32)
    }
}

/// A spatially varying colour.
#[derive(Clone, Debug)]
pub enum Texture {
    /// The same value everywhere.
    Constant(Rgb),
    /// An image mapped by the surface's uv coordinates.
    Bitmap(Arc<Bitmap>),
}

impl Texture {
    /// The value at `uv`.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap(b) => b.eval_bilinear(uv),
        }
    }

    /// The uv gradient of the first channel (zero for a constant; see
    /// [`Bitmap::gradient_bilinear`]).
    #[inline]
    pub fn gradient(&self, uv: Vec2) -> Vec2 {
        match self {
            Texture::Constant(_) => Vec2::ZERO,
            Texture::Bitmap(b) => b.gradient_bilinear(uv),
        }
    }

    /// Mitsuba 3's `Texture::mean()`: the channel mean of a constant, the mean texel luminance
    /// of a bitmap (computed once per bitmap and thread, then cached).
    pub(crate) fn mean(&self) -> f32 {
        match self {
            Texture::Constant(c) => (c.x + c.y + c.z) / 3.0,
            Texture::Bitmap(b) => cached_bitmap_mean(b),
        }
    }
}

thread_local! {
    /// Mean luminance per bitmap, keyed by address. The `Weak` pins the allocation, so an
    /// address cannot be reused by another bitmap while its entry exists.
    static BITMAP_MEANS: RefCell<HashMap<usize, (Weak<Bitmap>, f32)>> = RefCell::new(HashMap::new());
}

/// The mean texel luminance of `bitmap`, from the per-thread cache.
fn cached_bitmap_mean(bitmap: &Arc<Bitmap>) -> f32 {
    let key = Arc::as_ptr(bitmap) as usize;
    BITMAP_MEANS.with(|cell| {
        let mut cache = cell.borrow_mut();
        if let Some((_, mean)) = cache.get(&key) {
            return *mean;
        }
        if cache.len() >= 256 {
            cache.retain(|_, (weak, _)| weak.strong_count() > 0);
        }
        let n = bitmap.texels.len().max(1) as f64;
        let mean = (bitmap.texels.iter().map(|&t| luminance(t) as f64).sum::<f64>() / n) as f32;
        let mean = if mean.is_finite() { mean } else { 0.0 };
        cache.insert(key, (Arc::downgrade(bitmap), mean));
        mean
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_of_the_bilinear_interpolant() {
        // A ramp rising by 1 per texel to the right and by 10 per texel up the image (texel
        // rows run down), 4 x 4: the gradient is (4, 40) per unit uv away from the wrap seam.
        let texels = (0..16).map(|i| Rgb::splat((i % 4) as f32 - 10.0 * (i / 4) as f32)).collect();
        let b = Bitmap { width: 4, height: 4, texels };
        let g = b.gradient_bilinear(Vec2::new(0.4, 0.45));
        assert!((g - Vec2::new(4.0, 40.0)).length() < 1e-4, "{g}");
        // And it is the derivative of eval_bilinear.
        let (uv, h) = (Vec2::new(0.41, 0.47), 1e-3);
        let fd = Vec2::new(
            (b.eval_bilinear(uv + Vec2::X * h).x - b.eval_bilinear(uv - Vec2::X * h).x) / (2.0 * h),
            (b.eval_bilinear(uv + Vec2::Y * h).x - b.eval_bilinear(uv - Vec2::Y * h).x) / (2.0 * h),
        );
        assert!((b.gradient_bilinear(uv) - fd).length() < 1e-2, "{fd}");
    }

    #[test]
    fn mean_as_mitsuba() {
        assert!((Texture::Constant(Rgb::new(0.2, 0.4, 0.9)).mean() - 0.5).abs() < 1e-6);
        let texels = vec![Rgb::ONE, Rgb::ZERO, Rgb::new(1.0, 0.0, 0.0), Rgb::new(0.0, 1.0, 0.0)];
        let bitmap = Arc::new(Bitmap {
            width: 2,
            height: 2,
            texels,
        });
        let expected = (1.0 + 0.212_671 + 0.715_160) / 4.0;
        let t = Texture::Bitmap(bitmap.clone());
        assert!((t.mean() - expected).abs() < 1e-6);
        // Cached: a second query (and one through another handle) gives the same value.
        assert_eq!(Texture::Bitmap(bitmap).mean(), t.mean());
        let other = Texture::Bitmap(Arc::new(Bitmap {
            width: 1,
            height: 1,
            texels: vec![Rgb::splat(0.25)],
        }));
        assert!((other.mean() - 0.25).abs() < 1e-6);
    }
}
