//! libFuzzer entry point: [`skyport_fuzz::pbrt`] on every input.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| skyport_fuzz::pbrt(data));
