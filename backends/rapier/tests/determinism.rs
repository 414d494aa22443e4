//! Same spec, seed and commands: bitwise identical states.

mod common;

use common::*;
use signbot_backend_rapier::RapierBackend;
use signbot_core::sim::{
    Command, DynamicsParams, Ground, PhysicsBackend, RobotState, World, WorldSpec,
};

/// A small walker: a box torso on two 2-joint legs with spherical feet, on the ground.
fn walker() -> WorldSpec {
    let leg = |side: &str, y: f64| {
        format!(
            r#"<joint name="{side}_hip" type="revolute"><origin xyz="0 {y} -0.1"/><parent link="torso"/><child link="{side}_thigh"/>
                 <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="60" velocity="10"/></joint>
               <link name="{side}_thigh"><inertial><origin xyz="0 0 -0.15"/><mass value="1"/>
                 <inertia ixx="0.008" iyy="0.008" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
                 <collision><origin xyz="0 0 -0.15"/><geometry><capsule radius="0.03" length="0.24"/></geometry></collision></link>
               <joint name="{side}_knee" type="revolute"><origin xyz="0 0 -0.3"/><parent link="{side}_thigh"/><child link="{side}_shin"/>
                 <axis xyz="0 1 0"/><limit lower="0" upper="2" effort="60" velocity="10"/></joint>
               <link name="{side}_shin"><inertial><origin xyz="0 0 -0.15"/><mass value="0.8"/>
                 <inertia ixx="0.006" iyy="0.006" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
                 <collision><origin xyz="0 0 -0.3"/><geometry><sphere radius="0.04"/></geometry></collision></link>"#
        )
    };
    let urdf = format!(
        r#"<robot name="walker"><link name="torso"><inertial><mass value="6"/>
             <inertia ixx="0.08" iyy="0.06" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
             <collision><geometry><box size="0.2 0.3 0.2"/></geometry></collision></link>
           {}{}</robot>"#,
        leg("left", 0.1),
        leg("right", -0.1)
    );
    let mut spec = WorldSpec::from_urdf(&urdf, true).unwrap();
    spec.ground = Some(Ground::default());
    spec.initial_q[2] = 0.72;
    for a in &mut spec.actuators {
        a.kp = 120.0;
        a.kd = 3.0;
    }
    spec.contact_links = vec!["left_shin".into(), "right_shin".into()];
    spec.with_seed(7)
}

/// Every number of a state as bits.
fn bits(s: &RobotState) -> Vec<u64> {
    let mut out = vec![s.time.to_bits()];
    let all = [&s.q, &s.v, &s.tau];
    out.extend(all.iter().flat_map(|v| v.iter().map(|x| x.to_bits())));
    let arrays = [
        s.base_position,
        s.base_linear_velocity,
        s.base_angular_velocity,
        s.imu.angular_velocity,
        s.imu.linear_acceleration,
        s.imu.projected_gravity,
    ];
    out.extend(arrays.iter().flat_map(|a| a.iter().map(|x| x.to_bits())));
    out.extend(s.base_orientation_xyzw.iter().map(|x| x.to_bits()));
    out.extend(s.contact_forces.iter().flatten().map(|x| x.to_bits()));
    out
}

/// 500 steps of PD with moving targets, a push and new dynamics; the bits of every state.
fn trajectory(world: &mut dyn World, dof: usize) -> Vec<Vec<u64>> {
    let mut out = Vec::new();
    for i in 0..500 {
        let phase = i as f64 * 0.02;
        let targets: Vec<f64> = (0..dof)
            .map(|d| 0.3 * (phase + d as f64).sin() + if d % 2 == 1 { 0.4 } else { -0.2 })
            .collect();
        world
            .command(Command::Pd {
                targets: &targets,
                feedforward: None,
            })
            .unwrap();
        if i == 150 {
            world.push([0.3, -0.2, 0.0]).unwrap();
        }
        if i == 250 {
            let mut p = DynamicsParams::nominal(dof, 0.7, [0.0, 0.0, -9.6]);
            p.gain_scale = vec![[1.1, 0.9]; dof];
            p.added_mass = vec![("torso".into(), 0.5, [0.02, 0.0, 0.05])];
            world.set_dynamics(&p).unwrap();
        }
        world.step().unwrap();
        out.push(bits(world.state()));
    }
    out
}

#[test]
fn two_worlds_from_the_same_spec_are_bitwise_identical() {
    let spec = walker();
    let mut a = RapierBackend.create_world(&spec).unwrap();
    let mut b = RapierBackend.create_world(&spec).unwrap();
    let dof = a.dims().dof;
    let (ta, tb) = (trajectory(&mut *a, dof), trajectory(&mut *b, dof));
    assert_eq!(ta.len(), 500);
    for (i, (x, y)) in ta.iter().zip(&tb).enumerate() {
        assert_eq!(x, y, "states differ at step {i}");
    }
    // The walker did something: it touched the ground.
    assert!(a.state().contact_forces.iter().any(|f| f[2] > 1.0));
    // A reset world replays the same bits (with the dynamics it was given, as a reset keeps
    // them: compare against a fresh world given the same dynamics first).
    a.reset(&spec.initial_q, &spec.initial_v).unwrap();
    let mut c = RapierBackend.create_world(&spec).unwrap();
    let mut p = DynamicsParams::nominal(dof, 0.7, [0.0, 0.0, -9.6]);
    p.gain_scale = vec![[1.1, 0.9]; dof];
    p.added_mass = vec![("torso".into(), 0.5, [0.02, 0.0, 0.05])];
    c.set_dynamics(&p).unwrap();
    c.reset(&spec.initial_q, &spec.initial_v).unwrap();
    assert_eq!(trajectory(&mut *a, dof), trajectory(&mut *c, dof));
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "H1 runs at ~20 steps/s unoptimized; run with --release"
)]
fn two_h1_worlds_are_bitwise_identical() {
    let e = repository_embodiment("h1", "h1.toml");
    let spec = WorldSpec::for_embodiment(&e);
    let targets = e.default_pose().to_vec();
    let mut states = Vec::new();
    for _ in 0..2 {
        let mut w = RapierBackend.create_world(&spec).unwrap();
        w.command(Command::Pd {
            targets: &targets,
            feedforward: None,
        })
        .unwrap();
        let mut all = Vec::new();
        for i in 0..500 {
            if i == 100 {
                w.push([0.2, 0.1, 0.0]).unwrap();
            }
            w.step().unwrap();
            all.push(bits(w.state()));
        }
        states.push(all);
    }
    assert!(states[0] == states[1]);
}
