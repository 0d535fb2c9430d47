//! Shading-frame perturbations: Mitsuba 3's `normalmap` and `bumpmap` (`normalmap.cpp`,
//! `bumpmap.cpp` and their shared base): a map tilts the shading normal, and the material's
//! BSDF is evaluated in the tilted frame.
//!
//! Where it lives (the pbrt-v4 design, `Material::GetNormalMap`/`GetDisplacement` applied by
//! `SurfaceInteraction::GetBSDF`): a [`Perturbation`] is a property of the [`Material`]
//! (`Material::shading`), not a BSDF family. The integrator computes, once per path vertex,
//! the perturbed normal in the coordinates of the unperturbed shading frame
//! ([`Material::shading_point`], one texture lookup); eval, pdf and sample then compose the
//! frame change with the BSDF exactly as Mitsuba 3 composes its wrapper plugins, including
//! the order relative to `twosided` and the tests on which side directions lie.
//!
//! [`Material`]: super::Material
//! [`Material::shading_point`]: super::Material::shading_point

use glam::{Vec2, Vec3};
use portal_sampling::frame::Frame;

use super::Texture;

/// The map that perturbs the shading normal (a closed set: Mitsuba's two plugins).
#[derive(Clone, Debug)]
pub enum ShadingMap {
    /// `normalmap`: an RGB texture holding the tangent-space normal as `(n + 1) / 2`, in the
    /// frame (`dp_du` made orthogonal, `n × s`, the shading normal).
    NormalMap(Texture),
    /// `bumpmap`: a height field whose uv gradient (of its luminance), times `scale`, moves
    /// the surface along the shading normal.
    BumpMap {
        /// The height texture (luminance).
        height: Texture,
        /// Mitsuba's `scale` (default 1).
        scale: f32,
    },
}

/// A shading-frame perturbation of a material, with Mitsuba 3's options.
#[derive(Clone, Debug)]
pub struct Perturbation {
    /// The map.
    pub map: ShadingMap,
    /// Mitsuba's `flip_invalid_normals` (default true): a perturbed normal that faces away
    /// from the viewer is mirrored about the unperturbed normal (Schüssler et al. 2017,
    /// "Microfacet-based Normal Mapping for Robust Monte Carlo Path Tracing", section 3).
    pub flip_invalid_normals: bool,
    /// Mitsuba's `use_shadowing_function` (default true): the result is attenuated by the
    /// bump-terminator shadowing term of Estevez et al. 2019.
    pub shadowing: bool,
    /// The map sits inside the material's `twosided` wrapper (`twosided(normalmap(X))`): a
    /// back-side hit sees the map mirrored to the back. False for `normalmap(twosided(X))`,
    /// where the two-sided test runs in the perturbed frame.
    pub inside_two_sided: bool,
}

/// The differential geometry of a shading point, in the coordinates of its unperturbed
/// shading frame (whose normal is +z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalGeometry {
    /// ∂p/∂u.
    pub dp_du: Vec3,
    /// ∂p/∂v (our v, up the image).
    pub dp_dv: Vec3,
    /// The geometric normal.
    pub ng: Vec3,
}

impl LocalGeometry {
    /// A flat surface with the unit parameterisation of Mitsuba's parity tables (`dp_du` =
    /// x, Mitsuba's `dp_dv` = y, which is -y in our bottom-up v), normal +z.
    pub const FLAT: Self = Self { dp_du: Vec3::X, dp_dv: Vec3::NEG_Y, ng: Vec3::Z };

    /// The geometry of a hit, expressed in its shading frame `frame`.
    #[inline]
    pub fn new(frame: &Frame, dp_du: Vec3, dp_dv: Vec3, ng: Vec3) -> Self {
        Self { dp_du: frame.to_local(dp_du), dp_dv: frame.to_local(dp_dv), ng: frame.to_local(ng) }
    }
}

/// What a material needs of one shading point: its texture coordinates and, for a material
/// with a [`Perturbation`], the perturbed normal (unnormalised, in the coordinates of the
/// unperturbed shading frame). Computed once per path vertex by
/// [`super::Material::shading_point`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingPoint {
    /// Texture coordinates.
    pub uv: Vec2,
    /// The perturbed normal before Mitsuba's flip and normalisation; `None` without a map.
    pub(crate) normal: Option<Vec3>,
}

impl ShadingPoint {
    /// A point of a material without a perturbation (or where it is to be ignored).
    #[inline]
    pub fn unperturbed(uv: Vec2) -> Self {
        Self { uv, normal: None }
    }
}

impl Perturbation {
    /// The perturbed normal at `uv` (unnormalised, local coordinates of the unperturbed
    /// frame; Mitsuba's `perturbation()`).
    pub(crate) fn normal(&self, uv: Vec2, g: &LocalGeometry) -> Vec3 {
        match &self.map {
            // n = 2 c - 1 (Mitsuba's `normalmap`).
            ShadingMap::NormalMap(t) => t.eval(uv) * 2.0 - Vec3::ONE,
            ShadingMap::BumpMap { height, scale } => {
                // Displace along the shading normal by h(u, v): the tangents gain the height's
                // gradient as their normal part (Blinn 1978, "Simulation of Wrinkled
                // Surfaces"; Mitsuba's `bumpmap` replaces the normal part rather than adding).
                let grad = height.gradient(uv) * *scale;
                let dp_du = g.dp_du + Vec3::Z * (grad.x - g.dp_du.z);
                let dp_dv = g.dp_dv + Vec3::Z * (grad.y - g.dp_dv.z);
                let n = dp_du.cross(dp_dv);
                // On the side of the geometric normal (whatever the uv orientation).
                if g.ng.dot(n) < 0.0 {
                    -n
                } else {
                    n
                }
            }
        }
    }

    /// The perturbed frame, in the coordinates of the unperturbed one, seen from the viewer
    /// direction `wo` (Mitsuba's `PerturbedBSDF::frames`).
    pub(crate) fn frame(&self, normal: Vec3, wo: Vec3) -> Frame {
        let mut n = normal;
        if self.flip_invalid_normals && wo.z * wo.dot(n) <= 0.0 {
            n = Vec3::new(-n.x, -n.y, n.z);
        }
        let len2 = n.length_squared();
        n = if len2 > 0.0 && len2.is_finite() { n / len2.sqrt() } else { Vec3::Z };
        // s: the unperturbed tangent (x) made orthogonal to n (Gram–Schmidt).
        let s = Vec3::X - n * n.x;
        let s2 = s.length_squared();
        let s = if s2 > 0.0 && s2.is_finite() { s / s2.sqrt() } else { Vec3::Y };
        Frame { s, t: n.cross(s), n }
    }

    /// The factor applied to the value and the sample weight for the light direction `wi`
    /// (unperturbed frame) under the perturbed normal `n` (unit): 1 without shadowing, else
    /// Estevez et al. 2019 ("A Microfacet-Based Shadowing Function to Solve the Bump
    /// Terminator Problem", Ray Tracing Gems ch. 12, eq. 4: a GGX G1 with
    /// α² = min(tan²θ_n / 8, 1)).
    #[inline]
    pub(crate) fn shadowing(&self, n: Vec3, wi: Vec3) -> f32 {
        if !self.shadowing {
            return 1.0;
        }
        let tan2 = |v: Vec3| (1.0 - v.z * v.z).max(0.0) / (v.z * v.z);
        let alpha2 = (0.125 * tan2(n)).min(1.0);
        let g = 2.0 / (1.0 + (1.0 + alpha2 * tan2(wi)).sqrt());
        if g.is_finite() {
            g
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::materials::Bitmap;
    use crate::Rgb;

    fn perturbation(map: ShadingMap) -> Perturbation {
        Perturbation { map, flip_invalid_normals: true, shadowing: true, inside_two_sided: false }
    }

    #[test]
    fn a_flat_normal_map_leaves_the_frame_as_it_is() {
        let p = perturbation(ShadingMap::NormalMap(Texture::Constant(Rgb::new(0.5, 0.5, 1.0))));
        let n = p.normal(Vec2::new(0.2, 0.9), &LocalGeometry::FLAT);
        let f = p.frame(n, Vec3::new(0.3, 0.1, 0.9).normalize());
        assert_eq!((f.s, f.t, f.n), (Vec3::X, Vec3::Y, Vec3::Z));
        assert_eq!(p.shadowing(f.n, Vec3::new(0.9, 0.0, 0.1).normalize()), 1.0);
    }

    #[test]
    fn a_normal_facing_away_from_the_viewer_is_mirrored() {
        let p = perturbation(ShadingMap::NormalMap(Texture::Constant(Rgb::new(0.9, 0.3, 0.8))));
        let n = p.normal(Vec2::ZERO, &LocalGeometry::FLAT);
        let tilt = (n / n.length()).x;
        // Seen from +x the normal tilts towards the viewer; from far -x it would face away.
        assert!((p.frame(n, Vec3::new(0.8, 0.0, 0.6)).n.x - tilt).abs() < 1e-6);
        assert!((p.frame(n, Vec3::new(-0.99, 0.0, 0.141).normalize()).n.x + tilt).abs() < 1e-6);
        let keep = Perturbation { flip_invalid_normals: false, ..p };
        assert!((keep.frame(n, Vec3::new(-0.99, 0.0, 0.141).normalize()).n.x - tilt).abs() < 1e-6);
    }

    #[test]
    fn a_height_ramp_tilts_the_normal_against_its_gradient() {
        // h = 2u (texels 0, 0.5, 1, 1.5 across a 4 x 1 image), bump scale 0.5: dh/du = 0.5 *
        // 2 = 1 on the flat unit parameterisation, so n ∝ (-1, 0, 1).
        let texels = (0..4).map(|i| Rgb::splat(0.5 * i as f32)).collect();
        let height = Texture::Bitmap(Arc::new(Bitmap::new(4, 1, texels)));
        let p = perturbation(ShadingMap::BumpMap { height, scale: 0.5 });
        let n = p.normal(Vec2::new(0.4, 0.5), &LocalGeometry::FLAT).normalize();
        assert!((n - Vec3::new(-1.0, 0.0, 1.0).normalize()).length() < 1e-5, "{n}");
        // The same with the uv orientation mirrored (v down): the side follows ng.
        let g = LocalGeometry { dp_dv: Vec3::Y, ..LocalGeometry::FLAT };
        assert!((p.normal(Vec2::new(0.4, 0.5), &g).normalize() - n).length() < 1e-5);
        // A constant height changes nothing.
        let flat = perturbation(ShadingMap::BumpMap { height: Texture::Constant(Rgb::splat(0.7)), scale: 3.0 });
        assert_eq!(flat.normal(Vec2::new(0.4, 0.5), &LocalGeometry::FLAT).normalize(), Vec3::Z);
    }

    #[test]
    fn shadowing_term_as_estevez() {
        let p = perturbation(ShadingMap::NormalMap(Texture::Constant(Rgb::ONE)));
        // n at 45°: α² = 1/8; light at 60°: tan² = 3; G = 2 / (1 + sqrt(1 + 3/8)).
        let n = Vec3::new(1.0, 0.0, 1.0).normalize();
        let wi = Vec3::new(0.0, 3f32.sqrt() / 2.0, 0.5);
        let expected = 2.0 / (1.0 + (1.0f32 + 0.375).sqrt());
        assert!((p.shadowing(n, wi) - expected).abs() < 1e-6);
        assert_eq!(Perturbation { shadowing: false, ..p }.shadowing(n, wi), 1.0);
    }
}
