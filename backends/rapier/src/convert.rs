//! The edge between signbot's nalgebra `f64` types and rapier's glam types (`f32` by default,
//! `f64` with the `f64` feature). Nothing else in the crate converts numbers.

// In the `f64` build `x as Real` is a no-op cast.
#![allow(clippy::unnecessary_cast)]

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use signbot_core::spatial::Se3;

use crate::rapier::math::{Pose, Real, Rotation, Vector};

/// nalgebra → glam vector.
pub(crate) fn vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as Real, v.y as Real, v.z as Real)
}

/// glam → nalgebra vector.
pub(crate) fn vec_f64(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// A scalar to rapier's precision.
pub(crate) fn real(x: f64) -> Real {
    x as Real
}

/// A scalar from rapier's precision.
pub(crate) fn f64_of(x: Real) -> f64 {
    x as f64
}

/// nalgebra → glam rotation.
pub(crate) fn rot(q: &UnitQuaternion<f64>) -> Rotation {
    let c = q.coords; // x, y, z, w
    Rotation::from_xyzw(c[0] as Real, c[1] as Real, c[2] as Real, c[3] as Real).normalize()
}

/// glam → nalgebra rotation (renormalized in f64).
pub(crate) fn rot_f64(r: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(
        r.w as f64, r.x as f64, r.y as f64, r.z as f64,
    ))
}

/// signbot transform → rapier pose.
pub(crate) fn pose(t: &Se3) -> Pose {
    Pose::from_parts(vec(&t.translation), rot(&t.quaternion()))
}

/// rapier pose → signbot transform.
pub(crate) fn se3(p: &Pose) -> Se3 {
    Se3::from_translation_quaternion(vec_f64(p.translation), &rot_f64(p.rotation))
}
