"""``signbot train --ray`` on a local Ray cluster (2 CPUs, started by the driver): the same
training as without Ray for the same seed and environments.

Needs the CLI built with the trainer: its path in ``SIGNBOT_CLI`` (scripts/test.sh sets it to
target/debug/signbot); the test fails, not skips, without it.
"""

from __future__ import annotations

import csv
import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest

#: Columns of training.csv that are timings (they differ run to run).
TIMINGS = {"steps_per_second", "wall_seconds"}


def cli() -> str:
    path = os.environ.get("SIGNBOT_CLI")
    assert path, "SIGNBOT_CLI must name the signbot binary built with `--features signbot-cli/train`"
    assert Path(path).is_file(), f"SIGNBOT_CLI={path}: no such file"
    return path


def train(out: Path, *extra: str) -> dict:
    run = subprocess.run(
        [cli(), "train", "--embodiment", "h1", "--backend", "rapier", "--out", str(out),
         "--iterations", "2", "--envs", "4", "--random-motions", "2", "--signed-sentences", "0",
         "--seed", "5", "--checkpoint-interval", "100", "--json", *extra],
        capture_output=True, text=True, timeout=600,
    )
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def rows(out: Path) -> list[dict[str, str]]:
    with open(out / "training.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k not in TIMINGS} for r in csv.DictReader(f)]


def policy(out: Path) -> tuple[dict, bytes]:
    """A safetensors file as (header, tensor bytes)."""
    data = (out / "policy.safetensors").read_bytes()
    n = struct.unpack("<Q", data[:8])[0]
    return json.loads(data[8 : 8 + n]), data[8 + n :]


def test_training_on_two_ray_workers_matches_the_local_training(tmp_path: Path):
    local = train(tmp_path / "local")
    remote = train(tmp_path / "ray", "--ray", "auto", "--ray-workers", "2", "--python", sys.executable,
                   "--ray-timeout", "300")
    assert local["ray"] is None
    assert remote["ray"] == {"address": "auto", "workers": 2, "envs_per_worker": 2}
    assert remote["env_steps"] == local["env_steps"] == 2 * 24 * 4
    a, b = rows(tmp_path / "local"), rows(tmp_path / "ray")
    assert len(a) == 2 and a == b
    # The same policy, bit for bit (the header's metadata compared as JSON: its key order is
    # not fixed from run to run).
    assert policy(tmp_path / "local") == policy(tmp_path / "ray")
    # The driver's local cluster is gone with the run.
    import ray

    try:
        with pytest.raises(ConnectionError):
            ray.init(address="auto", include_dashboard=False, log_to_driver=False)
    finally:
        ray.shutdown()
