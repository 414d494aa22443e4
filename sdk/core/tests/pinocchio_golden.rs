//! Kinematics and dynamics against golden values computed by pinocchio.
//!
//! The fixtures (`tests/fixtures/golden/*.json`, URDFs in `tests/fixtures/urdf/`) are produced by
//! `scripts/golden/pinocchio_golden.py`; the README's test command regenerates them with a pinned
//! pinocchio and checks they match the committed files. Joint order in a fixture is pinocchio's
//! and is mapped by name here.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use signbot_core::dynamics;
use signbot_core::kinematics::{self, ReferenceFrame};
use signbot_core::model::{BaseJoint, JointKind, LoadOptions, RobotModel};

/// |ours − pinocchio| ≤ TOLERANCE · max(1, |pinocchio|).
const TOLERANCE: f64 = 1e-9;

#[derive(Deserialize)]
struct Golden {
    model: String,
    urdf: String,
    floating_base: bool,
    nq: usize,
    nv: usize,
    joint_names: Vec<String>,
    total_mass: f64,
    samples: Vec<Sample>,
    /// A fixture of lenient loading (`tests/fixtures/lenient/`): strict loading refuses it, and
    /// it is loaded with [`LoadOptions::default`], repairs and all (issue 20).
    #[serde(default)]
    lenient: bool,
}

#[derive(Deserialize)]
struct FramePose {
    translation: Vec<f64>,
    rotation: Vec<f64>,
}

#[derive(Deserialize)]
struct FrameJacobians {
    world: Vec<f64>,
    local_world_aligned: Vec<f64>,
    local: Vec<f64>,
}

#[derive(Deserialize)]
struct Sample {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
    frames: BTreeMap<String, FramePose>,
    jacobians: BTreeMap<String, FrameJacobians>,
    rnea: Vec<f64>,
    gravity_torque: Vec<f64>,
    crba: Vec<f64>,
    aba: Vec<f64>,
    com: Vec<f64>,
    com_jacobian: Vec<f64>,
}

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn golden_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(fixtures_dir().join("golden"))
        .expect("golden fixtures directory")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files
}

fn load(path: &Path) -> (Golden, RobotModel) {
    let text = std::fs::read_to_string(path).expect("readable fixture");
    let golden: Golden = serde_json::from_str(&text).expect("well-formed fixture");
    let base = if golden.floating_base {
        BaseJoint::Floating
    } else {
        BaseJoint::Fixed
    };
    let path = fixtures_dir().join(&golden.urdf);
    let model = if golden.lenient {
        assert!(
            RobotModel::from_urdf_file(&path, base).is_err(),
            "{}: a lenient fixture that strict loading accepts tests no repair",
            golden.model
        );
        RobotModel::from_urdf_file_with(&path, base, LoadOptions::default()).map(|(m, _)| m)
    } else {
        RobotModel::from_urdf_file(&path, base)
    }
    .unwrap_or_else(|e| panic!("{}: {e}", golden.model));
    (golden, model)
}

/// Maps fixture velocity indices (pinocchio order) to ours.
struct IndexMap {
    v: Vec<usize>,
    q: Vec<usize>,
}

fn index_map(golden: &Golden, model: &RobotModel) -> IndexMap {
    assert_eq!(golden.nq, model.nq(), "{}: nq", golden.model);
    assert_eq!(golden.nv, model.nv(), "{}: nv", golden.model);
    assert_eq!(
        golden.joint_names.len(),
        model.dof(),
        "{}: DoF",
        golden.model
    );
    let (qo, vo) = (model.q_offset(), model.v_offset());
    let dofs: Vec<usize> = golden
        .joint_names
        .iter()
        .map(|n| {
            model
                .dof_id(n)
                .unwrap_or_else(|| panic!("{}: no DoF named {n}", golden.model))
        })
        .collect();
    IndexMap {
        q: (0..qo).chain(dofs.iter().map(|d| qo + d)).collect(),
        v: (0..vo).chain(dofs.iter().map(|d| vo + d)).collect(),
    }
}

fn permute(x: &[f64], map: &[usize]) -> Vec<f64> {
    let mut out = vec![0.0; x.len()];
    for (k, &i) in map.iter().enumerate() {
        out[i] = x[k];
    }
    out
}

struct Report {
    checked: usize,
    failures: Vec<String>,
}

impl Report {
    fn check(&mut self, what: &dyn Fn() -> String, ours: f64, reference: f64) {
        self.checked += 1;
        let err = (ours - reference).abs();
        // NaN fails too: only a finite error within tolerance passes.
        let within = err <= TOLERANCE * reference.abs().max(1.0);
        if !within {
            if self.failures.len() < 40 {
                self.failures.push(format!(
                    "{}: ours {ours:.15e}, pinocchio {reference:.15e}, error {err:.3e}",
                    what()
                ));
            } else if self.failures.len() == 40 {
                self.failures.push("…".to_owned());
            }
        }
    }
}

fn check_model(path: &Path, report: &mut Report) {
    let (golden, model) = load(path);
    let map = index_map(&golden, &model);
    let nv = model.nv();
    let mut data = model.data();
    let name = golden.model.as_str();
    report.check(
        &|| format!("{name}: total mass"),
        model.total_mass(),
        golden.total_mass,
    );
    for (s, sample) in golden.samples.iter().enumerate() {
        let q = permute(&sample.q, &map.q);
        let v = permute(&sample.v, &map.v);
        let a = permute(&sample.a, &map.v);
        let tau = permute(&sample.tau, &map.v);

        kinematics::forward_kinematics(&model, &mut data, &q).unwrap();
        for (link, pose) in &sample.frames {
            let id = model
                .link_id(link)
                .unwrap_or_else(|| panic!("{name}: no link {link}"));
            let ours = kinematics::link_pose(&model, &data, id);
            for r in 0..3 {
                report.check(
                    &|| format!("{name}[{s}] {link} translation[{r}]"),
                    ours.translation[r],
                    pose.translation[r],
                );
                for c in 0..3 {
                    report.check(
                        &|| format!("{name}[{s}] {link} rotation[{r},{c}]"),
                        ours.rotation[(r, c)],
                        pose.rotation[3 * r + c],
                    );
                }
            }
        }
        for (link, jacobians) in &sample.jacobians {
            let id = model.link_id(link).unwrap();
            for (frame, reference) in [
                (ReferenceFrame::World, &jacobians.world),
                (
                    ReferenceFrame::LocalWorldAligned,
                    &jacobians.local_world_aligned,
                ),
                (ReferenceFrame::Local, &jacobians.local),
            ] {
                let ours = kinematics::link_jacobian(&model, &mut data, &q, id, frame).unwrap();
                for r in 0..6 {
                    for c in 0..nv {
                        report.check(
                            &|| format!("{name}[{s}] J_{frame:?}({link})[{r},{c}]"),
                            ours[(r, map.v[c])],
                            reference[r * nv + c],
                        );
                    }
                }
            }
        }
        let rnea = dynamics::rnea(&model, &mut data, &q, &v, &a)
            .unwrap()
            .clone();
        let gravity = dynamics::gravity_torques(&model, &mut data, &q)
            .unwrap()
            .clone();
        let crba = dynamics::crba(&model, &mut data, &q).unwrap().clone();
        let aba = dynamics::aba(&model, &mut data, &q, &v, &tau)
            .unwrap()
            .clone();
        for c in 0..nv {
            let i = map.v[c];
            report.check(
                &|| format!("{name}[{s}] rnea[{c}]"),
                rnea[i],
                sample.rnea[c],
            );
            report.check(
                &|| format!("{name}[{s}] gravity[{c}]"),
                gravity[i],
                sample.gravity_torque[c],
            );
            report.check(&|| format!("{name}[{s}] aba[{c}]"), aba[i], sample.aba[c]);
            for r in 0..nv {
                report.check(
                    &|| format!("{name}[{s}] crba[{r},{c}]"),
                    crba[(map.v[r], i)],
                    sample.crba[r * nv + c],
                );
            }
        }
        let com = kinematics::center_of_mass(&model, &mut data, &q).unwrap();
        let com_jacobian = kinematics::center_of_mass_jacobian(&model, &mut data, &q)
            .unwrap()
            .clone();
        for r in 0..3 {
            report.check(&|| format!("{name}[{s}] com[{r}]"), com[r], sample.com[r]);
            for c in 0..nv {
                report.check(
                    &|| format!("{name}[{s}] com_jacobian[{r},{c}]"),
                    com_jacobian[(r, map.v[c])],
                    sample.com_jacobian[r * nv + c],
                );
            }
        }
    }
}

#[test]
fn kinematics_and_dynamics_match_pinocchio() {
    let files = golden_files();
    assert!(
        files.len() >= 19,
        "expected the random trees and the humanoid, found {} fixtures",
        files.len()
    );
    // Each of the project's robots is in the set (scripts/golden/pinocchio_golden.py EMBODIMENTS),
    // and the lenient-loading fixtures (LENIENT).
    for robot in [
        "h1",
        "w1",
        "linker_hand",
        "linker_hand_left",
        "linker_hand_l20",
        "lenient_leg",
        "lenient_arm",
    ] {
        assert!(
            files
                .iter()
                .any(|f| f.file_stem().and_then(|s| s.to_str()) == Some(robot)),
            "no golden fixture for the embodiment {robot}"
        );
    }
    let mut report = Report {
        checked: 0,
        failures: Vec::new(),
    };
    for file in &files {
        check_model(file, &mut report);
    }
    assert!(
        report.failures.is_empty(),
        "{} of {} values differ from pinocchio beyond {TOLERANCE:e}:\n{}",
        report.failures.len(),
        report.checked,
        report.failures.join("\n")
    );
    eprintln!(
        "{} values from {} models agree with pinocchio",
        report.checked,
        files.len()
    );
}

/// Guards the fixture set: every joint type, mimic joints and both base kinds are covered.
#[test]
fn golden_fixtures_cover_every_joint_type() {
    let mut kinds = std::collections::HashSet::new();
    let (mut mimic, mut fixed_base, mut floating_base, mut max_dof) = (false, false, false, 0);
    for file in golden_files() {
        let (golden, model) = load(&file);
        if golden.floating_base {
            floating_base = true;
        } else {
            fixed_base = true;
        }
        mimic |= model.has_mimic();
        max_dof = max_dof.max(model.dof());
        for j in model.joints() {
            kinds.insert(format!("{:?}", j.kind));
        }
    }
    for kind in [
        JointKind::Revolute,
        JointKind::Continuous,
        JointKind::Prismatic,
        JointKind::Fixed,
    ] {
        assert!(
            kinds.contains(&format!("{kind:?}")),
            "no {kind:?} joint in the fixtures"
        );
    }
    assert!(mimic, "no mimic joint in the fixtures");
    assert!(fixed_base && floating_base, "fixtures need both base kinds");
    assert!(
        max_dof >= 60,
        "fixtures need a 60-DoF tree, largest has {max_dof}"
    );
}
