"""signbot: humanoid robots signing sign language.

Embodiments, motion I/O, retargeting, episodes and policies from the Rust SDK, with numpy
arrays in and out. Every error the Rust API returns is raised as a subclass of
:class:`SignbotError`. The Gymnasium environments are in :mod:`signbot.gym`, the Ray jobs in
:mod:`signbot.ray`.

>>> import signbot
>>> h1 = signbot.Embodiment("h1")
>>> ref = signbot.retarget_file(h1, "clip.npz")          # doctest: +SKIP
>>> report, trajectory = signbot.run_episode(h1, ref)    # doctest: +SKIP
"""

from __future__ import annotations

import json
import os
from typing import Any

from . import _native
from ._native import (
    ArgumentError,
    ControlError,
    Embodiment,
    EmbodimentError,
    Motion,
    MotionError,
    Policy,
    PolicyError,
    Reference,
    RetargetError,
    SignbotError,
    SimError,
    read_motion,
    read_reference,
    write_onnx_mlp,
    retarget,
    retarget_file,
    retarget_files,
)

__version__ = _native.__version__

__all__ = [
    "ArgumentError",
    "ControlError",
    "Embodiment",
    "EmbodimentError",
    "Motion",
    "MotionError",
    "Policy",
    "PolicyError",
    "Reference",
    "RetargetError",
    "SignbotError",
    "SimError",
    "read_motion",
    "read_reference",
    "retarget",
    "retarget_file",
    "retarget_files",
    "write_onnx_mlp",
    "run_episode",
]


def _embodiment(e: Embodiment | str) -> Embodiment:
    return e if isinstance(e, Embodiment) else Embodiment(os.fspath(e))


def _reference(r: Reference | str | os.PathLike[str], embodiment: Embodiment) -> Reference:
    if isinstance(r, Reference):
        return r
    # A file: a robot reference as is, else a human clip retargeted on the way (as `signbot run`).
    try:
        return read_reference(os.fspath(r))
    except MotionError:
        return retarget_file(embodiment, os.fspath(r))


def run_episode(
    embodiment: Embodiment | str,
    reference: Reference | str | os.PathLike[str],
    *,
    backend: str = "rapier",
    lower: str | None = None,
    policy: str | os.PathLike[str] | None = None,
    policy_layout: str | os.PathLike[str] | None = None,
    seed: int = 123,
    duration: float | None = None,
    start_time: float = 0.0,
    start_from_reference: bool = False,
    pushes: bool = False,
    randomize: bool = False,
    record_trajectory: bool = True,
) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """Runs one episode as ``signbot run`` does; returns its report (metrics, end, rates) and
    its trajectory (``None`` when ``record_trajectory`` is false) as dictionaries.

    ``lower`` is ``pd-stand``, ``whole-body``, ``ankle-balance``, ``mpc`` (a wheeled base),
    ``ppo`` (``policy`` = a directory written by ``signbot train``) or ``onnx`` (``policy`` = an
    ONNX actor, ``policy_layout`` = its layout TOML); by default ``onnx``/``ppo`` when a policy
    is given, else ``mpc`` for a wheeled robot and ``pd-stand`` for the others.
    """
    emb = _embodiment(embodiment)
    ref = _reference(reference, emb)
    report, trajectory = _native.run_episode(
        emb,
        ref,
        backend=backend,
        lower=lower,
        policy=None if policy is None else os.fspath(policy),
        policy_layout=None if policy_layout is None else os.fspath(policy_layout),
        seed=seed,
        duration=duration,
        start_time=start_time,
        start_from_reference=start_from_reference,
        pushes=pushes,
        randomize=randomize,
        record_trajectory=record_trajectory,
    )
    return json.loads(report), None if trajectory is None else json.loads(trajectory)


def _register_gym() -> None:
    try:
        from . import gym as _gym
    except ImportError:  # gymnasium is an optional dependency
        return
    _gym.register_envs()


_register_gym()
