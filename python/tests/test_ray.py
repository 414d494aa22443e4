"""signbot.ray.retarget on a local Ray cluster (2 CPUs): a small folder of clips."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import ray

import signbot
from conftest import waving_motion
from signbot.ray import retarget as job


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def clips(folder: Path, count: int) -> list[str]:
    (folder / "sub").mkdir(parents=True, exist_ok=True)
    names = []
    for i in range(count):
        rel = f"sub/clip{i}.sbm" if i % 2 else f"clip{i}.sbm"
        waving_motion(0.5 + 0.1 * i).write(str(folder / rel))
        names.append(rel)
    return names


def test_retargets_a_folder_skips_what_is_done_and_records_failures(cluster, tmp_path: Path):
    inp, out = tmp_path / "in", tmp_path / "out"
    good = clips(inp, 4)
    (inp / "broken.npz").write_bytes(b"PK\x03\x04 not a zip")
    (inp / "notes.txt").write_text("not a clip: ignored")
    manifest = job.run(inp, out, embodiment="h1", workers=2, batch_size=1)
    assert sorted(manifest["retargeted"]) == sorted(good)
    assert [f["input"] for f in manifest["failed"]] == ["broken.npz"]
    assert "MotionError" in manifest["failed"][0]["error"]
    assert manifest["clips_per_second"] > 0
    for rel in good:
        ref = signbot.read_reference(str(out / Path(rel).with_suffix(".sbm")))
        assert ref.embodiment == "h1" and ref.frames > 0
    assert json.loads((out / "manifest.json").read_text()) == manifest
    # No temporary files left beside the outputs.
    assert not [p for p in out.rglob("*") if p.name.startswith(".")]
    # A rerun skips what is done and retries the failure only.
    again = job.run(inp, out, embodiment="h1", workers=1)
    assert sorted(again["skipped"]) == sorted(good) and again["retargeted"] == []
    assert [f["input"] for f in again["failed"]] == ["broken.npz"]


def test_refuses_an_output_inside_the_input(cluster, tmp_path: Path):
    clips(tmp_path, 1)
    with pytest.raises(signbot.ArgumentError, match="inside"):
        job.run(tmp_path, tmp_path / "out")
    with pytest.raises(signbot.EmbodimentError):
        job.run(tmp_path, tmp_path.parent / "elsewhere", embodiment="no_such_robot")


def test_the_command_line(tmp_path: Path):
    inp, out = tmp_path / "in", tmp_path / "out"
    clips(inp, 2)
    run = subprocess.run(
        [sys.executable, "-m", "signbot.ray.retarget", "--input", str(inp), "--output", str(out),
         "--num-cpus", "2", "--workers", "2"],
        capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert "retargeted 2, skipped 0 (done), failed 0" in run.stdout, run.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "signbot.ray.retarget", "--input", str(tmp_path / "missing"),
         "--output", str(out), "--num-cpus", "1"],
        capture_output=True, text=True, timeout=300,
    )
    assert bad.returncode == 2 and "not a directory" in bad.stderr, bad.stderr
