//! libFuzzer entry point: [`skyport_fuzz::image`] on every input.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| skyport_fuzz::image(data));
