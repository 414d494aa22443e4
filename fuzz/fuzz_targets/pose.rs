//! pose-format `.pose` files: the header and body reader.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let _ = signbot_motion_io::PoseKeypoints::from_bytes(data, Path::new("fuzz.pose"));
});
