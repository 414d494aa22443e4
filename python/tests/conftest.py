"""Shared fixtures of the signbot package's tests (built wheel installed in the venv)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import signbot

REPO = Path(__file__).resolve().parents[2]
MOTION_FIXTURES = REPO / "sdk" / "motion-io" / "tests" / "fixtures" / "motion"
POSE_VALUES = 165


def waving_motion(seconds: float = 1.0, fps: float = 30.0) -> signbot.Motion:
    """Both arms lowered from the T-pose, waving at the shoulders (flat hands)."""
    frames = int(seconds * fps) + 1
    t = np.arange(frames) / fps
    poses = np.zeros((frames, POSE_VALUES))
    wave = np.sin(2 * np.pi * 0.7 * t)
    poses[:, 16 * 3 + 2] = -1.1 + 0.3 * wave
    poses[:, 17 * 3 + 2] = 1.1 - 0.3 * wave
    poses[:, 18 * 3 + 1] = -0.8 - 0.4 * wave
    poses[:, 19 * 3 + 1] = 0.8 + 0.4 * wave
    return signbot.Motion.smplx(poses, np.zeros((frames, 3)), fps, text="hello")


@pytest.fixture(scope="session")
def h1() -> signbot.Embodiment:
    return signbot.Embodiment("h1")


@pytest.fixture(scope="session")
def h1_reference(h1: signbot.Embodiment) -> signbot.Reference:
    return signbot.retarget(h1, waving_motion(2.0))
