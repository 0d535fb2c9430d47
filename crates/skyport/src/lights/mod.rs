//! Lights: the dome at infinity (uniform or image) and area lights on shapes.
//!
//! Next-event estimation picks one light uniformly (as Mitsuba 3 does), so the probability of
//! a light is `1 / count`.

pub mod area;
pub mod dome;

use glam::Vec3;

pub use area::AreaLight;
pub use dome::{Dome, DomeDirection, SampleRadiance};

use crate::geometry::Ray;
use crate::Rgb;

/// A light sample as seen from a shading point, before its shadow ray is traced.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Radiance arriving along `wi` if nothing blocks it, read with [`Lights::resolve`]
    /// once the shadow ray is free.
    pub radiance: SampleRadiance,
    /// Solid-angle pdf (the light's own; the caller includes the light's selection).
    pub pdf: f32,
    /// The shadow ray.
    pub shadow: Ray,
    /// How far the shadow ray must be free.
    pub t_max: f32,
}

/// One light, as chosen for next-event estimation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightRef {
    /// The dome.
    Dome,
    /// Area light by index.
    Area(u32),
}

/// All lights of a scene.
pub struct Lights {
    /// The environment, if the scene has one.
    pub dome: Option<Dome>,
    /// Area lights, indexed by the emitter ids stored on shapes.
    pub areas: Vec<AreaLight>,
}

impl Lights {
    /// Collects the lights.
    pub fn new(dome: Option<Dome>, areas: Vec<AreaLight>) -> Self {
        Self { dome, areas }
    }

    /// Number of lights.
    pub fn count(&self) -> usize {
        self.areas.len() + usize::from(self.dome.is_some())
    }

    /// Radiance arriving along a ray that escapes the scene in direction `d` (the dome's);
    /// `None` without a dome.
    #[inline]
    pub fn escaped(&self, d: Vec3) -> Option<Rgb> {
        self.dome.as_ref().map(|dome| dome.radiance(d))
    }

    /// The radiance of a light sample (see [`SampleRadiance`]).
    #[inline]
    pub fn resolve(&self, radiance: SampleRadiance) -> Rgb {
        match (radiance, &self.dome) {
            (SampleRadiance::Known(c), _) => c,
            (r, Some(dome)) => dome.resolve(r),
            (_, None) => Rgb::ZERO,
        }
    }

    /// Probability that [`Lights::choose`] picks any given light.
    pub fn selection_probability(&self) -> f32 {
        match self.count() {
            0 => 0.0,
            n => 1.0 / n as f32,
        }
    }

    /// Picks a light uniformly with `u` in [0, 1).
    pub fn choose(&self, u: f32) -> Option<LightRef> {
        let n = self.count();
        if n == 0 {
            return None;
        }
        let i = ((u * n as f32) as usize).min(n - 1);
        Some(match (&self.dome, i) {
            (Some(_), 0) => LightRef::Dome,
            (Some(_), i) => LightRef::Area(i as u32 - 1),
            (None, i) => LightRef::Area(i as u32),
        })
    }
}
