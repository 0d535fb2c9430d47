//! box-room, built in code so that the tests of the main claims run on a fresh clone: the
//! closed 4 x 3 x 4 m room of `../shared/scenes/box-room` (x [0, 4], y [0, 3], z [0, 4], Y up,
//! metres) with its two openings, a window in x = 4 (y [0.9, 2.1], z [1, 3]) and a skylight in
//! y = 3 (x [1, 2], z [1.5, 2.5]), their portals, the same camera, materials and dome. Its
//! SOURCE.md gives exact values for tests (floor irradiance under a uniform dome).

use glam::Vec3;
use skyport::demo::look_at;
use skyport::diagnostics::Diagnostic;
use skyport::materials::Material;
use skyport::description::*;
use skyport::Rgb;

/// The window's corners, counter-clockwise seen from inside (normal -X, into the room).
pub const WINDOW: [Vec3; 4] = [Vec3::new(4.0, 0.9, 1.0), Vec3::new(4.0, 0.9, 3.0), Vec3::new(4.0, 2.1, 3.0), Vec3::new(4.0, 2.1, 1.0)];
/// The skylight's corners, counter-clockwise seen from inside (normal -Y, into the room).
pub const SKYLIGHT: [Vec3; 4] = [Vec3::new(1.0, 3.0, 1.5), Vec3::new(2.0, 3.0, 1.5), Vec3::new(2.0, 3.0, 2.5), Vec3::new(1.0, 3.0, 2.5)];

/// Floor points with their exact irradiance over radiance, E / L, of a uniform dome through
/// both openings (direct light only; box-room/SOURCE.md).
pub const FLOOR_IRRADIANCE: [(Vec3, f64); 2] = [(Vec3::new(1.5, 0.0, 2.0), 0.218254), (Vec3::new(2.0, 0.0, 2.0), 0.262926)];

/// Reflectance of the floor (walls and ceiling: 0.8).
pub const FLOOR_ALBEDO: f32 = 0.5;

/// The room's quads, counter-clockwise seen from inside, with their material (0 floor,
/// 1 walls and ceiling).
fn quads() -> Vec<(&'static str, [[f32; 3]; 4], u32)> {
    vec![
        ("floor", [[0.0, 0.0, 0.0], [0.0, 0.0, 4.0], [4.0, 0.0, 4.0], [4.0, 0.0, 0.0]], 0),
        ("ceiling_x0", [[0.0, 3.0, 0.0], [1.0, 3.0, 0.0], [1.0, 3.0, 4.0], [0.0, 3.0, 4.0]], 1),
        ("ceiling_x2", [[2.0, 3.0, 0.0], [4.0, 3.0, 0.0], [4.0, 3.0, 4.0], [2.0, 3.0, 4.0]], 1),
        ("ceiling_z0", [[1.0, 3.0, 0.0], [2.0, 3.0, 0.0], [2.0, 3.0, 1.5], [1.0, 3.0, 1.5]], 1),
        ("ceiling_z2", [[1.0, 3.0, 2.5], [2.0, 3.0, 2.5], [2.0, 3.0, 4.0], [1.0, 3.0, 4.0]], 1),
        ("wall_x0", [[0.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 3.0, 4.0], [0.0, 0.0, 4.0]], 1),
        ("wall_x4_below", [[4.0, 0.0, 0.0], [4.0, 0.0, 4.0], [4.0, 0.9, 4.0], [4.0, 0.9, 0.0]], 1),
        ("wall_x4_above", [[4.0, 2.1, 0.0], [4.0, 2.1, 4.0], [4.0, 3.0, 4.0], [4.0, 3.0, 0.0]], 1),
        ("wall_x4_z0", [[4.0, 0.9, 0.0], [4.0, 0.9, 1.0], [4.0, 2.1, 1.0], [4.0, 2.1, 0.0]], 1),
        ("wall_x4_z4", [[4.0, 0.9, 3.0], [4.0, 0.9, 4.0], [4.0, 2.1, 4.0], [4.0, 2.1, 3.0]], 1),
        ("wall_z0", [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [4.0, 3.0, 0.0], [0.0, 3.0, 0.0]], 1),
        ("wall_z4", [[0.0, 0.0, 4.0], [0.0, 3.0, 4.0], [4.0, 3.0, 4.0], [4.0, 0.0, 4.0]], 1),
    ]
}

/// box-room at `width` x `height` with both portals, under a uniform dome of radiance 1;
/// `max_depth` 8 as its scene.xml.
pub fn box_room(width: u32, height: u32) -> SceneDescription {
    let meshes = quads()
        .into_iter()
        .map(|(name, corners, material)| MeshDesc {
            name: name.into(),
            positions: corners.iter().map(|&c| Vec3::from(c)).collect(),
            indices: vec![[0, 1, 2], [0, 2, 3]],
            material,
            ..Default::default()
        })
        .collect();
    let source = std::path::PathBuf::from("<box-room>");
    let portal = |corners, name: &str| PortalDesc { corners, origin: Diagnostic::new(&source, None, format!("portal '{name}'")) };
    SceneDescription {
        source: source.clone(),
        camera: CameraDesc { to_world: look_at(Vec3::new(0.6, 1.4, 0.6), Vec3::new(3.2, 1.0, 3.0), Vec3::Y), fov_degrees: 70.0, fov_axis: FovAxis::Y },
        film: FilmDesc { width, height, crop: None, filter: FilterDesc::Box },
        spp: 64,
        integrator: IntegratorDesc { max_depth: 8, ..Default::default() },
        materials: vec![Material::diffuse(Rgb::splat(FLOOR_ALBEDO)), Material::diffuse(Rgb::splat(0.8))],
        meshes,
        spheres: Vec::new(),
        dome: Some(DomeDesc::Constant { radiance: Rgb::ONE }),
        portals: vec![portal(WINDOW, "window"), portal(SKYLIGHT, "skylight")],
        portal_weight: None,
        sampler: None,
        warnings: Vec::new(),
    }
}
