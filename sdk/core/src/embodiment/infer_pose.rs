//! A default (standing) pose for a robot no one has described yet (issue 20, `embodiment new`).
//!
//! The pose a signing robot rests in and starts from: arms hanging at the sides with the elbows
//! bent a little forward, knees bent a little with the feet flat. Kept simple, each step a
//! one-dimensional search on the forward kinematics, so it works for any chain the keypoints
//! were found on ([`super::infer_keypoints`]):
//! 1. **arms**: if the upper arm (shoulder → elbow keypoint) does not already hang within
//!    37° of straight down, the shoulder DoFs (the arm DoFs above the elbow) are searched
//!    coordinate by coordinate to bring the elbow to the shoulder plus the upper-arm length
//!    along a direction 11° out from straight down; then the elbow DoF (the one that moves the
//!    elbow keypoint's link) points the forearm [`ELBOW_BEND`] rad forward (+x) of straight down;
//! 2. **legs**: the knee DoF turns [`KNEE_BEND`] rad the way that moves the ankle backward (a
//!    knee bends forward); the hip DoF with the knee's axis (the hip pitch) then brings the ankle
//!    back under the hip, and the ankle DoF with that axis turns the foot back to its zero-pose
//!    orientation, so the sole stays flat (the usual `hip = −θ, knee = 2θ, ankle = −θ` of ExBody's
//!    and SignBot's H1 stance, found without knowing the axes' signs). A leg without such a hip
//!    or ankle DoF is left straight: bending its knee would tilt the foot;
//! 3. the **spawn height**: the root's height above the lowest collision point at that pose,
//!    plus [`SPAWN_CLEARANCE`].

use nalgebra::{Matrix3, Vector3};

use super::infer_keypoints::InferredKeypoint;
use super::JointGroup;
use crate::kinematics::{forward_kinematics, link_pose};
use crate::model::{ModelData, RobotModel};
use crate::side::Side;

/// The elbow bend of the default pose \[rad\] (about 17°).
pub const ELBOW_BEND: f64 = 0.3;

/// The knee bend of the default pose \[rad\] (about 17°): enough to stand compliant, small
/// enough that the ankle torques of a model-based balance stay low.
pub const KNEE_BEND: f64 = 0.3;

/// Height of the soles above the ground at reset \[m\]: settled at once, no drop.
pub const SPAWN_CLEARANCE: f64 = 0.005;

/// One guessed value of the default pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseValue {
    /// The DoF.
    pub dof: usize,
    /// Its value \[rad or m\].
    pub value: f64,
    /// Why, for the manifest's comment.
    pub reason: &'static str,
}

/// The guessed default pose.
#[derive(Debug, Clone, PartialEq)]
pub struct InferredPose {
    /// The DoFs not left at 0.
    pub values: Vec<PoseValue>,
    /// The root's height above the lowest collision point at the pose, plus the clearance
    /// (floating bases; 0 for a fixed one) \[m\].
    pub spawn_height: f64,
    /// What was not done and why (a leg left straight, …).
    pub notes: Vec<String>,
}

struct Posed<'a> {
    model: &'a RobotModel,
    q: Vec<f64>,
    data: ModelData,
}

impl Posed<'_> {
    fn dof_value(&self, d: usize) -> f64 {
        self.q[self.model.q_offset() + d]
    }

    fn set(&mut self, d: usize, v: f64) {
        let qo = self.model.q_offset();
        self.q[qo + d] = v;
        // The configuration is the model's own size: forward kinematics cannot fail on it.
        let _ = forward_kinematics(self.model, &mut self.data, &self.q);
    }

    fn position(&self, link: usize) -> Vector3<f64> {
        link_pose(self.model, &self.data, link).translation
    }

    fn rotation(&self, link: usize) -> Matrix3<f64> {
        link_pose(self.model, &self.data, link).rotation
    }

    /// The DoF's range, narrowed to ±π.
    fn range(&self, d: usize) -> (f64, f64) {
        let l = &self.model.joints()[self.model.dof_joints()[d]].limits;
        (
            l.lower.max(-std::f64::consts::PI),
            l.upper.min(std::f64::consts::PI),
        )
    }

    /// The value of DoF `d` in its range minimizing `cost`: a 41-point grid, then a golden
    /// section search around the best point.
    fn minimize(&mut self, d: usize, cost: &dyn Fn(&Self) -> f64) -> f64 {
        let (lo, hi) = self.range(d);
        if hi <= lo || hi.is_nan() || lo.is_nan() {
            return self.dof_value(d);
        }
        // The current value first: a DoF the cost does not depend on (a shoulder pitch that
        // only spins a sideways arm about itself) stays where it is.
        let current = self.dof_value(d).clamp(lo, hi);
        self.set(d, current);
        let mut best = (cost(self), current);
        let n = 40;
        for i in 0..=n {
            let v = lo + (hi - lo) * i as f64 / n as f64;
            self.set(d, v);
            let c = cost(self);
            if c < best.0 - 1e-12 {
                best = (c, v);
            }
        }
        let step = (hi - lo) / n as f64;
        let (mut a, mut b) = ((best.1 - step).max(lo), (best.1 + step).min(hi));
        let g = 0.618_033_988_75;
        for _ in 0..40 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            self.set(d, x1);
            let c1 = cost(self);
            self.set(d, x2);
            let c2 = cost(self);
            if c1 < c2 {
                b = x2;
            } else {
                a = x1;
            }
        }
        let v = 0.5 * (a + b);
        self.set(d, v);
        if cost(self) > best.0 {
            self.set(d, best.1);
            return best.1;
        }
        v
    }

    /// The world axis of DoF `d` at the current pose.
    fn axis(&self, d: usize) -> Vector3<f64> {
        let j = &self.model.joints()[self.model.dof_joints()[d]];
        self.rotation(j.child_link) * j.axis
    }

    fn child(&self, d: usize) -> usize {
        self.model.joints()[self.model.dof_joints()[d]].child_link
    }
}

/// The default pose of `model` (module docs), given each DoF's group and side and the
/// keypoints found on the model. `None` when the model's forward kinematics fails.
pub fn infer_default_pose(
    model: &RobotModel,
    groups: &[Option<JointGroup>],
    sides: &[Option<Side>],
    keypoints: &[InferredKeypoint],
) -> Option<InferredPose> {
    let q = model.neutral_configuration().as_slice().to_vec();
    let mut data = model.data();
    forward_kinematics(model, &mut data, &q).ok()?;
    let mut p = Posed { model, q, data };
    let mut notes = Vec::new();
    let mut values: Vec<PoseValue> = Vec::new();
    let link_of = |name: &str| {
        keypoints
            .iter()
            .find(|k| k.name == name)
            .and_then(|k| model.link_id(&k.link))
    };
    pose_arms(&mut p, groups, &link_of, &mut values);
    pose_legs(&mut p, groups, sides, &link_of, &mut values, &mut notes);
    let spawn_height = if model.is_floating() {
        let mut low = f64::INFINITY;
        for (i, link) in model.links().iter().enumerate() {
            let pose = link_pose(model, &p.data, i);
            for shape in &link.collisions {
                low = low
                    .min(super::summary::z_extent(&pose.compose(&shape.origin), &shape.geometry).0);
            }
            low = low.min(pose.translation.z);
        }
        -low + SPAWN_CLEARANCE
    } else {
        0.0
    };
    values.sort_by_key(|v| v.dof);
    values.dedup_by_key(|v| v.dof);
    // A value rounded for the manifest must stay within the limits it was searched in.
    for v in &mut values {
        v.value = (v.value * 1e4).round() / 1e4;
        let (lo, hi) = p.range(v.dof);
        v.value = v.value.clamp(lo, hi);
    }
    Some(InferredPose {
        values,
        spawn_height,
        notes,
    })
}

/// Step 1 of the module docs for the arms of both sides.
fn pose_arms(
    p: &mut Posed<'_>,
    groups: &[Option<JointGroup>],
    link_of: &dyn Fn(&str) -> Option<usize>,
    values: &mut Vec<PoseValue>,
) {
    for side in [Side::Left, Side::Right] {
        let prefix = match side {
            Side::Left => "left",
            Side::Right => "right",
        };
        let (arm, wrist) = match side {
            Side::Left => (JointGroup::LeftArm, JointGroup::LeftWrist),
            Side::Right => (JointGroup::RightArm, JointGroup::RightWrist),
        };
        let arm_dofs: Vec<usize> = (0..groups.len())
            .filter(|&d| groups[d] == Some(arm) || groups[d] == Some(wrist))
            .collect();
        let (Some(shoulder), Some(elbow), Some(hand)) = (
            link_of(&format!("{prefix}_shoulder")),
            link_of(&format!("{prefix}_elbow")),
            link_of(&format!("{prefix}_hand")),
        ) else {
            continue;
        };
        let Some(elbow_dof) = arm_dofs.iter().copied().find(|&d| p.child(d) == elbow) else {
            continue;
        };
        let upper = (p.position(elbow) - p.position(shoulder)).norm();
        let out = match side {
            Side::Left => 1.0,
            Side::Right => -1.0,
        };
        let hanging = Vector3::new(0.0, 0.2 * out, -1.0).normalize();
        let is_hanging = |p: &Posed<'_>| {
            let u = p.position(elbow) - p.position(shoulder);
            u.norm() > 1e-6 && u.normalize().z < -0.8
        };
        if upper > 1e-6 && !is_hanging(p) {
            let shoulder_dofs: Vec<usize> = arm_dofs
                .iter()
                .copied()
                .filter(|&d| d < elbow_dof)
                .collect();
            let cost = |p: &Posed<'_>| {
                (p.position(elbow) - p.position(shoulder) - upper * hanging).norm_squared()
            };
            for _ in 0..3 {
                for &d in &shoulder_dofs {
                    p.minimize(d, &cost);
                }
            }
            for &d in &shoulder_dofs {
                values.push(PoseValue {
                    dof: d,
                    value: p.dof_value(d),
                    reason: "lowers the upper arm to hang at the side",
                });
            }
        }
        // The forearm ELBOW_BEND forward of straight down (whatever the zero pose's elbow is).
        let forearm = Vector3::new(ELBOW_BEND.sin(), 0.0, -ELBOW_BEND.cos());
        let before = p.dof_value(elbow_dof);
        let v = p.minimize(elbow_dof, &|p: &Posed<'_>| {
            let f = p.position(hand) - p.position(elbow);
            if f.norm() < 1e-9 {
                return 0.0;
            }
            (f.normalize() - forearm).norm_squared()
        });
        if (v - before).abs() > 1e-4 {
            values.push(PoseValue {
                dof: elbow_dof,
                value: v,
                reason: "the elbow that points the forearm 17° forward of straight down",
            });
        }
    }
}

/// Step 2 of the module docs for the legs of both sides.
fn pose_legs(
    p: &mut Posed<'_>,
    groups: &[Option<JointGroup>],
    sides: &[Option<Side>],
    link_of: &dyn Fn(&str) -> Option<usize>,
    values: &mut Vec<PoseValue>,
    notes: &mut Vec<String>,
) {
    for side in [Side::Left, Side::Right] {
        let prefix = match side {
            Side::Left => "left",
            Side::Right => "right",
        };
        let leg: Vec<usize> = (0..groups.len())
            .filter(|&d| groups[d] == Some(JointGroup::Legs) && sides[d] == Some(side))
            .collect();
        let (Some(hip), Some(knee), Some(ankle)) = (
            link_of(&format!("{prefix}_hip")),
            link_of(&format!("{prefix}_knee")),
            link_of(&format!("{prefix}_ankle")),
        ) else {
            continue;
        };
        let Some(knee_dof) = leg.iter().copied().find(|&d| p.child(d) == knee) else {
            continue;
        };
        let axis = p.axis(knee_dof);
        let parallel = |p: &Posed<'_>, d: usize| p.axis(d).dot(&axis).abs() > 0.9;
        let hip_dof = leg
            .iter()
            .copied()
            .find(|&d| d < knee_dof && parallel(p, d));
        let ankle_dof = leg
            .iter()
            .copied()
            .rev()
            .find(|&d| d > knee_dof && parallel(p, d));
        let (Some(hip_dof), Some(ankle_dof)) = (hip_dof, ankle_dof) else {
            notes.push(format!(
                "the {prefix} leg is left straight: no hip and ankle DoF turn about the knee's axis, so bending the knee would tilt the foot"
            ));
            continue;
        };
        let foot = *leg.last().expect("the knee is in the leg");
        let foot = p.child(foot);
        let foot_rotation = p.rotation(foot);
        let (lo, hi) = p.range(knee_dof);
        let mut best: Option<(f64, f64)> = None;
        for v in [KNEE_BEND, -KNEE_BEND] {
            let v = v.clamp(lo, hi);
            p.set(knee_dof, v);
            let x = p.position(ankle).x;
            if best.is_none_or(|(bx, _)| x < bx) {
                best = Some((x, v));
            }
        }
        let v = best.map_or(0.0, |(_, v)| v);
        p.set(knee_dof, v);
        if v == 0.0 {
            continue;
        }
        p.minimize(hip_dof, &|p: &Posed<'_>| {
            (p.position(ankle).x - p.position(hip).x).powi(2)
        });
        p.minimize(ankle_dof, &|p: &Posed<'_>| {
            (p.rotation(foot) - foot_rotation).norm_squared()
        });
        for (dof, reason) in [
            (hip_dof, "the hip pitch that brings the ankle under the hip"),
            (knee_dof, "the knee bent forward"),
            (ankle_dof, "the ankle that keeps the foot flat"),
        ] {
            values.push(PoseValue {
                dof,
                value: p.dof_value(dof),
                reason,
            });
        }
    }
}
