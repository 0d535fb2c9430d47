//! The WGSL program (one module of every kernel), its bind group layout and pipelines.

use crate::device::Gpu;
use crate::GpuError;

/// The kernels of the module, by entry point.
pub(crate) const KERNELS: [&str; 10] =
    ["generate", "extend", "shade", "shadow", "finish", "probe_sampler", "probe_dome", "probe_dome_pdf", "probe_bsdf", "probe_hit"];

/// Bindings of the one bind group: 0 the globals (uniform), 1..=9 the scene (read), 10..=14
/// the wavefront's state (read-write), 15 the probes' input (read), 16 their output: 16
/// storage buffers, what GL adapters bind.
pub(crate) const BINDINGS: u32 = 17;

fn source() -> String {
    let matrix = portal_sampling::sobol::generator_matrix(1).expect("Sobol dimension 1 exists");
    let words: Vec<String> = matrix.iter().map(|w| format!("{w:#010x}u")).collect();
    let mut s = format!(
        "// Generated from portal_sampling::sobol::generator_matrix(1).\nconst SOBOL_MATRIX_1: array<u32, 32> = array<u32, 32>({});\n\n",
        words.join(", ")
    );
    for part in [
        include_str!("shaders/rng.wgsl"),
        include_str!("shaders/scene.wgsl"),
        include_str!("shaders/geometry.wgsl"),
        include_str!("shaders/sampling.wgsl"),
        include_str!("shaders/bsdf.wgsl"),
        include_str!("shaders/path.wgsl"),
        include_str!("shaders/probe.wgsl"),
    ] {
        s.push_str(part);
        s.push('\n');
    }
    s
}

/// The compiled program.
pub(crate) struct Program {
    pub(crate) layout: wgpu::BindGroupLayout,
    pipelines: Vec<wgpu::ComputePipeline>,
}

impl Program {
    pub(crate) fn new(gpu: &Gpu) -> Result<Self, GpuError> {
        let storage_buffers = BINDINGS - 1;
        if gpu.max_storage_buffers() < storage_buffers {
            return Err(GpuError::Unsupported(format!(
                "this adapter, which binds {} storage buffers per shader where the kernels need {storage_buffers}",
                gpu.max_storage_buffers()
            )));
        }
        let device = &gpu.device;
        // A validation error of the program is reported, not raised as a panic.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("skyport kernels"),
            source: wgpu::ShaderSource::Wgsl(source().into()),
        });
        let entries: Vec<wgpu::BindGroupLayoutEntry> = (0..BINDINGS)
            .map(|binding| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: if binding == 0 {
                    wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None }
                } else {
                    let read_only = binding <= 9 || binding == 15;
                    wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only }, has_dynamic_offset: false, min_binding_size: None }
                },
                count: None,
            })
            .collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("skyport bindings"), entries: &entries });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skyport pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipelines = KERNELS
            .iter()
            .map(|entry| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
            })
            .collect();
        if let Some(error) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Shader(error.to_string()));
        }
        Ok(Self { layout, pipelines })
    }

    /// The pipeline of kernel `name` (one of [`KERNELS`]).
    pub(crate) fn pipeline(&self, name: &str) -> &wgpu::ComputePipeline {
        let i = KERNELS.iter().position(|k| *k == name).expect("a kernel of the module");
        &self.pipelines[i]
    }
}
