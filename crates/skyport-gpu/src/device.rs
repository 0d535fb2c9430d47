//! The adapter and device the backend runs on.

use std::sync::OnceLock;

use crate::shader::Program;
use crate::GpuError;

/// A wgpu device with its queue, on the first adapter wgpu finds (a discrete GPU before an
/// integrated one before a software one).
pub struct Gpu {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
    /// The kernels, compiled once per device (seconds on a software adapter).
    program: OnceLock<Program>,
}

impl Gpu {
    /// Opens the best adapter on Vulkan, then GL (lavapipe and llvmpipe are both software
    /// adapters of Mesa); [`GpuError::NoAdapter`] where there is none.
    pub fn new() -> Result<Self, GpuError> {
        pollster::block_on(Self::open())
    }

    async fn open() -> Result<Self, GpuError> {
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
        descriptor.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
        let instance = wgpu::Instance::new(descriptor);
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|_| GpuError::NoAdapter)?;
        let info = adapter.get_info();
        // The kernels bind the whole scene at once: ask for what the adapter can give.
        let limits = adapter.limits();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("skyport"),
                required_features: wgpu::Features::empty(),
                required_limits: limits.clone(),
                memory_hints: wgpu::MemoryHints::Performance,
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::Device { adapter: info.name.clone(), reason: e.to_string() })?;
        Ok(Self { device, queue, info, limits, program: OnceLock::new() })
    }

    /// The adapter's name, device type and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)
    /// (Cpu, Vulkan)`.
    pub fn description(&self) -> String {
        format!("{} ({:?}, {:?})", self.info.name, self.info.device_type, self.info.backend)
    }

    /// Whether the adapter is a software rasteriser on the CPU (lavapipe, llvmpipe).
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// The compiled kernels, built on first use.
    pub(crate) fn program(&self) -> Result<&Program, GpuError> {
        if let Some(program) = self.program.get() {
            return Ok(program);
        }
        let program = Program::new(self)?;
        Ok(self.program.get_or_init(|| program))
    }

    pub(crate) fn max_binding(&self) -> u64 {
        self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size)
    }

    pub(crate) fn max_storage_buffers(&self) -> u32 {
        self.limits.max_storage_buffers_per_shader_stage
    }
}
