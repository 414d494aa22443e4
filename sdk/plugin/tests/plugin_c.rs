//! Plugins written in C against the generated header (`sdk/plugin/include/signbot_plugin.h`), compiled
//! here with `gcc -shared -fPIC` from `sdk/plugin/tests/c_plugins/*.c` and loaded through the host path
//! every plugin takes (`Plugin::load`, `.backend()`, `create_world`, `command`, `step`, `state`).
//!
//! A good backend (`joints.c`: independent unit-mass joints, the SDK's PD law applied in C) must
//! step to the analytic result; broken ones (not a library, no entry symbol, wrong magic, another
//! ABI major, an older world table, errors from `step`, two plugins with one name) must each give
//! a clear error naming the file, and leave the host working.
//!
//! Needs `gcc` on the PATH.

use std::collections::HashMap;
use std::mem::{align_of, offset_of, size_of};
use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::sync::{Mutex, OnceLock};

use signbot_core::sim::{
    Command, CommandBuffer, DynamicsParams, PhysicsBackend, Pose, SimError, World, WorldSpec,
};
use signbot_plugin::abi::*;
use signbot_plugin::{discover, Plugin, PluginError, PluginKind};

/// Three revolute joints in a chain, bolted to the world (the C world ignores the URDF itself,
/// but its JSON-escaped text is part of the spec the C parser has to get through).
const URDF: &str = r#"<robot name="three">
  <link name="base"/>
  <joint name="j0" type="revolute"><parent link="base"/><child link="l0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="20" velocity="10"/></joint>
  <link name="l0"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="20" velocity="10"/></joint>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="5" velocity="10"/></joint>
  <link name="l2"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>"#;

const JOINTS_C: &str = "joints.c";

// ---------------------------------------------------------------------------------------------
// Building the C plugins

fn sdk_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// This test process's output directory under cargo's target/tmp (stale ones of earlier runs
/// are removed).
fn out_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
        if let Ok(entries) = std::fs::read_dir(tmp) {
            for entry in entries.flatten() {
                let stale = entry
                    .file_name()
                    .to_string_lossy()
                    .starts_with("c_plugins-")
                    && entry
                        .metadata()
                        .and_then(|m| m.modified())
                        .ok()
                        .and_then(|t| t.elapsed().ok())
                        .is_some_and(|age| age.as_secs() > 3600);
                if stale {
                    let _ = std::fs::remove_dir_all(entry.path());
                }
            }
        }
        let dir = tmp.join(format!("c_plugins-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::canonicalize(&dir).unwrap()
    })
}

/// Runs gcc with `args`, failing clearly when it is missing or the compile fails.
fn gcc(args: &[String]) {
    let output = match Process::new("gcc").args(args).output() {
        Ok(output) => output,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => panic!(
            "gcc was not found on the PATH: the C plugin tests compile sdk/plugin/tests/c_plugins/*.c \
             with `gcc -shared -fPIC` (install it, e.g. `apt-get install gcc`)"
        ),
        Err(e) => panic!("cannot run gcc: {e}"),
    };
    assert!(
        output.status.success(),
        "gcc {} failed ({}):\n{}",
        args.join(" "),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Compiles `sdk/plugin/tests/c_plugins/<source>` with `-D<defines>` into `lib<name>.so` (once per
/// test process and name).
fn build(name: &str, source: &str, defines: &[&str]) -> PathBuf {
    static BUILT: Mutex<Option<HashMap<String, PathBuf>>> = Mutex::new(None);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(path) = built.get_or_insert_with(HashMap::new).get(name) {
        return path.clone();
    }
    let library = out_dir().join(format!(
        "{}{name}.{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_EXTENSION
    ));
    let mut args: Vec<String> = [
        "-std=c11",
        "-Wall",
        "-Wextra",
        "-pedantic",
        "-Werror",
        "-O2",
        "-shared",
        "-fPIC",
        "-fvisibility=hidden",
    ]
    .map(String::from)
    .to_vec();
    args.push(format!("-I{}", sdk_dir().join("include").display()));
    args.extend(defines.iter().map(|d| format!("-D{d}")));
    args.push("-o".into());
    args.push(library.display().to_string());
    args.push(
        sdk_dir()
            .join("tests/c_plugins")
            .join(source)
            .display()
            .to_string(),
    );
    args.push("-lm".into());
    gcc(&args);
    built
        .get_or_insert_with(HashMap::new)
        .insert(name.to_owned(), library.clone());
    library
}

fn good_plugin() -> PathBuf {
    build("sbt_c_joints", JOINTS_C, &[])
}

// ---------------------------------------------------------------------------------------------
// Worlds

fn spec() -> WorldSpec {
    let mut spec = WorldSpec::from_urdf(URDF, false).unwrap().with_dt(0.01);
    spec.initial_q = vec![0.1, -0.2, 0.3];
    spec.initial_v = vec![0.5, 0.0, -1.0];
    for a in &mut spec.actuators {
        a.kp = 100.0;
        a.kd = 20.0;
    }
    spec
}

fn world_of(library: &Path, spec: &WorldSpec) -> Box<dyn World> {
    let plugin = Plugin::load(library).unwrap();
    plugin.backend().unwrap().create_world(spec).unwrap()
}

fn assert_close(actual: &[f64], expected: &[f64], tol: f64, what: &str) {
    assert_eq!(actual.len(), expected.len(), "{what}");
    for (i, (a, e)) in actual.iter().zip(expected).enumerate() {
        assert!((a - e).abs() <= tol, "{what}[{i}]: {a} vs {e}");
    }
}

/// After a failure, the host still loads and steps the good C plugin.
fn assert_host_alive() {
    let mut world = world_of(&good_plugin(), &spec());
    world.command(Command::Torque(&[1.0, 0.0, 0.0])).unwrap();
    world.step().unwrap();
    assert!((world.state().time - 0.01).abs() < 1e-15);
    assert!(world.state().v[0] > 0.5);
}

fn assert_names_file(err: &PluginError, path: &Path) {
    let path = std::fs::canonicalize(path).unwrap();
    let message = err.to_string();
    assert!(
        message.contains(&path.display().to_string()),
        "the error does not name {}: {message}",
        path.display()
    );
}

// ---------------------------------------------------------------------------------------------
// The good plugin

#[test]
fn descriptor_of_the_c_plugin() {
    let plugin = Plugin::load(good_plugin()).unwrap();
    let info = plugin.info();
    assert_eq!(info.name, "c-joints");
    assert_eq!(info.kind, PluginKind::Backend);
    assert_eq!(info.version, "1.2.3");
    assert_eq!(info.sdk_version, "C header");
    assert_eq!(
        (info.abi_major, info.abi_minor),
        (SB_ABI_MAJOR, SB_ABI_MINOR)
    );
    assert_eq!(plugin.backend().unwrap().name(), "c-joints");
}

#[test]
fn constant_torque_gives_the_analytic_trajectory() {
    let spec = spec();
    let mut world = world_of(&good_plugin(), &spec);
    let dims = world.dims();
    assert_eq!(
        (dims.nq, dims.nv, dims.dof, dims.contacts, dims.links),
        (3, 3, 3, 0, 4)
    );
    assert_eq!(world.state().q, spec.initial_q);
    assert_eq!(world.state().v, spec.initial_v);
    assert_eq!(world.state().time, 0.0);

    // The third torque is past its limit (effort 5) and is clipped.
    world.command(Command::Torque(&[1.0, -2.0, 8.0])).unwrap();
    let tau = [1.0, -2.0, 5.0];
    for _ in 0..100 {
        world.step().unwrap();
    }
    let s = world.state();
    let t = 1.0;
    assert!((s.time - t).abs() < 1e-12, "time {}", s.time);
    // q(t) = q0 + v0 t + τ t²/2, v(t) = v0 + τ t: exact for a torque held constant.
    let q: Vec<f64> = (0..3)
        .map(|i| spec.initial_q[i] + spec.initial_v[i] * t + 0.5 * tau[i] * t * t)
        .collect();
    let v: Vec<f64> = (0..3).map(|i| spec.initial_v[i] + tau[i] * t).collect();
    assert_close(&s.q, &q, 1e-12, "q");
    assert_close(&s.v, &v, 1e-12, "v");
    assert_eq!(s.tau, tau);
    assert_eq!(s.base_orientation_xyzw, [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(s.imu.projected_gravity, [0.0, 0.0, -1.0]);
}

#[test]
fn pd_law_in_c_is_the_sdk_law() {
    let spec = spec();
    let mut world = world_of(&good_plugin(), &spec);
    let targets = [0.5, 0.0, -0.4];
    let feedforward = [0.0, 1.0, 0.0];
    let gain_scale = vec![[1.0, 1.0], [0.5, 2.0], [1.2, 0.8]];
    let mut params = DynamicsParams::nominal(3, 1.0, spec.gravity);
    params.gain_scale = gain_scale.clone();
    world.set_dynamics(&params).unwrap();
    let command = Command::Pd {
        targets: &targets,
        feedforward: Some(&feedforward),
    };
    world.command(command).unwrap();

    // The same law (the SDK's own CommandBuffer::torques) and integration, in Rust.
    let law = CommandBuffer::from_command(command, 3).unwrap();
    let (mut q, mut v) = (spec.initial_q.clone(), spec.initial_v.clone());
    let mut tau = [0.0; 3];
    for step in 0..300 {
        law.torques(&spec.actuators, &gain_scale, &q, &v, &mut tau);
        for i in 0..3 {
            q[i] += v[i] * spec.dt + 0.5 * tau[i] * spec.dt * spec.dt;
            v[i] += tau[i] * spec.dt;
        }
        world.step().unwrap();
        let s = world.state();
        assert_close(&s.q, &q, 1e-12, &format!("q at step {step}"));
        assert_close(&s.v, &v, 1e-12, &format!("v at step {step}"));
        assert_close(&s.tau, &tau, 1e-12, &format!("tau at step {step}"));
    }
    // Joint 0 (ζ = 1, ω = 10 rad/s) has settled at its target after 3 s.
    assert!(
        (world.state().q[0] - targets[0]).abs() < 1e-6,
        "{:?}",
        world.state().q
    );
}

#[test]
fn the_other_calls_cross_with_their_results_and_errors() {
    let spec = spec();
    let plugin = Plugin::load(good_plugin()).unwrap();
    let backend = plugin.backend().unwrap();
    let mut world = backend.create_world(&spec).unwrap();

    world.reset(&[1.0, 2.0, 3.0], &[0.0; 3]).unwrap();
    assert_eq!(world.state().q, [1.0, 2.0, 3.0]);
    let mut poses = vec![
        Pose {
            position: [9.0; 3],
            orientation_xyzw: [9.0; 4],
        };
        4
    ];
    world.link_poses(&mut poses).unwrap();
    assert_eq!(poses[0].position, [0.0; 3]);
    assert_eq!(poses[0].orientation_xyzw, [0.0, 0.0, 0.0, 1.0]);
    for (l, pose) in poses.iter().enumerate().skip(1) {
        let angle = world.state().q[l - 1];
        assert_eq!(pose.position, [l as f64, 0.0, 0.0]);
        assert_close(
            &pose.orientation_xyzw,
            &[0.0, 0.0, (0.5 * angle).sin(), (0.5 * angle).cos()],
            1e-15,
            "orientation",
        );
    }

    match world.push([0.1, 0.0, 0.0]) {
        Err(SimError::Unsupported { backend, what }) => {
            assert_eq!(backend, "c-joints");
            assert!(what.contains("bolted to the world"), "{what}");
        }
        other => panic!("push: {other:?}"),
    }
    let mut params = DynamicsParams::nominal(3, 1.0, spec.gravity);
    params.gain_scale.pop();
    match world.set_dynamics(&params) {
        Err(SimError::InvalidInput { what, detail }) => {
            assert_eq!(what, "dynamics parameters");
            assert!(detail.contains("gain_scale has 4 numbers"), "{detail}");
        }
        other => panic!("set_dynamics: {other:?}"),
    }

    let mut floating = spec.clone();
    floating.floating_base = true;
    match backend.create_world(&floating) {
        Err(SimError::InvalidSpec { detail }) => assert!(detail.contains("fixed base"), "{detail}"),
        other => panic!("floating base: {other:?}"),
    }
    let mut short = spec;
    short.initial_q.pop();
    match backend.create_world(&short) {
        Err(SimError::InvalidSpec { detail }) => {
            assert!(detail.contains("initial_q has 2 values"), "{detail}")
        }
        other => panic!("short initial_q: {other:?}"),
    }
}

/// Every type of the generated header has the size, alignment and field offsets of abi.rs.
#[test]
fn header_layout_is_the_rust_layout() {
    let mut c = String::from("#include <stdalign.h>\n#include \"signbot_plugin.h\"\n\n");
    macro_rules! layout {
        ($($ty:ident { $($field:ident),* $(,)? })*) => {$(
            c += &format!(
                "_Static_assert(sizeof({0}) == {1}, \"sizeof({0}) is not Rust's {1}\");\n\
                 _Static_assert(alignof({0}) == {2}, \"alignof({0}) is not Rust's {2}\");\n",
                stringify!($ty), size_of::<$ty>(), align_of::<$ty>(),
            );
            $(c += &format!(
                "_Static_assert(offsetof({0}, {1}) == {2}, \"offsetof({0}, {1}) is not Rust's {2}\");\n",
                stringify!($ty), stringify!($field), offset_of!($ty, $field),
            );)*
        )*};
    }
    layout! {
        SbStr { ptr, len }
        SbError { kind, message, capacity, len, value }
        SbDescriptor { magic, abi_major, abi_minor, struct_size, kind, name, version, sdk_version, vtable }
        SbWorldHandle { ctx, vtable }
        SbBackendVTable { struct_size, create_world }
        SbWorldDims { nq, nv, dof, contacts, links }
        SbStateBuffers {
            time, q, v, tau, base_position, base_orientation_xyzw, base_linear_velocity,
            base_angular_velocity, imu_angular_velocity, imu_linear_acceleration,
            imu_projected_gravity, contact_forces,
        }
        SbPose { position, orientation_xyzw }
        SbWorldVTable {
            struct_size, destroy, dims, reset, command_pd, command_torque, step, read_state,
            push, set_dynamics, link_poses,
        }
        SbEmbodimentSource { name, manifest_path, manifest, urdf }
        SbEmbodimentVTable { struct_size, count, get }
        SbClipView { fps, frames, poses, trans, betas, n_betas, flat_hand_mean, has_text, text }
        SbOwnedStr { text, ctx, release }
        SbOwnedClip { clip, ctx, release }
        SbCerebralHandle { ctx, vtable }
        SbCerebralVTable { struct_size, create }
        SbCerebralInstanceVTable { struct_size, destroy, translate, respond, generate }
    }
    c += &format!(
        "_Static_assert(sizeof(SbStatus) == {}, \"sizeof(SbStatus)\");\n",
        size_of::<SbStatus>()
    );
    for (name, value) in [
        ("SB_MAGIC", SB_MAGIC),
        ("SB_ABI_MAJOR", SB_ABI_MAJOR.into()),
        ("SB_ABI_MINOR", SB_ABI_MINOR.into()),
        ("SB_KIND_BACKEND", SB_KIND_BACKEND.into()),
        ("SB_KIND_EMBODIMENT", SB_KIND_EMBODIMENT.into()),
        ("SB_KIND_CEREBRAL", SB_KIND_CEREBRAL.into()),
        ("SB_OK", SB_OK as u64),
        ("SB_ERROR", SB_ERROR as u64),
        ("SB_ERR_INVALID_SPEC", SB_ERR_INVALID_SPEC.into()),
        ("SB_ERR_INVALID_INPUT", SB_ERR_INVALID_INPUT.into()),
        ("SB_ERR_DIVERGED", SB_ERR_DIVERGED.into()),
        ("SB_ERR_UNSUPPORTED", SB_ERR_UNSUPPORTED.into()),
        ("SB_ERR_FAILED", SB_ERR_FAILED.into()),
        ("SB_ERR_PANIC", SB_ERR_PANIC.into()),
    ] {
        c += &format!(
            "_Static_assert((unsigned long long)({name}) == {value}ULL, \"{name} is not {value}\");\n"
        );
    }
    let source = out_dir().join("layout_check.c");
    std::fs::write(&source, c).unwrap();
    gcc(&[
        "-std=c11".into(),
        "-Wall".into(),
        "-Werror".into(),
        "-fsyntax-only".into(),
        format!("-I{}", sdk_dir().join("include").display()),
        source.display().to_string(),
    ]);
}

// ---------------------------------------------------------------------------------------------
// Broken plugins: each a clear error naming the file, and the host lives on

#[test]
fn a_text_file_is_not_a_library() {
    let path = out_dir().join(format!("not_a_library.{}", std::env::consts::DLL_EXTENSION));
    std::fs::write(&path, "this is a text file, not a shared library\n").unwrap();
    let err = Plugin::load(&path).unwrap_err();
    assert!(matches!(err, PluginError::NotALibrary { .. }), "{err:?}");
    assert_names_file(&err, &path);
    assert!(
        err.to_string().contains("is not a loadable shared library"),
        "{err}"
    );
    assert_host_alive();
}

#[test]
fn a_library_without_the_entry_symbol_is_not_a_plugin() {
    let path = build("sbt_c_no_entry", "no_entry.c", &[]);
    let err = Plugin::load(&path).unwrap_err();
    assert!(matches!(err, PluginError::MissingEntry { .. }), "{err:?}");
    assert_names_file(&err, &path);
    assert!(err.to_string().contains("signbot_plugin_entry"), "{err}");
    assert_host_alive();
}

#[test]
fn a_wrong_magic_number_is_refused() {
    let path = build(
        "sbt_c_bad_magic",
        JOINTS_C,
        &["SBT_MAGIC=0x0123456789ABCDEFULL"],
    );
    let err = Plugin::load(&path).unwrap_err();
    match &err {
        PluginError::BadMagic {
            found, expected, ..
        } => {
            assert_eq!(*found, 0x0123_4567_89AB_CDEF);
            assert_eq!(*expected, SB_MAGIC);
        }
        other => panic!("{other:?}"),
    }
    assert_names_file(&err, &path);
    assert!(err.to_string().contains("bad magic number"), "{err}");
    assert_host_alive();
}

#[test]
fn another_abi_major_is_refused() {
    let path = build("sbt_c_abi2", JOINTS_C, &["SBT_ABI_MAJOR=2"]);
    let err = Plugin::load(&path).unwrap_err();
    match &err {
        PluginError::AbiMismatch {
            plugin_major,
            host_major,
            ..
        } => assert_eq!((*plugin_major, *host_major), (2, SB_ABI_MAJOR)),
        other => panic!("{other:?}"),
    }
    assert_names_file(&err, &path);
    assert!(
        err.to_string().contains("built for plugin ABI 2.0"),
        "{err}"
    );
    assert_host_alive();
}

#[test]
fn an_older_world_table_steps_but_has_no_link_poses() {
    let path = build("sbt_c_old_table", JOINTS_C, &["SBT_OLD_WORLD_TABLE"]);
    let mut world = world_of(&path, &spec());
    world.command(Command::Torque(&[2.0, 0.0, 0.0])).unwrap();
    for _ in 0..10 {
        world.step().unwrap();
    }
    let s = world.state();
    // 0.1 + 0.5·0.1 + ½·2·0.1²
    assert!((s.q[0] - 0.16).abs() < 1e-12, "{:?}", s.q);
    assert!((s.time - 0.1).abs() < 1e-12);
    let mut poses = vec![
        Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        };
        4
    ];
    match world.link_poses(&mut poses) {
        Err(SimError::Unsupported { backend, what }) => {
            assert_eq!(backend, "c-joints");
            assert!(what.contains("link_poses"), "{what}");
            assert!(what.contains("predates"), "{what}");
        }
        other => panic!("{other:?}"),
    }
    // The calls the table has still work after the refusal.
    world.step().unwrap();
    assert_host_alive();
}

#[test]
fn an_error_from_step_crosses_with_its_kind_message_and_time() {
    let mut spec = spec();
    spec.options.insert("diverge_at".into(), 0.105.into());
    let mut world = world_of(&good_plugin(), &spec);
    for _ in 0..10 {
        world.step().unwrap();
    }
    let time = world.state().time;
    match world.step() {
        Err(SimError::Diverged { time: at, detail }) => {
            assert_eq!(at, time);
            assert!(detail.contains("the C joints blew up"), "{detail}");
            assert!(detail.contains("diverge_at = 0.105 s"), "{detail}");
        }
        other => panic!("{other:?}"),
    }
    // The state stays the last good one.
    assert_eq!(world.state().time, time);
    assert_host_alive();
}

#[test]
fn two_plugins_with_one_name_are_a_discovery_problem() {
    let first = build("sbt_c_dup_a", JOINTS_C, &[]);
    let second = build("sbt_c_dup_b", JOINTS_C, &[]);
    let found = discover(&[first.clone(), second.clone()]);
    let duplicate = found
        .problems
        .iter()
        .find(|p| matches!(p, PluginError::DuplicateName { name, .. } if name == "c-joints"))
        .unwrap_or_else(|| panic!("no duplicate-name problem in {:?}", found.problems));
    match duplicate {
        PluginError::DuplicateName {
            first: a,
            second: b,
            ..
        } => assert_eq!((a, b), (&first, &second)),
        _ => unreachable!(),
    }
    let message = duplicate.to_string();
    assert!(
        message.contains("two plugins are named 'c-joints'"),
        "{message}"
    );
    assert!(message.contains(&first.display().to_string()), "{message}");
    assert!(message.contains(&second.display().to_string()), "{message}");
    // The first one found is the one used.
    let plugin = found.find(PluginKind::Backend, "c-joints").unwrap();
    assert_eq!(plugin.info().path, first);
    assert_host_alive();
}
