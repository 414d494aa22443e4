//! Resolving a manifest against its robot model: names to indices, patterns expanded, every value
//! checked. All problems are collected, so one run of `check` lists everything to fix.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use super::manifest::{BaseKind, Manifest};
use super::{
    BodyRetargetEntry, BodyRetargetMap, ControlRates, EmbodimentSpec, HandRetargetConfig,
    JointGroup, Keypoint, LowerBodyKind, ManifestError, ManifestProblem, PdGains,
};
use crate::model::{BaseJoint, JointKind, LoadOptions, RobotModel};
use crate::motion::smplx;

/// Number of hand keypoints in the MediaPipe / OpenPose order.
const HAND_KEYPOINTS: usize = 21;

pub(super) fn resolve(
    text: &str,
    path: &Path,
    load_urdf: impl FnOnce(&str) -> Result<(PathBuf, String), ManifestError>,
) -> Result<EmbodimentSpec, ManifestError> {
    let manifest: Manifest = toml::from_str(text).map_err(|e| ManifestError::Toml {
        path: path.to_owned(),
        message: e.to_string().trim_end().to_owned(),
    })?;
    let (urdf_path, xml) = load_urdf(&manifest.robot.urdf)?;
    let base = match manifest.robot.base {
        BaseKind::Floating => BaseJoint::Floating,
        BaseKind::Fixed => BaseJoint::Fixed,
    };
    // Lenient, as every URDF loads (issue 20); `repairs` says what was assumed.
    let (model, repairs) = RobotModel::from_urdf_str_with(&xml, base, LoadOptions::lenient())
        .map_err(|source| ManifestError::Urdf {
            manifest: path.to_owned(),
            urdf: urdf_path.clone(),
            source,
        })?;
    let mut r = Resolver {
        model: &model,
        problems: Vec::new(),
    };
    let resolved = r.resolve_all(&manifest);
    if !r.problems.is_empty() {
        return Err(ManifestError::Invalid {
            path: path.to_owned(),
            problems: r.problems,
        });
    }
    let parts = resolved.expect("every missing part was reported as a problem");
    Ok(EmbodimentSpec {
        name: manifest.robot.name.clone(),
        description: manifest.robot.description.clone(),
        manifest_path: path.to_owned(),
        urdf_path,
        urdf: xml,
        spawn_height: parts.spawn_height,
        lower_body: manifest.control.lower_body,
        rates: parts.rates,
        group_of_dof: parts.group_of_dof,
        default_pose: parts.default_pose,
        pd: parts.pd,
        keypoints: parts.keypoints,
        contact_links: parts.contact_links,
        body_retarget: parts.body_retarget,
        hand_retarget: parts.hand_retarget,
        policy: manifest.policy,
        repairs,
        mass_policy: manifest.simulation.mass_policy,
        kinematic_joints: parts.kinematic_joints,
        package_paths: manifest
            .robot
            .package_path
            .iter()
            .map(|p| path.parent().unwrap_or(Path::new("")).join(p))
            .collect(),
        model,
    })
}

struct Parts {
    spawn_height: f64,
    rates: ControlRates,
    group_of_dof: Vec<JointGroup>,
    default_pose: Vec<f64>,
    pd: Vec<PdGains>,
    keypoints: Vec<Keypoint>,
    contact_links: Vec<usize>,
    body_retarget: Option<BodyRetargetMap>,
    hand_retarget: Vec<HandRetargetConfig>,
    kinematic_joints: Vec<String>,
}

struct Resolver<'m> {
    model: &'m RobotModel,
    problems: Vec<ManifestProblem>,
}

fn is_pattern(s: &str) -> bool {
    s.contains(['*', '?', '['])
}

impl Resolver<'_> {
    fn problem(&mut self, p: ManifestProblem) {
        self.problems.push(p);
    }

    fn invalid(&mut self, field: impl Into<String>, detail: impl Into<String>) {
        self.problem(ManifestProblem::InvalidValue {
            field: field.into(),
            detail: detail.into(),
        });
    }

    fn dof_name(&self, dof: usize) -> &str {
        &self.model.joints()[self.model.dof_joints()[dof]].name
    }

    /// The DoFs a name or glob pattern selects, in canonical order; reports what selects nothing.
    fn dofs_matching(&mut self, section: &str, pattern: &str) -> Vec<usize> {
        if !is_pattern(pattern) {
            if let Some(dof) = self.model.dof_id(pattern) {
                return vec![dof];
            }
            let hint = match self
                .model
                .joint_id(pattern)
                .map(|j| &self.model.joints()[j])
            {
                Some(j) if j.mimic.is_some() => {
                    " (it is a mimic joint and takes no DoF; name the joint it mimics)".to_owned()
                }
                Some(j) if j.kind == JointKind::Fixed => " (it is a fixed joint)".to_owned(),
                Some(_) => " (it is the floating base joint)".to_owned(),
                None => String::new(),
            };
            self.problem(ManifestProblem::UnknownJoint {
                section: section.to_owned(),
                name: pattern.to_owned(),
                hint,
            });
            return Vec::new();
        }
        let glob = match glob::Pattern::new(pattern) {
            Ok(g) => g,
            Err(e) => {
                self.problem(ManifestProblem::InvalidPattern {
                    section: section.to_owned(),
                    pattern: pattern.to_owned(),
                    message: e.msg.to_owned(),
                });
                return Vec::new();
            }
        };
        let dofs: Vec<usize> = self
            .model
            .dof_names()
            .enumerate()
            .filter(|(_, name)| glob.matches(name))
            .map(|(i, _)| i)
            .collect();
        if dofs.is_empty() {
            self.problem(ManifestProblem::PatternMatchesNothing {
                section: section.to_owned(),
                pattern: pattern.to_owned(),
            });
        }
        dofs
    }

    /// The DoFs of a list of names/patterns, deduplicated, in canonical order.
    fn dofs_of_list(&mut self, section: &str, patterns: &[String]) -> Vec<usize> {
        let mut dofs: Vec<usize> = patterns
            .iter()
            .flat_map(|p| self.dofs_matching(section, p))
            .collect();
        dofs.sort_unstable();
        dofs.dedup();
        dofs
    }

    fn link(&mut self, section: &str, name: &str) -> Option<usize> {
        let id = self.model.link_id(name);
        if id.is_none() {
            self.problem(ManifestProblem::UnknownLink {
                section: section.to_owned(),
                name: name.to_owned(),
            });
        }
        id
    }

    fn check_within_limits(&mut self, section: &str, dof: usize, value: f64) {
        let limits = self.model.joints()[self.model.dof_joints()[dof]].limits;
        if !value.is_finite() {
            let name = self.dof_name(dof).to_owned();
            self.invalid(
                format!("[{section}] {name}"),
                format!("{value} is not finite"),
            );
        } else if value < limits.lower || value > limits.upper {
            let joint = self.dof_name(dof).to_owned();
            self.problem(ManifestProblem::OutsideLimits {
                section: section.to_owned(),
                joint,
                value,
                lower: limits.lower,
                upper: limits.upper,
            });
        }
    }

    fn resolve_all(&mut self, m: &Manifest) -> Option<Parts> {
        let spawn_height = self.robot_and_control(m);
        let rates = self.rates(m);
        let group_of_dof = self.groups(m);
        let default_pose = self.default_pose(&m.default_pose);
        let pd = self.pd(m);
        let keypoints = self.keypoints(m);
        let contact_links: Vec<usize> = m
            .frames
            .contact_links
            .iter()
            .filter_map(|l| self.link("frames.contact_links", l))
            .collect();
        let body_retarget = self.body_retarget(m);
        let hand_retarget = self.hand_retarget(m);
        let kinematic_joints = self.kinematic_joints(m, group_of_dof.as_deref());
        Some(Parts {
            spawn_height,
            rates: rates?,
            group_of_dof: group_of_dof?,
            default_pose,
            pd: pd?,
            keypoints,
            contact_links,
            body_retarget,
            hand_retarget,
            kinematic_joints,
        })
    }

    /// `[simulation] kinematic_joints`: joint groups, joint names or patterns, resolved to DoF
    /// names in canonical order (what [`crate::sim::WorldSpec::kinematic_joints`] takes).
    fn kinematic_joints(&mut self, m: &Manifest, groups: Option<&[JointGroup]>) -> Vec<String> {
        const SECTION: &str = "simulation.kinematic_joints";
        let mut dofs = Vec::new();
        for entry in &m.simulation.kinematic_joints {
            if let Some(group) = JointGroup::ALL.into_iter().find(|g| g.key() == entry) {
                let Some(groups) = groups else { continue };
                let before = dofs.len();
                dofs.extend((0..groups.len()).filter(|&d| groups[d] == group));
                if dofs.len() == before {
                    self.invalid(
                        format!("[{SECTION}] {entry}"),
                        "names a joint group with no joints",
                    );
                }
            } else if !is_pattern(entry) && self.model.joint_id(entry).is_none() {
                let groups: Vec<&str> = JointGroup::ALL.iter().map(|g| g.key()).collect();
                self.problem(ManifestProblem::UnknownJoint {
                    section: SECTION.to_owned(),
                    name: entry.clone(),
                    hint: format!(", nor a joint group ({})", groups.join(", ")),
                });
            } else {
                dofs.extend(self.dofs_matching(SECTION, entry));
            }
        }
        dofs.sort_unstable();
        dofs.dedup();
        dofs.into_iter()
            .map(|d| self.dof_name(d).to_owned())
            .collect()
    }

    fn robot_and_control(&mut self, m: &Manifest) -> f64 {
        if m.robot.name.trim().is_empty() {
            self.invalid("[robot] name", "is empty");
        }
        let lower = m.control.lower_body;
        let floating = self.model.is_floating();
        match (floating, lower) {
            (true, LowerBodyKind::FixedBase) => self.invalid(
                "[control] lower_body",
                "is \"fixed_base\" but [robot] base is \"floating\"; use \"legged\" or \"wheeled\", or base = \"fixed\"",
            ),
            (false, LowerBodyKind::Legged | LowerBodyKind::Wheeled) => self.invalid(
                "[control] lower_body",
                format!("is \"{}\" but [robot] base is \"fixed\"; a fixed base takes \"fixed_base\"", lower.key()),
            ),
            _ => {}
        }
        match (floating, m.robot.spawn_height) {
            (true, Some(h)) if h.is_finite() && h > 0.0 => h,
            (true, Some(h)) => {
                self.invalid(
                    "[robot] spawn_height",
                    format!("{h} m; expected a positive height"),
                );
                0.0
            }
            (true, None) => {
                self.invalid(
                    "[robot] spawn_height",
                    "is missing; a floating base needs the root link's height above the ground at reset [m]",
                );
                0.0
            }
            (false, Some(_)) => {
                self.invalid(
                    "[robot] spawn_height",
                    "is given, but a fixed base does not spawn; remove it",
                );
                0.0
            }
            (false, None) => 0.0,
        }
    }

    fn rates(&mut self, m: &Manifest) -> Option<ControlRates> {
        let (physics_hz, control_hz) = (m.control.physics_hz, m.control.control_hz);
        // An absurd rate (1e19 Hz) would have every command loop for ever on physics steps.
        let mut in_range = true;
        for (field, hz) in [
            ("[control] physics_hz", physics_hz),
            ("[control] control_hz", control_hz),
        ] {
            if let Err(detail) = crate::limits::check_rate("the rate", hz) {
                self.invalid(field, detail);
                in_range = false;
            }
        }
        if !in_range {
            return None;
        }
        let ratio = physics_hz / control_hz;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-9 {
            self.invalid(
                "[control] physics_hz",
                format!("{physics_hz} Hz is not a whole multiple of control_hz {control_hz} Hz"),
            );
            return None;
        }
        Some(ControlRates {
            physics_hz,
            control_hz,
        })
    }

    fn groups(&mut self, m: &Manifest) -> Option<Vec<JointGroup>> {
        let n = self.model.dof();
        let mut group_of: Vec<Option<JointGroup>> = vec![None; n];
        for (group, patterns) in m.groups.patterns() {
            let section = format!("groups.{}", group.key());
            for dof in self.dofs_of_list(&section, patterns) {
                match group_of[dof] {
                    Some(first) if first != group => {
                        let joint = self.dof_name(dof).to_owned();
                        self.problem(ManifestProblem::DofInTwoGroups {
                            joint,
                            first: first.key().to_owned(),
                            second: group.key().to_owned(),
                        });
                    }
                    _ => group_of[dof] = Some(group),
                }
            }
        }
        let mut ok = true;
        for (dof, g) in group_of.iter().enumerate() {
            if g.is_none() {
                ok = false;
                let joint = self.dof_name(dof).to_owned();
                self.problem(ManifestProblem::DofInNoGroup { joint });
            }
        }
        let groups: Vec<JointGroup> = group_of.into_iter().flatten().collect();
        let has = |g: JointGroup| groups.contains(&g);
        match m.control.lower_body {
            LowerBodyKind::Legged if !has(JointGroup::Legs) => {
                self.invalid("[groups] legs", "is empty, but lower_body is \"legged\"")
            }
            LowerBodyKind::Wheeled if !has(JointGroup::Wheels) => {
                self.invalid("[groups] wheels", "is empty, but lower_body is \"wheeled\"")
            }
            _ => {}
        }
        ok.then_some(groups)
    }

    fn default_pose(&mut self, table: &BTreeMap<String, f64>) -> Vec<f64> {
        let n = self.model.dof();
        // An exact name beats any pattern; patterns that disagree on a joint are reported.
        let mut exact: Vec<Option<f64>> = vec![None; n];
        let mut globbed: Vec<Vec<(&str, f64)>> = vec![Vec::new(); n];
        for (key, &value) in table {
            for dof in self.dofs_matching("default_pose", key) {
                if is_pattern(key) {
                    globbed[dof].push((key.as_str(), value));
                } else {
                    exact[dof] = Some(value);
                }
            }
        }
        let mut pose = vec![0.0; n];
        for dof in 0..n {
            pose[dof] = match (exact[dof], globbed[dof].as_slice()) {
                (Some(v), _) => v,
                (None, []) => 0.0,
                (None, [(first, v), rest @ ..]) => {
                    if let Some((second, _)) = rest.iter().find(|(_, w)| w != v) {
                        let joint = self.dof_name(dof).to_owned();
                        self.problem(ManifestProblem::AmbiguousDefault {
                            joint,
                            first: (*first).to_owned(),
                            second: (*second).to_owned(),
                        });
                    }
                    *v
                }
            };
            self.check_within_limits("default_pose", dof, pose[dof]);
        }
        pose
    }

    fn pd(&mut self, m: &Manifest) -> Option<Vec<PdGains>> {
        let n = self.model.dof();
        let mut gains: Vec<Option<PdGains>> = vec![None; n];
        for (i, entry) in m.pd.iter().enumerate() {
            let dofs = self.dofs_of_list(&format!("pd entry {}", i + 1), &entry.joints);
            let who = entry.joints.join(", ");
            let mut bad = |field: &'static str, value: f64, expected: &'static str| {
                self.problems.push(ManifestProblem::BadGain {
                    entry: i + 1,
                    joints: who.clone(),
                    field,
                    value,
                    expected,
                });
            };
            if !(entry.kp.is_finite() && entry.kp > 0.0) {
                bad("kp", entry.kp, "set a positive stiffness");
            }
            if !(entry.kd.is_finite() && entry.kd >= 0.0) {
                bad("kd", entry.kd, "set a non-negative damping");
            }
            if let Some(t) = entry.torque_limit {
                if !(t.is_finite() && t > 0.0) {
                    bad(
                        "torque_limit",
                        t,
                        "set a positive limit or leave it out (URDF effort)",
                    );
                }
            }
            for dof in dofs {
                let effort = self.model.joints()[self.model.dof_joints()[dof]]
                    .limits
                    .effort;
                gains[dof] = Some(PdGains {
                    kp: entry.kp,
                    kd: entry.kd,
                    torque_limit: entry.torque_limit.unwrap_or(effort),
                });
            }
        }
        let mut ok = true;
        for (dof, g) in gains.iter().enumerate() {
            if g.is_none() {
                ok = false;
                let joint = self.dof_name(dof).to_owned();
                self.problem(ManifestProblem::MissingGains { joint });
            }
        }
        ok.then(|| gains.into_iter().flatten().collect())
    }

    fn keypoints(&mut self, m: &Manifest) -> Vec<Keypoint> {
        let mut names = HashSet::new();
        let mut out = Vec::new();
        for k in &m.frames.keypoints {
            if !names.insert(k.name.as_str()) {
                self.invalid("keypoints", format!("name '{}' appears twice", k.name));
            }
            let offset = k.offset.unwrap_or([0.0; 3]);
            if offset.iter().any(|x| !x.is_finite()) {
                self.invalid(format!("keypoints {}", k.name), "offset is not finite");
            }
            if let Some(link) = self.link("frames.keypoints", &k.link) {
                out.push(Keypoint {
                    name: k.name.clone(),
                    link,
                    offset: Vector3::from(offset),
                });
            }
        }
        out
    }

    fn body_retarget(&mut self, m: &Manifest) -> Option<BodyRetargetMap> {
        let body = m.retarget.body.as_ref()?;
        let n = self.model.dof();
        let mut tpose = vec![0.0; n];
        for (name, &value) in &body.tpose {
            if is_pattern(name) {
                self.invalid(
                    "[retarget.body] tpose",
                    format!("'{name}': name joints exactly here"),
                );
                continue;
            }
            for dof in self.dofs_matching("retarget.body.tpose", name) {
                tpose[dof] = value;
                self.check_within_limits("retarget.body.tpose", dof, value);
            }
        }
        let mut entries = Vec::new();
        let mut seen_smplx = HashSet::new();
        let mut seen_dofs: BTreeMap<usize, String> = BTreeMap::new();
        for entry in &body.map {
            let Some(smplx_joint) = smplx::joint_index(&entry.smplx) else {
                self.problem(ManifestProblem::UnknownSmplxJoint {
                    name: entry.smplx.clone(),
                });
                continue;
            };
            if !seen_smplx.insert(smplx_joint) {
                self.invalid(
                    "[retarget.body] map",
                    format!("SMPL-X joint '{}' is mapped twice", entry.smplx),
                );
            }
            // Keep the entry's order (root outward), not the canonical order.
            let mut dofs = Vec::new();
            for j in &entry.joints {
                for dof in self.dofs_matching("retarget.body.map", j) {
                    if let Some(other) = seen_dofs.insert(dof, entry.smplx.clone()) {
                        let joint = self.dof_name(dof).to_owned();
                        self.invalid(
                            "[retarget.body] map",
                            format!(
                                "joint '{joint}' is driven by both '{other}' and '{}'",
                                entry.smplx
                            ),
                        );
                    }
                    dofs.push(dof);
                }
            }
            entries.push(BodyRetargetEntry { smplx_joint, dofs });
        }
        Some(BodyRetargetMap { tpose, entries })
    }

    fn hand_retarget(&mut self, m: &Manifest) -> Vec<HandRetargetConfig> {
        let mut out: Vec<HandRetargetConfig> = Vec::new();
        for h in &m.retarget.hand {
            let side = match h.side {
                super::Side::Left => "left",
                super::Side::Right => "right",
            };
            let field = format!("[[retarget.hand]] {side}");
            if out.iter().any(|o| o.side == h.side) {
                self.invalid(&field, "this side is configured twice");
            }
            let dofs = self.dofs_of_list(&format!("retarget.hand {side} joints"), &h.joints);
            let origin_links: Vec<usize> = h
                .origin_links
                .iter()
                .filter_map(|l| self.link("retarget.hand origin_links", l))
                .collect();
            let task_links: Vec<usize> = h
                .task_links
                .iter()
                .filter_map(|l| self.link("retarget.hand task_links", l))
                .collect();
            let n = h.task_links.len();
            if n == 0 {
                self.invalid(&field, "task_links is empty");
            }
            if h.origin_links.len() != n || h.human_origin.len() != n || h.human_task.len() != n {
                self.invalid(
                    &field,
                    format!(
                        "origin_links ({}), task_links ({n}), human_origin ({}) and human_task ({}) must have one entry per vector",
                        h.origin_links.len(),
                        h.human_origin.len(),
                        h.human_task.len()
                    ),
                );
            }
            if let Some(bad) = h
                .human_origin
                .iter()
                .chain(&h.human_task)
                .find(|&&k| k >= HAND_KEYPOINTS)
            {
                self.invalid(
                    &field,
                    format!("human keypoint {bad} is out of range 0..=20 (MediaPipe hand)"),
                );
            }
            if !(h.scaling.is_finite() && h.scaling > 0.0) {
                self.invalid(&field, format!("scaling {} must be positive", h.scaling));
            }
            if !(0.0..=1.0).contains(&h.low_pass_alpha) {
                self.invalid(
                    &field,
                    format!("low_pass_alpha {} must be in [0, 1]", h.low_pass_alpha),
                );
            }
            if !(h.huber_delta.is_finite() && h.huber_delta > 0.0) {
                self.invalid(
                    &field,
                    format!("huber_delta {} must be positive", h.huber_delta),
                );
            }
            if !(h.normal_delta.is_finite() && h.normal_delta >= 0.0) {
                self.invalid(
                    &field,
                    format!("normal_delta {} must be non-negative", h.normal_delta),
                );
            }
            out.push(HandRetargetConfig {
                side: h.side,
                dofs,
                origin_links,
                task_links,
                human_origin: h.human_origin.clone(),
                human_task: h.human_task.clone(),
                scaling: h.scaling,
                low_pass_alpha: h.low_pass_alpha,
                huber_delta: h.huber_delta,
                normal_delta: h.normal_delta,
            });
        }
        out
    }
}
