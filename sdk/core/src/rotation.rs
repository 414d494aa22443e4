//! Angles and orientations at the boundaries: wrapping angle differences, quaternions stored
//! **xyzw** (the order of every array in the SDK's files and states) to and from nalgebra's, and
//! roll/pitch/yaw.
//!
//! # Example
//! ```
//! use std::f64::consts::PI;
//! use signbot_core::rotation::{quat_from_xyzw, roll_pitch_yaw, wrap_angle};
//!
//! assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
//! let half_turn_about_z = [0.0, 0.0, 1.0, 0.0]; // xyzw
//! assert!((quat_from_xyzw(&half_turn_about_z).angle() - PI).abs() < 1e-12);
//! assert!((roll_pitch_yaw(&half_turn_about_z)[2] - PI).abs() < 1e-12);
//! ```

use std::f64::consts::PI;

use nalgebra::{Quaternion, UnitQuaternion};

/// An angle difference wrapped into [−π, π) \[rad\] (yaw errors, heading servos).
pub fn wrap_angle(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// `a` minus the nearest whole number of turns, in [−π, π] \[rad\]. Unlike [`wrap_angle`] an
/// angle already inside (−π, π) comes back bit for bit (no round trip through a + π), which a
/// tracker stepping a continuous joint by small differences relies on; and the two ends differ:
/// π maps to −π and −π to π (rounding half away from zero), where [`wrap_angle`] maps both to −π.
pub fn subtract_turns(a: f64) -> f64 {
    a - 2.0 * PI * (a / (2.0 * PI)).round()
}

/// The unit quaternion of `q`, stored **xyzw**, normalized.
pub fn quat_from_xyzw(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[3], q[0], q[1], q[2]))
}

/// `q` stored **xyzw**.
pub fn quat_to_xyzw(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.i, q.j, q.k, q.w]
}

/// Roll, pitch, yaw \[rad\] of a quaternion **xyzw** with the standard ZYX (yaw–pitch–roll)
/// formulas; pitch is clamped to [−π/2, π/2] against round-off.
pub fn roll_pitch_yaw(q_xyzw: &[f64; 4]) -> [f64; 3] {
    let [x, y, z, w] = *q_xyzw;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_is_half_open_at_pi() {
        assert_eq!(wrap_angle(PI), -PI);
        assert_eq!(wrap_angle(-PI), -PI);
        assert!((wrap_angle(7.0) - (7.0 - 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn subtract_turns_keeps_small_angles_exact_and_flips_the_ends() {
        assert_eq!(subtract_turns(0.1), 0.1);
        assert_eq!(subtract_turns(PI), -PI);
        assert_eq!(subtract_turns(-PI), PI);
        assert!((subtract_turns(7.0) - (7.0 - 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn xyzw_round_trips() {
        let q = [0.1, -0.2, 0.3, 0.9];
        let u = quat_from_xyzw(&q);
        let n = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
        for (a, b) in quat_to_xyzw(&u).iter().zip(q) {
            assert!((a - b / n).abs() < 1e-15);
        }
    }
}
