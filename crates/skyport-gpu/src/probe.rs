//! The shaders' sampling routines run on their own, their results read back: how the tests
//! check the GPU's random numbers against the CPU's sampler bit for bit and the GPU's dome
//! and portal sampling against its own pdf (chi-square) and against portal-sampling's.

use glam::{Vec2, Vec3};
use skyport::sampler::SamplerKind;

use crate::device::Gpu;
use crate::render::{bind_group, read_buffer};
use crate::upload::GpuScene;
use crate::GpuError;

/// Three words of `w` from `k` on, as f32 bits.
fn vec3_at(w: &[u32; 4], k: usize) -> Vec3 {
    Vec3::new(f32::from_bits(w[k]), f32::from_bits(w[k + 1]), f32::from_bits(w[k + 2]))
}

/// Runs probe kernel `kernel` over `invocations` with `input` (vec4s) and returns `output`
/// vec4s of raw words.
fn run(gpu: &Gpu, scene: &GpuScene, seed: [u32; 4], kernel: &str, invocations: u32, input: &[[f32; 4]], outputs: usize) -> Result<Vec<[u32; 4]>, GpuError> {
    use wgpu::util::DeviceExt;
    let program = gpu.program()?;
    let device = &gpu.device;
    let mut globals = scene.globals;
    globals.seed = seed;
    let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("probe globals"),
        contents: bytemuck::bytes_of(&globals),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let dummy = |label| device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: 16, usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false });
    let (paths, shadows, hits, radiance, counters) = (dummy("paths"), dummy("shadows"), dummy("hits"), dummy("radiance"), dummy("counters"));
    let input = if input.is_empty() { vec![[0.0f32; 4]] } else { input.to_vec() };
    let probe_in = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("probe input"),
        contents: bytemuck::cast_slice(&input),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = (outputs.max(1) * 16) as u64;
    let probe_out = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probe output"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probe read-back"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = bind_group(gpu, program, &uniform, scene, &[&paths, &shadows, &hits, &radiance, &counters, &probe_in, &probe_out]);
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(kernel) });
    {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(kernel), timestamp_writes: None });
        pass.set_pipeline(program.pipeline(kernel));
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(invocations.div_ceil(64).max(1), 1, 1);
    }
    encoder.copy_buffer_to_buffer(&probe_out, 0, &readback, 0, size);
    gpu.queue.submit([encoder.finish()]);
    let bytes = read_buffer(gpu, &readback)?;
    Ok(bytemuck::cast_slice(&bytes).to_vec())
}

/// The sampler's draws on the GPU for `count` pixel samples of render `seed`: sample `i`
/// is pixel `(i % 61, i / 61)`, sample index `7 i + 3`, and draws `next_1d`, `next_2d`,
/// `next_u64`, `next_1d`, `next_2d`, returned as their bits: `[a, b.x, b.y, c.lo, c.hi, d,
/// e.x, e.y]`.
pub fn sampler_draws(gpu: &Gpu, scene: &GpuScene, kind: SamplerKind, seed: u64, count: u32) -> Result<Vec<[u32; 8]>, GpuError> {
    let kind = match kind {
        SamplerKind::Independent => 0,
        SamplerKind::Sobol => 1,
    };
    let out = run(gpu, scene, [seed as u32, (seed >> 32) as u32, 0, kind], "probe_sampler", count, &[], 2 * count as usize)?;
    Ok(out.chunks(2).map(|c| [c[0][0], c[0][1], c[0][2], c[0][3], c[1][0], c[1][1], c[1][2], c[1][3]]).collect())
}

/// A sample of the scene's dome strategy (the one it was uploaded with) taken on the GPU:
/// the direction, its pdf as sampling returned it, and its pdf evaluated anew.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DomeProbe {
    /// Unit direction (zero where nothing was sampled).
    pub direction: Vec3,
    /// The pdf sampling returned (0: no sample).
    pub pdf: f32,
    /// The strategy's pdf of `direction` at the point, evaluated on its own.
    pub pdf_evaluated: f32,
}

/// The dome strategy's samples on the GPU at points `p` with random numbers `(u_select,
/// u)`, one per entry of `inputs`.
pub fn dome_samples(gpu: &Gpu, scene: &GpuScene, inputs: &[(Vec3, f32, Vec2)]) -> Result<Vec<DomeProbe>, GpuError> {
    let input: Vec<[f32; 4]> = inputs.iter().flat_map(|(p, s, u)| [[p.x, p.y, p.z, *s], [u.x, u.y, 0.0, 0.0]]).collect();
    let out = run(gpu, scene, [0; 4], "probe_dome", inputs.len() as u32, &input, 2 * inputs.len())?;
    Ok(out
        .chunks(2)
        .map(|c| DomeProbe {
            direction: vec3_at(&c[0], 0),
            pdf: f32::from_bits(c[0][3]),
            pdf_evaluated: f32::from_bits(c[1][0]),
        })
        .collect())
}

/// The dome strategy's pdf on the GPU at point `p` of each of `directions`.
pub fn dome_pdfs(gpu: &Gpu, scene: &GpuScene, p: Vec3, directions: &[Vec3]) -> Result<Vec<f32>, GpuError> {
    let input: Vec<[f32; 4]> = std::iter::once([p.x, p.y, p.z, 0.0]).chain(directions.iter().map(|d| [d.x, d.y, d.z, 0.0])).collect();
    let out = run(gpu, scene, [0; 4], "probe_dome_pdf", directions.len() as u32, &input, directions.len() + 1)?;
    Ok(out[1..].iter().map(|w| f32::from_bits(w[0])).collect())
}

/// A sample of a material's BSDF taken on the GPU (at uv (0.5, 0.5), in the local frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfProbe {
    /// The sampled direction (zero where nothing was sampled).
    pub wi: Vec3,
    /// The pdf sampling returned (0: no sample; a delta lobe: its probability).
    pub pdf: f32,
    /// The BSDF's pdf of `wi`, evaluated on its own (0 for a delta lobe).
    pub pdf_evaluated: f32,
    /// Whether a delta lobe was sampled.
    pub delta: bool,
}

/// Samples of material `material` of the scene at outgoing directions `wo` with random
/// numbers `(u_lobe, u)`, one per entry of `inputs`.
pub fn bsdf_samples(gpu: &Gpu, scene: &GpuScene, material: u32, inputs: &[(Vec3, f32, Vec2)]) -> Result<Vec<BsdfProbe>, GpuError> {
    let input: Vec<[f32; 4]> =
        inputs.iter().flat_map(|(wo, u_lobe, u)| [[wo.x, wo.y, wo.z, f32::from_bits(material)], [u.x, u.y, *u_lobe, 0.0]]).collect();
    let out = run(gpu, scene, [0; 4], "probe_bsdf", inputs.len() as u32, &input, 2 * inputs.len())?;
    Ok(out
        .chunks(2)
        .map(|c| BsdfProbe {
            wi: vec3_at(&c[0], 0),
            pdf: f32::from_bits(c[0][3]),
            pdf_evaluated: f32::from_bits(c[1][0]),
            delta: c[1][1] != 0,
        })
        .collect())
}

/// The closest hit of a ray on the GPU: distance (negative: none), shading normal, and the
/// first tangent of the shading frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitProbe {
    /// Distance along the (unit) direction; negative where the ray hits nothing.
    pub t: f32,
    /// The shading normal.
    pub ns: Vec3,
    /// The shading frame's first tangent (from dp/du).
    pub tangent: Vec3,
}

/// Traces `rays` (origin, unit direction) on the GPU.
pub fn hits(gpu: &Gpu, scene: &GpuScene, rays: &[(Vec3, Vec3)]) -> Result<Vec<HitProbe>, GpuError> {
    let input: Vec<[f32; 4]> = rays.iter().flat_map(|(o, d)| [[o.x, o.y, o.z, 0.0], [d.x, d.y, d.z, 0.0]]).collect();
    let out = run(gpu, scene, [0; 4], "probe_hit", rays.len() as u32, &input, 2 * rays.len())?;
    Ok(out.chunks(2).map(|c| HitProbe { t: f32::from_bits(c[0][0]), ns: vec3_at(&c[0], 1), tangent: vec3_at(&c[1], 0) }).collect())
}
