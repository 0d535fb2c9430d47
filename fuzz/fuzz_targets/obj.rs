//! libFuzzer entry point: [`skyport_fuzz::obj`] on every input.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| skyport_fuzz::obj(data));
