//! Handshapes → SMPL-X hand joint angles (45 values per hand), the thumb placed by inverse
//! kinematics for contact handshapes, and the hand points of the notation in the wrist frame.

use nalgebra::{Matrix3, Vector3};
use signbot::motion::skeleton::HumanSkeleton;
use signbot::motion::POSE_VALUES;
use signbot::side::Side;

use super::math::{exp, log, mirror_rotvec, set_joint};
use crate::lexicon::{HandPoint, Handshape, Thumb};

/// Pose values of one hand (15 joints × axis-angle, SMPL-X order: index, middle, pinky, ring,
/// thumb; three joints each).
pub type HandPose = [f64; 45];

/// First joint of the left / right hand block.
pub(crate) fn hand_first_joint(side: Side) -> usize {
    match side {
        Side::Left => 25,
        Side::Right => 40,
    }
}

/// The wrist joint of a side.
pub(crate) fn wrist_joint(side: Side) -> usize {
    match side {
        Side::Left => 20,
        Side::Right => 21,
    }
}

/// Offsets of the fingers' first joints inside a hand block: index, middle, ring, little (the
/// block stores index, middle, pinky, ring, thumb).
const FINGER_BLOCK: [usize; 4] = [0, 3, 9, 6];
const THUMB_BLOCK: usize = 12;

/// Mirror for the right hand: handshape angles are defined on the left hand.
fn side_map(side: Side, v: Vector3<f64>) -> Vector3<f64> {
    match side {
        Side::Left => v,
        Side::Right => mirror_rotvec(&v),
    }
}

/// Palmar direction of a hand at rest (both hands: down).
pub(crate) const PALMAR: Vector3<f64> = Vector3::new(0.0, -1.0, 0.0);

/// The rest direction along the hand (wrist → knuckles) of a side: the left arm lies along +x.
pub(crate) fn along(side: Side) -> Vector3<f64> {
    match side {
        Side::Left => Vector3::new(1.0, 0.0, 0.0),
        Side::Right => Vector3::new(-1.0, 0.0, 0.0),
    }
}

/// The thumb side at rest (both hands: forward).
pub(crate) const RADIAL: Vector3<f64> = Vector3::new(0.0, 0.0, 1.0);

/// The fingers (not the thumb) of a handshape, on one side.
fn write_fingers(shape: &Handshape, side: Side, out: &mut HandPose) {
    for (k, block) in FINGER_BLOCK.iter().enumerate() {
        let [mcp, pip, dip] = shape.fingers[k];
        // Left hand: flexion about −z (the finger, along +x, turns towards −y), spread about −y
        // (towards +z, the thumb side). MCP = spread ∘ flexion.
        let m = exp(&Vector3::new(0.0, -shape.spread[k], 0.0)) * exp(&Vector3::new(0.0, 0.0, -mcp));
        let values = [
            log(&m),
            Vector3::new(0.0, 0.0, -pip),
            Vector3::new(0.0, 0.0, -dip),
        ];
        for (j, v) in values.iter().enumerate() {
            let v = side_map(side, *v);
            out[3 * (block + j)..3 * (block + j) + 3].copy_from_slice(v.as_slice());
        }
    }
}

/// Rest geometry of one thumb, relative to the wrist (arm at rest, so wrist-local).
struct ThumbChain {
    cmc: Vector3<f64>,
    mcp: Vector3<f64>,
    ip: Vector3<f64>,
    tip: Vector3<f64>,
    /// Flexion axis of the MCP and IP joints (local = rest frame).
    axis: Vector3<f64>,
}

impl ThumbChain {
    fn new(skeleton: &HumanSkeleton, side: Side) -> Self {
        let r = skeleton.rest_positions();
        let w = r[wrist_joint(side)];
        let first = hand_first_joint(side) + THUMB_BLOCK;
        let cmc = r[first] - w;
        let mcp = r[first + 1] - w;
        let ip = r[first + 2] - w;
        let tip = skeleton.rest_fingertips(side)[0] - w;
        let ray = (ip - mcp).normalize();
        let mut axis = ray.cross(&PALMAR);
        if axis.norm() < 1e-9 {
            axis = along(side).cross(&PALMAR);
        }
        Self {
            cmc,
            mcp,
            ip,
            tip,
            axis: axis.normalize(),
        }
    }

    fn tip(&self, c: &Matrix3<f64>, mcp: f64, ip: f64) -> Vector3<f64> {
        let p_m = self.cmc + c * (self.mcp - self.cmc);
        let r2 = c * exp(&(self.axis * mcp));
        let p_i = p_m + r2 * (self.ip - self.mcp);
        let r3 = r2 * exp(&(self.axis * ip));
        p_i + r3 * (self.tip - self.ip)
    }
}

/// The CMC rotation of the angle form (defined on the left hand, mirrored for the right).
fn cmc_rotation(side: Side, abduct: f64, oppose: f64) -> Matrix3<f64> {
    let left = exp(&Vector3::new(oppose, 0.0, 0.0)) * exp(&Vector3::new(0.0, -abduct, 0.0));
    exp(&side_map(side, log(&left)))
}

fn write_thumb(
    out: &mut HandPose,
    side: Side,
    chain: &ThumbChain,
    c: &Matrix3<f64>,
    mcp: f64,
    ip: f64,
) {
    let vals = [log(c), chain.axis * mcp, chain.axis * ip];
    for (j, v) in vals.iter().enumerate() {
        out[3 * (THUMB_BLOCK + j)..3 * (THUMB_BLOCK + j) + 3].copy_from_slice(v.as_slice());
    }
    let _ = side;
}

/// Builds a full pose with only one hand block set (everything else at rest).
fn pose_with_hand(side: Side, hand: &HandPose) -> Vec<f64> {
    let mut pose = vec![0.0; POSE_VALUES];
    let first = hand_first_joint(side);
    pose[3 * first..3 * first + 45].copy_from_slice(hand);
    pose
}

/// The 21 hand keypoints (MediaPipe order) of a hand pose relative to the wrist, in the wrist's
/// frame (the arm at rest, whose wrist frame is the world's axes).
pub(crate) fn keypoints_local(
    skeleton: &HumanSkeleton,
    side: Side,
    hand: &HandPose,
) -> [Vector3<f64>; 21] {
    let pose = pose_with_hand(side, hand);
    let joints = skeleton
        .forward(&pose, [0.0; 3])
        .expect("a finite pose of the right length");
    let kp = skeleton.hand_keypoints_from(&joints, side);
    let w = Vector3::from(kp[0]);
    std::array::from_fn(|i| Vector3::from(kp[i]) - w)
}

/// A thumb-contact landmark among the keypoints (wrist-local).
fn landmark(
    skeleton: &HumanSkeleton,
    side: Side,
    kp: &[Vector3<f64>; 21],
    name: &str,
) -> Vector3<f64> {
    if name == "palm" {
        return skeleton.palm_centre_offset(side) + PALMAR * palm_thickness(skeleton, side);
    }
    let (finger, joint) = name.split_once('_').unwrap_or((name, "tip"));
    let base = match finger {
        "index" => 5,
        "middle" => 9,
        "ring" => 13,
        _ => 17,
    };
    let k = match joint {
        "mcp" => 0,
        "pip" => 1,
        "dip" => 2,
        _ => 3,
    };
    kp[base + k]
}

/// Hand length (wrist → middle fingertip at rest) \[m\].
pub(crate) fn hand_length(skeleton: &HumanSkeleton, side: Side) -> f64 {
    (skeleton.rest_fingertips(side)[2] - skeleton.rest_positions()[wrist_joint(side)]).norm()
}

/// Half the thickness of the palm (joint centres lie inside the hand) \[m\].
pub(crate) fn palm_thickness(skeleton: &HumanSkeleton, side: Side) -> f64 {
    0.075 * hand_length(skeleton, side)
}

/// The hand pose of a handshape on one side (the thumb of a contact handshape solved by
/// damped least squares); also returns the thumb's contact residual \[m\] (0 for angle thumbs).
pub(crate) fn handshape_pose(
    skeleton: &HumanSkeleton,
    shape: &Handshape,
    side: Side,
) -> (HandPose, f64) {
    let mut out = [0.0; 45];
    write_fingers(shape, side, &mut out);
    let chain = ThumbChain::new(skeleton, side);
    match &shape.thumb {
        Thumb::Angles {
            abduct,
            oppose,
            mcp,
            ip,
        } => {
            let c = cmc_rotation(side, *abduct, *oppose);
            write_thumb(&mut out, side, &chain, &c, *mcp, *ip);
            (out, 0.0)
        }
        Thumb::Touch(t) => {
            let kp = keypoints_local(skeleton, side, &out);
            let hl = hand_length(skeleton, side);
            let target = landmark(skeleton, side, &kp, &t.point)
                + (along(side) * t.offset[0] + PALMAR * t.offset[1] + RADIAL * t.offset[2]) * hl;
            let (c, mcp, ip, residual) = solve_thumb(&chain, side, &target);
            write_thumb(&mut out, side, &chain, &c, mcp, ip);
            (out, residual)
        }
    }
}

const MCP_LIMITS: (f64, f64) = (-0.17, 1.3);
const IP_LIMITS: (f64, f64) = (-0.35, 1.57);
const CMC_MAX: f64 = 1.75;

/// Damped least squares on the thumb chain (CMC 3 DoF, MCP, IP) to put the tip at `target`.
fn solve_thumb(
    chain: &ThumbChain,
    side: Side,
    target: &Vector3<f64>,
) -> (Matrix3<f64>, f64, f64, f64) {
    let c0 = cmc_rotation(side, 0.0, 0.6);
    let (pref_mcp, pref_ip) = (0.3, 0.3);
    let mut best = (c0, pref_mcp, pref_ip, f64::INFINITY);
    // Two starts: the thumb in front of the palm and the thumb beside it.
    for start in [cmc_rotation(side, 0.0, 0.6), cmc_rotation(side, -0.3, 1.2)] {
        let (mut c, mut mcp, mut ip) = (start, pref_mcp, pref_ip);
        let lambda2 = 1e-6;
        let mu = 1e-6;
        let mut previous = f64::INFINITY;
        for _ in 0..100 {
            let p = chain.tip(&c, mcp, ip);
            let e = target - p;
            let en = e.norm();
            // Converged, or no longer improving (an unreachable target: keep the closest).
            if en < 2e-5 || previous - en < 1e-7 {
                break;
            }
            previous = en;
            let h = 1e-6;
            let mut jac = nalgebra::SMatrix::<f64, 3, 5>::zeros();
            for k in 0..3 {
                let mut d = Vector3::zeros();
                d[k] = h;
                let pk = chain.tip(&(exp(&d) * c), mcp, ip);
                jac.set_column(k, &((pk - p) / h));
            }
            jac.set_column(3, &((chain.tip(&c, mcp + h, ip) - p) / h));
            jac.set_column(4, &((chain.tip(&c, mcp, ip + h) - p) / h));
            let mut hm = jac.transpose() * jac;
            for i in 0..5 {
                hm[(i, i)] += lambda2 + mu;
            }
            let posture = log(&(c * start.transpose()));
            let mut g = jac.transpose() * e;
            for k in 0..3 {
                g[k] -= mu * posture[k];
            }
            g[3] -= mu * (mcp - pref_mcp);
            g[4] -= mu * (ip - pref_ip);
            let Some(chol) = hm.cholesky() else { break };
            let mut step = chol.solve(&g);
            let n = step.norm();
            if n > 0.2 {
                step *= 0.2 / n;
            }
            c = exp(&Vector3::new(step[0], step[1], step[2])) * c;
            let v = log(&c);
            if v.norm() > CMC_MAX {
                c = exp(&(v * (CMC_MAX / v.norm())));
            }
            mcp = (mcp + step[3]).clamp(MCP_LIMITS.0, MCP_LIMITS.1);
            ip = (ip + step[4]).clamp(IP_LIMITS.0, IP_LIMITS.1);
        }
        let r = (target - chain.tip(&c, mcp, ip)).norm();
        if r < best.3 {
            best = (c, mcp, ip, r);
        }
    }
    best
}

/// The hand point of the notation in the wrist frame for a hand pose.
pub(crate) fn hand_point_local(
    skeleton: &HumanSkeleton,
    side: Side,
    hand: &HandPose,
    point: HandPoint,
) -> Vector3<f64> {
    let t = palm_thickness(skeleton, side);
    let palm = skeleton.palm_centre_offset(side);
    match point {
        HandPoint::Palm => palm + PALMAR * t,
        HandPoint::Back => palm - PALMAR * t,
        HandPoint::Wrist => Vector3::zeros(),
        HandPoint::Heel => palm * 0.25 + PALMAR * t,
        _ => {
            let kp = keypoints_local(skeleton, side, hand);
            match point {
                HandPoint::Fingertips | HandPoint::Middle => kp[12],
                HandPoint::Index => kp[8],
                HandPoint::Thumb => kp[4],
                HandPoint::Pinky => kp[20],
                HandPoint::Knuckles => kp[9] - PALMAR * t,
                HandPoint::Side => kp[17] - RADIAL * t,
                _ => unreachable!("handled above"),
            }
        }
    }
}

/// Writes a hand pose into a full pose.
pub(crate) fn write_hand(pose: &mut [f64], side: Side, hand: &HandPose) {
    let first = hand_first_joint(side);
    for j in 0..15 {
        set_joint(
            pose,
            first + j,
            &Vector3::new(hand[3 * j], hand[3 * j + 1], hand[3 * j + 2]),
        );
    }
}
