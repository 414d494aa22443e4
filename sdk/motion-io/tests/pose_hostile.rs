//! Hostile `.pose` inputs: every one gives an `Err` whose message names the file and what is
//! wrong, never a panic, and absurd counts in a small file never make the reader allocate in
//! proportion to the counts.
//!
//! The cuts use a real MediaPipe-holistic recording (`tests/fixtures/pose/real/gss_beta.pose`,
//! 6 frames, a 14.9 kB header; see the README there); the absurd counts a file of a few hundred
//! bytes built here in the documented v0.2 layout.

use std::alloc::{GlobalAlloc, Layout, System};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use signbot_motion_io::{MotionError, PoseKeypoints};

/// The system allocator, recording the largest single request since the last reset.
struct Largest;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static ALLOCATOR: Largest = Largest;

/// Serializes the allocation-measuring sections (the other tests of this binary allocate well
/// under the bound, so they cannot disturb a measurement).
static MEASURE: Mutex<()> = Mutex::new(());

/// The largest single allocation a reader may make on a few-hundred-byte file: a little over
/// what one component's `u16` point count can ask for up front (65 535 names).
const ALLOCATION_BOUND: usize = 2 << 20;

fn real_file() -> (Vec<u8>, PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/pose/real/gss_beta.pose");
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (bytes, path)
}

/// Parses `bytes` under the name `name`; the error and its message with the file's name replaced
/// by `<file>`, or a test failure naming `name` if the reader accepts the file, panics, or does
/// not name the file.
fn refused(bytes: &[u8], name: &str) -> (MotionError, String) {
    let file = PathBuf::from(format!("hostile/{name}.pose"));
    let result = catch_unwind(AssertUnwindSafe(|| PoseKeypoints::from_bytes(bytes, &file)));
    match result {
        Err(_) => panic!("{name}: the reader panicked"),
        Ok(Ok(_)) => panic!("{name}: accepted"),
        Ok(Err(e)) => {
            let msg = e.to_string();
            assert!(
                msg.contains(&file.display().to_string()),
                "{name}: the message does not name the file: {msg}"
            );
            assert_eq!(e.file(), file, "{name}");
            // What the message says besides the file name (which holds words of the case).
            let rest = msg.replace(&file.display().to_string(), "<file>");
            (e, rest)
        }
    }
}

/// The byte offset where the body starts (after the header) in a v0.2 file.
fn header_len(bytes: &[u8]) -> usize {
    let file = Path::new("real.pose");
    PoseKeypoints::from_bytes(bytes, file)
        .unwrap()
        .header
        .encoded_len()
}

#[test]
fn the_real_file_reads_and_its_header_length_is_where_the_body_starts() {
    let (bytes, path) = real_file();
    let pose = PoseKeypoints::from_bytes(&bytes, &path).unwrap();
    let body = 10 + 4 * (pose.data.len() + pose.confidence.len());
    assert_eq!(header_len(&bytes) + body, bytes.len());
    assert_eq!(
        (pose.frames, pose.people, pose.points, pose.dims),
        (6, 1, 586, 3)
    );
}

/// The cuts of the header: every byte of its first 3000 bytes (version, dimensions, the whole
/// `POSE_LANDMARKS` component, the start of `FACE_LANDMARKS`) and of its last 1000 (the end of
/// `POSE_WORLD_LANDMARKS`), every 11th byte in between (all residues mod 2 and 4 come up), and
/// the header's full length. Every byte of the 14.9 kB header would be 15 000 parses of up to
/// 15 kB each: about a minute in a debug build, for cuts that repeat the same string and `u16`
/// reads.
fn header_cuts(end: usize) -> Vec<usize> {
    (0..=end)
        .filter(|&c| c < 3000 || c + 1000 > end || c % 11 == 0)
        .collect()
}

#[test]
fn truncation_in_the_header_is_an_error_naming_the_part() {
    let (bytes, _) = real_file();
    let end = header_len(&bytes);
    assert!(end > 10_000, "header of {end} bytes");
    let cuts = header_cuts(end);
    assert!(cuts.len() > 4500 && cuts.contains(&end));
    for cut in cuts {
        let (e, msg) = refused(&bytes[..cut], &format!("header_cut_{cut}"));
        assert!(
            matches!(e, MotionError::Truncated { .. }),
            "cut at {cut}: not a truncation: {msg}"
        );
        assert!(msg.contains("truncated: "), "cut at {cut}: {msg}");
    }
    // The message says what was being read.
    for (cut, what) in [
        (3, "version"),
        (5, "width"),
        (9, "depth"),
        (11, "component count"),
        (13, "component 0 name"),
        (end - 1, "component 4 (`POSE_WORLD_LANDMARKS`) colours"),
        (end, "fps"),
    ] {
        let (_, msg) = refused(&bytes[..cut], &format!("cut_in_{what}"));
        assert!(msg.contains(what), "cut at {cut}: no `{what}` in {msg}");
    }
}

#[test]
fn truncation_at_body_boundaries_is_an_error_naming_the_part() {
    let (bytes, path) = real_file();
    let pose = PoseKeypoints::from_bytes(&bytes, &path).unwrap();
    let h = header_len(&bytes);
    let data = 4 * pose.data.len();
    let conf = 4 * pose.confidence.len();
    let frame = 4 * pose.points * pose.dims;
    let cases = [
        (h + 2, "fps"),
        (h + 4, "frame count"),
        (h + 7, "frame count"),
        (h + 8, "people count"),
        (h + 9, "people count"),
        (h + 10, "data"),
        (h + 10 + frame, "data"),
        (h + 10 + data - 1, "data"),
        (h + 10 + data, "confidence"),
        (h + 10 + data + conf / 2, "confidence"),
        (h + 10 + data + conf - 1, "confidence"),
    ];
    for (cut, what) in cases {
        let (e, msg) = refused(&bytes[..cut], &format!("body_cut_{}", cut - h));
        assert!(
            matches!(e, MotionError::Truncated { .. }),
            "cut at body byte {}: {msg}",
            cut - h
        );
        assert!(
            msg.contains(what),
            "cut at body byte {}: no `{what}` in {msg}",
            cut - h
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    let (_, msg) = refused(&longer, "one_byte_too_many");
    assert!(msg.contains("1 bytes after the confidences"), "{msg}");
}

#[test]
fn unknown_versions_are_errors_naming_the_version() {
    let (bytes, _) = real_file();
    for (version, shown) in [
        (0.3f32, "0.3"),
        (f32::NAN, "NaN"),
        (0.0, "0"),
        (-0.2, "-0.2"),
    ] {
        let mut b = bytes.clone();
        b[..4].copy_from_slice(&version.to_le_bytes());
        let (e, msg) = refused(&b, &format!("version_{shown}"));
        assert!(
            matches!(e, MotionError::UnsupportedVersion { .. }),
            "{shown}: {msg}"
        );
        assert!(
            msg.contains(&format!("unsupported pose version {shown}")),
            "{shown}: {msg}"
        );
    }
}

/// A small v0.2 file: one component `BODY` (`XYZC`) of `names.len()` points, one limb, one
/// colour; then fps, `frames`, `people` and exactly `values` floats of body.
fn small_file(points: u16, frames: u32, people: u16, values: usize) -> Vec<u8> {
    let mut b = Vec::new();
    let s = |b: &mut Vec<u8>, t: &str| {
        b.extend_from_slice(&(t.len() as u16).to_le_bytes());
        b.extend_from_slice(t.as_bytes());
    };
    b.extend_from_slice(&0.2f32.to_le_bytes());
    for v in [640u16, 480, 0, 1] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    s(&mut b, "BODY");
    s(&mut b, "XYZC");
    for v in [points, 1, 1] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for p in 0..points.min(2) {
        s(&mut b, &format!("P{p}"));
    }
    for v in [0u16, 1, 255, 0, 0] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&25.0f32.to_le_bytes());
    b.extend_from_slice(&frames.to_le_bytes());
    b.extend_from_slice(&people.to_le_bytes());
    for i in 0..values {
        b.extend_from_slice(&(0.5 + i as f32).to_le_bytes());
    }
    b
}

/// `refused`, asserting that no single allocation exceeded [`ALLOCATION_BOUND`].
fn refused_small(bytes: &[u8], name: &str) -> String {
    assert!(bytes.len() < 400, "{name}: {} bytes", bytes.len());
    let _guard = MEASURE.lock().unwrap_or_else(|e| e.into_inner());
    LARGEST.store(0, Ordering::Relaxed);
    let (_, msg) = refused(bytes, name);
    let largest = LARGEST.load(Ordering::Relaxed);
    assert!(
        largest <= ALLOCATION_BOUND,
        "{name}: a {largest}-byte allocation for a {}-byte file",
        bytes.len()
    );
    msg
}

#[test]
fn the_small_file_is_valid_as_built() {
    // 2 frames × 1 person × 2 points: 12 coordinates and 4 confidences.
    let b = small_file(2, 2, 1, 16);
    let pose = PoseKeypoints::from_bytes(&b, Path::new("small.pose")).unwrap();
    assert_eq!(
        (pose.frames, pose.people, pose.points, pose.dims),
        (2, 1, 2, 3)
    );
    assert_eq!(pose.point(1, 0, 1), Some(&[9.5f32, 10.5, 11.5][..]));
    assert_eq!(pose.to_bytes(), b);
}

#[test]
fn absurd_counts_in_a_small_file_are_errors_without_huge_allocations() {
    // u32 frame count of 4e9 (and the maximum): the data would be tens of gigabytes.
    for frames in [4_000_000_000u32, u32::MAX] {
        let msg = refused_small(&small_file(2, frames, 1, 16), &format!("frames_{frames}"));
        assert!(msg.contains(&format!("{frames} frames")), "{msg}");
        assert!(msg.contains("truncated"), "{msg}");
    }
    // u16 people 65535 × 4e9 frames.
    let msg = refused_small(&small_file(2, 4_000_000_000, 65535, 16), "people_65535");
    assert!(msg.contains("truncated"), "{msg}");
    // A u16 point count of 65535 with two names in the file.
    let msg = refused_small(&small_file(65535, 2, 1, 16), "points_65535");
    assert!(msg.contains("point") && msg.contains("name"), "{msg}");
    // Limb, colour and component counts of 65535.
    let mut b = small_file(2, 2, 1, 16);
    let counts = 4 + 8 + 6 + 6; // version, dims + component count, name, format
    b[counts + 2..counts + 4].copy_from_slice(&65535u16.to_le_bytes());
    let msg = refused_small(&b, "limbs_65535");
    assert!(msg.contains("limbs") || msg.contains("colours"), "{msg}");
    let mut b = small_file(2, 2, 1, 16);
    b[counts + 4..counts + 6].copy_from_slice(&65535u16.to_le_bytes());
    let msg = refused_small(&b, "colours_65535");
    assert!(msg.contains("colours"), "{msg}");
    let mut b = small_file(2, 2, 1, 16);
    b[10..12].copy_from_slice(&65535u16.to_le_bytes());
    let msg = refused_small(&b, "components_65535");
    assert!(msg.contains("truncated"), "{msg}");
    // A string length of 65535.
    let mut b = small_file(2, 2, 1, 16);
    b[12..14].copy_from_slice(&65535u16.to_le_bytes());
    let msg = refused_small(&b, "name_65535");
    assert!(msg.contains("component 0 name"), "{msg}");
}

#[test]
fn nan_coordinates_on_an_unmasked_point_are_an_error_naming_frame_and_index() {
    let (bytes, path) = real_file();
    let pose = PoseKeypoints::from_bytes(&bytes, &path).unwrap();
    // An unmasked point of the last frame.
    let f = pose.frames - 1;
    let k = (0..pose.points)
        .find(|&k| pose.point(f, 0, k).is_some())
        .unwrap();
    let value_index = ((f * pose.people) * pose.points + k) * pose.dims + 1;
    let at = header_len(&bytes) + 10 + 4 * value_index;
    let mut b = bytes.clone();
    b[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let (e, msg) = refused(&b, "nan_unmasked");
    match e {
        MotionError::NonFinite {
            key, frame, index, ..
        } => {
            assert_eq!(key, "data");
            assert_eq!(frame, f);
            assert_eq!(index, k * pose.dims + 1);
        }
        other => panic!("not a NonFinite error: {other}"),
    }
    assert!(msg.contains("`data` is not finite"), "{msg}");
    // On a masked point the same NaN is pose-format's business as usual (it is masked).
    let masked = (0..pose.points)
        .find(|&k| pose.point(f, 0, k).is_none())
        .unwrap();
    let at = header_len(&bytes) + 10 + 4 * (((f * pose.people) * pose.points + masked) * pose.dims);
    let mut b = bytes.clone();
    b[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let read = PoseKeypoints::from_bytes(&b, &path).unwrap();
    assert!(read.is_masked(f, 0, masked));
}

#[test]
fn nan_confidence_is_an_error() {
    let (bytes, path) = real_file();
    let pose = PoseKeypoints::from_bytes(&bytes, &path).unwrap();
    let at = header_len(&bytes) + 10 + 4 * pose.data.len() + 4 * 7;
    let mut b = bytes.clone();
    b[at..at + 4].copy_from_slice(&f32::INFINITY.to_le_bytes());
    let (_, msg) = refused(&b, "inf_confidence");
    assert!(
        msg.contains("`confidence` is not finite at frame 0, index 7"),
        "{msg}"
    );
}

#[test]
fn all_points_masked_reads_as_pose_format_reads_it() {
    // pose-format reads such a file (every point masked); so does signbot, with every point
    // masked whatever the coordinates hold. A consumer that needs keypoints decides.
    let (bytes, path) = real_file();
    let pose = PoseKeypoints::from_bytes(&bytes, &path).unwrap();
    let conf_at = header_len(&bytes) + 10 + 4 * pose.data.len();
    let mut b = bytes.clone();
    b[conf_at..].fill(0);
    for v in b[header_len(&bytes) + 10..conf_at].chunks_exact_mut(4) {
        v.copy_from_slice(&f32::NAN.to_le_bytes());
    }
    let read = PoseKeypoints::from_bytes(&b, &path).unwrap();
    for f in 0..read.frames {
        for k in 0..read.points {
            assert!(read.point(f, 0, k).is_none(), "frame {f} point {k}");
        }
    }
}

#[test]
fn zero_people_is_an_error_that_says_so() {
    let (bytes, _) = real_file();
    let h = header_len(&bytes);
    let mut b = bytes[..h + 10].to_vec();
    b[h + 8..h + 10].copy_from_slice(&0u16.to_le_bytes());
    let (_, msg) = refused(&b, "zero_count");
    assert!(
        msg.contains("people"),
        "the message does not say that there are 0 people: {msg}"
    );
    // v0.2 with zero frames.
    let mut b = bytes[..h + 10].to_vec();
    b[h + 4..h + 8].copy_from_slice(&0u32.to_le_bytes());
    let (e, msg) = refused(&b, "zero_t");
    assert!(matches!(e, MotionError::NoFrames { .. }), "{msg}");
}

#[test]
fn bad_frame_rates_are_errors() {
    let (bytes, _) = real_file();
    let h = header_len(&bytes);
    // Absurdly low and high rates too (FPS_RANGE): 1e-6 fps would stretch a clip to years.
    for fps in [0.0f32, -25.0, f32::NAN, f32::INFINITY, 1e-6, 1e30] {
        let mut b = bytes.clone();
        b[h..h + 4].copy_from_slice(&fps.to_le_bytes());
        let (e, msg) = refused(&b, &format!("fps_{fps}"));
        assert!(matches!(e, MotionError::BadFps { .. }), "{fps}: {msg}");
    }
}

#[test]
fn a_header_without_points_is_an_error() {
    let mut b = small_file(0, 1, 1, 0);
    // No point names were written for 0 points; keep the limb and colour out too.
    let counts = 4 + 8 + 6 + 6;
    b[counts + 2..counts + 6].fill(0);
    b.drain(counts + 6..counts + 6 + 14);
    let (_, msg) = refused(&b, "no_points");
    assert!(msg.contains("0 points"), "{msg}");
}

#[test]
fn the_allocation_probe_sees_a_large_allocation() {
    let _guard = MEASURE.lock().unwrap_or_else(|e| e.into_inner());
    LARGEST.store(0, Ordering::Relaxed);
    let v = std::hint::black_box(vec![1u8; ALLOCATION_BOUND + 1]);
    assert!(LARGEST.load(Ordering::Relaxed) > ALLOCATION_BOUND);
    drop(v);
}
