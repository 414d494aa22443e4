"""Embodiments, motion I/O, retargeting, episodes and policies through the Python API."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import signbot
from conftest import MOTION_FIXTURES, REPO, waving_motion

REAL_POSE = REPO / "sdk" / "motion-io" / "tests" / "fixtures" / "pose" / "real"


def test_errors_are_a_hierarchy_under_signbot_error():
    for name in ["EmbodimentError", "MotionError", "RetargetError", "ControlError", "SimError",
                 "PolicyError", "ArgumentError"]:
        assert issubclass(getattr(signbot, name), signbot.SignbotError), name
    assert issubclass(signbot.SignbotError, Exception)


def test_embodiment_by_name_and_by_manifest(h1):
    assert h1.name == "h1"
    assert h1.dof == len(h1.dof_names) == h1.default_pose.shape[0]
    lower, upper = h1.position_limits
    assert lower.shape == upper.shape == (h1.dof,)
    assert np.all(lower <= h1.default_pose) and np.all(h1.default_pose <= upper)
    assert h1.velocity_limits.shape == h1.effort_limits.shape == (h1.dof,)
    groups = h1.groups
    assert "legs" in groups and all(0 <= d < h1.dof for g in groups.values() for d in g)
    assert h1.floating_base and h1.control_hz == 50.0 and h1.total_mass > 10.0
    by_path = signbot.Embodiment(str(REPO / "embodiments" / "h1" / "h1.toml"))
    assert by_path.dof_names == h1.dof_names
    assert "linker_hand" in signbot.Embodiment.builtin()
    with pytest.raises(signbot.EmbodimentError, match="neither a built-in"):
        signbot.Embodiment("no_such_robot")


def test_forward_kinematics_reproduces_the_references_keypoints(h1, h1_reference):
    ref = h1_reference
    kp = ref.keypoints
    assert kp.shape == (ref.frames, len(ref.keypoint_names), 3)
    for f in [0, ref.frames // 2, ref.frames - 1]:
        got = h1.forward_kinematics(ref.q[f], ref.root_position[f], ref.root_orientation_xyzw[f])
        np.testing.assert_allclose(got, kp[f], atol=1e-6)
    with pytest.raises(signbot.ArgumentError, match="q has 3 values"):
        h1.forward_kinematics(np.zeros(3))


def test_motion_arrays_round_trip_through_files(tmp_path: Path):
    motion = waving_motion(0.5)
    arrays = motion.arrays()
    assert motion.kind == "smplx" and arrays["poses"].shape == (16, 165)
    for fmt, name in [("binary", "wave.sbm"), ("json", "wave.json")]:
        motion.write(str(tmp_path / name), format=fmt)
        back = signbot.read_motion(str(tmp_path / name))
        np.testing.assert_array_equal(back.arrays()["poses"], arrays["poses"])
        assert back.fps == 30.0 and back.text == "hello"
    with pytest.raises(signbot.MotionError):
        signbot.read_motion(str(tmp_path / "missing.npz"))
    with pytest.raises(signbot.ArgumentError, match="165"):
        signbot.Motion.smplx(np.zeros((4, 10)), np.zeros((4, 3)), 30.0)
    with pytest.raises(signbot.MotionError):
        signbot.Motion.smplx(np.zeros((4, 165)), np.zeros((4, 3)), 0.0)
    with pytest.raises(signbot.ArgumentError, match="format"):
        motion.write(str(tmp_path / "x"), format="yaml")


def test_reads_the_clips_the_cli_reads():
    amass = signbot.read_motion(str(MOTION_FIXTURES / "amass_smplx.npz"))
    assert amass.kind == "smplx" and amass.frames > 0
    pose = signbot.read_motion(str(REAL_POSE / "ase_H.pose"))
    assert pose.kind == "keypoints"
    a = pose.arrays()
    assert a["left_hand"].shape == (pose.frames, 21, 3)


def test_retargeting_a_clip_and_a_batch_of_files(h1, h1_reference, tmp_path: Path):
    ref = h1_reference
    assert ref.embodiment == "h1" and ref.dof_names == h1.dof_names
    assert ref.q.shape == (ref.frames, h1.dof) and ref.qd.shape == ref.q.shape
    assert ref.root_orientation_xyzw.shape == (ref.frames, 4)
    # The arms move with the clip; the reference stays within the joint limits.
    lower, upper = h1.position_limits
    assert np.ptp(ref.q, axis=0).max() > 0.1
    assert np.all(ref.q >= lower) and np.all(ref.q <= upper)
    ref.write(str(tmp_path / "ref.sbm"))
    back = signbot.read_reference(str(tmp_path / "ref.sbm"))
    np.testing.assert_array_equal(back.q, ref.q)
    # A batch: one good clip, one broken file; the broken one fails alone.
    waving_motion(1.0).write(str(tmp_path / "good.sbm"))
    (tmp_path / "bad.npz").write_bytes(b"not an npz")
    errors = signbot.retarget_files(
        h1,
        [str(tmp_path / "good.sbm"), str(tmp_path / "bad.npz")],
        [str(tmp_path / "good_ref.sbm"), str(tmp_path / "bad_ref.sbm")],
    )
    assert errors[0] is None and "bad.npz" in errors[1], errors
    # 1 s resampled at the robot's 50 Hz control rate.
    assert signbot.read_reference(str(tmp_path / "good_ref.sbm")).frames == 51
    assert not (tmp_path / "bad_ref.sbm").exists()
    single = signbot.retarget_file(h1, str(tmp_path / "good.sbm"))
    np.testing.assert_array_equal(single.q, signbot.read_reference(str(tmp_path / "good_ref.sbm")).q)
    with pytest.raises(signbot.MotionError):
        signbot.retarget_file(h1, str(tmp_path / "bad.npz"))


def test_mean_relative_hands_need_the_smplx_model_or_hands_off(h1, tmp_path: Path):
    # A SignAvatars clip: hand poses relative to the SMPL-X mean hand (flat_hand_mean = False).
    clip = str(MOTION_FIXTURES / "signavatars.pkl")
    assert signbot.read_motion(clip).flat_hand_mean is False
    with pytest.raises(signbot.RetargetError, match="smplx_model=PATH"):
        signbot.retarget_file(h1, clip)
    body_only = signbot.retarget_file(h1, clip, hands=False)
    # A made-up model file in the real ones' layout (never a real model) carries the mean hands.
    subprocess.run([sys.executable, str(REPO / "scripts/fixtures/make_smplx_model.py"),
                    "--out", str(tmp_path)], check=True, capture_output=True)
    model = tmp_path / "SMPLX_FAKE.npz"
    with_hands = signbot.retarget_file(h1, clip, smplx_model=model)
    assert with_hands.frames == body_only.frames
    fingers = [i for i, n in enumerate(h1.dof_names) if "index" in n or "thumb" in n]
    assert np.abs(with_hands.q[:, fingers] - body_only.q[:, fingers]).max() > 1e-3
    with pytest.raises(signbot.MotionError):
        signbot.retarget_file(h1, clip, smplx_model=tmp_path / "missing.npz")
    errors = signbot.retarget_files(h1, [clip], [str(tmp_path / "out.sbm")], smplx_model=model)
    assert errors == [None]


def test_an_episode_as_signbot_run_runs_it(h1, h1_reference):
    report, trajectory = signbot.run_episode(h1, h1_reference, duration=0.2, lower="pd-stand")
    assert report["ticks"] == 10 and report["backend"] == "rapier"
    assert report["lower_body"] and "metrics" in report
    assert len(trajectory["time"]) == 10
    assert len(trajectory["q"]) == 10 * h1.dof
    again, _ = signbot.run_episode(h1, h1_reference, duration=0.2, lower="pd-stand")
    assert again["metrics"] == report["metrics"], "same seed, same episode"
    report, trajectory = signbot.run_episode(
        h1, h1_reference, duration=0.2, policy=REPO / "policies" / "h1", record_trajectory=False)
    assert trajectory is None and report["ticks"] == 10
    with pytest.raises(signbot.SimError, match="unknown backend"):
        signbot.run_episode(h1, h1_reference, backend="bullet")
    with pytest.raises(signbot.ArgumentError, match="policy_layout"):
        signbot.run_episode(h1, h1_reference, policy="actor.onnx")
    with pytest.raises(signbot.PolicyError):
        signbot.run_episode(h1, h1_reference, policy="/nonexistent/dir")


def test_a_wheeled_robot_drives_on_its_mpc_by_default():
    w1 = signbot.Embodiment("w1")
    reference = signbot.retarget(w1, waving_motion(1.0))
    report, _ = signbot.run_episode(w1, reference, duration=0.4, record_trajectory=False)
    assert report["lower_body"] == "mpc", report["lower_body"]
    assert report["ticks"] == 20
    with pytest.raises(signbot.ControlError):
        signbot.run_episode(signbot.Embodiment("h1"), reference, lower="mpc")


def test_the_shipped_policy_acts_on_observations():
    policy = signbot.Policy.ppo(str(REPO / "policies" / "h1" / "policy.safetensors"))
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(3, policy.observation_size)).astype(np.float32)
    actions = policy.act(obs)
    assert actions.shape == (3, policy.action_size) and actions.dtype == np.float32
    assert np.all(np.isfinite(actions))
    np.testing.assert_array_equal(policy.act(obs[1]), actions[1:2])
    assert not np.allclose(actions[0], actions[1])
    with pytest.raises(signbot.ArgumentError):
        policy.act(np.zeros(5, dtype=np.float32))
    with pytest.raises(signbot.PolicyError):
        signbot.Policy.onnx("/nonexistent.onnx", 10, 2)


def test_an_onnx_actor_written_from_numpy_acts_as_its_forward_pass(tmp_path: Path):
    rng = np.random.default_rng(1)
    w1, b1 = rng.normal(size=(8, 5)).astype(np.float32), rng.normal(size=8).astype(np.float32)
    w2, b2 = rng.normal(size=(3, 8)).astype(np.float32), rng.normal(size=3).astype(np.float32)
    path = tmp_path / "actor.onnx"
    signbot.write_onnx_mlp(str(path), [(w1, b1, "elu"), (w2, b2, "identity")])
    policy = signbot.Policy.onnx(str(path), 5, 3)
    obs = rng.normal(size=(4, 5)).astype(np.float32)
    h = obs @ w1.T + b1
    h = np.where(h > 0, h, np.expm1(h))
    np.testing.assert_allclose(policy.act(obs), h @ w2.T + b2, rtol=1e-5, atol=1e-5)
    with pytest.raises(signbot.PolicyError, match="takes 5 values"):
        signbot.Policy.onnx(str(path), 6, 3)
    with pytest.raises(signbot.ArgumentError, match="activation"):
        signbot.write_onnx_mlp(str(path), [(w1, b1, "gelu")])
