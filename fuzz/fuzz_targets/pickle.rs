//! SignAvatars-style pickles (plain or gzip-wrapped) through the restricted pickle VM.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let _ = signbot_motion_io::signavatars_from_bytes(data, Path::new("fuzz.pkl"));
});
