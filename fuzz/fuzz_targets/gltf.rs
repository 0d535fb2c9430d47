//! libFuzzer entry point: [`skyport_fuzz::gltf`] on every input.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| skyport_fuzz::gltf(data));
