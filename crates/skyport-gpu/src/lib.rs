//! skyport's GPU backend: the CPU renderer's path tracer (next-event estimation with MIS,
//! Russian roulette, Mitsuba 3's `max_depth`) as a wavefront of WGSL compute kernels on
//! wgpu, with the same dome and portal sampling and the same random numbers per (seed,
//! pixel, sample, decision), so that GPU and CPU images agree within their standard errors.
//!
//! - [`Gpu`]: an adapter and its device ([`Gpu::new`] says which, or that there is none).
//! - [`GpuScene`]: a [`skyport::scene::Scene`] uploaded: obvhs's CWBVH nodes as obvhs lays
//!   them out, triangles in BVH order, materials, textures, the dome with its sampling
//!   tables, the portals. What the backend does not cover yet is refused by name
//!   ([`GpuError::Unsupported`]), never rendered differently.
//! - [`GpuRenderer`]: renders samples of a [`GpuScene`] into the CPU's
//!   [`skyport::film::AccumulationImage`], so passes, merges and image output are the CPU's.
//! - [`probe`]: the shaders' sampling routines exposed to tests.

#![deny(missing_docs)]

mod device;
pub mod probe;
mod render;
mod shader;
mod upload;

pub use device::Gpu;
pub use render::{GpuRenderStats, GpuRenderer};
pub use upload::GpuScene;

/// Why the GPU backend cannot render.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter (GPU or software rasteriser such as lavapipe) is available.
    #[error("no GPU adapter found (wgpu saw none on Vulkan or GL; for a software one: apt-get install mesa-vulkan-drivers libvulkan1)")]
    NoAdapter,
    /// The adapter would not give a device.
    #[error("the GPU adapter '{adapter}' gave no device: {reason}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// What wgpu said.
        reason: String,
    },
    /// The scene or the settings use something the GPU backend does not cover yet.
    #[error("the GPU backend does not support {0} yet (render it with the CPU backend)")]
    Unsupported(String),
    /// A buffer is larger than the device lets a shader see at once.
    #[error("the scene's {what} need {bytes} bytes, more than the {limit} bytes this GPU binds")]
    TooLarge {
        /// What the buffer holds.
        what: &'static str,
        /// Its size.
        bytes: u64,
        /// The device's limit.
        limit: u64,
    },
    /// The BVH is deeper than the traversal stack.
    #[error("the BVH is {0} levels deep, more than the GPU traversal's stack of 32")]
    TooDeep(u32),
    /// The WGSL program did not compile on this device (a bug of the backend).
    #[error("the GPU kernels do not compile on this device: {0}")]
    Shader(String),
    /// Reading results back from the GPU failed.
    #[error("reading back from the GPU failed: {0}")]
    Readback(String),
    /// The render settings are not valid.
    #[error(transparent)]
    Render(#[from] skyport::render::RenderError),
}
