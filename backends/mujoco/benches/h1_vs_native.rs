//! H1 (55 DoF) steps per second through the MuJoCo backend (`MujocoWorld` through the `World`
//! trait) against a plain C program stepping the same MJCF with MuJoCo directly, in the same run.
//!
//! `scripts/bench_mujoco_vs_native.sh` sets up the environment and runs it; by hand:
//!
//! ```sh
//! export MUJOCO_DYNAMIC_LINK_DIR=$PWD/target/mujoco/lib LD_LIBRARY_PATH=$PWD/target/mujoco/lib
//! cargo bench -p signbot-backend-mujoco --features mujoco --bench h1_vs_native -- \
//!     [--steps N] [--reps R] [--scenario fixed|floating]
//! ```
//!
//! The bench writes the world's MJCF (`mjcf_from_spec`) and the PD targets to files, compiles
//! `scripts/bench/mujoco_native.c` with `$CC` (default `gcc`) against the headers in
//! `$MUJOCO_INCLUDE_DIR` (default: the `include` directory next to the library that
//! `$MUJOCO_DYNAMIC_LINK_DIR/libmujoco.so` points to, as in the PyPI wheel) and that library, and
//! then, `R` times in turn, runs `N` native steps (one process; its loop alone is timed) and `N`
//! backend steps, with the same resets and the same servo targets. Reported: the medians, the
//! ratio backend / native, and the largest difference of the final joint positions (0 when the
//! backend ran the very same trajectory). One line per scenario starts with `RESULT` for the
//! script: `RESULT mujoco <scenario> <backend steps/s> <native steps/s> <ratio> <max |dq|>`.

#[path = "support/scenario.rs"]
mod scenario;

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use scenario::{median, run, Scenario};
use signbot_backend_mujoco::{availability, mjcf_from_spec, MujocoWorld};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::sim::World;

const MANIFEST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");
const NATIVE_SOURCE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scripts/bench/mujoco_native.c"
);

#[derive(Debug)]
struct Args {
    steps: usize,
    reps: usize,
    scenarios: Vec<Scenario>,
}

fn args() -> Args {
    let mut args = Args {
        steps: 4000,
        reps: 5,
        scenarios: Scenario::ALL.to_vec(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--steps" => args.steps = value().parse().expect("--steps N"),
            "--reps" => args.reps = value().parse().expect("--reps R"),
            "--scenario" => {
                let v = value();
                args.scenarios =
                    vec![Scenario::parse(&v).unwrap_or_else(|| panic!("unknown scenario {v}"))];
            }
            // `cargo bench` passes `--bench`; filters and other harness flags are ignored.
            _ => {}
        }
    }
    assert!(
        args.steps > 0 && args.reps > 0,
        "--steps and --reps must be > 0"
    );
    args
}

/// The directory holding `libmujoco.so` (run time first, then the build's).
fn lib_dir() -> PathBuf {
    std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR")
        .map(PathBuf::from)
        .or_else(|| option_env!("MUJOCO_DYNAMIC_LINK_DIR").map(PathBuf::from))
        .expect("MUJOCO_DYNAMIC_LINK_DIR is not set")
}

/// MuJoCo's headers: `$MUJOCO_INCLUDE_DIR`, else `include/` next to the real library (the wheel's
/// `mujoco` package directory).
fn include_dir(lib: &Path) -> PathBuf {
    if let Some(dir) = std::env::var_os("MUJOCO_INCLUDE_DIR") {
        return PathBuf::from(dir);
    }
    let real = std::fs::canonicalize(lib.join("libmujoco.so")).expect("libmujoco.so");
    real.parent().expect("library directory").join("include")
}

/// Compiles the native baseline into `dir`.
fn compile_native(dir: &Path) -> PathBuf {
    let lib = lib_dir();
    let include = include_dir(&lib);
    assert!(
        include.join("mujoco/mujoco.h").is_file(),
        "no mujoco/mujoco.h in {} (set MUJOCO_INCLUDE_DIR)",
        include.display()
    );
    let exe = dir.join("mujoco_native");
    let cc = std::env::var("CC").unwrap_or_else(|_| "gcc".into());
    let status = Process::new(&cc)
        .args(["-O2", "-o"])
        .arg(&exe)
        .arg(NATIVE_SOURCE)
        .arg(format!("-I{}", include.display()))
        .arg(format!("-L{}", lib.display()))
        .arg("-lmujoco")
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .status()
        .unwrap_or_else(|e| panic!("running {cc}: {e}"));
    assert!(status.success(), "{cc} failed on {NATIVE_SOURCE}");
    exe
}

/// One native run of `steps` steps: (steps/s, final actuated joint positions, warnings).
fn native(
    exe: &Path,
    xml: &Path,
    ctrl: &Path,
    steps: usize,
    reset_every: usize,
) -> (f64, Vec<f64>, u64) {
    let out = Process::new(exe)
        .arg(xml)
        .arg(ctrl)
        .args([steps.to_string(), reset_every.to_string(), "1".into()])
        .output()
        .expect("running the native program");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "native program failed: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (mut rate, mut q, mut warnings) = (None, Vec::new(), 0);
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("rep") => rate = words.nth(2).and_then(|w| w.parse().ok()),
            Some("q") => q = words.map(|w| w.parse().expect("q")).collect(),
            Some("warnings") => warnings = words.next().and_then(|w| w.parse().ok()).unwrap_or(0),
            _ => {}
        }
    }
    (rate.expect("native steps/s"), q, warnings)
}

fn main() {
    let args = args();
    if let Err(e) = availability() {
        println!("SKIPPED h1_vs_native: MuJoCo is not available: {e}");
        return;
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("h1_vs_native");
    std::fs::create_dir_all(&dir).expect("bench directory");
    let exe = compile_native(&dir);
    let e = EmbodimentSpec::from_manifest_file(MANIFEST).expect("H1 manifest");
    let targets = e.default_pose().to_vec();
    let ctrl = dir.join("ctrl.txt");
    let text: Vec<String> = targets.iter().map(|t| format!("{t:e}")).collect();
    std::fs::write(&ctrl, text.join("\n") + "\n").expect("writing the controls");
    let limits: Vec<f64> = e.pd_gains().iter().map(|g| g.torque_limit).collect();
    let (steps, reps) = (args.steps, args.reps);
    for scenario in args.scenarios {
        let name = scenario.name();
        let spec = scenario.spec(&e);
        let reset_every = scenario.reset_every(spec.dt);
        let xml = dir.join(format!("h1_{name}.xml"));
        std::fs::write(&xml, mjcf_from_spec(&spec).expect("MJCF")).expect("writing the MJCF");
        let mut world = MujocoWorld::new(&spec).expect("H1 world");
        // Untimed: how many steps had a servo at its torque limit (the backend then takes the step
        // a second time, which the native loop does not).
        let mut saturated = 0usize;
        run(
            &mut world,
            &spec,
            &targets,
            steps,
            reset_every,
            |w: &dyn World| {
                let tau = &w.state().tau;
                if tau.iter().zip(&limits).any(|(t, l)| t.abs() >= *l) {
                    saturated += 1;
                }
            },
        )
        .expect("backend run");
        let (mut backend, mut native_rates) = (Vec::new(), Vec::new());
        let (mut q_native, mut warnings) = (Vec::new(), 0);
        for _ in 0..reps {
            let (rate, q, w) = native(&exe, &xml, &ctrl, steps, reset_every);
            native_rates.push(rate);
            (q_native, warnings) = (q, w);
            let rate = run(
                &mut world,
                &spec,
                &targets,
                steps,
                reset_every,
                |_: &dyn World| {},
            )
            .expect("backend run");
            backend.push(rate);
        }
        let qo = world.model().q_offset();
        let q_backend = &world.state().q[qo..];
        assert_eq!(q_backend.len(), q_native.len(), "actuated joints");
        let dq = q_backend
            .iter()
            .zip(&q_native)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let (b, n) = (median(&backend), median(&native_rates));
        println!(
            "h1 {name}: {steps} steps (dt {} s, reset every {reset_every}) x {reps}: backend {b:.0} \
             steps/s, native {n:.0} steps/s, ratio {:.3}; final |dq| {dq:.1e} rad; saturated \
             steps {saturated}; native warnings {warnings}",
            spec.dt,
            b / n
        );
        println!("  backend runs: {backend:.0?}\n  native runs:  {native_rates:.0?}");
        println!("RESULT mujoco {name} {b:.1} {n:.1} {:.4} {dq:.3e}", b / n);
    }
}
