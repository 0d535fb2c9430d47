//! The GPU draws the CPU sampler's random numbers, bit for bit, for both kinds.

mod common;

use skyport::sampler::{Sampler, SamplerKind};
use skyport_gpu::{probe, GpuScene};

#[test]
fn gpu_sampler_draws_the_cpu_samplers_numbers_bit_for_bit() {
    let gpu = common::gpu();
    let scene = common::demo(16, 16);
    let uploaded = GpuScene::new(&gpu, &scene, &skyport::integrator::DomeSampling::dome()).unwrap();
    for kind in SamplerKind::ALL {
        for seed in [0u64, 7, 0x1234_5678_9abc_def0] {
            let draws = probe::sampler_draws(&gpu, &uploaded, kind, seed, 500).unwrap();
            for (i, gpu_draw) in draws.iter().enumerate() {
                let i = i as u32;
                let mut s = Sampler::new(kind, seed, i % 61, i / 61, i * 7 + 3);
                let (a, b, c, d, e) = (s.next_1d(), s.next_2d(), s.next_u64(), s.next_1d(), s.next_2d());
                let cpu = [a.to_bits(), b.x.to_bits(), b.y.to_bits(), c as u32, (c >> 32) as u32, d.to_bits(), e.x.to_bits(), e.y.to_bits()];
                assert_eq!(*gpu_draw, cpu, "{kind:?}, seed {seed}, sample {i}");
            }
        }
    }
}
