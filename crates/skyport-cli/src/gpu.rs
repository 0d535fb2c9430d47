//! `--backend gpu`: the GPU backend (crate `skyport-gpu`, in builds with the `gpu` feature)
//! behind the render loop's [`Backend`].

use anyhow::Result;
use clap::ValueEnum;
use skyport::render::RenderSettings;
use skyport::scene::Scene;

use crate::checkpoint::Backend;

/// Which processor renders.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum BackendKind {
    /// The CPU renderer (every feature).
    #[default]
    Cpu,
    /// The GPU backend (wgpu; diffuse triangle and sphere scenes, dome and portal sampling
    /// by area or solid angle; refuses anything else by name).
    Gpu,
}

#[cfg(feature = "gpu")]
mod enabled {
    use std::ops::Range;
    use std::sync::atomic::AtomicBool;

    use anyhow::{bail, Result};
    use skyport::film::AccumulationImage;
    use skyport::render::{Progress, RenderSettings, RenderStats};
    use skyport::scene::Scene;
    use skyport_gpu::{Gpu, GpuRenderer, GpuScene};

    use crate::checkpoint::Backend;

    /// The device and the scene on it.
    pub struct GpuState {
        gpu: Gpu,
        scene: GpuScene,
    }

    /// Opens the GPU (printing the adapter) and uploads `scene` for `settings`.
    pub fn open(scene: &Scene, settings: &RenderSettings) -> Result<GpuState> {
        let gpu = Gpu::new()?;
        eprintln!("GPU backend on {}", gpu.description());
        let uploaded = GpuScene::new(&gpu, scene, &settings.integrator.dome_sampling)?;
        eprintln!("uploaded {} triangles ({:.1} MB)", uploaded.triangles, uploaded.bytes as f64 / 1e6);
        Ok(GpuState { gpu, scene: uploaded })
    }

    /// Samples `samples` of every pixel on `renderer`, into `acc`, with their stats as the
    /// CPU's report them (CPU time: the process's meanwhile).
    fn render_samples(renderer: &mut GpuRenderer<'_>, samples: Range<u32>, acc: &mut AccumulationImage) -> Result<RenderStats, skyport_gpu::GpuError> {
        let cpu_start = skyport::cpu_time::process_cpu_time();
        let s = renderer.render_samples(samples, acc)?;
        Ok(RenderStats {
            time: s.time,
            cpu_time: skyport::cpu_time::cpu_time_since(cpu_start),
            samples: s.samples,
            rays: s.rays,
            shadow_rays: s.shadow_rays,
            dropped_samples: s.dropped_samples,
        })
    }

    struct GpuBackend<'a> {
        renderer: GpuRenderer<'a>,
        height: u64,
    }

    impl Backend for GpuBackend<'_> {
        fn render(&mut self, samples: Range<u32>, acc: &mut AccumulationImage, _cancel: &AtomicBool, progress: &dyn Progress) -> Result<RenderStats> {
            let (lo, hi) = acc.sample_counts();
            if lo != hi {
                bail!("the GPU backend continues only renders whose pixels hold equal sample counts (this one holds {lo} to {hi}): finish it with --backend cpu");
            }
            let start = samples.start.saturating_add(lo);
            if start >= samples.end {
                return Ok(RenderStats::default());
            }
            let s = render_samples(&mut self.renderer, start..samples.end, acc)?;
            progress.rows_done(self.height, self.height, s.rays + s.shadow_rays);
            Ok(s)
        }
    }

    /// The GPU alone, as `bench`'s pass renderer (it uploads each strategy's scene itself).
    pub struct GpuDevice(Gpu);

    /// Opens the GPU, printing the adapter.
    pub fn device() -> Result<GpuDevice> {
        let gpu = Gpu::new()?;
        eprintln!("GPU backend on {}", gpu.description());
        Ok(GpuDevice(gpu))
    }

    impl skyport::experiment::PassRenderer for GpuDevice {
        fn render_for(
            &self,
            scene: &Scene,
            settings: &RenderSettings,
            passes: Range<u32>,
            budget: std::time::Duration,
            acc: &mut AccumulationImage,
            progress: &dyn Progress,
        ) -> std::result::Result<(u32, RenderStats), skyport::experiment::ExperimentError> {
            let fail = |e: skyport_gpu::GpuError| skyport::experiment::ExperimentError::Backend(e.to_string());
            let uploaded = GpuScene::new(&self.0, scene, &settings.integrator.dome_sampling).map_err(fail)?;
            let mut renderer = GpuRenderer::new(&self.0, &uploaded, settings).map_err(fail)?;
            let height = u64::from(uploaded.size().1);
            skyport::render::passes_within(settings.spp, passes, budget, |samples| {
                let s = render_samples(&mut renderer, samples, acc).map_err(fail)?;
                progress.rows_done(height, height, s.rays + s.shadow_rays);
                Ok(s)
            })
        }
    }

    /// The render loop's backend on the GPU.
    pub fn backend<'a>(state: &'a GpuState, settings: &RenderSettings) -> Result<Box<dyn Backend + 'a>> {
        let renderer = GpuRenderer::new(&state.gpu, &state.scene, settings)?;
        Ok(Box::new(GpuBackend { renderer, height: u64::from(state.scene.size().1) }))
    }
}

#[cfg(not(feature = "gpu"))]
mod enabled {
    use anyhow::{bail, Result};
    use skyport::render::RenderSettings;
    use skyport::scene::Scene;

    use crate::checkpoint::Backend;

    /// Stands for the device in a build without the GPU backend.
    pub enum GpuState {}

    /// Says that this build has no GPU backend.
    pub fn open(_scene: &Scene, _settings: &RenderSettings) -> Result<GpuState> {
        open_error()
    }

    /// Stands for the device in a build without the GPU backend.
    pub enum GpuDevice {}

    /// Says that this build has no GPU backend.
    pub fn device() -> Result<GpuDevice> {
        open_error()
    }

    fn open_error<T>() -> Result<T> {
        bail!("this skyport was built without the GPU backend: build it with `cargo build --release -p skyport-cli --features gpu`")
    }

    impl skyport::experiment::PassRenderer for GpuDevice {
        fn render_for(
            &self,
            _scene: &Scene,
            _settings: &RenderSettings,
            _passes: std::ops::Range<u32>,
            _budget: std::time::Duration,
            _acc: &mut skyport::film::AccumulationImage,
            _progress: &dyn skyport::render::Progress,
        ) -> std::result::Result<(u32, skyport::render::RenderStats), skyport::experiment::ExperimentError> {
            match *self {}
        }
    }

    /// Never called: no [`GpuState`] exists.
    pub fn backend<'a>(state: &'a GpuState, _settings: &RenderSettings) -> Result<Box<dyn Backend + 'a>> {
        match *state {}
    }
}

pub use enabled::{device, GpuState};

/// Opens the GPU backend for `scene` rendered with `settings` (an error naming the cause
/// where there is no adapter, the scene uses what the backend does not cover, or the build
/// has no backend).
pub fn open(scene: &Scene, settings: &RenderSettings) -> Result<GpuState> {
    enabled::open(scene, settings)
}

/// The render loop's backend on an opened GPU.
pub fn backend<'a>(state: &'a GpuState, settings: &RenderSettings) -> Result<Box<dyn Backend + 'a>> {
    enabled::backend(state, settings)
}
