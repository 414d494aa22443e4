"""signbot.gym: the single and vector environments against Gymnasium's checks."""

from __future__ import annotations

import copy
import os
import pickle

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import signbot
from conftest import waving_motion
from signbot.gym import SignbotEnv, SignbotVectorEnv


#: How the episode's end by its time limit reads in ``info["end"]``.
COMPLETED = {"kind": "completed"}


def test_the_environments_are_registered():
    assert "signbot/H1Sign-v0" in gymnasium.registry
    env = gymnasium.make("signbot/H1Sign-v0")
    assert isinstance(env.unwrapped, SignbotEnv)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    env.close()


def test_check_env_passes_through_make_with_references_and_references_pickle(h1_reference):
    # gymnasium's checker re-makes the environment from a deep copy of make's keyword arguments.
    env = gymnasium.make("signbot/H1Sign-v0", motions=[h1_reference])
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    back = pickle.loads(pickle.dumps(h1_reference))
    np.testing.assert_array_equal(back.q, h1_reference.q)
    assert back.embodiment == h1_reference.embodiment and back.fps == h1_reference.fps
    assert copy.deepcopy(h1_reference).frames == h1_reference.frames
    with pytest.raises(signbot.MotionError):
        signbot._native._reference_from_bytes(b"not a reference")


def test_single_env_passes_check_env(h1_reference):
    env = SignbotEnv("h1", motions=[h1_reference])
    check_env(env, skip_render_check=True)
    # And as gymnasium.make builds it (time limit, order enforcing, passive checker).
    check_env(gymnasium.make("signbot/H1Sign-v0").unwrapped, skip_render_check=True)


def test_vector_env_follows_gymnasiums_vector_api(h1_reference):
    n = 3
    venv = gymnasium.make_vec(
        "signbot/H1Sign-v0", num_envs=n, vectorization_mode="vector_entry_point",
        motions=[h1_reference],
    )
    assert isinstance(venv, SignbotVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (n, venv.single_observation_space.shape[0])
    assert venv.action_space.shape == (n, venv.single_action_space.shape[0])
    obs, _ = venv.reset(seed=7)
    assert venv.observation_space.contains(obs)
    venv.action_space.seed(0)
    actions = venv.action_space.sample() * 0.01
    o1, r1, te1, tr1, _ = venv.step(actions)
    assert venv.observation_space.contains(o1)
    assert r1.shape == te1.shape == tr1.shape == (n,) and te1.dtype == bool
    assert np.all(np.isfinite(r1))
    # Seeded resets are deterministic...
    obs2, _ = venv.reset(seed=7)
    np.testing.assert_array_equal(obs, obs2)
    o2, r2, *_ = venv.step(actions)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    # ... different environments differ (their seeds and random start phases) ...
    assert not np.array_equal(obs[0], obs[1])
    # ... and environment e is the single environment seeded with seed + e.
    single = SignbotEnv("h1", motions=[h1_reference])
    for e in range(n):
        so, _ = single.reset(seed=7 + e)
        np.testing.assert_array_equal(so, obs[e])
        so1, sr1, *_ = single.step(actions[e])
        np.testing.assert_array_equal(so1, o1[e])
        assert sr1 == pytest.approx(float(r1[e]), rel=1e-6)
    venv.close()


def test_next_step_autoreset_and_truncation_at_the_time_limit(h1_reference):
    venv = SignbotVectorEnv(2, motions=[h1_reference], max_episode_seconds=0.1,
                            pushes=False, randomize=False, observation_noise=False)
    venv.reset(seed=3)
    zero = np.zeros(venv.action_space.shape, dtype=np.float32)
    steps = round(0.1 / venv.dt)
    for k in range(steps - 1):
        _, _, term, trunc, info = venv.step(zero)
        assert not term.any() and not trunc.any(), k
    _, rew, term, trunc, info = venv.step(zero)
    assert trunc.all() and not term.any(), (term, trunc)
    assert info["_end"].all() and list(info["end"]) == [COMPLETED, COMPLETED], info
    # The next step resets: reward 0, a new episode's first observation.
    obs, rew, term, trunc, _ = venv.step(zero)
    assert np.all(rew == 0.0) and not term.any() and not trunc.any()
    assert venv.observation_space.contains(obs)


def test_falling_terminates(h1_reference):
    env = SignbotEnv("h1", motions=[h1_reference], pushes=False, randomize=False)
    env.reset(seed=0)
    # Full-range actions flail the legs: the robot falls, tilts or strays, and the episode
    # is terminated (not truncated) with its reason.
    rng = np.random.default_rng(0)
    for _ in range(500):
        action = rng.choice([-1.0, 1.0], size=env.action_space.shape).astype(np.float32) * env.action_space.high
        _, _, term, trunc, info = env.step(action)
        if term or trunc:
            break
    assert term and not trunc, info
    assert "end" in info


def test_bad_arguments_raise_signbot_errors(h1_reference):
    with pytest.raises(signbot.ArgumentError):
        SignbotVectorEnv(0, motions=[h1_reference])
    with pytest.raises(signbot.SimError):
        SignbotEnv("h1", backend="bullet", motions=[h1_reference])
    hand = signbot.retarget(signbot.Embodiment("linker_hand"), waving_motion(1.5))
    with pytest.raises(signbot.ControlError, match="linker_hand"):
        SignbotEnv("h1", motions=[hand])
    env = SignbotVectorEnv(2, motions=[h1_reference])
    env.reset(seed=0)
    with pytest.raises(signbot.ArgumentError, match="shape"):
        env.step(np.zeros((3, 2), dtype=np.float32))
    with pytest.raises(signbot.ArgumentError, match="finite"):
        env.step(np.full(env.action_space.shape, np.nan, dtype=np.float32))


def test_mujoco_backend(h1_reference):
    """H1 on MuJoCo (the wheel built with the `mujoco` feature, as scripts/test.sh builds it)."""
    try:
        env = gymnasium.make("signbot/H1SignMujoco-v0", motions=[h1_reference])
    except signbot.SimError as e:
        if os.environ.get("SIGNBOT_REQUIRE_MUJOCO"):
            raise
        pytest.skip(f"MuJoCo is not linked into this build: {e}")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    total = 0.0
    for _ in range(10):
        obs, reward, term, trunc, _ = env.step(zero)
        assert env.observation_space.contains(obs) and not term and not trunc
        total += reward
    assert total > 0.0, "holding the default pose under the tracker scores positive rewards"
