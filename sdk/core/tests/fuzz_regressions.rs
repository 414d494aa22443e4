//! Replays every URDF the fuzz target ever found (`fuzz/regressions/urdf/`, see its README)
//! through the loader: each must return (an error or a model), never panic or overflow the stack.

use std::path::Path;

use signbot_core::model::{BaseJoint, RobotModel};

#[test]
fn kept_urdf_findings_are_refused_cleanly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/urdf");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    for file in files {
        let bytes = std::fs::read(&file).unwrap();
        if let Ok(xml) = std::str::from_utf8(&bytes) {
            let _ = RobotModel::from_urdf_str(xml, BaseJoint::Fixed);
            let _ = RobotModel::from_urdf_str(xml, BaseJoint::Floating);
        }
    }
}
