//! Body sites of the notation resolved on a skeleton.

use nalgebra::Vector3;
use signbot::motion::skeleton::HumanSkeleton;
use signbot::side::Side;

use crate::lexicon::{Direction, Offset, Site};

/// The signer's space on a skeleton for a dominant side: the axes of signer coordinates in the
/// SMPL-X frame and every body site (rest posture: the torso and head do not move).
///
/// | site | position (u = pelvis→head distance / 0.333, ≈ the stature; `side` = the hand's side) | surface normal |
/// |---|---|---|
/// | forehead | head centre + (0, 0.035u, 0.045u) | forward |
/// | temple | head centre + (side 0.04u, 0.02u, 0.02u) | side |
/// | eye | head centre + (side 0.02u, 0, 0.05u) | forward |
/// | nose | head centre + (0, −0.015u, 0.065u) | forward |
/// | cheek | head centre + (side 0.035u, −0.025u, 0.035u) | side + forward |
/// | mouth | chin + (0, 0.022u, 0) | forward |
/// | chin | chin landmark + (0, 0, 0.005u) | forward |
/// | ear | head centre + (side 0.045u, 0, −0.005u) | side |
/// | head_top | head centre + (0, 0.065u, 0) | up |
/// | throat | neck joint + (0, 0.005u, 0.03u) | forward |
/// | shoulder | shoulder joint + (0, 0.03u, 0) | up |
/// | chest | spine3 joint + (0, 0.04u, 0.06u) | forward |
/// | chest_side, chest_other | chest ± side 0.05u | forward |
/// | stomach | spine1 joint + (0, 0.02u, 0.065u) | forward |
/// | hip | hip joint + (side 0.06u, 0.02u, 0.02u) | side |
/// | neutral | chest + (side 0.03u, −0.06u, 0.13u) | — |
/// | neutral_high | neutral + (side 0.01u, 0.15u, −0.02u) | — |
/// | neutral_low | neutral + (0, −0.12u, −0.02u) | — |
/// | neutral_side | neutral + (side 0.08u, 0.07u, −0.01u) | — |
/// | centre | neutral on the midline | — |
///
/// The base-hand sites are resolved on the base hand's posed keypoints by the synthesizer.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteFrame {
    /// The dominant side.
    pub dominant: Side,
    /// Unit of the table above \[m\].
    pub unit: f64,
    head_centre: Vector3<f64>,
    chin: Vector3<f64>,
    neck: Vector3<f64>,
    spine3: Vector3<f64>,
    spine1: Vector3<f64>,
    shoulders: [Vector3<f64>; 2],
    hips: [Vector3<f64>; 2],
}

/// The x sign of a side in SMPL-X (x is the subject's left).
pub(crate) fn side_x(side: Side) -> f64 {
    match side {
        Side::Left => 1.0,
        Side::Right => -1.0,
    }
}

fn idx(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl SiteFrame {
    /// The sites of a skeleton (at rest) for a dominant side.
    pub fn new(skeleton: &HumanSkeleton, dominant: Side) -> Self {
        let r = skeleton.rest_positions();
        let unit = (r[15] - r[0]).norm() / 0.333;
        Self {
            dominant,
            unit,
            head_centre: skeleton.rest_head_centre(),
            chin: skeleton.rest_chin(),
            neck: r[12],
            spine3: r[9],
            spine1: r[3],
            shoulders: [r[16], r[17]],
            hips: [r[1], r[2]],
        }
    }

    /// A direction of signer coordinates in the SMPL-X frame (ipsi = the dominant side).
    pub fn direction(&self, d: &Direction) -> Vector3<f64> {
        Vector3::new(side_x(self.dominant) * d.ipsi, d.up, d.forward).normalize()
    }

    /// An offset of signer coordinates in the SMPL-X frame \[m\].
    pub fn offset(&self, o: &Offset) -> Vector3<f64> {
        Vector3::new(side_x(self.dominant) * o.ipsi, o.up, o.forward)
    }

    /// A body site for the hand of `side` (lateral sites are on that hand's side): its position
    /// and outward surface normal (`None` in the signing space). `None` for base-hand sites.
    pub fn body_site(
        &self,
        site: Site,
        side: Side,
    ) -> Option<(Vector3<f64>, Option<Vector3<f64>>)> {
        let u = self.unit;
        let sx = side_x(side);
        let v = |x: f64, y: f64, z: f64| Vector3::new(sx * x * u, y * u, z * u);
        let fwd = Some(Vector3::z());
        let lateral = Some(Vector3::new(sx, 0.0, 0.0));
        let chest = self.spine3 + v(0.0, 0.04, 0.06);
        let neutral = chest + v(0.03, -0.06, 0.13);
        Some(match site {
            Site::Forehead => (self.head_centre + v(0.0, 0.035, 0.045), fwd),
            Site::Temple => (self.head_centre + v(0.04, 0.02, 0.02), lateral),
            Site::Eye => (self.head_centre + v(0.02, 0.0, 0.05), fwd),
            Site::Nose => (self.head_centre + v(0.0, -0.015, 0.065), fwd),
            Site::Cheek => (
                self.head_centre + v(0.035, -0.025, 0.035),
                Some(Vector3::new(sx, 0.0, 1.0).normalize()),
            ),
            Site::Mouth => (self.chin + v(0.0, 0.022, 0.0), fwd),
            Site::Chin => (self.chin + v(0.0, 0.0, 0.005), fwd),
            Site::Ear => (self.head_centre + v(0.045, 0.0, -0.005), lateral),
            Site::HeadTop => (self.head_centre + v(0.0, 0.065, 0.0), Some(Vector3::y())),
            Site::Throat => (self.neck + v(0.0, 0.005, 0.03), fwd),
            Site::Shoulder => (
                self.shoulders[idx(side)] + v(0.0, 0.03, 0.0),
                Some(Vector3::y()),
            ),
            Site::Chest => (chest, fwd),
            Site::ChestSide => (chest + v(0.05, 0.0, 0.0), fwd),
            Site::ChestOther => (chest + v(-0.05, 0.0, 0.0), fwd),
            Site::Stomach => (self.spine1 + v(0.0, 0.02, 0.065), fwd),
            Site::Hip => (self.hips[idx(side)] + v(0.06, 0.02, 0.02), lateral),
            Site::Neutral => (neutral, None),
            Site::NeutralHigh => (neutral + v(0.01, 0.15, -0.02), None),
            Site::NeutralLow => (neutral + v(0.0, -0.12, -0.02), None),
            Site::NeutralSide => (neutral + v(0.08, 0.07, -0.01), None),
            Site::Centre => (Vector3::new(0.0, neutral.y, neutral.z), None),
            _ => return None,
        })
    }
}
