//! H1 seen as a signer (`signbot_core::embodiment::signer`): its arm keypoints and both Linker
//! hands' landmarks, the chin (H1 has no head) placed by the human skeleton's proportions.

use nalgebra::Vector3;
use signbot_core::embodiment::signer::SignerView;
use signbot_core::motion::keypoints::BodyPoint;
use signbot_core::side::Side;

#[test]
fn h1_standing_is_read_with_both_hands_beside_its_body() {
    let spec = signbot_embodiment_h1::spec().unwrap();
    let view = SignerView::new(&spec).unwrap();
    let model = spec.model();
    let q = &spec.default_configuration()[model.q_offset()..];
    let clip = view.keypoints(&spec, &q.repeat(2), 50.0).unwrap();
    clip.validate().unwrap();
    let b = |p: BodyPoint| clip.body_point(0, p);
    let (l, r) = (b(BodyPoint::LeftShoulder), b(BodyPoint::RightShoulder));
    // The signer frame: z up, x forward, the left shoulder at +y, centred on the shoulders.
    assert!(l.y > 0.1 && r.y < -0.1 && (l + r).norm() < 1e-9, "{l} {r}");
    assert!(b(BodyPoint::Chin).z > 0.05, "chin above the shoulders");
    assert!(b(BodyPoint::LeftHip).z < -0.3, "hips below");
    for side in [Side::Left, Side::Right] {
        let hand = clip.hand(0, side).expect("H1 has both hands");
        let wrist = Vector3::from(hand[0]);
        // The wrist landmark is the body's wrist, below the shoulder (arms down), on its side.
        assert!((wrist - b(BodyPoint::wrist(side))).norm() < 1e-12);
        assert!(wrist.z < b(BodyPoint::shoulder(side)).z - 0.2, "{wrist}");
        let elbow = b(BodyPoint::elbow(side));
        assert!(
            elbow.z < b(BodyPoint::shoulder(side)).z && elbow.z > wrist.z - 0.1,
            "{elbow}"
        );
        // A palm of about 15 cm (Linker L20_8).
        let palm = (Vector3::from(hand[9]) - wrist).norm();
        assert!((0.1..0.2).contains(&palm), "{palm}");
    }
}
