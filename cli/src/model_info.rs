//! `signbot model`: what the SDK makes of a URDF.

use std::fmt::Write as _;
use std::path::PathBuf;

use signbot::dynamics::gravity_torques;
use signbot::kinematics::center_of_mass;
use signbot::model::{BaseJoint, JointKind, LoadOptions, Repair, RobotModel};

/// What `model` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct ModelArgs {
    /// Path of the URDF file.
    pub(crate) urdf: PathBuf,
    /// Attach the root link to the world instead of giving the robot a floating base.
    #[arg(long)]
    pub(crate) fixed_base: bool,
    /// Print a JSON report on stdout instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
    /// Refuse what loading would otherwise repair with a warning (a massless moving link, an
    /// inertia off by round-off or breaking the triangle inequality, a joint without <limit>,
    /// an empty <texture/>), as the URDF specification has it.
    #[arg(long)]
    pub(crate) strict: bool,
}

pub(crate) fn run(args: &ModelArgs) -> Result<(), String> {
    let base = if args.fixed_base {
        BaseJoint::Fixed
    } else {
        BaseJoint::Floating
    };
    let options = LoadOptions {
        strict: args.strict,
    };
    let (model, repairs) =
        RobotModel::from_urdf_file_with(&args.urdf, base, options).map_err(|e| e.to_string())?;
    warn_repairs(&repairs, true);
    let q = model.neutral_configuration();
    let mut data = model.data();
    let com = center_of_mass(&model, &mut data, q.as_slice()).map_err(|e| e.to_string())?;
    let gravity = gravity_torques(&model, &mut data, q.as_slice())
        .map_err(|e| e.to_string())?
        .clone();
    let report = Report {
        model: &model,
        com: [com.x, com.y, com.z],
        gravity: gravity.as_slice(),
        repairs: &repairs,
    };
    let text = if args.json {
        report.json()
    } else {
        report.table()
    };
    stdoutln!("{text}");
    Ok(())
}

/// Prints what lenient loading repaired, on stderr; the note on merged frames only with
/// `note_frames` (`embodiment check` leaves it out: a manifest's keypoint frames are merged
/// frames by design).
pub(crate) fn warn_repairs(repairs: &[Repair], note_frames: bool) {
    // Massless fixed links are how URDFs name frames (cameras, contacts, sensors): one note for
    // all of them; every other repair changes the robot and gets its own warning.
    let merged: Vec<&str> = repairs
        .iter()
        .filter_map(|r| match r {
            Repair::MergedFrame { link, .. } => Some(link.as_str()),
            _ => None,
        })
        .collect();
    if note_frames && !merged.is_empty() {
        eprintln!(
            "note: {} massless fixed link(s) kept as frames of their parent bodies: {}",
            merged.len(),
            merged.join(", ")
        );
    }
    for repair in repairs
        .iter()
        .filter(|r| !matches!(r, Repair::MergedFrame { .. }))
    {
        eprintln!("warning: {repair}");
    }
}

struct Report<'a> {
    model: &'a RobotModel,
    com: [f64; 3],
    gravity: &'a [f64],
    repairs: &'a [Repair],
}

fn kind_name(kind: JointKind) -> &'static str {
    match kind {
        JointKind::Revolute => "revolute",
        JointKind::Continuous => "continuous",
        JointKind::Prismatic => "prismatic",
        JointKind::Fixed => "fixed",
        JointKind::Floating => "floating",
    }
}

impl Report<'_> {
    /// One row per DoF in the canonical order, with its gravity torque at the neutral pose.
    fn dof_rows(&self) -> impl Iterator<Item = (usize, &signbot::model::Joint, f64)> + '_ {
        let offset = self.model.v_offset();
        self.model
            .dof_joints()
            .iter()
            .enumerate()
            .map(move |(i, &j)| (i, &self.model.joints()[j], self.gravity[offset + i]))
    }

    fn table(&self) -> String {
        let m = self.model;
        let mut out = String::new();
        let base = if m.is_floating() {
            "floating (q = [x y z qx qy qz qw] + joints)"
        } else {
            "fixed"
        };
        let _ = writeln!(out, "robot       {}", m.name());
        let _ = writeln!(out, "base        {base}");
        let _ = writeln!(
            out,
            "dof         {} (nq {}, nv {}), {} links, {} rigid bodies{}",
            m.dof(),
            m.nq(),
            m.nv(),
            m.links().len(),
            m.bodies().len(),
            if m.has_mimic() { ", mimic joints" } else { "" }
        );
        let _ = writeln!(out, "total mass  {:.4} kg", m.total_mass());
        let _ = writeln!(
            out,
            "CoM         [{:.4}, {:.4}, {:.4}] m at the neutral pose",
            self.com[0], self.com[1], self.com[2]
        );
        let _ = writeln!(
            out,
            "\n{:>4}  {:<32} {:<10} {:>9} {:>9} {:>9} {:>11}",
            "dof", "joint", "type", "lower", "upper", "effort", "τ_gravity"
        );
        for (i, joint, tau) in self.dof_rows() {
            let l = &joint.limits;
            let _ = writeln!(
                out,
                "{i:>4}  {:<32} {:<10} {:>9.3} {:>9.3} {:>9.1} {:>11.4}",
                joint.name,
                kind_name(joint.kind),
                l.lower,
                l.upper,
                l.effort,
                tau
            );
        }
        out.trim_end().to_owned()
    }

    fn json(&self) -> String {
        let m = self.model;
        // Infinite limits are not JSON numbers: write them as null.
        let num = |x: f64| {
            if x.is_finite() {
                serde_json::json!(x)
            } else {
                serde_json::Value::Null
            }
        };
        let dofs: Vec<_> = self
            .dof_rows()
            .map(|(i, joint, tau)| {
                serde_json::json!({
                    "index": i,
                    "joint": joint.name,
                    "type": kind_name(joint.kind),
                    "lower": num(joint.limits.lower),
                    "upper": num(joint.limits.upper),
                    "velocity": num(joint.limits.velocity),
                    "effort": num(joint.limits.effort),
                    "gravity_torque": tau,
                })
            })
            .collect();
        let report = serde_json::json!({
            "robot": m.name(),
            "floating_base": m.is_floating(),
            "quaternion_order": if m.is_floating() { Some("xyzw") } else { None },
            "dof": m.dof(),
            "nq": m.nq(),
            "nv": m.nv(),
            "links": m.links().iter().map(|l| l.name.as_str()).collect::<Vec<_>>(),
            "total_mass": m.total_mass(),
            "com": self.com,
            "dofs": dofs,
            "repairs": self.repairs.iter().map(ToString::to_string).collect::<Vec<_>>(),
        });
        serde_json::to_string_pretty(&report).expect("a JSON value always serializes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(strict: bool) -> ModelArgs {
        ModelArgs {
            urdf: PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../sdk/core/tests/fixtures/lenient/lenient_leg.urdf"
            )),
            fixed_base: false,
            json: true,
            strict,
        }
    }

    #[test]
    fn lenient_by_default_strict_on_request() {
        // lenient_leg.urdf has a revolute joint without <limit>, massless links between joints,
        // a round-off inertia and an empty <texture/>: loaded with warnings, refused by --strict.
        run(&args(false)).expect("lenient loading accepts it");
        let err = run(&args(true)).unwrap_err();
        assert!(err.contains("filename"), "{err}");
        use clap::Parser as _;
        let parsed = crate::Cli::try_parse_from(["signbot", "model", "robot.urdf", "--strict"]);
        assert!(parsed.is_ok(), "{:?}", parsed.err());
    }
}
