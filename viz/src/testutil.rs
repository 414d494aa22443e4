//! Trajectories for the tests: a synthetic H1 waving its right arm, and a real episode of the
//! Linker hand on the SDK's reference backend.

use embedded_graphics::pixelcolor::{Rgb888, RgbColor};
use signbot::control::episode::{EndReason, EpisodeConfig, EpisodeRunner, Trajectory};
use signbot::control::{DecoupledController, PdStand, ReferenceSampler};
use signbot::embodiment::EmbodimentSpec;
use signbot::kinematics::forward_kinematics;
use signbot::motion::{FiniteDifference, RobotReference};
use signbot::sim::reference::ReferenceBackend;
use signbot::sim::{PhysicsBackend, WorldSpec};

use crate::animation::PALETTE;

pub(crate) fn h1() -> EmbodimentSpec {
    signbot_embodiment_h1::spec().unwrap()
}

pub(crate) fn hand() -> EmbodimentSpec {
    signbot_embodiment_linker_hand::right().unwrap()
}

/// The keypoints of `spec` at the full configuration `q`, appended to `out`.
fn keypoints(spec: &EmbodimentSpec, q: &[f64], out: &mut Vec<f64>) {
    let model = spec.model();
    let mut data = model.data();
    forward_kinematics(model, &mut data, q).unwrap();
    for k in spec.keypoints() {
        out.extend_from_slice(k.position(model, &data).as_slice());
    }
}

/// The base quaternion `xyzw` of a small roll and pitch.
fn tilt(roll: f64, pitch: f64) -> [f64; 4] {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    // q = q_pitch(y) * q_roll(x)
    [cp * sr, sp * cr, -sp * sr, cp * cr]
}

/// `seconds` of H1 at 50 Hz standing at its default pose, the right arm swinging up and
/// forward (shoulder pitch and roll, elbow) and the reference leading it by 0.2 s; the base
/// rocks by a few degrees. Keypoints from forward kinematics of both.
pub(crate) fn h1_waving(seconds: f64) -> (EmbodimentSpec, Trajectory) {
    let spec = h1();
    let model = spec.model();
    let off = model.q_offset();
    let dof = |n: &str| model.dof_id(n).unwrap();
    let (pitch, roll, elbow) = (
        dof("right_shoulder_pitch_joint"),
        dof("right_shoulder_roll_joint"),
        dof("right_elbow_joint"),
    );
    let arm = |t: f64, q: &mut [f64]| {
        let s = 0.5 - 0.5 * (std::f64::consts::PI * t).cos();
        q[off + pitch] = -1.4 * s;
        q[off + roll] = -0.8 * s;
        q[off + elbow] = 0.3 + 1.0 * s;
    };
    let mut tr = Trajectory {
        dof_names: model.dof_names().map(str::to_owned).collect(),
        keypoint_names: spec.keypoints().iter().map(|k| k.name.clone()).collect(),
        ..Trajectory::default()
    };
    let ticks = (seconds * 50.0).round() as usize;
    for tick in 1..=ticks {
        let t = tick as f64 / 50.0;
        let mut q = spec.default_configuration();
        let mut q_ref = q.clone();
        arm(t, &mut q);
        arm(t + 0.2, &mut q_ref);
        let quat = tilt(0.03 * (2.0 * t).sin(), 0.05 * (1.5 * t).sin());
        q[3..7].copy_from_slice(&quat);
        tr.time.push(t);
        tr.q.extend_from_slice(&q[off..]);
        tr.q_reference.extend_from_slice(&q_ref[off..]);
        tr.targets.extend_from_slice(&q_ref[off..]);
        tr.base_position.extend_from_slice(&q[..3]);
        tr.base_orientation_xyzw.extend_from_slice(&quat);
        keypoints(&spec, &q, &mut tr.keypoints);
        keypoints(&spec, &q_ref, &mut tr.reference_keypoints);
        tr.reward.push(1.0);
    }
    (spec, tr)
}

/// A real episode: the fixed-base Linker hand closing its fingers slowly for `seconds` under the
/// decoupled controller on the SDK's reference backend (soft gains at 1 kHz, as in the SDK's
/// episode tests), the reference keypoints from forward kinematics of the reference.
pub(crate) fn hand_episode(seconds: f64) -> (EmbodimentSpec, Trajectory) {
    let spec = hand();
    let model = spec.model();
    let dof = model.dof();
    let fps = 50.0;
    let frames = (seconds * fps) as usize + 1;
    let mut q = Vec::with_capacity(frames * dof);
    let mut kp = Vec::new();
    for f in 0..frames {
        let s = 0.5 - 0.5 * (std::f64::consts::PI * f as f64 / fps).cos();
        let start = q.len();
        for &j in model.dof_joints() {
            let l = model.joints()[j].limits;
            q.push(l.lower + (0.1 + 0.8 * s) * (l.upper - l.lower));
        }
        keypoints(&spec, &q[start..], &mut kp);
    }
    let reference = RobotReference {
        embodiment: spec.name().into(),
        fps,
        dof_names: model.dof_names().map(str::to_owned).collect(),
        q,
        qd: Vec::new(),
        keypoint_names: spec.keypoints().iter().map(|k| k.name.clone()).collect(),
        keypoints: kp,
        root_position: vec![0.0; frames * 3],
        root_orientation_xyzw: [0.0, 0.0, 0.0, 1.0].repeat(frames),
        root_linear_velocity: Vec::new(),
        root_angular_velocity: Vec::new(),
        text: Some("fist".into()),
    }
    .with_finite_difference_velocities(FiniteDifference::Forward);
    let sampler = ReferenceSampler::for_embodiment(reference, &spec).unwrap();
    let mut ws = WorldSpec::for_embodiment(&spec)
        .without_ground()
        // Gram-light fingers at the tracker's 8 rad/s: the reference backend needs 5 kHz.
        .with_dt(2e-4);
    for a in &mut ws.actuators {
        a.kp = 0.05;
        a.kd = 4e-4;
    }
    let mut world = ReferenceBackend.create_world(&ws).unwrap();
    let mut controller =
        DecoupledController::with_reference_tracker(&spec, Box::new(PdStand::new(&spec))).unwrap();
    let mut config = EpisodeConfig::for_embodiment(&spec).unwrap();
    config.physics_hz = Some(5000.0);
    let episode = EpisodeRunner::new(&spec, "reference")
        .run(world.as_mut(), &mut controller, &sampler, &config)
        .unwrap();
    assert_eq!(
        episode.report.end,
        EndReason::Completed,
        "{:?}",
        episode.report
    );
    let trajectory = episode.trajectory.unwrap();
    (spec, trajectory)
}

/// A decoded GIF: size, frames as palette indices, delays \[10 ms\], looping.
#[derive(Debug)]
pub(crate) struct Gif {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) palette: Vec<u8>,
    pub(crate) frames: Vec<Vec<u8>>,
    pub(crate) delays: Vec<u16>,
    pub(crate) infinite: bool,
}

impl Gif {
    pub(crate) fn decode(bytes: &[u8]) -> Self {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut d = opts.read_info(std::io::Cursor::new(bytes)).unwrap();
        let (width, height) = (usize::from(d.width()), usize::from(d.height()));
        let palette = d.global_palette().unwrap().to_vec();
        let infinite = d.repeat() == gif::Repeat::Infinite;
        let (mut frames, mut delays) = (Vec::new(), Vec::new());
        // Frames after the first are rectangles drawn over the previous ones (transparent pixels
        // keep what was there): compose them into full frames.
        let mut screen = vec![0u8; width * height];
        while let Some(f) = d.read_next_frame().unwrap() {
            assert_eq!(f.dispose, gif::DisposalMethod::Keep);
            let (fw, fh) = (usize::from(f.width), usize::from(f.height));
            let (left, top) = (usize::from(f.left), usize::from(f.top));
            assert!(left + fw <= width && top + fh <= height);
            if frames.is_empty() {
                assert_eq!((fw, fh), (width, height), "the first frame is a full one");
            }
            for y in 0..fh {
                for x in 0..fw {
                    let v = f.buffer[y * fw + x];
                    if Some(v) != f.transparent {
                        screen[(top + y) * width + left + x] = v;
                    }
                }
            }
            frames.push(screen.clone());
            delays.push(f.delay);
        }
        Self {
            width,
            height,
            palette,
            frames,
            delays,
            infinite,
        }
    }

    /// The index of `colour` in the GIF's palette (which must hold it).
    pub(crate) fn index_of(&self, colour: Rgb888) -> u8 {
        let i = self
            .palette
            .chunks_exact(3)
            .position(|p| p == [colour.r(), colour.g(), colour.b()])
            .unwrap_or_else(|| panic!("{colour:?} is not in the palette"));
        assert!(i < PALETTE.len());
        i as u8
    }
}
