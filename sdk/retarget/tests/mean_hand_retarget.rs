//! Mean-relative hand poses (`flat_hand_mean = false`) retarget when the skeleton carries the
//! SMPL-X mean hand: a clip with zero hand offsets gives the same robot motion as the flat clip
//! whose hand pose is the mean, on the H1 (body and hands) and the Linker hand (hands alone).

use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::{SmplxClip, POSE_VALUES};
use signbot_retarget::body::BodyRetargetOptions;
use signbot_retarget::retarget_clip_full;

fn manifest(name: &str) -> EmbodimentSpec {
    let path = format!("{}/../../embodiments/{name}", env!("CARGO_MANIFEST_DIR"));
    EmbodimentSpec::from_manifest_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A made-up mean hand: a clear curl of every finger (not the SMPL-X model's values).
fn mean(side: f64) -> Vec<f64> {
    (0..45)
        .map(|i| match i % 3 {
            0 => 0.05 * side,
            1 => 0.1 * side * ((i / 3) % 3) as f64,
            _ => 0.45 + 0.02 * (i / 3) as f64,
        })
        .collect()
}

/// Three frames of a little arm motion; the hand blocks hold `left`/`right` (45 values each).
fn clip(left: &[f64], right: &[f64], flat_hand_mean: bool) -> SmplxClip {
    let frames = 3;
    let mut poses = vec![0.0; frames * POSE_VALUES];
    for (f, p) in poses.chunks_exact_mut(POSE_VALUES).enumerate() {
        p[16 * 3 + 2] = -0.9 + 0.1 * f as f64; // left shoulder
        p[17 * 3 + 2] = 0.9 - 0.1 * f as f64; // right shoulder
        p[18 * 3 + 1] = -0.4; // left elbow
        p[75..120].copy_from_slice(left);
        p[120..165].copy_from_slice(right);
    }
    SmplxClip {
        fps: 30.0,
        poses,
        trans: vec![0.0; frames * 3],
        betas: vec![0.0; 10],
        flat_hand_mean,
        text: None,
    }
}

fn same_motion(spec_name: &str) {
    let spec = manifest(spec_name);
    assert!(
        !spec.hand_retarget().is_empty(),
        "{spec_name} has hand maps"
    );
    let (ml, mr) = (mean(1.0), mean(-1.0));
    let skeleton = HumanSkeleton::default().with_hands_mean(&ml, &mr).unwrap();
    let options = BodyRetargetOptions::default();
    let zeros = vec![0.0; 45];

    let relative = clip(&zeros, &zeros, false);
    let (got, _) = retarget_clip_full(&spec, &skeleton, &relative, &options, true)
        .unwrap_or_else(|e| panic!("{spec_name}: {e}"));
    let flat = clip(&ml, &mr, true);
    let (want, _) = retarget_clip_full(&spec, &skeleton, &flat, &options, true).unwrap();
    assert_eq!(got.dof_names, want.dof_names);
    assert_eq!(got.q.len(), want.q.len());
    for (i, (a, b)) in got.q.iter().zip(&want.q).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12,
            "{spec_name}: q[{i}] ({}) {a} vs {b}",
            got.dof_names[i % got.dof_names.len()]
        );
    }

    // The mean matters: the flat clip with open hands retargets to other hand joints.
    let open = clip(&zeros, &zeros, true);
    let (open, _) = retarget_clip_full(&spec, &skeleton, &open, &options, true).unwrap();
    let moved = open
        .q
        .iter()
        .zip(&want.q)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        moved > 0.05,
        "{spec_name}: the mean hand moves the joints by {moved}"
    );

    // Without a mean on the skeleton the mean-relative clip is refused, not retargeted wrongly.
    let err = retarget_clip_full(&spec, &HumanSkeleton::default(), &relative, &options, true)
        .unwrap_err()
        .to_string();
    assert!(err.contains("mean hand"), "{err}");
    // The body alone needs no mean (an embodiment with a body map).
    if spec.body_retarget().is_some() {
        let body_only =
            retarget_clip_full(&spec, &HumanSkeleton::default(), &relative, &options, false);
        assert!(body_only.is_ok(), "{spec_name}: {:?}", body_only.err());
    }
}

#[test]
fn mean_relative_hands_on_the_h1_equal_the_flat_clip_holding_the_mean() {
    same_motion("h1/h1.toml");
}

#[test]
fn mean_relative_hands_on_the_linker_hand_equal_the_flat_clip_holding_the_mean() {
    same_motion("linker_hand/linker_hand.toml");
}
