//! Lights: the dome at infinity (uniform or image) and area lights on shapes.
//!
//! Next-event estimation picks one light uniformly (as Mitsuba 3 does), so the probability of
//! a light is `1 / count`.

pub mod area;
pub mod dome;

pub use area::AreaLight;
pub use dome::Dome;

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
