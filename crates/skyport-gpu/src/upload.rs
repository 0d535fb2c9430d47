//! A scene copied to the GPU, in the layouts the shaders read (src/shaders/scene.wgsl).

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3A};
use obvhs::cwbvh::CwBvh;
use obvhs::triangle::Triangle as BvhTriangle;
use obvhs::BvhBuildParams;
use skyport::integrator::{portal_radiance_weights, DomeSampling, PortalPick, TechniqueKind};
use skyport::lights::Dome;
use skyport::materials::{Bitmap, BitmapStorage, Bsdf, Material, MicrofacetKind, Texture};
use skyport::render::RenderSettings;
use skyport::scene::Scene;
use wgpu::util::DeviceExt;

use crate::device::Gpu;
use crate::GpuError;

/// The scene's part of the shaders' uniform `Globals` (the render's settings fill the rest).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct Globals {
    pub camera_to_world: [f32; 16],
    pub camera: [f32; 4],
    pub region: [u32; 4],
    pub seed: [u32; 4],
    pub path: [u32; 4],
    pub filter_params: [f32; 4],
    pub dome: [u32; 4],
    pub dome_radiance: [f32; 4],
    pub env_to_world: [f32; 16],
    pub env_to_local: [f32; 16],
    pub env_size: [u32; 4],
    pub weights: [f32; 4],
    pub shapes: [u32; 4],
    pub tile: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct GpuMaterial {
    albedo: [f32; 4],
    opacity_texture: u32,
    opacity: f32,
    flags: u32,
    kind: u32,
    eta: [f32; 4],
    k: [f32; 4],
    texture2: [f32; 4],
    plastic: [f32; 4],
    distribution: u32,
    pad: [u32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct TextureInfo {
    offset: u32,
    width: u32,
    height: u32,
    kind: u32,
    table: u32,
    pad: [u32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct GpuPortal {
    corner: [f32; 4],
    axis_u: [f32; 4],
    axis_v: [f32; 4],
    normal: [f32; 4],
}

const NO_TEXTURE: u32 = u32::MAX;
const TWO_SIDED: u32 = 1;
const MASKED: u32 = 1 << 31;

/// A scene on the GPU: its geometry, materials, dome and portals in storage buffers (bindings
/// 1 to 11 of the kernels), and the uniform values they imply.
pub struct GpuScene {
    pub(crate) buffers: Vec<wgpu::Buffer>,
    pub(crate) globals: Globals,
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// Bytes uploaded.
    pub bytes: u64,
    /// Triangles in the BVH.
    pub triangles: usize,
}

/// The name of a BSDF family, as the scene file's plugin.
fn bsdf_name(bsdf: &Bsdf) -> &'static str {
    match bsdf {
        Bsdf::Diffuse(_) => "diffuse",
        Bsdf::Conductor(_) => "conductor",
        Bsdf::Dielectric(_) => "dielectric",
        Bsdf::ThinDielectric(_) => "thindielectric",
        Bsdf::Plastic(_) => "plastic",
        Bsdf::Blend(_) => "blendbsdf",
        Bsdf::Principled(_) => "principled",
        Bsdf::PrincipledThin(_) => "principledthin",
    }
}

/// What the backend refuses: anything but diffuse (plain, textured, alpha-masked) triangle
/// meshes lit by a constant or image dome, sampled by the dome's own sampling and portals by
/// area or solid angle, without path guiding.
pub(crate) fn check_supported(scene: &Scene, sampling: &DomeSampling) -> Result<(), GpuError> {
    let refuse = |what: String| Err(GpuError::Unsupported(what));
    if !scene.lights.areas.is_empty() {
        return refuse("area lights (emitting shapes)".into());
    }
    // A leaf model, or (at the top only) a blend of two leaves.
    let check = |i: usize, m: &Material, nested: bool| -> Result<(), GpuError> {
        match &m.bsdf {
            Bsdf::Diffuse(_) | Bsdf::Conductor(_) | Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) | Bsdf::Plastic(_) => {}
            Bsdf::Blend(_) if !nested => {}
            Bsdf::Blend(_) => return refuse(format!("a blendbsdf inside a blendbsdf (material {i})")),
            _ => {
                return refuse(format!(
                    "the '{}' material (material {i}; supported: diffuse, conductor, roughconductor, dielectric, roughdielectric, thindielectric, plastic, roughplastic, blendbsdf)",
                    bsdf_name(&m.bsdf)
                ))
            }
        }
        if m.shading.is_some() {
            return refuse(format!("normal and bump maps (material {i})"));
        }
        if nested && m.opacity.is_some() {
            return refuse(format!("a mask inside a blendbsdf (material {i})"));
        }
        Ok(())
    };
    for (i, m) in scene.materials.iter().enumerate() {
        check(i, m, false)?;
        if let Bsdf::Blend(b) = &m.bsdf {
            check(i, &b.first, true)?;
            check(i, &b.second, true)?;
        }
    }
    for (kind, _) in sampling.weights().members() {
        if !matches!(kind, TechniqueKind::Dome | TechniqueKind::PortalArea | TechniqueKind::PortalSolidAngle) {
            return refuse(format!("the {} dome sampling technique (supported: dome, portal-area, portal-solid-angle)", kind.name()));
        }
    }
    Ok(())
}

/// What the backend refuses of the render settings: path guiding.
pub(crate) fn check_supported_settings(settings: &RenderSettings) -> Result<(), GpuError> {
    if settings.integrator.guide.is_some() {
        return Err(GpuError::Unsupported("path guiding (--guiding on)".into()));
    }
    Ok(())
}

/// The BVH's depth in levels of nodes (the traversal stack needs one entry per level).
fn bvh_depth(bvh: &CwBvh) -> u32 {
    if bvh.nodes.is_empty() {
        return 0;
    }
    let mut deepest = 0;
    let mut stack = vec![(0u32, 1u32)];
    while let Some((index, depth)) = stack.pop() {
        deepest = deepest.max(depth);
        let node = &bvh.nodes[index as usize];
        for child in 0..8 {
            if !node.is_child_empty(child) && !node.is_leaf(child) {
                stack.push((node.child_node_index(child), depth + 1));
            }
        }
    }
    deepest
}

/// Texels and tables of the scene's bitmaps as the shaders read them: one array of words
/// (tables, 8-bit texels, float texels as f32 bits) and a header per texture.
#[derive(Default)]
struct TextureSet {
    infos: Vec<TextureInfo>,
    words: Vec<u32>,
    by_bitmap: HashMap<*const Bitmap, u32>,
    by_table: HashMap<*const [f32; 256], u32>,
}

impl TextureSet {
    fn table(&mut self, table: &'static [f32; 256]) -> u32 {
        *self.by_table.entry(table as *const _).or_insert_with(|| {
            let first = self.words.len() as u32;
            self.words.extend(table.iter().map(|v| v.to_bits()));
            first
        })
    }

    /// Appends `values` (a material's table), returning the word offset of the first.
    fn table_of(&mut self, values: &[f32]) -> u32 {
        let first = self.words.len() as u32;
        self.words.extend(values.iter().map(|v| v.to_bits()));
        first
    }

    fn add(&mut self, texture: &Texture) -> u32 {
        let Texture::Bitmap(bitmap) = texture else { return NO_TEXTURE };
        if let Some(&i) = self.by_bitmap.get(&Arc::as_ptr(bitmap)) {
            return i;
        }
        let mut info = TextureInfo { offset: 0, width: bitmap.width(), height: bitmap.height(), kind: 0, table: 0, pad: [0; 3] };
        match bitmap.storage() {
            BitmapStorage::Rgb8(t, table) => {
                info.table = self.table(table);
                info.offset = self.words.len() as u32;
                self.words.extend(t.iter().map(|&[r, g, b, _]| u32::from_le_bytes([r, g, b, 0])));
            }
            BitmapStorage::Grey8(t, table) => {
                info.table = self.table(table);
                info.offset = self.words.len() as u32;
                self.words.extend(t.iter().map(|&c| u32::from_le_bytes([c, c, c, 0])));
            }
            BitmapStorage::Rgb(t) => {
                info.kind = 1;
                info.offset = self.words.len() as u32;
                self.words.extend(t.iter().flat_map(|c| [c.x.to_bits(), c.y.to_bits(), c.z.to_bits(), 0]));
            }
            BitmapStorage::Grey(t) => {
                info.kind = 1;
                info.offset = self.words.len() as u32;
                self.words.extend(t.iter().flat_map(|&c| [c.to_bits(), c.to_bits(), c.to_bits(), 0]));
            }
        }
        let i = self.infos.len() as u32;
        self.infos.push(info);
        self.by_bitmap.insert(Arc::as_ptr(bitmap), i);
        i
    }
}

/// The scene's materials in the shaders' layout, a blend's two nested materials after all of
/// them.
fn materials(list: &[Material], textures: &mut TextureSet) -> Vec<GpuMaterial> {
    let mut out: Vec<GpuMaterial> = list.iter().map(|m| material(m, textures)).collect();
    for (i, m) in list.iter().enumerate() {
        if let Bsdf::Blend(b) = &m.bsdf {
            let first = out.len() as u32;
            out.push(material(&b.first, textures));
            out.push(material(&b.second, textures));
            let (weight, texture) = match &b.weight {
                Texture::Constant(c) => (c.x, NO_TEXTURE),
                t => (0.0, textures.add(t)),
            };
            out[i].plastic = [weight, f32::from_bits(texture), f32::from_bits(first), f32::from_bits(first + 1)];
        }
    }
    out
}

fn material(m: &Material, textures: &mut TextureSet) -> GpuMaterial {
    let rough = |d: Option<skyport::materials::Microfacet>| match d {
        None => ((0.0, 0.0), 0),
        Some(md) => ((md.alpha_u, md.alpha_v), if md.kind == MicrofacetKind::Ggx { 1 } else { 2 }),
    };
    let (kind, reflectance, transmittance, eta, k, distribution) = match &m.bsdf {
        Bsdf::Diffuse(d) => (0, &d.reflectance, None, [0.0; 4], [0.0; 4], 0),
        Bsdf::Conductor(c) => {
            let (alpha, distribution) = rough(c.distribution);
            (1, &c.specular_reflectance, None, [c.eta.x, c.eta.y, c.eta.z, alpha.0], [c.k.x, c.k.y, c.k.z, alpha.1], distribution)
        }
        Bsdf::Dielectric(d) => {
            let (alpha, distribution) = rough(d.distribution);
            (2, &d.specular_reflectance, Some(&d.specular_transmittance), [d.eta, 0.0, 0.0, alpha.0], [0.0, 0.0, 0.0, alpha.1], distribution)
        }
        Bsdf::ThinDielectric(d) => (3, &d.specular_reflectance, Some(&d.specular_transmittance), [d.eta, 0.0, 0.0, 0.0], [0.0; 4], 0),
        Bsdf::Plastic(p) => {
            let (alpha, distribution) = rough(p.distribution().copied());
            (4, &p.diffuse_reflectance, Some(&p.specular_reflectance), [p.eta(), 0.0, 0.0, alpha.0], [0.0, 0.0, 0.0, alpha.1], distribution)
        }
        // The weight and the nested materials are filled in by `materials`.
        Bsdf::Blend(b) => (5, &b.weight, None, [0.0; 4], [0.0; 4], 0),
        _ => unreachable!("checked by check_supported"),
    };
    let plastic = match &m.bsdf {
        Bsdf::Plastic(p) => {
            let table = match p.transmittance_table() {
                Some(t) => textures.table_of(t),
                None => NO_TEXTURE,
            };
            [p.internal_reflectance(), p.specular_sampling_weight(), f32::from_bits(table), if p.nonlinear { 1.0 } else { 0.0 }]
        }
        _ => [0.0, 0.0, f32::from_bits(NO_TEXTURE), 0.0],
    };
    let texture2 = match transmittance {
        None => [0.0, 0.0, 0.0, f32::from_bits(NO_TEXTURE)],
        Some(Texture::Constant(c)) => [c.x, c.y, c.z, f32::from_bits(NO_TEXTURE)],
        Some(t) => [0.0, 0.0, 0.0, f32::from_bits(textures.add(t))],
    };
    let (albedo, albedo_texture) = match reflectance {
        Texture::Constant(c) => ([c.x, c.y, c.z], NO_TEXTURE),
        t => ([0.0; 3], textures.add(t)),
    };
    let (opacity, opacity_texture) = match &m.opacity {
        None => (1.0, NO_TEXTURE),
        Some(Texture::Constant(c)) => (c.x.clamp(0.0, 1.0), NO_TEXTURE),
        Some(t) => (1.0, textures.add(t)),
    };
    GpuMaterial {
        albedo: [albedo[0], albedo[1], albedo[2], f32::from_bits(albedo_texture)],
        opacity_texture,
        opacity,
        flags: if m.two_sided { TWO_SIDED } else { 0 },
        kind,
        eta,
        k,
        texture2,
        plastic,
        distribution,
        pad: [0; 3],
    }
}

/// The marginal CDF (rows + 1 entries) and then each row's CDF (columns + 1 entries) of the
/// env map's sampling distribution, accumulated in f64 from its cell probabilities.
fn env_cdfs(dist: &portal_sampling::Distribution2D) -> Vec<f32> {
    let cdf = |pmf: &mut dyn Iterator<Item = f64>, n: usize, out: &mut Vec<f32>| {
        let values: Vec<f64> = pmf.take(n).collect();
        let total: f64 = values.iter().sum();
        out.push(0.0);
        let mut running = 0.0;
        for (i, v) in values.iter().enumerate() {
            running += if total > 0.0 { v / total } else { 1.0 / n as f64 };
            out.push(if i + 1 == n { 1.0 } else { running.min(1.0) as f32 });
        }
    };
    let (w, h) = (dist.width(), dist.height());
    let mut out = Vec::with_capacity((h + 1) + h * (w + 1));
    let marginal = dist.marginal();
    cdf(&mut (0..h).map(|i| f64::from(marginal.pmf(i))), h, &mut out);
    for y in 0..h {
        let row = dist.row(y).expect("row of the distribution");
        cdf(&mut (0..w).map(|i| f64::from(row.pmf(i))), w, &mut out);
    }
    out
}

impl GpuScene {
    /// Width and height of the image it renders (the film's crop window).
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Uploads `scene` for rendering with the dome sampling `sampling` (that of the render
    /// settings the scene is then rendered with).
    pub fn new(gpu: &Gpu, scene: &Scene, sampling: &DomeSampling) -> Result<Self, GpuError> {
        check_supported(scene, sampling)?;
        let soup = &scene.triangles;
        let tris: Vec<BvhTriangle> =
            soup.positions.iter().map(|t| BvhTriangle { v0: Vec3A::from(t[0]), v1: Vec3A::from(t[1]), v2: Vec3A::from(t[2]) }).collect();
        let bvh = if tris.is_empty() {
            CwBvh::default()
        } else {
            obvhs::cwbvh::builder::build_cwbvh_from_tris(&tris, BvhBuildParams::fast_build(), &mut Duration::default())
        };
        let depth = bvh_depth(&bvh);
        if depth > 32 {
            return Err(GpuError::TooDeep(depth));
        }

        // Triangles in the BVH's primitive order, with their attributes.
        let mut textures = TextureSet::default();
        let materials = materials(&scene.materials, &mut textures);
        let mut triangles: Vec<[f32; 4]> = Vec::with_capacity(3 * bvh.primitive_indices.len());
        let mut attributes: Vec<[f32; 4]> = Vec::with_capacity(5 * bvh.primitive_indices.len());
        for &soup_index in &bvh.primitive_indices {
            let j = soup_index as usize;
            let p = soup.positions[j];
            let m = soup.material(j);
            let masked = scene.materials[m as usize].opacity.is_some();
            let id = soup_index | if masked { MASKED } else { 0 };
            let flags = u32::from(soup.normals(j).is_some()) | (u32::from(soup.uvs(j).is_some()) << 1);
            triangles.push([p[0].x, p[0].y, p[0].z, f32::from_bits(m)]);
            triangles.push([p[1].x, p[1].y, p[1].z, f32::from_bits(id)]);
            triangles.push([p[2].x, p[2].y, p[2].z, f32::from_bits(flags)]);
            let n = soup.normals(j).unwrap_or([glam::Vec3::ZERO; 3]);
            for v in n {
                attributes.push([v.x, v.y, v.z, 0.0]);
            }
            let uv = soup.uvs(j).unwrap_or([glam::Vec2::ZERO; 3]);
            attributes.push([uv[0].x, uv[0].y, uv[1].x, uv[1].y]);
            attributes.push([uv[2].x, uv[2].y, 0.0, 0.0]);
        }

        // The dome.
        let mut globals = Globals::zeroed();
        let mut env_data: Vec<f32> = Vec::new();
        match &scene.lights.dome {
            None => {}
            Some(Dome::Constant { radiance }) => {
                globals.dome[0] = 1;
                globals.dome_radiance = [radiance.x, radiance.y, radiance.z, 1.0];
            }
            Some(Dome::EnvMap(map)) => {
                globals.dome[0] = 2;
                globals.dome_radiance = [0.0, 0.0, 0.0, map.scale()];
                env_data = map.image().texels().flat_map(|t| [t.x, t.y, t.z, 0.0]).collect();
                let dist = map.distribution();
                env_data.extend(env_cdfs(dist));
                let (w, h) = map.resolution();
                globals.env_size = [w, h, dist.width() as u32, dist.height() as u32];
                let to_world = Mat4::from_mat3(map.to_world());
                globals.env_to_world = to_world.to_cols_array();
                globals.env_to_local = to_world.inverse().to_cols_array();
            }
        }

        // The portals and the technique probabilities.
        let portal_set = sampling.portals();
        let pick_weights = match (&scene.lights.dome, sampling.portal_pick()) {
            (Some(dome), PortalPick::SolidAngleRadiance) => portal_radiance_weights(dome, portal_set),
            _ => vec![1.0; portal_set.len()],
        };
        let portals: Vec<GpuPortal> = portal_set
            .portals()
            .iter()
            .zip(&pick_weights)
            .map(|(p, &w)| {
                let (c, u, v, n, l) = (p.corner(), p.axis_u(), p.axis_v(), p.normal(), p.lengths());
                GpuPortal {
                    corner: [c.x, c.y, c.z, p.facing_epsilon()],
                    axis_u: [u.x, u.y, u.z, l.x],
                    axis_v: [v.x, v.y, v.z, l.y],
                    normal: [n.x, n.y, n.z, if w > 0.0 && w.is_finite() { w } else { 0.0 }],
                }
            })
            .collect();
        let weights = sampling.weights();
        globals.weights = [weights.get(TechniqueKind::Dome), weights.get(TechniqueKind::PortalArea), weights.get(TechniqueKind::PortalSolidAngle), 0.0];
        globals.dome[1] = portals.len() as u32;
        globals.dome[2] = match sampling.portal_pick() {
            PortalPick::Uniform => 0,
            PortalPick::SolidAngle => 1,
            PortalPick::SolidAngleRadiance => 2,
        };
        globals.dome[3] = bvh.primitive_indices.len() as u32;
        let spheres: Vec<[f32; 4]> = scene
            .spheres
            .iter()
            .flat_map(|s| {
                let masked = scene.materials[s.material as usize].opacity.is_some();
                let flags = u32::from(s.flip_normals) | (u32::from(masked) << 1);
                [[s.center.x, s.center.y, s.center.z, s.radius], [f32::from_bits(s.material), f32::from_bits(flags), 0.0, 0.0]]
            })
            .collect();
        globals.shapes[0] = scene.spheres.len() as u32;

        // The camera and the film.
        let pinhole = scene.camera.pinhole();
        globals.camera_to_world = pinhole.to_world.to_cols_array();
        globals.camera = [pinhole.tan_half.x, pinhole.tan_half.y, pinhole.film_size.x, pinhole.film_size.y];
        let (x0, y0, width, height) = scene.settings.film.region();
        globals.region = [x0, y0, width, height];
        match scene.settings.film.filter {
            skyport::description::FilterDesc::Box => {}
            skyport::description::FilterDesc::Gaussian { stddev } => {
                globals.path[3] = 1;
                globals.filter_params[0] = stddev;
            }
        }

        let limit = gpu.max_binding();
        let mut buffers = Vec::new();
        let mut bytes = 0u64;
        let mut upload = |what: &'static str, data: &[u8]| -> Result<(), GpuError> {
            // Bindings may not be empty, nor smaller than one element (64 bytes at most).
            let padded;
            let data = if data.is_empty() {
                padded = [0u8; 64];
                &padded[..]
            } else {
                data
            };
            if data.len() as u64 > limit {
                return Err(GpuError::TooLarge { what, bytes: data.len() as u64, limit });
            }
            bytes += data.len() as u64;
            buffers.push(gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(what),
                contents: data,
                usage: wgpu::BufferUsages::STORAGE,
            }));
            Ok(())
        };
        upload("BVH nodes", bytemuck::cast_slice(&bvh.nodes))?;
        upload("triangles", bytemuck::cast_slice(&triangles))?;
        upload("triangle normals and uvs", bytemuck::cast_slice(&attributes))?;
        upload("materials", bytemuck::cast_slice(&materials))?;
        upload("texture headers", bytemuck::cast_slice(&textures.infos))?;
        upload("textures", bytemuck::cast_slice(&textures.words))?;
        upload("environment map and its sampling tables", bytemuck::cast_slice(&env_data))?;
        upload("portals", bytemuck::cast_slice(&portals))?;
        upload("spheres", bytemuck::cast_slice(&spheres))?;
        Ok(Self { buffers, globals, width, height, bytes, triangles: bvh.primitive_indices.len() })
    }
}
