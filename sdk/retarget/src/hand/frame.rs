//! Human hand keypoints into the palm ("operator") frame the retargeter expects.
//!
//! Both functions take the 21 keypoints in the MediaPipe / OpenPose / manopth order (0 wrist;
//! 1–4 thumb CMC, MCP, IP, tip; 5–8 index MCP, PIP, DIP, tip; 9–12 middle; 13–16 ring; 17–20
//! little) in any world frame, and return them relative to the wrist in a palm frame with **+z**
//! from the wrist towards the middle finger. They differ in how they fix the rotation about z:
//!
//! - [`operator_frame_keypoints`] (dex-retargeting's operator frame) uses the palm plane
//!   through the wrist, index MCP and middle MCP: **+x** is the palm normal (out of the palm),
//!   **+y** points from the little finger to the thumb on a right hand and the other way on a
//!   left hand. This is the frame of the Linker palms (`base_link`), left and right.
//! - [`signbot_palm_frame_keypoints`] (SignBot's `data_process_hand.py`) points +x along the
//!   middle finger's flexion offset — see its documentation for why this is unstable for a
//!   straight middle finger.

use nalgebra::{Matrix3, Vector3};

use signbot_core::side::Side;

/// Number of hand keypoints.
pub const HAND_KEYPOINTS: usize = 21;

/// dex-retargeting's `OPERATOR2MANO_RIGHT`: operator coordinates (row vector) = MANO-frame
/// coordinates (row vector) · M.
const OPERATOR2MANO_RIGHT: Matrix3<f64> =
    Matrix3::new(0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
/// dex-retargeting's `OPERATOR2MANO_LEFT`.
const OPERATOR2MANO_LEFT: Matrix3<f64> =
    Matrix3::new(0.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0);

fn vec3(p: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// The keypoints relative to the wrist, each multiplied by `rotation` (`p' = rotation · p`).
fn wrist_relative_rotated(
    keypoints: &[[f64; 3]; HAND_KEYPOINTS],
    rotation: &Matrix3<f64>,
) -> [[f64; 3]; HAND_KEYPOINTS] {
    let wrist = vec3(&keypoints[0]);
    let mut out = [[0.0; 3]; HAND_KEYPOINTS];
    for (o, p) in out.iter_mut().zip(keypoints) {
        let r = rotation * (vec3(p) - wrist);
        *o = [r.x, r.y, r.z];
    }
    out
}

/// dex-retargeting's MANO wrist frame `R_mano = [x | n | z]` (columns) from the wrist-relative
/// wrist, index MCP and middle MCP (`estimate_frame_from_hand_points`).
///
/// The plane normal is the cross product of the two palm edges, the same line as the smallest
/// right-singular vector the reference takes from the centred points (its sign is then fixed by
/// the same rule), so the frame is identical.
fn mano_frame(keypoints: &[[f64; 3]; HAND_KEYPOINTS]) -> Matrix3<f64> {
    let p0 = vec3(&keypoints[0]);
    let p5 = vec3(&keypoints[5]);
    let p9 = vec3(&keypoints[9]);
    let mut normal = (p5 - p0).cross(&(p9 - p0)).normalize();
    let a = p0 - p9;
    let x = (a - normal * a.dot(&normal)).normalize();
    let mut z = x.cross(&normal);
    if z.dot(&(p5 - p9)) < 0.0 {
        normal = -normal;
        z = -z;
    }
    Matrix3::from_columns(&[x, normal, z])
}

/// The rotation from world to operator coordinates: `p_op = R p` (column vectors).
///
/// NaN if the palm is degenerate (wrist, index MCP and middle MCP collinear or coincident).
pub fn operator_frame_rotation(
    keypoints_world: &[[f64; 3]; HAND_KEYPOINTS],
    side: Side,
) -> Matrix3<f64> {
    let m = match side {
        Side::Right => OPERATOR2MANO_RIGHT,
        Side::Left => OPERATOR2MANO_LEFT,
    };
    // Row vectors: p_op = p · R_mano · M, i.e. p_op = (R_mano M)ᵀ p.
    (mano_frame(keypoints_world) * m).transpose()
}

/// dex-retargeting's operator frame (as its vector-retargeting example computes it): the
/// keypoints relative to the wrist, expressed in the MANO wrist frame estimated from the palm
/// plane (wrist, index MCP, middle MCP) and then in the operator axes through `OPERATOR2MANO` of
/// `side`:
///
/// 1. `p ← p − p₀`; `a = p₀ − p₉`; `n` = unit normal of the plane through `p₀, p₅, p₉`;
/// 2. `x = normalise(a − (a·n) n)`, `z = x × n`, flipping `n` and `z` if `z·(p₅ − p₉) < 0`;
///    `R_mano = [x | n | z]`;
/// 3. row vectors `p_op = p · R_mano · M_side`.
///
/// Result: +z wrist → middle finger, +x palm normal (out of the palm), +y little → thumb for the
/// right hand, thumb → little for the left. So the operator coordinates of a left hand are those
/// of its mirror-image right hand with y negated, as the left Linker palm is the mirror image of
/// the right one.
///
/// The frame is undefined when the wrist, index MCP and middle MCP are collinear; the output is
/// then NaN, which [`super::HandRetargeter::retarget`] rejects with an error.
pub fn operator_frame_keypoints(
    keypoints_world: &[[f64; 3]; HAND_KEYPOINTS],
    side: Side,
) -> [[f64; 3]; HAND_KEYPOINTS] {
    wrist_relative_rotated(
        keypoints_world,
        &operator_frame_rotation(keypoints_world, side),
    )
}

/// SignBot's hand preprocessing (`data_process_hand.py`, steps 2–4 below), for
/// either hand (SignBot uses the same rule on both sides, with no mirroring):
///
/// 2. `p ← p − p₀` (wrist-relative);
/// 3. rotate `u = normalise(p₉)` (wrist → middle MCP) onto +z with the minimal rotation
///    `R = I + [c]ₓ + [c]ₓ² (1 − d)/‖c‖²`, `c = u × e_z`, `d = u·e_z` (identity when
///    `‖c‖ < 1e-6` and `d > 0`);
/// 4. rotate about z by `−atan2(y, x)` of keypoint **11** (middle DIP; SignBot's comment says
///    joint 12), so that its projection on the xy plane lies on +x.
///
/// **Instability.** After step 3 the middle finger lies almost along z, so the xy projection of
/// its DIP is only the finger's small flexion offset. When the finger is bent towards the palm
/// that offset points along the palm normal and +x matches the operator frame; when the finger is
/// straight the projection is a few millimetres or less, its direction is set by noise (or by a
/// sideways bend), and the whole hand can spin about z from one frame to the next (exactly
/// straight: `atan2(0, 0) = 0`, no rotation at all). Prefer [`operator_frame_keypoints`], whose
/// palm plane is well conditioned; this variant exists to reproduce SignBot's data.
///
/// Deviation from SignBot: when the wrist → middle MCP direction is exactly −z (`‖c‖ < 1e-6`,
/// `d < 0`) SignBot's rule returns the identity and leaves the hand upside down; here the hand is
/// turned by 180° about x instead.
pub fn signbot_palm_frame_keypoints(
    keypoints_world: &[[f64; 3]; HAND_KEYPOINTS],
) -> [[f64; 3]; HAND_KEYPOINTS] {
    let wrist = vec3(&keypoints_world[0]);
    let u = (vec3(&keypoints_world[9]) - wrist).normalize();
    let c = u.cross(&Vector3::z());
    let d = u.z;
    let c_norm = c.norm();
    let align = if c_norm < 1e-6 {
        if d > 0.0 {
            Matrix3::identity()
        } else {
            Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
        }
    } else {
        let k = signbot_core::spatial::skew(&c);
        Matrix3::identity() + k + k * k * ((1.0 - d) / (c_norm * c_norm))
    };
    let dip = align * (vec3(&keypoints_world[11]) - wrist);
    let angle = -dip.y.atan2(dip.x);
    let (s, co) = angle.sin_cos();
    let spin = Matrix3::new(co, -s, 0.0, s, co, 0.0, 0.0, 0.0, 1.0);
    wrist_relative_rotated(keypoints_world, &(spin * align))
}
