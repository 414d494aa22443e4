//! The suite against the reference backend: every case that needs no contact and no joint limit
//! passes (the reference backend has neither, and says so instead of faking them).

use signbot::sim::reference::ReferenceBackend;
use signbot_conformance::run_physics_cases;

#[test]
fn contact_free_cases_pass_on_the_reference_backend() {
    let results = run_physics_cases(&ReferenceBackend);
    let needs_contact_or_limits = [
        "joint_limit_holds",
        "slope_below_friction_stays",
        "slope_above_friction_slides",
        "resting_contact_penetration",
        "resting_contact_drift",
        "no_bounce",
        "imu_at_rest",
        "push_direction",
        "kinematic_joints_ground_carries_mass",
    ];
    for r in &results {
        if needs_contact_or_limits.contains(&r.name.as_str()) {
            // Contact cases are refused with an error (the backend has no ground), never faked;
            // the joint limit is simply not enforced, so it must fail.
            assert!(
                !r.passed,
                "{} passed on a backend without contacts or limits",
                r.name
            );
        } else {
            assert!(
                r.passed,
                "{}: measured {:?} against {:?} ({:?})",
                r.name, r.measured, r.check, r.error
            );
        }
    }
    assert_eq!(results.len(), 25);
}
