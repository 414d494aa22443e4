//! What `signbot embodiment check` reports about a resolved embodiment.

use nalgebra::Vector3;

use super::{EmbodimentSpec, JointGroup, LowerBodyKind};
use crate::kinematics::{center_of_mass, forward_kinematics, link_pose};
use crate::model::Geometry;
use crate::spatial::Se3;

/// The number of DoFs in one group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroupCount {
    /// The group.
    pub group: JointGroup,
    /// Its DoFs.
    pub dofs: usize,
}

/// A summary of an embodiment at its default pose.
#[derive(Debug, Clone, PartialEq)]
pub struct EmbodimentSummary {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Independent DoFs.
    pub dof: usize,
    /// Whether the base floats.
    pub floating_base: bool,
    /// Lower-body controller kind.
    pub lower_body: LowerBodyKind,
    /// DoFs per group (groups the robot has, in manifest order).
    pub groups: Vec<GroupCount>,
    /// Total mass \[kg\].
    pub total_mass: f64,
    /// Height of the collision geometry at the default pose, lowest to highest point \[m\].
    pub standing_height: f64,
    /// Height of the root link above the lowest collision point at the default pose \[m\]: where
    /// the root is when the robot stands on the ground (compare with the spawn height).
    pub root_height: f64,
    /// Centre of mass at the default pose \[m\]: for a floating base in a frame on the ground below
    /// the root link (z = height above the ground); for a fixed base in the root link frame.
    pub com: Vector3<f64>,
    /// Keypoint frames.
    pub keypoints: usize,
    /// Contact link names.
    pub contact_links: Vec<String>,
}

impl EmbodimentSummary {
    /// Computes the summary.
    pub fn of(spec: &EmbodimentSpec) -> Self {
        let model = spec.model();
        let mut q = spec.default_configuration();
        if model.is_floating() {
            q[2] = 0.0;
        }
        let mut data = model.data();
        let com = center_of_mass(model, &mut data, &q).expect("the default pose is a valid state");
        forward_kinematics(model, &mut data, &q).expect("the default pose is a valid state");
        let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, link) in model.links().iter().enumerate() {
            let pose = link_pose(model, &data, i);
            for shape in &link.collisions {
                let (lo, hi) = z_extent(&pose.compose(&shape.origin), &shape.geometry);
                low = low.min(lo);
                high = high.max(hi);
            }
        }
        if !low.is_finite() {
            // No collision geometry: measure the link frames instead.
            for i in 0..model.links().len() {
                let z = link_pose(model, &data, i).translation.z;
                low = low.min(z);
                high = high.max(z);
            }
        }
        let mut com = com;
        if model.is_floating() {
            com.z -= low;
        }
        let groups = JointGroup::ALL
            .iter()
            .map(|&group| GroupCount {
                group,
                dofs: spec.group_of_dof().iter().filter(|&&g| g == group).count(),
            })
            .filter(|c| c.dofs > 0)
            .collect();
        Self {
            name: spec.name().to_owned(),
            description: spec.description().to_owned(),
            dof: model.dof(),
            floating_base: model.is_floating(),
            lower_body: spec.lower_body(),
            groups,
            total_mass: model.total_mass(),
            standing_height: high - low,
            root_height: -low,
            com,
            keypoints: spec.keypoints().len(),
            contact_links: spec
                .contact_links()
                .iter()
                .map(|&l| model.links()[l].name.clone())
                .collect(),
        }
    }
}

/// Lowest and highest world z of a shape at `pose`. Meshes are not loaded: their origin stands in.
pub(super) fn z_extent(pose: &Se3, geometry: &Geometry) -> (f64, f64) {
    let r = &pose.rotation;
    let c = pose.translation.z;
    // Half-extent along world z of a segment of half-length h along the local z axis.
    let along_z = |h: f64| (r[(2, 2)] * h).abs();
    let half = match geometry {
        Geometry::Box { size } => (0..3)
            .map(|k| (r[(2, k)] * size[k] * 0.5).abs())
            .sum::<f64>(),
        Geometry::Sphere { radius } => *radius,
        Geometry::Capsule { radius, length } => along_z(length * 0.5) + radius,
        Geometry::Cylinder { radius, length } => {
            // A disk of radius r whose normal n has world-z component n_z reaches r·√(1 − n_z²).
            let nz = r[(2, 2)];
            along_z(length * 0.5) + radius * (1.0 - nz * nz).max(0.0).sqrt()
        }
        Geometry::Mesh { .. } => 0.0,
    };
    (c - half, c + half)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::rpy_rotation;

    #[test]
    fn z_extent_of_a_tilted_cylinder() {
        // A cylinder lying along x (pitched 90°): its z extent is its radius.
        let pose = Se3::new(
            rpy_rotation(0.0, std::f64::consts::FRAC_PI_2, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
        );
        let (lo, hi) = z_extent(
            &pose,
            &Geometry::Cylinder {
                radius: 0.1,
                length: 2.0,
            },
        );
        assert!(
            (lo - 0.9).abs() < 1e-12 && (hi - 1.1).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    #[test]
    fn z_extent_of_an_upright_box() {
        let pose = Se3::from_translation(Vector3::new(0.0, 0.0, 0.5));
        let (lo, hi) = z_extent(
            &pose,
            &Geometry::Box {
                size: Vector3::new(1.0, 2.0, 0.2),
            },
        );
        assert!((lo - 0.4).abs() < 1e-12 && (hi - 0.6).abs() < 1e-12);
    }
}
