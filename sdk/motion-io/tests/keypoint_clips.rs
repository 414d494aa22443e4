//! Real signers as keypoint clips: every recording of spoken-to-signed's fingerspelling lexicon
//! (600 MediaPipe-holistic `.pose` files, `$SIGNBOT_FINGERSPELLING_LEXICON`, installed by
//! scripts/test.sh) converts into the signer frame, and what it holds is where a body is.

use std::path::PathBuf;

use signbot_core::motion::keypoints::{BodyPoint, KeypointScale};
use signbot_core::side::Side;
use signbot_motion_io::{read_keypoint_clip, read_motion, KeypointOptions, PoseKeypoints};

fn lexicon() -> PathBuf {
    PathBuf::from(std::env::var_os("SIGNBOT_FINGERSPELLING_LEXICON").expect(
        "SIGNBOT_FINGERSPELLING_LEXICON is not set: run scripts/test.sh, which installs \
         spoken-to-signed into target/pyenv and sets it",
    ))
}

fn recordings() -> Vec<(PathBuf, String)> {
    let dir = lexicon();
    let index = std::fs::read_to_string(dir.join("index.csv")).expect("index.csv");
    // index.csv lists some files once per spoken language (626 rows, 600 files).
    let mut seen = std::collections::BTreeSet::new();
    index
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .filter_map(|l| {
            let cols: Vec<&str> = l.split(',').collect();
            seen.insert(cols[0].to_owned())
                .then(|| (dir.join(cols[0]), cols[2].to_owned()))
        })
        .collect()
}

#[test]
fn every_lexicon_recording_becomes_a_keypoint_clip_in_the_signer_frame() {
    let files = recordings();
    assert_eq!(
        files.len(),
        600,
        "spoken-to-signed 0.4.0 lists 600 distinct recordings"
    );
    let mut widths = Vec::new();
    let mut palms = Vec::new();
    // The farthest landmark from the wrist [m] (an adult's open hand: about 0.2 m).
    let mut reaches = Vec::new();
    let mut implausible = Vec::new();
    let mut body_frames = 0usize;
    for (path, _language) in &files {
        let clip = read_keypoint_clip(path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(clip.scale, KeypointScale::Metric, "{}", path.display());
        assert!(clip.depth);
        for f in 0..clip.frames() {
            let w = clip.shoulder_width(f);
            widths.push(w);
            // The chin is above the shoulders' midpoint, the hips below, the signer's left
            // shoulder on the left (+y): counted, as MediaPipe loses the body in some frames.
            let chin = clip.body_point(f, BodyPoint::Chin);
            let l = clip.body_point(f, BodyPoint::LeftShoulder);
            let r = clip.body_point(f, BodyPoint::RightShoulder);
            let hip = clip.body_point(f, BodyPoint::LeftHip);
            body_frames += 1;
            if !(chin.z > 0.5 * (l.z + r.z) && hip.z < l.z - 0.2 && l.y > r.y) {
                implausible.push(format!("{} frame {f}", path.display()));
            }
            for side in [Side::Left, Side::Right] {
                if let Some(hand) = clip.hand(f, side) {
                    // A palm is 6–15 cm from the wrist to the middle finger's knuckle (adults:
                    // about 10 cm); the estimator's scale and depth errors stay inside that.
                    let palm = (nalgebra::Vector3::from(hand[9])
                        - nalgebra::Vector3::from(hand[0]))
                    .norm();
                    palms.push(palm);
                    let reach = hand
                        .iter()
                        .map(|p| {
                            (nalgebra::Vector3::from(*p) - nalgebra::Vector3::from(hand[0])).norm()
                        })
                        .fold(0.0, f64::max);
                    reaches.push(reach);
                }
            }
        }
    }
    widths.sort_by(f64::total_cmp);
    palms.sort_by(f64::total_cmp);
    let median = widths[widths.len() / 2];
    let palm = palms[palms.len() / 2];
    let (p1, p99) = (palms[palms.len() / 100], palms[palms.len() * 99 / 100]);
    eprintln!(
        "median shoulder width {median:.3} m; palm length median {palm:.3} m, 1st–99th \
         percentile {p1:.3}–{p99:.3} m over {} hand frames",
        palms.len()
    );
    reaches.sort_by(f64::total_cmp);
    let reach_max = reaches[reaches.len() - 1];
    eprintln!(
        "farthest landmark from the wrist: median {:.3} m, 99.9th percentile {:.3} m, max {reach_max:.3} m",
        reaches[reaches.len() / 2],
        reaches[reaches.len() * 999 / 1000]
    );
    // No landmark far off its hand (a depth scale blown up by a nearly edge-on palm was one).
    // (The reader drops hands with a landmark beyond 1.2 shoulder widths: about 0.5 m here.)
    assert!(reach_max < 0.6, "a landmark {reach_max} m from its wrist");
    assert!(reaches[reaches.len() / 2] < 0.3, "median reach");
    // Hands are nearer the camera than the shoulders that set the scale (perspective: larger);
    // MediaPipe's hand depth stays noisy after the palm-length constraint in a few frames.
    assert!(p1 > 0.03 && p99 < 0.3, "palm lengths {p1}–{p99} m");
    eprintln!(
        "{} of {body_frames} frames with an implausible body (chin, hips, sides), e.g. {:?}",
        implausible.len(),
        implausible.first()
    );
    assert!(
        implausible.len() * 100 < body_frames,
        "more than 1% implausible frames"
    );
    assert!(
        (0.25..0.5).contains(&median),
        "median shoulder width {median} m"
    );
    assert!((0.08..0.15).contains(&palm), "median palm length {palm} m");
}

#[test]
fn read_motion_reads_a_pose_file_as_keypoints() {
    let (path, _) = &recordings()[0];
    match read_motion(path).unwrap() {
        signbot_core::motion::HumanMotion::Keypoints(k) => assert!(k.frames() >= 2),
        other => panic!("read as {other:?}"),
    }
}

#[test]
fn without_world_landmarks_the_clip_is_normalized_by_the_shoulder_width() {
    let (path, _) = &recordings()[0];
    let mut pose = PoseKeypoints::read(path).unwrap();
    // Mask every world landmark: the image landmarks alone are used.
    let start = pose
        .header
        .point_index("POSE_WORLD_LANDMARKS", "NOSE")
        .unwrap();
    for f in 0..pose.frames {
        for p in start..start + 33 {
            pose.confidence[f * pose.points + p] = 0.0;
        }
    }
    let (clip, _) = pose
        .to_keypoint_clip(&KeypointOptions::default(), path)
        .unwrap();
    assert_eq!(clip.scale, KeypointScale::ShoulderWidth);
    let mut w: Vec<f64> = (0..clip.frames()).map(|f| clip.shoulder_width(f)).collect();
    w.sort_by(f64::total_cmp);
    let median = w[w.len() / 2];
    // The image shoulder width is measured in the image plane, the clip's in 3-D: close.
    assert!(
        (median / signbot_core::motion::keypoints::NOMINAL_SHOULDER_WIDTH - 1.0).abs() < 0.1,
        "{median}"
    );
}
