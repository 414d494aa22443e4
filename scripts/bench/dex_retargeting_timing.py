#!/usr/bin/env python3
"""Time dex-retargeting's vector retargeting on the Linker hand, for comparison with
`cargo bench -p signbot-retarget --bench hand_retarget` (group hand_retarget/linker_right).

    python dex_retargeting_timing.py [--manifest PATH] [--repeat N] [--out FILE]

Builds dex-retargeting (PyPI `dex-retargeting` 0.5.0: NLopt SLSQP, ftol_abs 1e-6, gradient-only
smoothing term, low-pass filter) from SignBot's right-hand configuration as our manifest
embodiments/linker_hand/linker_hand.toml states it (joints, links, human indices, scaling,
low_pass_alpha; huber_delta / normal_delta at dex-retargeting's defaults, which the manifest also
uses), on the manifest's URDF with its capsules rewritten as cylinders (dex-retargeting's
vendored yourdfpy does not know <capsule>; geometry plays no part in the kinematics).

The keypoint sequence is the one of sdk/retarget/benches/hand_retarget.rs, computed here with pinocchio's
forward kinematics (which agrees with signbot's to 1e-9): frame k at t = k/30 s (300 frames); joint
j of JOINTS at lo + (hi - lo)(0.5 + 0.4 sin(2 pi (0.3 + 0.05 j) t + 0.9 j)); the human keypoint of
vector i at R_palm^T (p_tip - p_palm) / s + 3 mm (sin(1.3t + i), cos(0.7t + 2i), sin(0.5t + 3i)),
the wrist at the origin.

Single thread (torch.set_num_threads(1)). Timed per run: a fresh SeqRetargeting (first guess the middle of each range, filter reset, as our
HandRetargeter::reset), then `retarget(ref_value)` for every frame, wall clock around the loop
(time.perf_counter); the best of --repeat runs gives frames/s. Also reported: mean objective
evaluations per frame and the fingertip-vector errors of the unfiltered solutions against the
scaled human vectors (the same figures the Rust benchmark prints).

Prints JSON on stdout. Requires dex-retargeting, torch (dex-retargeting imports it for its
SmoothL1 loss), six, pin and numpy:
    target/pyenv/bin/pip install dex-retargeting torch six
"""

import argparse
import fnmatch
import json
import math
import os
import re
import sys
import tempfile
import time
import tomllib

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
DEFAULT_MANIFEST = os.path.join(REPO, "embodiments", "linker_hand", "linker_hand.toml")

JOINTS = [
    "thumb_joint1", "thumb_joint3", "thumb_joint4",
    "index_joint1", "index_joint2", "index_joint3",
    "middle_joint1", "middle_joint2", "middle_joint3",
    "ring_joint1", "ring_joint2", "ring_joint3",
    "little_joint1", "little_joint2", "little_joint3",
]
FRAMES = 300
FPS = 30.0


def cylinder_urdf(urdf_path):
    """A copy of the URDF with <capsule .../> as <cylinder .../>, in a temporary folder."""
    with open(urdf_path) as f:
        text = f.read()
    text = re.sub(r"<capsule\b", "<cylinder", text)
    folder = tempfile.mkdtemp(prefix="dex_retargeting_")
    path = os.path.join(folder, os.path.basename(urdf_path))
    with open(path, "w") as f:
        f.write(text)
    return path


def keypoint_sequence(model, hand):
    """The benchmark's keypoints (FRAMES x 21 x 3), with pinocchio forward kinematics."""
    data = model.createData()
    palm = model.getFrameId(hand["origin_links"][0])
    tasks = [model.getFrameId(name) for name in hand["task_links"]]
    q = pin.neutral(model)
    frames = []
    for k in range(FRAMES):
        t = k / FPS
        for j, name in enumerate(JOINTS):
            jid = model.getJointId(name)
            idx = model.joints[jid].idx_q
            lo, hi = model.lowerPositionLimit[idx], model.upperPositionLimit[idx]
            phase = 2.0 * math.pi * (0.3 + 0.05 * j) * t + 0.9 * j
            q[idx] = lo + (hi - lo) * (0.5 + 0.4 * math.sin(phase))
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        r_palm = data.oMf[palm].rotation
        p_palm = data.oMf[palm].translation
        kp = np.zeros((21, 3))
        for i, (frame, human) in enumerate(zip(tasks, hand["human_task"])):
            v = r_palm.T @ (data.oMf[frame].translation - p_palm)
            noise = np.array([math.sin(1.3 * t + i), math.cos(0.7 * t + 2 * i), math.sin(0.5 * t + 3 * i)])
            kp[human] = v / hand["scaling"] + 0.003 * noise
        frames.append(kp)
    return np.array(frames)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--manifest", default=DEFAULT_MANIFEST)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--out", help="also write the JSON here")
    args = parser.parse_args()

    import dex_retargeting
    import torch
    from dex_retargeting.retargeting_config import RetargetingConfig

    torch.set_num_threads(1)  # single thread, like the Rust benchmark

    with open(args.manifest, "rb") as f:
        manifest = tomllib.load(f)
    hand = manifest["retarget"]["hand"][0]
    urdf = cylinder_urdf(os.path.join(os.path.dirname(args.manifest), manifest["robot"]["urdf"]))
    model = pin.buildModelFromUrdf(urdf)
    dof_names = [model.names[j] for j in range(1, model.njoints) if model.nqs[j] > 0]
    targets = [n for n in dof_names if any(fnmatch.fnmatchcase(n, p) for p in hand["joints"])]
    config = {
        "type": "vector",
        "urdf_path": urdf,
        "target_joint_names": targets,
        "target_origin_link_names": hand["origin_links"],
        "target_task_link_names": hand["task_links"],
        "target_link_human_indices": [hand["human_origin"], hand["human_task"]],
        "scaling_factor": hand["scaling"],
        "low_pass_alpha": hand["low_pass_alpha"],
    }
    if "huber_delta" in hand:
        config["huber_delta"] = hand["huber_delta"]
    if "normal_delta" in hand:
        config["normal_delta"] = hand["normal_delta"]

    keypoints = keypoint_sequence(model, hand)
    origin = np.array(hand["human_origin"])
    task = np.array(hand["human_task"])
    refs = [kp[task] - kp[origin] for kp in keypoints]

    seconds = []
    for _ in range(args.repeat):
        retargeting = RetargetingConfig.from_dict(config).build()
        tic = time.perf_counter()
        for ref in refs:
            retargeting.retarget(ref)
        seconds.append(time.perf_counter() - tic)

    # Evaluations and accuracy (a separate, untimed run).
    retargeting = RetargetingConfig.from_dict(config).build()
    opt = retargeting.optimizer
    counter = {"n": 0}
    make_objective = opt.get_objective_function

    def counting(*a, **kw):
        objective = make_objective(*a, **kw)

        def wrapped(x, grad):
            counter["n"] += 1
            return objective(x, grad)

        return wrapped

    opt.get_objective_function = counting
    data = model.createData()
    palm = model.getFrameId(hand["origin_links"][0])
    tips = [model.getFrameId(name) for name in hand["task_links"]]
    robot_names = retargeting.joint_names
    errors = []
    for ref in refs:
        retargeting.retarget(ref)
        q = pin.neutral(model)
        for name, value in zip(opt.target_joint_names, retargeting.last_qpos):
            q[model.joints[model.getJointId(name)].idx_q] = value
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        for i, frame in enumerate(tips):
            v = data.oMf[palm].rotation.T @ (data.oMf[frame].translation - data.oMf[palm].translation)
            errors.append(float(np.linalg.norm(v - hand["scaling"] * ref[i])))
    assert robot_names == dof_names

    best = min(seconds)
    result = {
        "dex_retargeting": getattr(dex_retargeting, "__version__", "0.5.0"),
        "torch": torch.__version__,
        "pinocchio": pin.__version__,
        "frames": FRAMES,
        "best_seconds": best,
        "median_seconds": float(np.median(seconds)),
        "frames_per_second": FRAMES / best,
        "us_per_frame": best / FRAMES * 1e6,
        "evaluations_per_frame": counter["n"] / FRAMES,
        "error_mean_mm": float(np.mean(errors)) * 1e3,
        "error_max_mm": float(np.max(errors)) * 1e3,
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
