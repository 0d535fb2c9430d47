//! Textures: constants and bitmaps (bilinear, repeat), evaluated at surface uv.

use std::sync::{Arc, OnceLock};

use glam::Vec2;
use portal_sampling::cache::prefetch;

use crate::spectrum::{luminance, srgb_to_linear};
use crate::Rgb;

/// How an 8-bit channel value becomes linear: the decoding table of [`Bitmap::from_bytes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding8 {
    /// sRGB-encoded (IEC 61966-2-1), as 8-bit colour images are unless read raw.
    Srgb,
    /// Linear: `v / 255`.
    Linear,
}

impl Encoding8 {
    /// The linear value of each of the 256 codes.
    pub fn table(self) -> &'static [f32; 256] {
        static SRGB: OnceLock<[f32; 256]> = OnceLock::new();
        static LINEAR: OnceLock<[f32; 256]> = OnceLock::new();
        match self {
            Encoding8::Srgb => SRGB.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0))),
            Encoding8::Linear => LINEAR.get_or_init(|| std::array::from_fn(|i| i as f32 / 255.0)),
        }
    }
}

/// A bitmap's texels in the smallest form that holds them exactly: the bilinear lookups of
/// shading are bound by memory traffic, so an 8-bit image stays 8-bit (decoded through a
/// 256-entry table at lookup) and a grey one keeps one channel.
#[derive(Clone, Debug)]
enum Texels {
    /// Linear RGB floats.
    Rgb(Vec<Rgb>),
    /// One linear float, the same in R, G and B.
    Grey(Vec<f32>),
    /// 8-bit codes per channel (the fourth byte unused, for one aligned load).
    Rgb8(Vec<[u8; 4]>, &'static [f32; 256]),
    /// One 8-bit code, the same in R, G and B.
    Grey8(Vec<u8>, &'static [f32; 256]),
}

/// The texels of a [`Bitmap`] as it stores them, row-major from the top row.
#[derive(Clone, Copy, Debug)]
pub enum BitmapStorage<'a> {
    /// Linear RGB floats.
    Rgb(&'a [Rgb]),
    /// One linear float per texel, the same in R, G and B.
    Grey(&'a [f32]),
    /// 8-bit codes `[r, g, b, 0]` and the table that decodes a code to linear.
    Rgb8(&'a [[u8; 4]], &'static [f32; 256]),
    /// One 8-bit code per texel (R = G = B) and its table.
    Grey8(&'a [u8], &'static [f32; 256]),
}

/// A decoded image in linear RGB, row 0 at the top.
#[derive(Clone, Debug)]
pub struct Bitmap {
    width: u32,
    height: u32,
    texels: Texels,
    /// The mean texel luminance, computed on first use ([`Bitmap::mean_luminance`]).
    mean_luminance: OnceLock<f32>,
}

/// The four texels of a bilinear lookup (indices, wrapped) and the weights between them.
struct Footprint {
    index: [usize; 4],
    fx: f32,
    fy: f32,
}

impl Bitmap {
    /// An image of `width x height` linear RGB texels, row-major from the top row; stored
    /// with one channel where every texel is grey.
    ///
    /// # Panics
    /// When `texels.len() != width * height` (a caller's bug, not bad input).
    pub fn new(width: u32, height: u32, texels: Vec<Rgb>) -> Self {
        assert_eq!(texels.len(), width as usize * height as usize, "bitmap size");
        let texels = if texels.iter().all(|t| t.x.to_bits() == t.y.to_bits() && t.y.to_bits() == t.z.to_bits()) {
            Texels::Grey(texels.iter().map(|t| t.x).collect())
        } else {
            Texels::Rgb(texels)
        };
        Self { width, height, texels, mean_luminance: OnceLock::new() }
    }

    /// An image of 8-bit codes `[r, g, b, unused]`, decoded with `encoding` at lookup
    /// (bit for bit the floats its table gives); one channel where every texel is grey.
    ///
    /// # Panics
    /// When `texels.len() != width * height`.
    pub fn from_bytes(width: u32, height: u32, texels: Vec<[u8; 4]>, encoding: Encoding8) -> Self {
        assert_eq!(texels.len(), width as usize * height as usize, "bitmap size");
        let table = encoding.table();
        let texels = if texels.iter().all(|t| t[0] == t[1] && t[1] == t[2]) {
            Texels::Grey8(texels.iter().map(|t| t[0]).collect(), table)
        } else {
            Texels::Rgb8(texels.into_iter().map(|[r, g, b, _]| [r, g, b, 0]).collect(), table)
        };
        Self { width, height, texels, mean_luminance: OnceLock::new() }
    }

    /// How the texels are stored, for a renderer that copies them elsewhere (a GPU).
    pub fn storage(&self) -> BitmapStorage<'_> {
        match &self.texels {
            Texels::Rgb(t) => BitmapStorage::Rgb(t),
            Texels::Grey(t) => BitmapStorage::Grey(t),
            Texels::Rgb8(t, table) => BitmapStorage::Rgb8(t, table),
            Texels::Grey8(t, table) => BitmapStorage::Grey8(t, table),
        }
    }

    /// The mean luminance of the texels (row-major sum in `f64`; 0 if not finite), computed
    /// once on first use: plastic's lobe choice asks for it at every vertex.
    pub fn mean_luminance(&self) -> f32 {
        *self.mean_luminance.get_or_init(|| {
            let n = self.len().max(1) as f64;
            let mean = (self.texels().map(|t| luminance(t) as f64).sum::<f64>() / n) as f32;
            if mean.is_finite() {
                mean
            } else {
                0.0
            }
        })
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of texels, `width * height`.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// True for a 0-texel image.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Texel `i` of the row-major order (row 0 at the top), linear RGB.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Rgb {
        match &self.texels {
            Texels::Rgb(t) => t[i],
            Texels::Grey(t) => Rgb::splat(t[i]),
            Texels::Rgb8(t, table) => {
                let [r, g, b, _] = t[i];
                Rgb::new(table[r as usize], table[g as usize], table[b as usize])
            }
            Texels::Grey8(t, table) => Rgb::splat(table[t[i] as usize]),
        }
    }

    /// The texels in row-major order (row 0 at the top), linear RGB.
    pub fn texels(&self) -> impl ExactSizeIterator<Item = Rgb> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }

    /// The texels as a vector (see [`Bitmap::texels`]).
    pub fn to_rgb_vec(&self) -> Vec<Rgb> {
        self.texels().collect()
    }

    /// Bytes the texels occupy (for reporting memory use).
    pub fn texel_bytes(&self) -> usize {
        match &self.texels {
            Texels::Rgb(t) => std::mem::size_of_val(t.as_slice()),
            Texels::Grey(t) => std::mem::size_of_val(t.as_slice()),
            Texels::Rgb8(t, _) => std::mem::size_of_val(t.as_slice()),
            Texels::Grey8(t, _) => t.len(),
        }
    }

    /// A copy with `f` applied to every texel.
    pub fn map(&self, f: impl Fn(Rgb) -> Rgb) -> Bitmap {
        Bitmap::new(self.width, self.height, self.texels().map(f).collect())
    }

    /// The texel at column `x`, row `y` (row 0 at the top), with wrap-around.
    #[inline]
    pub fn texel(&self, x: i64, y: i64) -> Rgb {
        self.get(self.wrapped_index(x, y))
    }

    #[inline]
    fn wrapped_index(&self, x: i64, y: i64) -> usize {
        let w = self.width as i64;
        let h = self.height as i64;
        let xi = x.rem_euclid(w) as usize;
        let yi = y.rem_euclid(h) as usize;
        yi * self.width as usize + xi
    }

    /// The 2x2 texels around `uv` (OBJ convention: v = 0 at the bottom row; repeating) and
    /// the bilinear weights; `None` for a non-finite uv.
    #[inline(always)]
    fn footprint(&self, uv: Vec2) -> Option<Footprint> {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (1.0 - uv.y) * self.height as f32 - 0.5;
        if !x.is_finite() || !y.is_finite() {
            return None;
        }
        let x0 = x.floor();
        let y0 = y.floor();
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let (w, h) = (self.width as i64, self.height as i64);
        // The wrap-around (a division) only where the square crosses an edge.
        let index = if x0 >= 0 && y0 >= 0 && x0 + 1 < w && y0 + 1 < h {
            let i = y0 as usize * self.width as usize + x0 as usize;
            let row = self.width as usize;
            [i, i + 1, i + row, i + row + 1]
        } else {
            [self.wrapped_index(x0, y0), self.wrapped_index(x0 + 1, y0), self.wrapped_index(x0, y0 + 1), self.wrapped_index(x0 + 1, y0 + 1)]
        };
        Some(Footprint { index, fx, fy })
    }

    /// Bilinear lookup at uv with the OBJ convention (v = 0 at the bottom row), repeating.
    #[inline]
    pub fn eval_bilinear(&self, uv: Vec2) -> Rgb {
        let Some(f) = self.footprint(uv) else { return self.get(0) };
        let [t00, t10, t01, t11] = self.get4(f.index);
        t00.lerp(t10, f.fx).lerp(t01.lerp(t11, f.fx), f.fy)
    }

    /// Texels `index` (row-major), with one match on the storage for all four.
    #[inline(always)]
    pub fn get4(&self, index: [usize; 4]) -> [Rgb; 4] {
        // Spelled out: `[T; 4]::map` is not always inlined, and this is a hot path.
        #[inline(always)]
        fn gather(index: [usize; 4], f: impl Fn(usize) -> Rgb) -> [Rgb; 4] {
            [f(index[0]), f(index[1]), f(index[2]), f(index[3])]
        }
        match &self.texels {
            Texels::Rgb(t) => gather(index, |i| t[i]),
            Texels::Grey(t) => gather(index, |i| Rgb::splat(t[i])),
            Texels::Rgb8(t, table) => gather(index, |i| {
                let [r, g, b, _] = t[i];
                Rgb::new(table[r as usize], table[g as usize], table[b as usize])
            }),
            Texels::Grey8(t, table) => gather(index, |i| Rgb::splat(table[t[i] as usize])),
        }
    }

    /// Starts loading the texels of a lookup at `uv` into the cache (a hint: no effect on
    /// any result), so that the miss overlaps the work before the lookup.
    #[inline]
    pub fn prefetch(&self, uv: Vec2) {
        if let Some(f) = self.footprint(uv) {
            let at = |i: usize| -> *const u8 {
                match &self.texels {
                    Texels::Rgb(t) => t.as_ptr().wrapping_add(i).cast(),
                    Texels::Grey(t) => t.as_ptr().wrapping_add(i).cast(),
                    Texels::Rgb8(t, _) => t.as_ptr().wrapping_add(i).cast(),
                    Texels::Grey8(t, _) => t.as_ptr().wrapping_add(i).cast(),
                }
            };
            prefetch(at(f.index[0]));
            prefetch(at(f.index[2]));
        }
    }

    /// The uv gradient of the bilinear interpolant of the first channel at `uv`, as
    /// Mitsuba 3's `bitmap` `eval_1_grad` (the derivative of the bilinear weights, times the
    /// resolution), with d/dv for our bottom-up v.
    pub fn gradient_bilinear(&self, uv: Vec2) -> Vec2 {
        let Some(Footprint { index, fx, fy }) = self.footprint(uv) else { return Vec2::ZERO };
        let [f00, f10, f01, f11] = self.get4(index).map(|t| t.x);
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

    /// Starts loading what [`Texture::eval`] at `uv` reads (see [`Bitmap::prefetch`]).
    #[inline]
    pub fn prefetch(&self, uv: Vec2) {
        if let Texture::Bitmap(b) = self {
            b.prefetch(uv);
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
    /// of a bitmap ([`Bitmap::mean_luminance`]).
    pub(crate) fn mean(&self) -> f32 {
        match self {
            Texture::Constant(c) => (c.x + c.y + c.z) / 3.0,
            Texture::Bitmap(b) => b.mean_luminance(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic 8-bit colour image (not grey) of `w x h` codes.
    fn codes(w: u32, h: u32, grey: bool) -> Vec<[u8; 4]> {
        (0..w * h)
            .map(|i| {
                let c = (i.wrapping_mul(2_654_435_761) >> 8) as u8;
                if grey {
                    [c, c, c, 0]
                } else {
                    [c, c.wrapping_mul(3), c ^ 0x5a, 0]
                }
            })
            .collect()
    }

    #[test]
    fn compact_storage_gives_the_floats_of_the_plain_one() {
        // Each compact form against the same image stored as linear floats: every texel and
        // every bilinear lookup (inside, across the wrap seam, outside [0, 1]) bit for bit.
        let (w, h) = (7, 5);
        for grey in [false, true] {
            for encoding in [Encoding8::Srgb, Encoding8::Linear] {
                let bytes = codes(w, h, grey);
                let table = encoding.table();
                let floats: Vec<Rgb> = bytes.iter().map(|c| Rgb::new(table[c[0] as usize], table[c[1] as usize], table[c[2] as usize])).collect();
                let compact = Bitmap::from_bytes(w, h, bytes, encoding);
                let plain = Bitmap { width: w, height: h, texels: Texels::Rgb(floats.clone()), mean_luminance: OnceLock::new() };
                let via_new = Bitmap::new(w, h, floats.clone());
                assert_eq!(matches!(compact.texels, Texels::Grey8(..)), grey);
                assert_eq!(matches!(via_new.texels, Texels::Grey(..)), grey);
                assert_eq!(compact.to_rgb_vec(), floats);
                assert_eq!(via_new.to_rgb_vec(), floats);
                assert!(compact.texel_bytes() * 3 <= plain.texel_bytes());
                for k in 0..200 {
                    let uv = Vec2::new(k as f32 * 0.0137 - 0.3, 1.2 - k as f32 * 0.0071);
                    let want = plain.eval_bilinear(uv);
                    assert_eq!(compact.eval_bilinear(uv).to_array().map(f32::to_bits), want.to_array().map(f32::to_bits), "{uv}");
                    assert_eq!(via_new.eval_bilinear(uv).to_array().map(f32::to_bits), want.to_array().map(f32::to_bits), "{uv}");
                    assert_eq!(compact.gradient_bilinear(uv), plain.gradient_bilinear(uv));
                }
            }
        }
    }

    #[test]
    fn eight_bit_tables() {
        assert_eq!(Encoding8::Linear.table()[255], 1.0);
        assert_eq!(Encoding8::Linear.table()[51], 51.0 / 255.0);
        assert_eq!(Encoding8::Srgb.table()[0], 0.0);
        assert_eq!(Encoding8::Srgb.table()[255], 1.0);
        assert!((Encoding8::Srgb.table()[128] - 0.215_861).abs() < 1e-6);
    }

    #[test]
    fn gradient_of_the_bilinear_interpolant() {
        // A ramp rising by 1 per texel to the right and by 10 per texel up the image (texel
        // rows run down), 4 x 4: the gradient is (4, 40) per unit uv away from the wrap seam.
        let texels = (0..16).map(|i| Rgb::splat((i % 4) as f32 - 10.0 * (i / 4) as f32)).collect();
        let b = Bitmap::new(4, 4, texels);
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
        let bitmap = Arc::new(Bitmap::new(2, 2, texels));
        let expected = (1.0 + 0.212_671 + 0.715_160) / 4.0;
        let t = Texture::Bitmap(bitmap.clone());
        assert!((t.mean() - expected).abs() < 1e-6);
        // Cached: a second query (and one through another handle) gives the same value.
        assert_eq!(Texture::Bitmap(bitmap).mean(), t.mean());
        let other = Texture::Bitmap(Arc::new(Bitmap::new(1, 1, vec![Rgb::splat(0.25)])));
        assert!((other.mean() - 0.25).abs() < 1e-6);
    }
}
