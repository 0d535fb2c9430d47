//! The renderable scene (geometry, materials, lights, camera), built from a
//! [`SceneDescription`] (which the loaders of the `skyport-loaders` crate produce).

use glam::{Vec2, Vec3};
use portal_sampling::rng::hash_u64s;
use portal_sampling::{Portal, PortalSet};

use crate::camera::Camera;
use crate::geometry::mesh::NO_EMITTER;
use crate::geometry::{accel, Accel, AccelKind, Ray, Sphere, SurfaceInteraction, TriangleHit, TriangleSoup};
use crate::lights::{AreaLight, Dome, Lights};
use crate::materials::Material;
use crate::{Diagnostic, Rgb, SceneError};
use crate::description::{self, SceneDescription};

/// Separates the mask coins of spheres from those of triangles (which hash two words).
const SPHERE_MASK_TAG: u64 = 0x5fe7_e3a5_c0de_0001;

/// A uniform number in [0, 1) from a hash of `words` (24 bits: exact in f32).
#[inline]
fn mask_coin(words: &[u64]) -> f32 {
    (hash_u64s(words) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// Options that change how a description becomes a scene.
#[derive(Clone, Debug, Default)]
pub struct BuildOptions {
    /// Which acceleration structure to use.
    pub accel: AccelKind,
}

/// A scene ready to render.
pub struct Scene {
    /// The description it was built from (settings, film, camera, ...), without its meshes.
    pub settings: SceneSettings,
    /// The camera.
    pub camera: Camera,
    /// Materials.
    pub materials: Vec<Material>,
    /// All triangles.
    pub triangles: TriangleSoup,
    /// Analytic spheres (intersected by brute force: scenes have few).
    pub spheres: Vec<Sphere>,
    /// Lights.
    pub lights: Lights,
    /// The valid portals (invalid ones are reported in `warnings` and left out).
    pub portals: PortalSet,
    accel: Box<dyn Accel>,
    /// Warnings from loading and building.
    pub warnings: Vec<Diagnostic>,
}

/// The description's settings, kept after its meshes moved into the scene.
#[derive(Clone, Debug)]
pub struct SceneSettings {
    /// The scene file.
    pub source: std::path::PathBuf,
    /// Film.
    pub film: description::FilmDesc,
    /// Samples per pixel.
    pub spp: u32,
    /// Integrator settings.
    pub integrator: description::IntegratorDesc,
    /// Portals as written in the scene.
    pub portals: Vec<description::PortalDesc>,
    /// The scene's portal probability for the mixture strategy, if it sets one.
    pub portal_weight: Option<f32>,
    /// The sampler the scene names, if any.
    pub sampler: Option<crate::sampler::SamplerKind>,
}

impl Scene {
    /// Builds geometry, acceleration structure and light distributions from a description.
    pub fn build(desc: SceneDescription, options: &BuildOptions) -> Result<Scene, SceneError> {
        let SceneDescription { source, camera, film, spp, integrator, materials, meshes, spheres, dome, portals, portal_weight, sampler, mut warnings } =
            desc;
        if meshes.is_empty() && spheres.is_empty() && dome.is_none() {
            return Err(SceneError::new(&source, None, "the scene is empty: it has no shapes and no emitters"));
        }
        if film.width == 0 || film.height == 0 {
            return Err(SceneError::new(&source, None, format!("zero image resolution {}x{}", film.width, film.height)));
        }
        let camera = Camera::new(&camera, &film).map_err(|e| SceneError::new(&source, None, e.to_string()))?;
        let mut triangles = TriangleSoup::default();
        let mut areas: Vec<AreaLight> = Vec::new();
        for mesh in &meshes {
            if mesh.material as usize >= materials.len() {
                return Err(SceneError::new(&source, None, format!("mesh '{}' refers to a missing material", mesh.name)));
            }
            let emitter = match mesh.emission {
                Some(radiance) if radiance.max_element() > 0.0 => {
                    areas.push(AreaLight::triangles(radiance));
                    (areas.len() - 1) as u32
                }
                _ => NO_EMITTER,
            };
            let first = triangles.len();
            let skipped = triangles.push_mesh(mesh, emitter);
            if skipped.invalid > 0 {
                warnings.push(Diagnostic::new(
                    &source,
                    None,
                    format!(
                        "mesh '{}': skipped {} triangles with bad indices or with non-finite or out-of-range (beyond {:e}) vertices",
                        mesh.name,
                        skipped.invalid,
                        crate::geometry::mesh::MAX_COORDINATE
                    ),
                ));
            }
            if emitter != NO_EMITTER {
                areas[emitter as usize].set_triangles(&triangles, first..triangles.len());
            }
        }
        let mut scene_spheres = Vec::new();
        for s in &spheres {
            let emitter = match s.emission {
                Some(radiance) if radiance.max_element() > 0.0 => {
                    areas.push(AreaLight::sphere(radiance, scene_spheres.len() as u32));
                    (areas.len() - 1) as u32
                }
                _ => NO_EMITTER,
            };
            scene_spheres.push(Sphere { center: s.center, radius: s.radius, flip_normals: s.flip_normals, material: s.material, emitter });
        }
        for (i, a) in areas.iter_mut().enumerate() {
            a.finish(&scene_spheres).map_err(|e| SceneError::new(&source, None, format!("area light {i}: {e}")))?;
        }
        let dome = dome.map(|d| Dome::new(&d)).transpose()?;
        if dome.is_none() && areas.is_empty() {
            warnings.push(Diagnostic::new(&source, None, "the scene has no emitters: the image will be black"));
        }
        let masked: Vec<bool> = triangles.materials().map(|m| materials[m as usize].opacity.is_some()).collect();
        let accel = accel::try_build(options.accel, &triangles.positions, &masked).map_err(|e| SceneError::new(&source, None, e.to_string()))?;
        let mut valid_portals = Vec::new();
        for desc in &portals {
            match Portal::from_corners(desc.corners) {
                Ok(p) => valid_portals.push(p),
                Err(e) => warnings.push(Diagnostic { message: format!("{}: {e}; this portal is ignored", desc.origin.message), ..desc.origin.clone() }),
            }
        }
        if !valid_portals.is_empty() && dome.is_none() {
            warnings.push(Diagnostic::new(&source, None, "the scene has portals but no dome light: they have no effect"));
        }
        let mut scene = Scene {
            settings: SceneSettings { source, film, spp, integrator, portals, portal_weight, sampler },
            camera,
            materials,
            triangles,
            spheres: scene_spheres,
            lights: Lights::new(dome, areas),
            portals: PortalSet::new(valid_portals),
            accel,
            warnings,
        };
        scene.check_portals_face_visible_points();
        Ok(scene)
    }

    /// Warns about portals that no camera-visible surface point faces: most likely their
    /// normal points out of the room. Such a portal costs samples but cannot bias the image.
    fn check_portals_face_visible_points(&mut self) {
        if self.portals.is_empty() {
            return;
        }
        const GRID: u32 = 24;
        let film = &self.settings.film;
        let mut faced = vec![false; self.portals.len()];
        for j in 0..GRID {
            for i in 0..GRID {
                let pos = Vec2::new((i as f32 + 0.5) / GRID as f32 * film.width as f32, (j as f32 + 0.5) / GRID as f32 * film.height as f32);
                let ray = self.camera.generate_ray(pos);
                let Some(si) = self.intersect(&ray, f32::INFINITY, 0) else { continue };
                for (k, portal) in self.portals.portals().iter().enumerate() {
                    faced[k] |= portal.faces(si.p);
                }
            }
        }
        for (k, desc) in self.settings.portals.iter().enumerate().filter(|(k, _)| *k < faced.len()) {
            if !faced[k] {
                self.warnings.push(Diagnostic {
                    message: format!(
                        "{}: no surface the camera sees is on this portal's inner side; is its normal pointing out of the room? (it cannot make the image wrong, only noisier)",
                        desc.origin.message
                    ),
                    ..desc.origin.clone()
                });
            }
        }
    }

    /// The acceleration structure's name.
    pub fn accel_name(&self) -> &'static str {
        self.accel.name()
    }

    /// Time the acceleration structure took to build.
    pub fn accel_build_time(&self) -> std::time::Duration {
        self.accel.build_time()
    }

    /// The bounding box `(min, max)` of the triangles and spheres, `None` without any.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for tri in &self.triangles.positions {
            for v in tri {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        for s in &self.spheres {
            lo = lo.min(s.center - Vec3::splat(s.radius));
            hi = hi.max(s.center + Vec3::splat(s.radius));
        }
        lo.cmple(hi).all().then_some((lo, hi))
    }

    /// The closest surface along `ray` within `t_max`. Masked surfaces are crossed
    /// stochastically with probability 1 - opacity, decided by a hash of `mask_seed` (from the
    /// path's sampler) and the crossing (triangle, or sphere and which of its two crossings),
    /// so the expected image equals Mitsuba's `mask` (a null lobe taken with probability
    /// 1 - opacity).
    pub fn intersect(&self, ray: &Ray, t_max: f32, mask_seed: u64) -> Option<SurfaceInteraction> {
        let filter = |h: &TriangleHit| self.mask_accepts(h, mask_seed);
        let tri = self.accel.intersect(ray, t_max, &filter);
        let mut best_t = tri.map_or(t_max, |h| h.t);
        let mut best_sphere = None;
        for (i, s) in self.spheres.iter().enumerate() {
            if let Some(t) = self.sphere_hit(i, s, ray, best_t, mask_seed) {
                best_t = t;
                best_sphere = Some(i);
            }
        }
        if let Some(i) = best_sphere {
            let s = &self.spheres[i];
            let p = ray.at(best_t);
            let g = s.surface(p);
            return Some(SurfaceInteraction {
                t: best_t,
                p,
                ng: g.n,
                ns: g.n,
                uv: g.uv,
                dp_du: g.dp_du,
                dp_dv: g.dp_dv,
                material: s.material,
                emitter: s.emitter,
            });
        }
        tri.map(|h| self.triangle_interaction(&h))
    }

    /// True when something blocks `ray` before `t_max` (masked surfaces as in
    /// [`Scene::intersect`]).
    pub fn occluded(&self, ray: &Ray, t_max: f32, mask_seed: u64) -> bool {
        let filter = |h: &TriangleHit| self.mask_accepts(h, mask_seed);
        if self.accel.occluded(ray, t_max, &filter) {
            return true;
        }
        self.spheres.iter().enumerate().any(|(i, s)| self.sphere_hit(i, s, ray, t_max, mask_seed).is_some())
    }

    /// The first crossing of sphere `i` along `ray` before `t_max` that its mask accepts:
    /// each of the (at most two) crossings gets its own coin, as two triangles would.
    fn sphere_hit(&self, i: usize, s: &Sphere, ray: &Ray, t_max: f32, mask_seed: u64) -> Option<f32> {
        let material = &self.materials[s.material as usize];
        let mut t_min = 0.0;
        for crossing in 0..2u64 {
            let t = s.intersect(ray.o, ray.d, t_min, t_max)?;
            if material.opacity.is_none() {
                return Some(t);
            }
            let opacity = material.opacity(s.surface(ray.at(t)).uv);
            if opacity >= 1.0 || mask_coin(&[mask_seed, SPHERE_MASK_TAG, i as u64, crossing]) < opacity {
                return Some(t);
            }
            t_min = t;
        }
        None
    }

    /// Whether a hit on a masked surface counts: with probability equal to the opacity at
    /// the hit, decided by a hash of `mask_seed` and the triangle.
    pub fn mask_accepts(&self, h: &TriangleHit, mask_seed: u64) -> bool {
        let i = h.prim as usize;
        let uv = self.triangles.uv(i, h.b1, h.b2);
        let opacity = self.materials[self.triangles.material(i) as usize].opacity(uv);
        opacity >= 1.0 || mask_coin(&[mask_seed, h.prim as u64]) < opacity
    }

    fn triangle_interaction(&self, h: &TriangleHit) -> SurfaceInteraction {
        let i = h.prim as usize;
        let [p0, p1, p2] = self.triangles.positions[i];
        let b0 = 1.0 - h.b1 - h.b2;
        let p = p0 * b0 + p1 * h.b1 + p2 * h.b2;
        let face_normal = (p1 - p0).cross(p2 - p0).normalize_or_zero();
        let attributes = self.triangles.hit_attributes(i, h.b1, h.b2);
        let mut ng = face_normal;
        let ns = match attributes.normals {
            Some([n0, n1, n2]) => {
                let n = (n0 * b0 + n1 * h.b1 + n2 * h.b2).normalize_or_zero();
                if n == Vec3::ZERO {
                    ng
                } else {
                    // With vertex normals, they define the front side (pbrt-v4, section 6.5.3).
                    if n.dot(ng) < 0.0 {
                        ng = -ng;
                    }
                    n
                }
            }
            None => ng,
        };
        let (dp_du, dp_dv) = crate::geometry::mesh::partials([p0, p1, p2], attributes.uvs, face_normal);
        SurfaceInteraction {
            t: h.t,
            p,
            ng,
            ns,
            uv: attributes.uv,
            dp_du,
            dp_dv,
            material: attributes.material,
            emitter: attributes.emitter,
        }
    }

    /// Radiance leaving an area-light surface point towards `wo` (zero on the back side).
    pub fn emitted(&self, si: &SurfaceInteraction, wo: Vec3) -> Rgb {
        if si.emitter == NO_EMITTER || si.ng.dot(wo) <= 0.0 {
            return Rgb::ZERO;
        }
        self.lights.areas[si.emitter as usize].radiance
    }
}
