// The scene as the GPU holds it (uploaded by src/upload.rs, which documents each layout),
// and the settings of the render.

struct Globals {
    camera_to_world: mat4x4<f32>,
    // xy: tangents of the half fields of view; zw: film width and height in pixels.
    camera: vec4<f32>,
    // Crop region: x0, y0, width, height.
    region: vec4<u32>,
    // xy: render seed (u64); z: sample index; w: sampler kind.
    seed: vec4<u32>,
    // max depth (0xffffffff: unbounded), rr depth, hide emitters, filter (0 box, 1 gaussian).
    path: vec4<u32>,
    // x: gaussian filter stddev.
    filter_params: vec4<f32>,
    // dome kind (0 none, 1 constant, 2 env map), portal count, portal pick (0 uniform,
    // 1 solid angle, 2 solid angle x radiance), triangle count.
    dome: vec4<u32>,
    // Constant dome: radiance; env map: w is the scale.
    dome_radiance: vec4<f32>,
    // Env map to world (columns) and world to map space.
    env_to_world: mat4x4<f32>,
    env_to_local: mat4x4<f32>,
    // Env map texels (w, h) and distribution cells (w, h).
    env_size: vec4<u32>,
    // Probabilities of the techniques: dome, portal by area, portal by solid angle.
    weights: vec4<f32>,
    // x: spheres.
    shapes: vec4<u32>,
    // The tile of the region rendered: first pixel (row-major in the region), pixel count.
    tile: vec4<u32>,
}

struct Material {
    // rgb: constant albedo (diffuse) or specular reflectance (conductor); w: its texture
    // index as f32 bits (0xffffffff: constant).
    albedo: vec4<f32>,
    // Texture of the opacity (0xffffffff: constant `opacity`).
    opacity_texture: u32,
    opacity: f32,
    // bit 0: two-sided.
    flags: u32,
    // 0 diffuse, 1 conductor, 2 dielectric, 3 thin dielectric, 4 plastic, 5 blend.
    kind: u32,
    // Conductor: eta (rgb) and alpha_u; k (rgb) and alpha_v. Dielectric and plastic: eta in x.
    eta: vec4<f32>,
    k: vec4<f32>,
    // A second texture (rgb, and w as albedo's): dielectrics' specular transmittance,
    // plastic's specular reflectance (albedo is then its diffuse reflectance).
    texture2: vec4<f32>,
    // Plastic: internal reflectance, specular sampling weight, the word offset of its rough
    // coating's transmittance table in texture_data (f32 bits; 0xffffffff: smooth), nonlinear.
    // Blend: the weight of the second material, its texture, the two materials' indices
    // (u32 bits).
    plastic: vec4<f32>,
    // 0: smooth; 1 GGX, 2 Beckmann.
    distribution: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct TextureInfo {
    offset: u32,
    width: u32,
    height: u32,
    // 0: 8-bit codes (one word per texel, RGBA), 1: floats (four words per texel).
    kind: u32,
    // Word offset of the texture's decoding table in texture_data (8-bit kinds).
    table: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct Portal {
    // xyz: corner; w: facing epsilon.
    corner: vec4<f32>,
    // xyz: unit edge directions; w: edge lengths.
    axis_u: vec4<f32>,
    axis_v: vec4<f32>,
    // xyz: unit normal into the room; w: the radiance weight of the portal pick.
    normal: vec4<f32>,
}

@group(0) @binding(0) var<uniform> globals: Globals;
// CWBVH nodes (obvhs's 80-byte layout as 5 vec4<u32>).
@group(0) @binding(1) var<storage, read> nodes: array<vec4<u32>>;
// Per triangle in BVH order, 3 vec4: vertices; w of the first: material, of the second: the
// soup index with bit 31 set when the material has a mask, of the third: bit 0 has normals,
// bit 1 has uvs.
@group(0) @binding(2) var<storage, read> triangles: array<vec4<f32>>;
// Per triangle 5 vec4: the 3 vertex normals (xyz), then the 3 uvs as (uv0, uv1), (uv2, -).
@group(0) @binding(3) var<storage, read> attributes: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> materials: array<Material>;
@group(0) @binding(5) var<storage, read> textures: array<TextureInfo>;
// Every texture's words: the 8-bit decoding tables (256 f32 bits each), 8-bit texels (one
// word, RGBA codes), float texels (four words, f32 bits); a header's offsets point into it.
// (Few bindings: GL adapters bind 16 storage buffers per shader.)
@group(0) @binding(6) var<storage, read> texture_data: array<u32>;
// Env map: texels (rgb + pad, row-major), then the marginal CDF (h + 1 entries), then each
// row's CDF (w + 1).
@group(0) @binding(7) var<storage, read> env_data: array<f32>;
@group(0) @binding(8) var<storage, read> portals: array<Portal>;
// Per sphere 2 vec4: centre and radius; material and flags (bit 0: normals flipped, bit 1:
// masked) as f32 bits.
@group(0) @binding(9) var<storage, read> spheres: array<vec4<f32>>;

const PI: f32 = 3.14159265358979;
const INV_PI: f32 = 0.318309886183791;
const NO_TEXTURE: u32 = 0xffffffffu;
const ONE_MINUS_EPSILON: f32 = 0.99999994;

fn unit_interval(u: f32) -> f32 {
    if u >= 0.0 {
        return min(u, ONE_MINUS_EPSILON);
    }
    return 0.0;
}

fn rem_euclid(a: i32, n: i32) -> i32 {
    let r = a % n;
    return select(r, r + n, r < 0);
}

fn texel(info: TextureInfo, x: i32, y: i32) -> vec3<f32> {
    let xi = rem_euclid(x, i32(info.width));
    let yi = rem_euclid(y, i32(info.height));
    let i = info.offset + u32(yi) * info.width + u32(xi);
    if info.kind == 1u {
        let w = info.offset + 4u * (u32(yi) * info.width + u32(xi));
        return vec3<f32>(bitcast<f32>(texture_data[w]), bitcast<f32>(texture_data[w + 1u]), bitcast<f32>(texture_data[w + 2u]));
    }
    let c = texture_data[i];
    let t = info.table;
    return vec3<f32>(bitcast<f32>(texture_data[t + (c & 0xffu)]), bitcast<f32>(texture_data[t + ((c >> 8u) & 0xffu)]), bitcast<f32>(texture_data[t + ((c >> 16u) & 0xffu)]));
}

// Bilinear lookup with the OBJ convention (v = 0 at the bottom row), repeating: the CPU's
// `Bitmap::eval_bilinear`.
fn texture_eval(index: u32, uv: vec2<f32>) -> vec3<f32> {
    let info = textures[index];
    let x = uv.x * f32(info.width) - 0.5;
    let y = (1.0 - uv.y) * f32(info.height) - 0.5;
    // Not finite (NaN fails every comparison): the first texel, as the CPU.
    if !(abs(x) < 1e30 && abs(y) < 1e30) {
        return texel(info, 0, 0);
    }
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let xi = i32(x0);
    let yi = i32(y0);
    let t00 = texel(info, xi, yi);
    let t10 = texel(info, xi + 1, yi);
    let t01 = texel(info, xi, yi + 1);
    let t11 = texel(info, xi + 1, yi + 1);
    return mix(mix(t00, t10, fx), mix(t01, t11, fx), fy);
}

fn material_albedo(m: Material, uv: vec2<f32>) -> vec3<f32> {
    let t = bitcast<u32>(m.albedo.w);
    if t == NO_TEXTURE {
        return m.albedo.xyz;
    }
    return texture_eval(t, uv);
}

fn material_opacity(m: Material, uv: vec2<f32>) -> f32 {
    if m.opacity_texture == NO_TEXTURE {
        return m.opacity;
    }
    return texture_eval(m.opacity_texture, uv).x;
}

// Texture coordinates of triangle `tri` (BVH order) at barycentrics (b1, b2).
fn triangle_uv(tri: u32, b1: f32, b2: f32) -> vec2<f32> {
    let flags = bitcast<u32>(triangles[3u * tri + 2u].w);
    var uv0 = vec2<f32>(0.0, 0.0);
    var uv1 = vec2<f32>(1.0, 0.0);
    var uv2 = vec2<f32>(1.0, 1.0);
    if (flags & 2u) != 0u {
        let a = attributes[5u * tri + 3u];
        let b = attributes[5u * tri + 4u];
        uv0 = a.xy;
        uv1 = a.zw;
        uv2 = b.xy;
    }
    return uv0 * (1.0 - b1 - b2) + uv1 * b1 + uv2 * b2;
}
