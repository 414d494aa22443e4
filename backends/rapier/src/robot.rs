//! The robot as the backend sees it: the SDK model cut into rapier rigid bodies ("parts"), where
//! each DoF lives, and the mass properties of every part (nominal, or changed by
//! `set_dynamics`).
//!
//! A part is a model body, unless `split_links` names links fixed inside a body: each such link
//! and everything fixed below it becomes a part of its own, attached to the rest of its body by
//! a fixed impulse joint, and the bodies moving below it join a separate multibody rooted there.

use nalgebra::{Matrix3, Vector3};
use signbot_core::model::{BodyMotion, JointKind, RobotModel};
use signbot_core::sim::{principal_axes, DynamicsParams, SimError};
use signbot_core::spatial::{Inertia, Se3};

/// Principal moments below this [kg·m²] are raised to it: rapier reads a zero principal moment as
/// an *infinite* one (it stores inverses), which would lock a point mass's rotation.
pub(crate) const MIN_PRINCIPAL_INERTIA: f64 = 1e-9;

/// How a DoF moves its body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum DofKind {
    Revolute,
    Prismatic,
}

/// A moving body's joint.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyJoint {
    pub(crate) kind: DofKind,
    /// Unit axis in the body (= part) frame.
    pub(crate) axis: Vector3<f64>,
}

/// How a part hangs from its parent part.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Attach {
    /// The robot's root.
    Root,
    /// The model body's joint, a multibody joint (`placement`: the joint frame at zero position
    /// in the parent part's frame).
    Joint(BodyJoint),
    /// A split: a fixed impulse joint (`placement`: this part's frame in the parent's).
    Fixed,
}

/// One rapier rigid body.
#[derive(Debug, Clone)]
pub(crate) struct Part {
    /// The model body it is (part of).
    pub(crate) body: usize,
    /// The link whose frame is the part's frame.
    pub(crate) link: usize,
    /// The part's frame in the model body's frame.
    pub(crate) in_body: Se3,
    pub(crate) parent: Option<usize>,
    pub(crate) attach: Attach,
    pub(crate) placement: Se3,
}

impl Part {
    /// Whether rapier moves it as a free rigid body or a free multibody root (as opposed to a
    /// multibody link or a fixed root).
    pub(crate) fn is_free(&self, floating: bool) -> bool {
        match self.attach {
            Attach::Root => floating,
            Attach::Fixed => true,
            Attach::Joint(_) => false,
        }
    }
}

/// The static layout of the robot.
#[derive(Debug, Clone)]
pub(crate) struct Robot {
    pub(crate) model: RobotModel,
    /// The rapier bodies; part 0 is the root, parents come before children.
    pub(crate) parts: Vec<Part>,
    /// The part of each link, and the link's pose in the part's frame.
    pub(crate) link_part: Vec<(usize, Se3)>,
    /// The part each DoF drives (its own joint's body).
    pub(crate) dof_part: Vec<usize>,
    /// Parts moved by mimic joints.
    pub(crate) mimic_parts: Vec<usize>,
}

/// A part's mass properties in rapier's terms (part frame).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MassProps {
    pub(crate) mass: f64,
    pub(crate) com: Vector3<f64>,
    pub(crate) principal: Vector3<f64>,
    /// Columns: the principal axes in the part frame (a proper rotation).
    pub(crate) frame: Matrix3<f64>,
}

fn invalid(detail: String) -> SimError {
    SimError::InvalidSpec { detail }
}

impl Robot {
    /// The layout of `model`, cut at `split_links` (names of links fixed inside a body).
    pub(crate) fn new(model: RobotModel, split_links: &[String]) -> Result<Self, SimError> {
        let links = model.links();
        let bodies = model.bodies();
        let mut split = vec![false; links.len()];
        for name in split_links {
            let l = model
                .link_id(name)
                .ok_or_else(|| invalid(format!("split link '{name}' is not in the URDF")))?;
            let fixed = links[l]
                .parent_joint
                .is_some_and(|j| model.joints()[j].kind == JointKind::Fixed);
            if !fixed {
                return Err(invalid(format!(
                    "split link '{name}' must hang from its parent by a fixed joint"
                )));
            }
            split[l] = true;
        }
        // The frame link of each link's part: up the fixed joints to a split or a body's link.
        let mut frame_of = vec![usize::MAX; links.len()];
        for (l, link) in links.iter().enumerate() {
            let own = bodies[link.body].link == l;
            frame_of[l] = if own || split[l] {
                l
            } else {
                let parent = link
                    .parent_joint
                    .map(|j| model.joints()[j].parent_link)
                    .ok_or_else(|| invalid(format!("link '{}' has no parent", link.name)))?;
                frame_of[parent] // Parents come first in the canonical order.
            };
        }
        let mut parts: Vec<Part> = Vec::new();
        let mut part_of_frame = vec![usize::MAX; links.len()];
        for (l, link) in links.iter().enumerate() {
            if frame_of[l] != l {
                continue;
            }
            let b = link.body;
            let body = &bodies[b];
            let in_body = link.placement;
            let part_of_link = |x: usize| part_of_frame[frame_of[x]];
            let (parent, attach, placement) = if split[l] {
                let parent_link = model.joints()[link.parent_joint.unwrap_or_default()].parent_link;
                let p = part_of_link(parent_link);
                let rel = parts[p].in_body.inverse().compose(&link.placement);
                (Some(p), Attach::Fixed, rel)
            } else if let Some(j) = body.joint {
                let joint = BodyJoint {
                    kind: match body.motion {
                        BodyMotion::Revolute(_) => DofKind::Revolute,
                        BodyMotion::Prismatic(_) => DofKind::Prismatic,
                        BodyMotion::Root(_) => {
                            return Err(invalid(format!("body {b} is a second root")))
                        }
                    },
                    axis: match body.motion {
                        BodyMotion::Revolute(a) | BodyMotion::Prismatic(a) => a,
                        BodyMotion::Root(_) => Vector3::zeros(),
                    },
                };
                let p = part_of_link(model.joints()[j].parent_link);
                let parent_body = body
                    .parent
                    .ok_or_else(|| invalid(format!("body {b} has a joint but no parent")))?;
                if parts[p].body != parent_body {
                    return Err(invalid(format!(
                        "body {b}: joint parent outside its parent"
                    )));
                }
                let rel = parts[p].in_body.inverse().compose(&body.placement);
                (Some(p), Attach::Joint(joint), rel)
            } else {
                (None, Attach::Root, Se3::identity())
            };
            part_of_frame[l] = parts.len();
            parts.push(Part {
                body: b,
                link: l,
                in_body,
                parent,
                attach,
                placement,
            });
        }
        let link_part: Vec<(usize, Se3)> = links
            .iter()
            .enumerate()
            .map(|(l, link)| {
                let p = part_of_frame[frame_of[l]];
                (p, parts[p].in_body.inverse().compose(&link.placement))
            })
            .collect();
        let body_part: Vec<usize> = bodies.iter().map(|b| link_part[b.link].0).collect();
        let mut dof_part = vec![usize::MAX; model.dof()];
        let mut mimic_parts = Vec::new();
        for (b, body) in bodies.iter().enumerate().skip(1) {
            let joint = body.joint.and_then(|j| model.joints().get(j));
            match joint.and_then(|j| j.dof) {
                Some(d) => dof_part[d] = body_part[b],
                None => mimic_parts.push(body_part[b]),
            }
        }
        if let Some(d) = dof_part.iter().position(|&p| p == usize::MAX) {
            return Err(invalid(format!("DoF {d} drives no body")));
        }
        Ok(Self {
            model,
            parts,
            link_part,
            dof_part,
            mimic_parts,
        })
    }

    /// The joint of part `p` (`None` for roots and splits).
    pub(crate) fn joint(&self, p: usize) -> Option<BodyJoint> {
        match self.parts[p].attach {
            Attach::Joint(j) => Some(j),
            _ => None,
        }
    }

    /// The part inertias (part frames) under `params` (mass scales, added masses).
    pub(crate) fn part_inertias(&self, params: &DynamicsParams) -> Result<Vec<Inertia>, SimError> {
        params.body_inertias(&self.model, &self.link_part, self.parts.len())
    }

    /// The name of a part (its frame link's).
    pub(crate) fn part_name(&self, p: usize) -> &str {
        &self.model.links()[self.parts[p].link].name
    }
}

/// Mass properties of a part whose rapier frame is the part frame shifted by `offset`.
pub(crate) fn mass_props(
    name: &str,
    inertia: &Inertia,
    offset: &Vector3<f64>,
) -> Result<MassProps, SimError> {
    if !(inertia.mass.is_finite() && inertia.mass > 0.0) {
        return Err(SimError::InvalidSpec {
            detail: format!(
                "body '{name}' has mass {} kg; the rapier backend needs a positive mass on every \
                 moving body (give the link an <inertial>, or split elsewhere)",
                inertia.mass
            ),
        });
    }
    let (frame, principal) = principal_axes(inertia);
    let principal = principal.map(|p| p.max(MIN_PRINCIPAL_INERTIA));
    Ok(MassProps {
        mass: inertia.mass,
        com: inertia.com - offset,
        principal,
        frame,
    })
}
