//! The built-in demo scene: a closed room lit only through a skylight by a uniform dome.
//! It needs no files, so `skyport render --demo` works on a fresh checkout.

use std::path::PathBuf;

use glam::{Mat4, Vec3};

use crate::materials::Material;
use crate::description::*;
use crate::{Diagnostic, Rgb};

/// Room interior: x [0, 5], y [0, 3], z [0, 5]; the skylight spans x [1.5, 3], z [2, 3.5].
const ROOM: Vec3 = Vec3::new(5.0, 3.0, 5.0);
const SKYLIGHT_MIN: (f32, f32) = (1.5, 2.0);
const SKYLIGHT_MAX: (f32, f32) = (3.0, 3.5);

/// A planar quad as a two-triangle mesh (front side: counter-clockwise corners).
fn quad(name: &str, corners: [Vec3; 4], material: u32) -> MeshDesc {
    MeshDesc {
        name: name.into(),
        positions: corners.to_vec(),
        normals: None,
        uvs: None,
        indices: vec![[0, 1, 2], [0, 2, 3]],
        material,
        emission: None,
    }
}

/// An axis-aligned box with outward faces.
fn block(name: &str, min: Vec3, max: Vec3, material: u32) -> MeshDesc {
    let c = |x: bool, y: bool, z: bool| Vec3::new(if x { max.x } else { min.x }, if y { max.y } else { min.y }, if z { max.z } else { min.z });
    let positions = vec![
        c(false, false, false),
        c(true, false, false),
        c(true, true, false),
        c(false, true, false),
        c(false, false, true),
        c(true, false, true),
        c(true, true, true),
        c(false, true, true),
    ];
    let indices = vec![
        [0, 3, 2], [0, 2, 1], // -z
        [4, 5, 6], [4, 6, 7], // +z
        [0, 4, 7], [0, 7, 3], // -x
        [1, 2, 6], [1, 6, 5], // +x
        [0, 1, 5], [0, 5, 4], // -y
        [3, 7, 6], [3, 6, 2], // +y
    ];
    MeshDesc { name: name.into(), positions, normals: None, uvs: None, indices, material, emission: None }
}

/// The demo scene at the given resolution: a room whose only opening is a skylight, a uniform
/// dome of radiance 1, a portal over the skylight.
pub fn demo_scene(width: u32, height: u32) -> SceneDescription {
    let materials = vec![
        Material::diffuse(Rgb::splat(0.8)),            // 0 white walls and ceiling
        Material::diffuse(Rgb::new(0.55, 0.5, 0.45)), // 1 floor
        Material::diffuse(Rgb::new(0.7, 0.15, 0.12)), // 2 red wall
        Material::diffuse(Rgb::new(0.15, 0.45, 0.2)), // 3 green wall
        Material::diffuse(Rgb::new(0.6, 0.6, 0.7)),   // 4 objects
    ];
    let (w, h, d) = (ROOM.x, ROOM.y, ROOM.z);
    let (sx0, sz0) = SKYLIGHT_MIN;
    let (sx1, sz1) = SKYLIGHT_MAX;
    let v = Vec3::new;
    let mut meshes = vec![
        quad("floor", [v(0.0, 0.0, 0.0), v(0.0, 0.0, d), v(w, 0.0, d), v(w, 0.0, 0.0)], 1),
        quad("wall_x0", [v(0.0, 0.0, 0.0), v(0.0, h, 0.0), v(0.0, h, d), v(0.0, 0.0, d)], 2),
        quad("wall_x1", [v(w, 0.0, 0.0), v(w, 0.0, d), v(w, h, d), v(w, h, 0.0)], 3),
        quad("wall_z0", [v(0.0, 0.0, 0.0), v(w, 0.0, 0.0), v(w, h, 0.0), v(0.0, h, 0.0)], 0),
        quad("wall_z1", [v(0.0, 0.0, d), v(0.0, h, d), v(w, h, d), v(w, 0.0, d)], 0),
    ];
    // Ceiling: four quads around the skylight hole.
    let ceiling = [
        (0.0, 0.0, w, sz0),
        (0.0, sz1, w, d),
        (0.0, sz0, sx0, sz1),
        (sx1, sz0, w, sz1),
    ];
    for (i, &(x0, z0, x1, z1)) in ceiling.iter().enumerate() {
        meshes.push(quad(&format!("ceiling_{i}"), [v(x0, h, z0), v(x1, h, z0), v(x1, h, z1), v(x0, h, z1)], 0));
    }
    meshes.push(block("tall_block", v(3.2, 0.0, 1.0), v(4.2, 1.8, 2.0), 4));
    meshes.push(block("low_block", v(1.0, 0.0, 3.3), v(2.0, 0.6, 4.3), 4));
    let spheres = vec![SphereDesc { center: v(2.6, 0.5, 2.6), radius: 0.5, flip_normals: false, material: 4, emission: None }];
    let eye = v(0.3, 1.6, 0.3);
    let target = v(3.0, 0.9, 3.6);
    let source = PathBuf::from("<built-in demo>");
    SceneDescription {
        source: source.clone(),
        camera: CameraDesc { to_world: look_at(eye, target, Vec3::Y), fov_degrees: 75.0, fov_axis: FovAxis::X },
        film: FilmDesc { width, height, crop: None, filter: FilterDesc::Box },
        spp: 64,
        integrator: IntegratorDesc { max_depth: 8, ..Default::default() },
        materials,
        meshes,
        spheres,
        dome: Some(DomeDesc::Constant { radiance: Rgb::ONE }),
        portals: vec![PortalDesc {
            corners: [v(sx0, h, sz0), v(sx1, h, sz0), v(sx1, h, sz1), v(sx0, h, sz1)],
            origin: Diagnostic::new(&source, None, "skylight portal"),
        }],
        portal_weight: None,
        sampler: None,
        warnings: Vec::new(),
    }
}

/// Mitsuba's `lookat` camera-to-world matrix: columns left, up, forward, origin.
pub fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let dir = (target - origin).normalize();
    let left = up.cross(dir).normalize();
    let new_up = dir.cross(left);
    Mat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0))
}

