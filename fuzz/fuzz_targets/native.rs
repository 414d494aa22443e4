//! signbot's own clip and reference files (JSON and binary), and format detection.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let file = Path::new("fuzz.sbm");
    let _ = signbot_motion_io::detect_from_bytes(data, file);
    let _ = signbot_motion_io::clip_from_bytes(data, file);
    let _ = signbot_motion_io::reference_from_bytes(data, file);
});
