//! Mitsuba 3's `blendbsdf`: a linear blend `(1 - w) f₀ + w f₁` of two nested materials, with
//! a constant or textured weight `w` (0 gives the first, 1 the second).
//!
//! Each nested material keeps its own sidedness: a one-sided nested BSDF is black from
//! behind, a dielectric sees its inside, and a `twosided` around the blend flips both (the
//! two-sided logic of [`Material`]).

use glam::{Vec2, Vec3};

use super::{is_positive_finite, BsdfModel, BsdfSample, Material, Texture};
use crate::Rgb;

/// Blend of two materials (Mitsuba 3's `blendbsdf`).
#[derive(Clone, Debug)]
pub struct Blend {
    /// Weight of `second` in [0, 1] (first channel; out-of-range values are clamped).
    pub weight: Texture,
    /// The material weighted by `1 - weight`.
    pub first: Box<Material>,
    /// The material weighted by `weight`.
    pub second: Box<Material>,
}

impl Blend {
    /// The clamped weight at `uv` (0 for non-finite values).
    #[inline]
    fn weight_at(&self, uv: Vec2) -> f32 {
        let w = self.weight.eval(uv).x;
        if w.is_finite() {
            w.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// True when either nested material has a non-delta component.
    pub(crate) fn has_smooth_component(&self) -> bool {
        self.first.has_smooth_component() || self.second.has_smooth_component()
    }

    /// True when either nested material transmits.
    pub(crate) fn has_transmission(&self) -> bool {
        self.first.has_transmission() || self.second.has_transmission()
    }
}

impl BsdfModel for Blend {
    /// `(1 - w) f₀ cos θi + w f₁ cos θi` (Mitsuba 3 `blendbsdf`).
    fn eval(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> Rgb {
        let w = self.weight_at(uv);
        self.first.eval(uv, wo, wi) * (1.0 - w) + self.second.eval(uv, wo, wi) * w
    }

    /// The mixture density `(1 - w) p₀ + w p₁` of the non-delta components.
    fn pdf(&self, uv: Vec2, wo: Vec3, wi: Vec3) -> f32 {
        let w = self.weight_at(uv);
        (1.0 - w) * self.first.pdf(uv, wo, wi) + w * self.second.pdf(uv, wo, wi)
    }

    /// Chooses the second material when `u_lobe < w`, the first otherwise (as Mitsuba 3),
    /// and samples it with the rescaled `u_lobe`. A delta sample keeps its weight, its
    /// probability times that of the choice; a non-delta one gets the mixture's pdf and
    /// `eval / pdf` (one-sample MIS over the two, Veach 1997, §9.2.4), so that `pdf()` and
    /// `eval()` agree with it.
    fn sample(&self, uv: Vec2, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        let w = self.weight_at(uv);
        let (chosen, p_choice, u_lobe) = if u_lobe < w {
            (&self.second, w, u_lobe / w)
        } else {
            (&self.first, 1.0 - w, (u_lobe - w) / (1.0 - w))
        };
        let s = chosen.sample(uv, wo, u_lobe.clamp(0.0, 1.0 - f32::EPSILON / 2.0), u)?;
        if s.delta {
            return Some(BsdfSample { pdf: s.pdf * p_choice, ..s });
        }
        let pdf = self.pdf(uv, wo, s.wi);
        if !is_positive_finite(pdf) {
            return None;
        }
        Some(BsdfSample { weight: self.eval(uv, wo, s.wi) / pdf, pdf, ..s })
    }
}
