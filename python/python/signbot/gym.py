"""Gymnasium environments of SignBot's lower-body task.

:class:`SignbotEnv` is a :class:`gymnasium.Env`, :class:`SignbotVectorEnv` a
:class:`gymnasium.vector.VectorEnv` whose worlds are stepped in Rust in parallel without the
GIL. Both have SignBot's observation (the embodiment's ``[policy]`` layout: proprioception
history, the reference's features), actions (lower-body joint targets ``q* = 0.25·a + q0``),
rewards (Table B.1), pushes, domain randomization and termination, on rapier by default
(``backend="mujoco"`` needs the package built with the ``mujoco`` feature).

Registered ids: ``signbot/H1Sign-v0`` (H1 on rapier), ``signbot/H1SignMujoco-v0`` (H1 on
MuJoCo); ``gymnasium.make_vec("signbot/H1Sign-v0", num_envs=8)`` gives the vector
environment.

An episode that ends by its time limit (the motion's end, or ``max_episode_seconds``) is
*truncated*; one that falls, tilts over or strays from the reference is *terminated*; the
reason is ``info["end"]``. The vector environment resets an ended environment at its next
step (``AutoresetMode.NEXT_STEP``).
"""

from __future__ import annotations

import json
from typing import Any, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native
from ._native import ArgumentError, Embodiment, Reference

__all__ = ["SignbotEnv", "SignbotVectorEnv", "register_envs", "ENV_IDS"]

#: Registered environment ids → (embodiment, backend).
ENV_IDS = {
    "signbot/H1Sign-v0": ("h1", "rapier"),
    "signbot/H1SignMujoco-v0": ("h1", "mujoco"),
}


def _native_env(
    embodiment: Embodiment | str,
    num_envs: int,
    backend: str,
    motions: Sequence[Reference | str] | None,
    seed: int,
    max_episode_steps: int | None = None,
    **options: Any,
) -> _native.VecEnv:
    emb = embodiment if isinstance(embodiment, Embodiment) else Embodiment(str(embodiment))
    if max_episode_steps is not None:
        # Gymnasium's step limit (make_vec passes the registered one) as the episode's time limit.
        if max_episode_steps < 1:
            raise ArgumentError(f"max_episode_steps {max_episode_steps}: need at least 1")
        limit = max_episode_steps / emb.control_hz
        options["max_episode_seconds"] = min(options.get("max_episode_seconds", limit), limit)
    refs = None
    if motions is not None:
        refs = [m if isinstance(m, Reference) else _native.read_reference(str(m)) for m in motions]
    return _native.VecEnv(
        emb, num_envs=num_envs, backend=backend, motions=refs, seed=seed, **options
    )


def _spaces(native: _native.VecEnv) -> tuple[spaces.Box, spaces.Box]:
    oc, ac = native.observation_clip, native.action_clip
    obs = spaces.Box(-oc, oc, (native.observation_size,), np.float32)
    act = spaces.Box(-ac, ac, (native.action_size,), np.float32)
    return obs, act


def _end_info(end: str | None) -> dict[str, Any]:
    return {} if end is None else {"end": json.loads(end)}


class SignbotEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """One simulated robot tracking sign-language motions (see the module doc).

    ``motions``: robot references (or their files) to play, default four smooth random
    upper-body motions; ``pushes``, ``randomize``, ``observation_noise`` switch SignBot's
    training perturbations; ``max_episode_seconds`` bounds an episode.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        embodiment: Embodiment | str = "h1",
        backend: str = "rapier",
        motions: Sequence[Reference | str] | None = None,
        seed: int = 0,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None:
            raise ArgumentError(f"render_mode {render_mode!r}: this environment does not render")
        self._native = _native_env(embodiment, 1, backend, motions, seed, **options)
        self.observation_space, self.action_space = _spaces(self._native)
        self.action_names = self._native.action_names
        self.dt = self._native.control_period

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        obs = self._native.reset(None if seed is None else [seed])
        return obs[0], {}

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=np.float32).reshape(1, -1)
        obs, rew, term, trunc, ends = self._native.step(a)
        return obs[0], float(rew[0]), bool(term[0]), bool(trunc[0]), _end_info(ends[0])


class SignbotVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` simulated robots stepped in Rust in parallel (all cores, no GIL).

    Environment ``e`` plays ``motions[e % len(motions)]``; ``reset(seed=s)`` seeds environment
    ``e`` with ``s + e`` (the same episode as :class:`SignbotEnv` reset with ``s + e``).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        embodiment: Embodiment | str = "h1",
        backend: str = "rapier",
        motions: Sequence[Reference | str] | None = None,
        seed: int = 0,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None:
            raise ArgumentError(f"render_mode {render_mode!r}: this environment does not render")
        self._native = _native_env(embodiment, num_envs, backend, motions, seed, **options)
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces(self._native)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.action_names = self._native.action_names
        self.dt = self._native.control_period

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is None:
            seeds = None
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + e for e in range(self.num_envs)]
        else:
            seeds = [None if s is None else int(s) for s in seed]
        first = seeds[0] if seeds else None
        super().reset(seed=first)
        return self._native.reset(seeds), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)
        obs, rew, term, trunc, ends = self._native.step(a)
        infos: dict[str, Any] = {}
        mask = np.array([e is not None for e in ends], dtype=bool)
        if mask.any():
            end = np.empty(self.num_envs, dtype=object)
            for i, e in enumerate(ends):
                end[i] = None if e is None else json.loads(e)
            infos["end"], infos["_end"] = end, mask
        return obs, rew.astype(np.float64), term, trunc, infos


def register_envs() -> None:
    """Registers :data:`ENV_IDS` with Gymnasium (done on ``import signbot``)."""
    for env_id, (embodiment, backend) in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="signbot.gym:SignbotEnv",
            vector_entry_point="signbot.gym:SignbotVectorEnv",
            kwargs={"embodiment": embodiment, "backend": backend},
            # 50 s at H1's 50 Hz control rate, SignBot's longest episode.
            max_episode_steps=2500,
        )
