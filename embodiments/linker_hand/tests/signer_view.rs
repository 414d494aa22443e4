//! The Linker hand seen as a signer (`signbot_core::embodiment::signer`): its 21 landmarks come
//! from its hand map and link chains, presented as a fingerspelling hand.

use nalgebra::Vector3;
use signbot_core::embodiment::signer::SignerView;
use signbot_core::motion::keypoints::BodyPoint;
use signbot_core::side::Side;

#[test]
fn the_open_hand_is_read_fingers_up_palm_forward_at_the_right_wrist() {
    let spec = signbot_embodiment_linker_hand::right().unwrap();
    let view = SignerView::new(&spec).unwrap();
    let dof = spec.model().dof();
    let clip = view.keypoints(&spec, &vec![0.0; 3 * dof], 50.0).unwrap();
    clip.validate().unwrap();
    assert_eq!(clip.frames(), 3);
    assert!(clip.hand(0, Side::Left).is_none());
    let hand = clip.hand(0, Side::Right).unwrap();
    let p = |k: usize| Vector3::from(hand[k]);
    // The wrist landmark is the presented right wrist.
    assert!((p(0) - clip.body_point(0, BodyPoint::RightWrist)).norm() < 1e-12);
    // Open hand: each finger's landmarks rise from knuckle to tip (+z is wrist → middle finger).
    for finger in 1..5 {
        let (mcp, tip) = (p(4 * finger + 1), p(4 * finger + 4));
        assert!(tip.z > mcp.z + 0.03, "finger {finger}: mcp {mcp} tip {tip}");
        assert!(
            mcp.z > p(0).z + 0.1,
            "finger {finger}: the palm is about 15 cm long"
        );
    }
    // The landmarks along a finger are distinct links (MCP, PIP, DIP, tip).
    for k in 5..8 {
        assert!((p(k + 1) - p(k)).norm() > 0.005, "landmarks {k}, {}", k + 1);
    }
    // A right hand raised palm forward has its thumb towards the signer's left (+y): the index
    // knuckle is on the left of the little finger's, and the fingertips curl (when they do)
    // towards the palm side, behind it (−x).
    assert!(p(5).y > p(17).y + 0.03, "index {} little {}", p(5), p(17));
    assert!(
        p(4).y > p(5).y,
        "the thumb tip is beyond the index knuckle: {}",
        p(4)
    );
}
