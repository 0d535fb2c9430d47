//! Rendering samples of a [`GpuScene`]: the host's loop over the wavefront kernels.

use std::ops::Range;
use std::time::{Duration, Instant};

use skyport::film::AccumulationImage;
use skyport::render::{RenderError, RenderSettings};
use skyport::sampler::SamplerKind;
use skyport::Rgb;

use crate::device::Gpu;
use crate::shader::{Program, BINDINGS};
use crate::upload::{GpuScene, Globals};
use crate::GpuError;

/// Bytes of one path's state, shadow ray, hit and radiance in the kernels (path.wgsl).
const PATH_STATE_BYTES: u64 = 144;
const SHADOW_RAY_BYTES: u64 = 64;
const VEC4_BYTES: u64 = 16;
const WORKGROUP: u32 = 64;
/// Most paths in flight at once: the image is rendered in tiles of this many pixels, which
/// bounds the wavefront's buffers (144 MiB of path states).
const MAX_TILE: u32 = 1 << 20;
/// Bounces between two checks of whether any path is still alive, where `max_depth` is
/// unbounded.
const BOUNCES_PER_CHECK: u32 = 8;

/// Counts and time of a GPU render.
#[derive(Clone, Copy, Debug, Default)]
pub struct GpuRenderStats {
    /// Wall-clock time of the samples (kernels and read-back).
    pub time: Duration,
    /// Pixel samples taken.
    pub samples: u64,
    /// Closest-hit rays.
    pub rays: u64,
    /// Shadow rays.
    pub shadow_rays: u64,
    /// Samples whose radiance was not finite and non-negative, dropped before the film.
    pub dropped_samples: u64,
}

/// Renders samples of one scene with one set of settings.
pub struct GpuRenderer<'a> {
    gpu: &'a Gpu,
    scene: &'a GpuScene,
    program: &'a Program,
    globals: Globals,
    max_depth: Option<u32>,
    uniform: wgpu::Buffer,
    counters: wgpu::Buffer,
    radiance: wgpu::Buffer,
    readback: wgpu::Buffer,
    counter_readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Pixels of the image, and of a tile.
    pixels: u32,
    tile: u32,
}

fn storage(gpu: &Gpu, label: &'static str, size: u64, usage: wgpu::BufferUsages) -> Result<wgpu::Buffer, GpuError> {
    let limit = gpu.max_binding();
    if size > limit {
        return Err(GpuError::TooLarge { what: label, bytes: size, limit });
    }
    Ok(gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: size.max(16), usage, mapped_at_creation: false }))
}

impl<'a> GpuRenderer<'a> {
    /// Prepares the kernels for `scene` with `settings` (its integrator's dome sampling must
    /// be the one the scene was uploaded with).
    pub fn new(gpu: &'a Gpu, scene: &'a GpuScene, settings: &RenderSettings) -> Result<Self, GpuError> {
        crate::upload::check_supported_settings(settings)?;
        let program = gpu.program()?;
        let mut globals = scene.globals;
        globals.seed = [settings.seed as u32, (settings.seed >> 32) as u32, 0, match settings.sampler {
            SamplerKind::Independent => 0,
            SamplerKind::Sobol => 1,
        }];
        let integrator = &settings.integrator;
        globals.path[0] = integrator.max_depth.unwrap_or(u32::MAX);
        globals.path[1] = integrator.rr_depth;
        globals.path[2] = u32::from(integrator.hide_emitters);
        let pixels = scene.width * scene.height;
        let tile = pixels.clamp(1, MAX_TILE);
        let n = u64::from(tile);
        let rw = wgpu::BufferUsages::STORAGE;
        let device = &gpu.device;
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let paths = storage(gpu, "paths", n * PATH_STATE_BYTES, rw)?;
        let shadows = storage(gpu, "shadow rays", n * SHADOW_RAY_BYTES, rw)?;
        let hits = storage(gpu, "hits", n * VEC4_BYTES, rw)?;
        let radiance = storage(gpu, "radiance", n * VEC4_BYTES, rw | wgpu::BufferUsages::COPY_SRC)?;
        let counters = storage(gpu, "counters", 16, rw | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST)?;
        let probe_in = storage(gpu, "probe input", 16, rw)?;
        let probe_out = storage(gpu, "probe output", 16, rw)?;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("radiance read-back"),
            size: n * VEC4_BYTES,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let counter_readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("counter read-back"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let rest = [&paths, &shadows, &hits, &radiance, &counters, &probe_in, &probe_out];
        let bind_group = bind_group(gpu, program, &uniform, scene, &rest);
        Ok(Self { gpu, scene, program, globals, max_depth: integrator.max_depth, uniform, counters, radiance, readback, counter_readback, bind_group, pixels, tile })
    }

    fn dispatch(&self, encoder: &mut wgpu::CommandEncoder, kernel: &str, paths: u32) {
        let workgroups = paths.div_ceil(WORKGROUP).max(1);
        let x = workgroups.min(32768);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(kernel), timestamp_writes: None });
        pass.set_pipeline(self.program.pipeline(kernel));
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups(x, workgroups.div_ceil(x), 1);
    }

    fn bounce(&self, encoder: &mut wgpu::CommandEncoder, paths: u32) {
        encoder.clear_buffer(&self.counters, 0, Some(4));
        self.dispatch(encoder, "extend", paths);
        self.dispatch(encoder, "shade", paths);
        self.dispatch(encoder, "shadow", paths);
    }

    /// Renders at most `paths` pixels at once (default and upper bound 2^20): less GPU
    /// memory, more kernel launches; the image is the same bit for bit.
    pub fn set_tile_size(&mut self, paths: u32) {
        self.tile = paths.clamp(1, self.tile);
    }

    /// Adds samples `samples` of every pixel to `acc` (of the scene's image size), as the
    /// CPU's `render_samples` does: each sample's radiance through the same finite guard.
    pub fn render_samples(&mut self, samples: Range<u32>, acc: &mut AccumulationImage) -> Result<GpuRenderStats, GpuError> {
        if samples.is_empty() {
            return Err(RenderError::NoSamples.into());
        }
        if (acc.width, acc.height) != (self.scene.width, self.scene.height) {
            return Err(RenderError::AccumulationSize { acc_width: acc.width, acc_height: acc.height, width: self.scene.width, height: self.scene.height }.into());
        }
        let start = Instant::now();
        let mut stats = GpuRenderStats::default();
        let device = &self.gpu.device;
        let queue = &self.gpu.queue;
        queue.write_buffer(&self.counters, 0, &[0u8; 16]);
        for s in samples {
            for first in (0..self.pixels).step_by(self.tile as usize) {
                let paths = self.tile.min(self.pixels - first);
                let pixels = &mut acc.pixels[first as usize..(first + paths) as usize];
                stats.dropped_samples += self.render_tile(s, first, paths, pixels)?;
            }
            stats.samples += u64::from(self.pixels);
        }
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("counters") });
        encoder.copy_buffer_to_buffer(&self.counters, 0, &self.counter_readback, 0, 16);
        queue.submit([encoder.finish()]);
        let counters = self.read_counters()?;
        stats.rays = u64::from(counters[1]);
        stats.shadow_rays = u64::from(counters[2]);
        stats.time = start.elapsed();
        Ok(stats)
    }

    /// Sample `s` of the `paths` pixels from `first` on, added to `pixels`; returns how many
    /// were dropped as not finite.
    fn render_tile(&self, s: u32, first: u32, paths: u32, pixels: &mut [skyport::film::PixelAccumulator]) -> Result<u64, GpuError> {
        let device = &self.gpu.device;
        let queue = &self.gpu.queue;
        let mut globals = self.globals;
        globals.seed[2] = s;
        globals.tile = [first, paths, 0, 0];
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&globals));
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sample") });
        self.dispatch(&mut encoder, "generate", paths);
        match self.max_depth {
            Some(depth) => {
                for _ in 0..depth {
                    self.bounce(&mut encoder, paths);
                }
            }
            None => {
                // Unbounded: bounce until no path is left (Russian roulette ends them).
                loop {
                    for _ in 0..BOUNCES_PER_CHECK {
                        self.bounce(&mut encoder, paths);
                    }
                    encoder.copy_buffer_to_buffer(&self.counters, 0, &self.counter_readback, 0, 16);
                    queue.submit([encoder.finish()]);
                    let alive = self.read_counters()?[0];
                    encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sample") });
                    if alive == 0 {
                        break;
                    }
                }
            }
        }
        self.dispatch(&mut encoder, "finish", paths);
        encoder.copy_buffer_to_buffer(&self.radiance, 0, &self.readback, 0, u64::from(paths) * VEC4_BYTES);
        queue.submit([encoder.finish()]);
        if let Some(error) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Shader(error.to_string()));
        }
        let values = read_buffer(self.gpu, &self.readback)?;
        let values: &[[f32; 4]] = bytemuck::cast_slice(&values);
        let mut dropped = 0;
        for (pixel, v) in pixels.iter_mut().zip(values) {
            let l = Rgb::new(v[0], v[1], v[2]);
            // Guard at the sample boundary: no NaN or Inf ever reaches a pixel.
            if l.is_finite() && l.min_element() >= 0.0 {
                pixel.add(l);
            } else {
                dropped += 1;
                pixel.add(Rgb::ZERO);
            }
        }
        Ok(dropped)
    }

    fn read_counters(&self) -> Result<[u32; 4], GpuError> {
        let bytes = read_buffer(self.gpu, &self.counter_readback)?;
        let words: &[u32] = bytemuck::cast_slice(&bytes);
        Ok([words[0], words[1], words[2], words[3]])
    }
}

/// The bind group of the kernels: the uniform, the scene's buffers, then `rest` (bindings
/// 12 and up).
pub(crate) fn bind_group(gpu: &Gpu, program: &Program, uniform: &wgpu::Buffer, scene: &GpuScene, rest: &[&wgpu::Buffer]) -> wgpu::BindGroup {
    let buffers: Vec<&wgpu::Buffer> = std::iter::once(uniform).chain(scene.buffers.iter()).chain(rest.iter().copied()).collect();
    assert_eq!(buffers.len() as u32, BINDINGS, "one buffer per binding");
    let entries: Vec<wgpu::BindGroupEntry> =
        buffers.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("skyport"), layout: &program.layout, entries: &entries })
}

/// The contents of a mappable buffer, once the GPU has written it.
pub(crate) fn read_buffer(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    let slice = buffer.slice(..);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = sender.send(r);
    });
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Readback(e.to_string()))?;
    receiver.recv().map_err(|e| GpuError::Readback(e.to_string()))?.map_err(|e| GpuError::Readback(e.to_string()))?;
    let data = slice.get_mapped_range().map_err(|e| GpuError::Readback(e.to_string()))?.to_vec();
    buffer.unmap();
    Ok(data)
}
