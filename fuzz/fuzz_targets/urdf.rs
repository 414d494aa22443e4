//! URDF robot descriptions (XML) into a model.
#![no_main]
use libfuzzer_sys::fuzz_target;
use signbot_core::model::{BaseJoint, RobotModel};

fuzz_target!(|data: &[u8]| {
    if let Ok(xml) = std::str::from_utf8(data) {
        let _ = RobotModel::from_urdf_str(xml, BaseJoint::Fixed);
        let _ = RobotModel::from_urdf_str(xml, BaseJoint::Floating);
    }
});
