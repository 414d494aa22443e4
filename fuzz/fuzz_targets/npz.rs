//! `.npz` archives (zip + npy): AMASS-style clips and SMPL-X model files.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let _ = signbot_motion_io::amass_npz_from_bytes(data, Path::new("fuzz.npz"));
    let _ = signbot_motion_io::smplx_model_from_bytes(data, Path::new("SMPLX_FUZZ.npz"));
});
