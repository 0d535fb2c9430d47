//! glTF 2.0 scenes (`.gltf` with embedded or external buffers, `.glb`) through the `gltf`
//! crate: the default scene's triangle meshes in world space, its first perspective camera and
//! its PBR metallic-roughness materials. Lighting comes from the dome (`--env`); emissive
//! materials become area lights. Errors name the file and the JSON line, or the node, mesh and
//! primitive they are about.
//!
//! Material mapping (glTF 2.0 specification, appendix B; alpha = roughness^2):
//!
//! | glTF | skyport |
//! | --- | --- |
//! | `KHR_materials_transmission` factor >= 0.5 | `Dielectric`, eta = `KHR_materials_ior` (1.5); rendered smooth |
//! | metallic >= 0.5 | conductor with F0 = base colour: eta = 1, k = 2 sqrt(F0) / sqrt(1 - F0) (pbrt-v4's fit of a reflectance); `Conductor`, smooth if alpha < 1e-3, else with a GGX distribution |
//! | metallic < 0.5, roughness >= 0.99 or `KHR_materials_specular` factor 0 | `Diffuse` (base colour) |
//! | metallic < 0.5, otherwise | `Plastic` (GGX alpha, eta = ior, base colour diffuse), smooth if alpha < 1e-3 |
//!
//! The base colour texture (sRGB, `TEXCOORD_0`) times the base colour factor is the diffuse
//! albedo; a metal's F0 uses the factor only. `doubleSided` is the material's two-sidedness;
//! alpha `MASK`/`BLEND` use the base colour factor's alpha as opacity; emission is
//! `emissiveFactor` x `KHR_materials_emissive_strength`. Metallic-roughness, normal, occlusion
//! and emissive textures are ignored with a warning.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3};
use ::gltf::mesh::Mode;

use skyport::image_io::ColorEncoding;
use skyport::materials::{Bitmap, Bsdf, Conductor, Dielectric, Diffuse, Encoding8, Material, Microfacet, MicrofacetKind, Plastic, Texture};
use skyport::description::{CameraDesc, FovAxis, MeshDesc, SceneDescription};
use crate::load::common::{mesh_to_world, ImageRequests};
use crate::load::{frame_bounds, mesh_scene};
use crate::mesh::obj::TriangleMesh;
use skyport::spectrum::srgb_to_linear;
use skyport::{Diagnostic, Rgb, SceneError};

/// Extensions whose absence would not make the image wrong, or that are handled.
const KNOWN_EXTENSIONS: &[&str] = &[
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_mesh_quantization",
];

/// Loads a glTF 2.0 file as a scene (without a dome: the caller adds `--env`).
pub fn load(path: &Path) -> Result<SceneDescription, SceneError> {
    let err = |msg: String| SceneError::new(path, None, msg);
    let ::gltf::Gltf { document, blob } = open(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut warnings = Vec::new();
    for ext in document.extensions_required() {
        if !KNOWN_EXTENSIONS.contains(&ext) {
            return Err(err(format!("requires the unsupported extension {ext}")));
        }
    }
    for ext in document.extensions_used() {
        if !KNOWN_EXTENSIONS.contains(&ext) {
            warnings.push(Diagnostic::new(path, None, format!("extension {ext} is not supported, ignored")));
        }
    }
    let buffers = load_buffers(&document, base, blob, path)?;

    // Materials, with their base colour images read once each, in parallel.
    let mut requests = ImageRequests::default();
    let mut pending: Vec<(usize, Source)> = Vec::new();
    for m in document.materials() {
        if let Some(info) = m.pbr_metallic_roughness().base_color_texture() {
            let image = info.texture().source();
            let source = match image.source() {
                ::gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                    let file = base.join(percent_decode(uri).ok_or_else(|| err(format!("image {}: bad URI '{uri}'", image.index())))?);
                    Source::Loaded(requests.request(file, ColorEncoding::Srgb, Diagnostic::new(path, None, "")))
                }
                source => Source::Decoded(Arc::new(decode_embedded(source, &buffers).map_err(|m| err(format!("image {}: {m}", image.index())))?)),
            };
            pending.push((m.index().unwrap_or(0), source));
        }
    }
    let images = requests.load()?;
    let mut materials: Vec<(Material, Option<Rgb>)> = Vec::new();
    for m in document.materials() {
        let texture = pending.iter().find(|(i, _)| Some(*i) == m.index()).map(|(_, s)| match s {
            Source::Loaded(id) => images[*id].clone(),
            Source::Decoded(b) => b.clone(),
        });
        materials.push(material(&m, texture, path, &mut warnings));
    }
    let (mut materials, mut emissions): (Vec<Material>, Vec<Option<Rgb>>) = materials.into_iter().unzip();
    let mut default_material = None;

    // Nodes of the default scene, depth first.
    let scene = document.default_scene().or_else(|| document.scenes().next()).ok_or_else(|| err("the file has no scene".into()))?;
    let mut stack: Vec<(::gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    stack.reverse();
    let mut meshes = Vec::new();
    let mut camera: Option<(CameraDesc, Option<f32>, String)> = None;
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 1_000_000 {
            return Err(err("the node hierarchy is too large or cyclic".into()));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        let node_name = describe_node(&node);
        if !world.is_finite() {
            return Err(err(format!("{node_name}: transform is not finite")));
        }
        if let Some(c) = node.camera() {
            match c.projection() {
                ::gltf::camera::Projection::Perspective(p) => {
                    if camera.is_none() {
                        // glTF cameras look down -z with +x right; skyport's look down +z with +x
                        // left: turn by 180 degrees about y.
                        let to_world = world * Mat4::from_scale(Vec3::new(-1.0, 1.0, -1.0));
                        let fov = p.yfov().to_degrees();
                        if !(fov > 0.0 && fov < 180.0) {
                            return Err(err(format!("{node_name}: camera yfov {fov} degrees is outside (0, 180)")));
                        }
                        camera = Some((CameraDesc { to_world, fov_degrees: fov, fov_axis: FovAxis::Y }, p.aspect_ratio(), node_name.clone()));
                    } else {
                        warnings.push(Diagnostic::new(path, None, format!("{node_name}: another camera, ignored (the first one is used)")));
                    }
                }
                ::gltf::camera::Projection::Orthographic(_) => {
                    warnings.push(Diagnostic::new(path, None, format!("{node_name}: orthographic cameras are not supported, ignored")))
                }
            }
        }
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                let at = format!("{node_name}, mesh {} '{}', primitive {}", mesh.index(), mesh.name().unwrap_or(""), prim.index());
                let Some(tri) = primitive(&prim, &buffers, &at, path, &mut warnings)? else { continue };
                let at_err = |m: String| err(format!("{at}: {m}"));
                let w = mesh_to_world(tri, world, false, &at_err)?;
                let material = match prim.material().index() {
                    Some(i) => i as u32,
                    None => *default_material.get_or_insert_with(|| {
                        // The glTF default material: white, metallic 1, roughness 1.
                        let (m, e) = material(&prim.material(), None, path, &mut warnings);
                        materials.push(m);
                        emissions.push(e);
                        (materials.len() - 1) as u32
                    }),
                };
                meshes.push(MeshDesc {
                    name: at,
                    positions: w.positions,
                    normals: w.normals,
                    uvs: w.uvs,
                    indices: w.indices,
                    material,
                    emission: emissions[material as usize],
                });
            }
        }
        let children: Vec<_> = node.children().collect();
        for c in children.into_iter().rev() {
            stack.push((c, world));
        }
    }
    if meshes.is_empty() {
        return Err(err("the scene has no triangle meshes".into()));
    }
    let (camera, width, height) = match camera {
        Some((c, aspect, _)) => {
            let aspect = aspect.filter(|a| *a > 0.0 && a.is_finite()).unwrap_or(4.0 / 3.0);
            let height = ((640.0 / aspect).round() as u32).clamp(1, 32768);
            (c, 640, height)
        }
        None => (frame_bounds(&meshes, &[]).map_err(|e| err(e.to_string()))?, 640, 480),
    };
    Ok(mesh_scene(path, camera, width, height, materials, meshes, None, warnings))
}

/// Where a base colour image comes from.
enum Source {
    /// A file, read through the shared image requests.
    Loaded(usize),
    /// Embedded in the glTF (data URI or buffer view), already decoded.
    Decoded(Arc<Bitmap>),
}

fn describe_node(node: &::gltf::Node) -> String {
    match node.name() {
        Some(n) => format!("node {} '{n}'", node.index()),
        None => format!("node {}", node.index()),
    }
}

/// Reads and validates a glTF or GLB file. The `gltf` crate (1.4) panics on some invalid
/// files (found by fuzzing): a GLB header length below 12, and a POSITION accessor index out
/// of range in its own validation. Those are checked first; then the crate validates.
fn open(path: &Path) -> Result<::gltf::Gltf, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| gltf_error(path, ::gltf::Error::Io(e)))?;
    if bytes.starts_with(b"glTF") {
        let length = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        if !length.is_some_and(|l| (12..=bytes.len() as u64).contains(&(l as u64))) {
            return Err(SceneError::new(path, None, format!("GLB header: length {length:?} is not between 12 and the file's {} bytes", bytes.len())));
        }
    }
    let ::gltf::Gltf { document, blob } = ::gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| gltf_error(path, e))?;
    let json = document.into_json();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(i) = prim.attributes.values().chain(&prim.indices).find(|i| i.value() >= json.accessors.len()) {
                let n = json.accessors.len();
                return Err(SceneError::new(path, None, format!("mesh {m} primitive {p}: accessor {} does not exist ({n} accessors)", i.value())));
            }
        }
    }
    let document = ::gltf::Document::from_json(json).map_err(|e| gltf_error(path, e))?;
    Ok(::gltf::Gltf { document, blob })
}

fn gltf_error(path: &Path, e: ::gltf::Error) -> SceneError {
    match e {
        ::gltf::Error::Deserialize(j) => SceneError::new(path, Some(j.line() as u32), format!("invalid glTF JSON: {j}")),
        ::gltf::Error::Validation(list) => {
            let items: Vec<String> = list.iter().take(5).map(|(p, e)| format!("{p}: {e}")).collect();
            SceneError::new(path, None, format!("invalid glTF: {}", items.join("; ")))
        }
        ::gltf::Error::Io(io) => SceneError::new(path, None, format!("cannot read: {io}")),
        other => SceneError::new(path, None, format!("cannot load glTF: {other}")),
    }
}

/// `%XX` escapes of a relative URI decoded (glTF URIs are RFC 3986).
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn load_buffers(document: &::gltf::Document, base: &Path, mut blob: Option<Vec<u8>>, path: &Path) -> Result<Vec<Vec<u8>>, SceneError> {
    let mut out = Vec::new();
    for b in document.buffers() {
        let err = |m: String| SceneError::new(path, None, format!("buffer {}: {m}", b.index()));
        let data = match b.source() {
            ::gltf::buffer::Source::Bin => blob.take().ok_or_else(|| err("refers to the GLB binary chunk, which is missing".into()))?,
            ::gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => ::gltf::buffer::Data::from_source(b.source(), None)
                .map_err(|e| err(format!("cannot decode its data URI: {e}")))?
                .0,
            ::gltf::buffer::Source::Uri(uri) => {
                let file: PathBuf = base.join(percent_decode(uri).ok_or_else(|| err(format!("bad URI '{uri}'")))?);
                std::fs::read(&file).map_err(|e| err(format!("cannot read {}: {e}", file.display())))?
            }
        };
        if data.len() < b.length() {
            return Err(err(format!("holds {} bytes, but byteLength says {}", data.len(), b.length())));
        }
        out.push(data);
    }
    Ok(out)
}

/// Decodes an image embedded as a data URI or a buffer view; base colour is sRGB.
fn decode_embedded(source: ::gltf::image::Source, buffers: &[Vec<u8>]) -> Result<Bitmap, String> {
    let bytes: Vec<u8> = match source {
        ::gltf::image::Source::Uri { uri, .. } => {
            ::gltf::buffer::Data::from_source(::gltf::buffer::Source::Uri(uri), None).map_err(|e| format!("cannot decode its data URI: {e}"))?.0
        }
        ::gltf::image::Source::View { view, .. } => {
            let buf = buffers.get(view.buffer().index()).ok_or("its buffer is missing")?;
            buf.get(view.offset()..view.offset() + view.length()).ok_or("its buffer view lies outside the buffer")?.to_vec()
        }
    };
    let img = image::load_from_memory(&bytes).map_err(|e| format!("cannot decode: {e}"))?;
    let (width, height) = (img.width(), img.height());
    if width == 0 || height == 0 {
        return Err("the image is empty".into());
    }
    let color = img.color();
    if color.bits_per_pixel() == 8 * u16::from(color.channel_count()) {
        // 8-bit: kept as codes, decoded through the sRGB table at lookup.
        let texels = img.into_rgb8().pixels().map(|p| [p[0], p[1], p[2], 0]).collect();
        return Ok(Bitmap::from_bytes(width, height, texels, Encoding8::Srgb));
    }
    let texels = img.into_rgb32f().pixels().map(|p| Rgb::new(srgb_to_linear(p[0]), srgb_to_linear(p[1]), srgb_to_linear(p[2]))).collect();
    Ok(Bitmap::new(width, height, texels))
}

/// Reads one primitive as a triangle mesh in node space; `None` (with a warning) for points
/// and lines.
fn primitive(prim: &::gltf::Primitive, buffers: &[Vec<u8>], at: &str, path: &Path, warnings: &mut Vec<Diagnostic>) -> Result<Option<TriangleMesh>, SceneError> {
    let err = |m: &str| SceneError::new(path, None, format!("{at}: {m}"));
    for (_, a) in prim.attributes() {
        check_accessor(&a).map_err(|m| err(&m))?;
    }
    if let Some(a) = prim.indices() {
        check_accessor(&a).map_err(|m| err(&m))?;
    }
    // The gltf crate reads indices and attributes as the types the spec requires, panicking
    // (indices: unreachable!), asserting (debug) or misreading (release) on others: check
    // the layouts first (found by fuzzing).
    use ::gltf::accessor::{DataType, Dimensions};
    use ::gltf::Semantic;
    let required: [(Semantic, Dimensions, &[DataType]); 3] = [
        (Semantic::Positions, Dimensions::Vec3, &[DataType::F32]),
        (Semantic::Normals, Dimensions::Vec3, &[DataType::F32]),
        (Semantic::TexCoords(0), Dimensions::Vec2, &[DataType::F32, DataType::U8, DataType::U16]),
    ];
    let index_layout = prim.indices().map(|a| ("index".to_string(), a, Dimensions::Scalar, &[DataType::U8, DataType::U16, DataType::U32][..]));
    let attribute_layouts = required.into_iter().filter_map(|(semantic, dimensions, types)| Some((format!("{semantic:?}"), prim.get(&semantic)?, dimensions, types)));
    for (what, a, dimensions, types) in index_layout.into_iter().chain(attribute_layouts) {
        if a.dimensions() != dimensions || !types.contains(&a.data_type()) {
            return Err(err(&format!("{what} accessor {} is {:?} {:?}, not {dimensions:?} of {types:?}", a.index(), a.data_type(), a.dimensions())));
        }
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<Vec3> = reader.read_positions().ok_or_else(|| err("no POSITION data (or it lies outside its buffer)"))?.map(Vec3::from).collect();
    let n = positions.len();
    let normals = match reader.read_normals() {
        Some(it) => Some(it.map(Vec3::from).collect::<Vec<_>>()),
        None if prim.get(&::gltf::Semantic::Normals).is_some() => return Err(err("NORMAL data lies outside its buffer")),
        None => None,
    };
    // glTF texture coordinates have v down from the image's top; the OBJ convention's v is up.
    let uvs = reader.read_tex_coords(0).map(|t| t.into_f32().map(|[u, v]| Vec2::new(u, 1.0 - v)).collect::<Vec<_>>());
    let idx: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None if prim.indices().is_some() => return Err(err("index data lies outside its buffer")),
        None => (0..n as u32).collect(),
    };
    if let Some(bad) = idx.iter().find(|&&i| i as usize >= n) {
        return Err(err(&format!("index {bad} is out of range ({n} vertices)")));
    }
    let triangles: Vec<[u32; 3]> = match prim.mode() {
        Mode::Triangles => idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        Mode::TriangleStrip => (2..idx.len())
            .map(|i| if i % 2 == 0 { [idx[i - 2], idx[i - 1], idx[i]] } else { [idx[i - 1], idx[i - 2], idx[i]] })
            .collect(),
        Mode::TriangleFan => (2..idx.len()).map(|i| [idx[0], idx[i - 1], idx[i]]).collect(),
        other => {
            warnings.push(Diagnostic::new(path, None, format!("{at}: {other:?} primitives are not rendered")));
            return Ok(None);
        }
    };
    if triangles.is_empty() {
        warnings.push(Diagnostic::new(path, None, format!("{at}: no triangles")));
        return Ok(None);
    }
    let mesh = TriangleMesh {
        positions,
        normals: normals.filter(|v| v.len() == n),
        uvs: uvs.filter(|v| v.len() == n),
        indices: triangles,
    };
    mesh.validate(path).map_err(|e| err(&e.0.message))?;
    Ok(Some(mesh))
}

fn check_accessor(a: &::gltf::Accessor) -> Result<(), String> {
    if a.sparse().is_some() {
        return Err(format!("accessor {}: sparse accessors are not supported", a.index()));
    }
    if a.count() == 0 {
        return Err(format!("accessor {} is empty", a.index()));
    }
    if a.view().is_none() {
        return Err(format!("accessor {} has no buffer view", a.index()));
    }
    Ok(())
}

/// The skyport material for a glTF material (the mapping in the module documentation), and
/// its emission.
fn material(m: &::gltf::Material, base_texture: Option<Arc<Bitmap>>, path: &Path, warnings: &mut Vec<Diagnostic>) -> (Material, Option<Rgb>) {
    let name = match (m.index(), m.name()) {
        (Some(i), Some(n)) => format!("material {i} '{n}'"),
        (Some(i), None) => format!("material {i}"),
        _ => "the default material".to_string(),
    };
    let warn = |w: &mut Vec<Diagnostic>, msg: String| w.push(Diagnostic::new(path, None, format!("{name}: {msg}")));
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, a] = pbr.base_color_factor();
    let factor = Rgb::new(r, g, b).clamp(Rgb::ZERO, Rgb::ONE);
    let roughness = pbr.roughness_factor().clamp(0.0, 1.0);
    let alpha = roughness * roughness;
    let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
    let eta = m.ior().filter(|e| *e >= 1.0 && e.is_finite()).unwrap_or(1.5);
    if pbr.metallic_roughness_texture().is_some() {
        warn(warnings, "metallicRoughnessTexture is not supported: the factors are used".into());
    }
    for (what, present) in [("normalTexture", m.normal_texture().is_some()), ("occlusionTexture", m.occlusion_texture().is_some()), ("emissiveTexture", m.emissive_texture().is_some())] {
        if present {
            warn(warnings, format!("{what} is not supported, ignored"));
        }
    }
    let albedo = match &base_texture {
        Some(t) if factor == Rgb::ONE => Texture::Bitmap(t.clone()),
        Some(t) => Texture::Bitmap(Arc::new(t.map(|x| x * factor))),
        None => Texture::Constant(factor),
    };
    let one = || Texture::Constant(Rgb::ONE);
    let ggx = Microfacet { kind: MicrofacetKind::Ggx, alpha_u: alpha, alpha_v: alpha };
    let transmission = m.transmission().map_or(0.0, |t| t.transmission_factor());
    let bsdf = if transmission >= 0.5 {
        if alpha >= 1e-3 {
            warn(warnings, "rough transmission is rendered smooth".into());
        }
        Bsdf::Dielectric(Dielectric { distribution: None, eta, specular_reflectance: one(), specular_transmittance: one() })
    } else if metallic >= 0.5 {
        if base_texture.is_some() {
            warn(warnings, "a metal's base colour texture is not supported: F0 is the base colour factor".into());
        }
        // F0 = base colour, as pbrt-v4's conductor "reflectance": eta = 1, k = 2 sqrt(r) / sqrt(1 - r).
        let f0 = factor.clamp(Rgb::ZERO, Rgb::splat(0.9999));
        let k = Rgb::new(f0.x.sqrt() * 2.0 / (1.0 - f0.x).sqrt(), f0.y.sqrt() * 2.0 / (1.0 - f0.y).sqrt(), f0.z.sqrt() * 2.0 / (1.0 - f0.z).sqrt());
        let distribution = if alpha < 1e-3 { None } else { Some(ggx) };
        Bsdf::Conductor(Conductor { distribution, eta: Rgb::ONE, k, specular_reflectance: one() })
    } else if roughness >= 0.99 || m.specular().is_some_and(|s| s.specular_factor() == 0.0) {
        Bsdf::Diffuse(Diffuse { reflectance: albedo })
    } else {
        let distribution = if alpha < 1e-3 { None } else { Some(ggx) };
        Bsdf::Plastic(Plastic::new(distribution, eta, albedo, one(), false))
    };
    let opacity = match m.alpha_mode() {
        ::gltf::material::AlphaMode::Opaque => None,
        ::gltf::material::AlphaMode::Mask => Some(Texture::Constant(Rgb::splat(if a >= m.alpha_cutoff().unwrap_or(0.5) { 1.0 } else { 0.0 }))),
        ::gltf::material::AlphaMode::Blend => Some(Texture::Constant(Rgb::splat(a.clamp(0.0, 1.0)))),
    };
    let emissive = Rgb::from_array(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0);
    let emission = (emissive.max_element() > 0.0 && emissive.is_finite()).then_some(emissive.max(Rgb::ZERO));
    if emission.is_some() && m.double_sided() {
        warn(warnings, "emission is from the front side only".into());
    }
    (Material { bsdf, two_sided: m.double_sided(), opacity, shading: None }, emission)
}
