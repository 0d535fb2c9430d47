//! libFuzzer entry point: [`skyport_fuzz::ply`] on every input.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| skyport_fuzz::ply(data));
