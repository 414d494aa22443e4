//! A skeleton with the robot's proportions, the known-answer fixture of the retargeter.

use nalgebra::Vector3;

use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::smplx::{JOINT_COUNT, PARENTS};
use signbot_core::side::Side;

use super::{
    link_world, BodyRetargetError, BodyRetargetOptions, BodyRetargeter, FaceLandmark,
    SMPLX_TO_ROBOT,
};

/// A human skeleton whose rest pose reproduces the robot's T-pose geometry: each mapped SMPL-X
/// joint sits at the robot's joint centre of its entry ([`BodyRetargeter::joint_centres_tpose`]),
/// the pelvis at the root origin, in SMPL-X axes (`Pᵀ`). Unmapped joints between two mapped ones
/// (spine1, spine2, collars, neck) are spaced evenly between them; other unmapped joints (feet,
/// jaw, eyes, fingers, …) keep the built-in skeleton's offsets from their parent scaled by the
/// mean arm-length ratio. The palm centre (middle MCP) and the face landmarks are placed where
/// the robot's hand points and face point ([`FaceAnchor::Auto`]) are at the T-pose, so that the
/// retargeting's IK anchors correspond exactly.
///
/// Human motion made from robot motion on this skeleton retargets back to the same robot motion;
/// it is the known-answer fixture of the retargeter's tests.
///
/// [`FaceAnchor::Auto`]: super::FaceAnchor::Auto
pub fn matched_skeleton(spec: &EmbodimentSpec) -> Result<HumanSkeleton, BodyRetargetError> {
    let reference = HumanSkeleton::default_adult();
    let options = BodyRetargetOptions::default();
    let retargeter = BodyRetargeter::new(spec, &reference, &options)?;
    let pt = SMPLX_TO_ROBOT.transpose();
    let mut mapped: [Option<Vector3<f64>>; JOINT_COUNT] = [None; JOINT_COUNT];
    mapped[0] = Some(Vector3::zeros());
    for (j, c) in retargeter.joint_centres_tpose() {
        mapped[j] = Some(pt * c);
    }
    // Palm centres: the middle MCP twice as far from the wrist as the robot's palm centre.
    let mut tpose_q = spec.model().neutral_configuration().as_slice().to_vec();
    let qo = spec.model().q_offset();
    if let Some(map) = spec.body_retarget() {
        tpose_q[qo..].copy_from_slice(&map.tpose);
    }
    let mut middle_mcp: [Option<Vector3<f64>>; 2] = [None, None];
    for side in [Side::Left, Side::Right] {
        let s = side.index();
        if let (Some(hand), Some(wrist)) =
            (retargeter.robot_hand_point(&tpose_q, side), mapped[20 + s])
        {
            let hand = pt * hand;
            if (hand - wrist).norm() > 1e-9 {
                middle_mcp[s] = Some(wrist + (hand - wrist) * 2.0);
            }
        }
    }
    let ratios: Vec<f64> = [Side::Left, Side::Right]
        .iter()
        .filter_map(|&s| retargeter.arm_length_ratio(s))
        .collect();
    let scale = if ratios.is_empty() {
        1.0
    } else {
        ratios.iter().sum::<f64>() / ratios.len() as f64
    };
    let default_rest = reference.rest_positions();
    let mut rest = [Vector3::zeros(); JOINT_COUNT];
    let mut placed = [false; JOINT_COUNT];
    // Mapped joints first; then, joint by joint in tree order, interpolate or offset.
    for j in 0..JOINT_COUNT {
        if let Some(p) = mapped[j] {
            rest[j] = p;
            placed[j] = true;
        }
    }
    for s in 0..2 {
        if let Some(p) = middle_mcp[s] {
            rest[28 + 15 * s] = p;
            placed[28 + 15 * s] = true;
        }
    }
    for j in 1..JOINT_COUNT {
        if placed[j] {
            continue;
        }
        // The nearest placed ancestor, and a placed descendant along a single chain, if any.
        let mut up = vec![j];
        let mut a = PARENTS[j].expect("non-root");
        while !placed[a] {
            up.push(a);
            a = PARENTS[a].expect("the pelvis is placed");
        }
        let descendant = mapped_descendant(j, &placed);
        match descendant {
            Some((d, depth)) => {
                // j is `up.len()` below `a`; d is `depth` below j.
                let steps = up.len() + depth;
                let frac = up.len() as f64 / steps as f64;
                let base = rest[a];
                rest[j] = base + (rest[d] - base) * frac;
            }
            None => {
                let parent = PARENTS[j].expect("non-root");
                rest[j] = rest[parent] + (default_rest[j] - default_rest[parent]) * scale;
            }
        }
        placed[j] = true;
    }
    let mut skeleton = HumanSkeleton::from_joint_positions(&std::array::from_fn(|j| {
        [rest[j].x, rest[j].y, rest[j].z]
    }))?;
    // Fingertips: the built-in offsets from the last joint, scaled.
    for side in [Side::Left, Side::Right] {
        let s = side.index();
        let tips = *reference.rest_fingertips(side);
        for (finger, tip) in tips.iter().enumerate() {
            let last = [39, 27, 30, 36, 33][finger] + 15 * s;
            skeleton.set_fingertip(
                side,
                finger,
                rest[last] + (tip - default_rest[last]) * scale,
            );
        }
    }
    let head = rest[15];
    skeleton.set_chin(head + (reference.rest_chin() - default_rest[15]) * scale);
    skeleton.set_head_centre(head + (reference.rest_head_centre() - default_rest[15]) * scale);
    if let Some(face) = retargeter.face_point() {
        let p = pt * link_world(spec.model(), &tpose_q, face.link).transform_point(&face.offset);
        match face.landmark {
            FaceLandmark::Chin => skeleton.set_chin(p),
            FaceLandmark::HeadCentre => skeleton.set_head_centre(p),
        }
    }
    Ok(skeleton)
}

/// A placed joint below `j` reached through single-child links only (depth from `j`).
fn mapped_descendant(j: usize, placed: &[bool; JOINT_COUNT]) -> Option<(usize, usize)> {
    // Breadth-first over the subtree; the first placed joint found on a path without branching
    // into another placed joint. Spine1 → spine2 → spine3 (placed), collar → shoulder (placed).
    let mut frontier = vec![(j, 0usize)];
    while let Some((x, depth)) = frontier.pop() {
        for c in 0..JOINT_COUNT {
            if PARENTS[c] == Some(x) {
                if placed[c] {
                    return Some((c, depth + 1));
                }
                frontier.insert(0, (c, depth + 1));
            }
        }
    }
    None
}
