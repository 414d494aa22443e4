"""Clips/s of ``signbot.ray.retarget`` with 1 and 2 workers, in one run on one local cluster.

``python python/bench/ray_retarget.py [--clips 40] [--seconds 2.0] [--num-cpus 2]``

Writes ``--clips`` SMPL-X clips (arms waving, ``--seconds`` long at 30 fps) into a temporary
folder, retargets them onto H1 with 1 worker, then again (into a fresh output folder) with 2,
and prints one line per run: workers, clips, seconds, clips/s. Ray's start-up is outside the
timing (the cluster is started once); each run's dataset planning and actor start-up are in it.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import ray

import signbot
from signbot.ray import retarget as job


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--clips", type=int, default=40)
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--num-cpus", type=int, default=2)
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = p.parse_args()
    fps = 30.0
    frames = int(args.seconds * fps) + 1
    t = np.arange(frames) / fps
    with tempfile.TemporaryDirectory() as tmp:
        inp = Path(tmp) / "clips"
        inp.mkdir()
        for i in range(args.clips):
            poses = np.zeros((frames, 165))
            wave = np.sin(2 * np.pi * (0.5 + 0.02 * i) * t)
            poses[:, 16 * 3 + 2] = -1.1 + 0.3 * wave
            poses[:, 17 * 3 + 2] = 1.1 - 0.3 * wave
            poses[:, 18 * 3 + 1] = -0.8 - 0.4 * wave
            poses[:, 19 * 3 + 1] = 0.8 + 0.4 * wave
            signbot.Motion.smplx(poses, np.zeros((frames, 3)), fps).write(str(inp / f"c{i:04}.sbm"))
        ray.init(num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
        try:
            print(f"{args.clips} clips of {args.seconds} s ({frames} frames) onto h1, "
                  f"local Ray cluster of {args.num_cpus} CPUs")
            for w in args.workers:
                m = job.run(inp, Path(tmp) / f"out{w}", workers=w, batch_size=2)
                assert not m["failed"], m["failed"]
                print(f"workers {w}: {len(m['retargeted'])} clips in {m['seconds']:.2f} s = "
                      f"{m['clips_per_second']:.2f} clips/s")
        finally:
            ray.shutdown()


if __name__ == "__main__":
    main()
