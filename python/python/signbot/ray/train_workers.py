"""The rollout workers of ``signbot train --ray`` as Ray actors.

``python -m signbot.ray.train_workers --address ADDRESS --workers W --learner HOST:PORT``
(the session token in the environment variable ``SIGNBOT_RAY_TOKEN``)

``signbot train --ray`` starts this driver; it is not meant to be run by hand. It joins the Ray
cluster, starts ``W`` actors (``--cpus-per-worker`` CPUs each), and each actor runs one rollout
worker (``signbot._native.serve_rollout_worker``): it connects to the learner at
``HOST:PORT``, builds the environments the learner sends and steps them until the learner
closes the session. The driver exits 0 when every worker ended normally, 1 (with the first
failure on stderr) when one failed; the others are then stopped.

``--address``: ``auto`` joins the cluster running on this machine (``ray start``) if there is
one, else starts a local cluster of ``W × --cpus-per-worker`` CPUs for the run (and says which
on stderr); any other value (``HEAD:6379``, ``ray://HEAD:10001``) is passed to ``ray.init``.

The driver watches its standard input: when it closes (the learner finished, failed or was
killed), the actors are stopped and the driver shuts Ray down and exits, so no process
outlives the run.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from typing import Any

TOKEN_ENV = "SIGNBOT_RAY_TOKEN"


class RolloutWorker:
    """One rollout worker (a Ray actor)."""

    def serve(self, learner: str, token: int, threads: int, connect_timeout: float) -> dict[str, Any]:
        from signbot import _native

        return _native.serve_rollout_worker(
            learner, token, threads=threads, connect_timeout=connect_timeout
        )


def say(message: str) -> None:
    print(f"signbot.ray.train_workers: {message}", file=sys.stderr, flush=True)


def init_ray(address: str, cpus: int) -> None:
    """Joins or starts the cluster (see the module doc)."""
    import logging

    import ray

    quiet = {"log_to_driver": False, "logging_level": logging.WARNING, "include_dashboard": False}
    if address == "auto":
        try:
            ray.init(address="auto", **quiet)
            say(f"joined the Ray cluster running on this machine ({ray.cluster_resources().get('CPU', 0):.0f} CPUs)")
            return
        except ConnectionError:
            pass
        ray.init(num_cpus=cpus, **quiet)
        say(f"no Ray cluster running on this machine: started a local one of {cpus} CPUs for this run")
        return
    ray.init(address=address, **quiet)
    say(f"joined the Ray cluster at {address} ({ray.cluster_resources().get('CPU', 0):.0f} CPUs)")


def watch_stdin(stop: threading.Event) -> None:
    """Sets ``stop`` when standard input closes (the learner is gone)."""
    try:
        while sys.stdin.buffer.read(4096):
            pass
    except (OSError, ValueError):
        pass
    stop.set()


def run(args: argparse.Namespace, token: int) -> int:
    import ray

    stop = threading.Event()
    threading.Thread(target=watch_stdin, args=(stop,), daemon=True).start()
    init_ray(args.address, args.workers * args.cpus_per_worker)
    try:
        have = ray.cluster_resources().get("CPU", 0)
        need = args.workers * args.cpus_per_worker
        if have < need:
            say(
                f"the cluster has {have:.0f} CPUs; {args.workers} workers of {args.cpus_per_worker} "
                f"CPU(s) need {need}: add nodes (ray start --address HEAD:6379) or use fewer --ray-workers"
            )
            return 1
        actor = ray.remote(num_cpus=args.cpus_per_worker)(RolloutWorker)
        actors = [actor.remote() for _ in range(args.workers)]
        pending = {
            a.serve.remote(args.learner, token, args.cpus_per_worker, args.connect_timeout): i
            for i, a in enumerate(actors)
        }
        status = 0

        def collect(done: list[Any]) -> int:
            """Reports the workers that ended; 1 if one of them failed."""
            failed = 0
            for ref in done:
                i = pending.pop(ref)
                try:
                    summary = ray.get(ref)
                    first, n = summary["first_env"], summary["num_envs"]
                    say(f"worker {summary['worker']} (environments {first}..{first + n - 1}): {summary['steps']} steps")
                except Exception as e:  # noqa: BLE001 - any actor failure ends the run
                    cause = getattr(e, "cause", None) or e
                    say(f"a rollout worker (Ray actor {i}) failed: {type(cause).__name__}: {cause}")
                    failed = 1
            return failed

        while pending and not status:
            if stop.is_set():
                # The learner closed our stdin: after a normal end its workers are closing too.
                deadline = time.monotonic() + 10
                while pending and time.monotonic() < deadline:
                    done, _ = ray.wait(list(pending), timeout=0.5)
                    status |= collect(done)
                if pending:
                    say(f"the learner is gone; stopping {len(pending)} worker(s)")
                    status = 1
                break
            done, _ = ray.wait(list(pending), timeout=0.5)
            status |= collect(done)
        for a in actors:
            ray.kill(a)
        return status
    finally:
        ray.shutdown()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m signbot.ray.train_workers",
        description="The rollout workers of `signbot train --ray` as Ray actors (started by signbot train).",
    )
    parser.add_argument("--address", required=True, help="auto, HEAD:6379 or ray://HEAD:10001")
    parser.add_argument("--workers", type=int, required=True, help="rollout workers (Ray actors)")
    parser.add_argument("--learner", required=True, help="the learner's HOST:PORT")
    parser.add_argument("--cpus-per-worker", type=int, default=1, help="CPUs (and threads) of each worker")
    parser.add_argument("--connect-timeout", type=float, default=60.0, help="seconds to reach the learner")
    args = parser.parse_args(argv)
    if args.workers < 1 or args.cpus_per_worker < 1:
        parser.error("--workers and --cpus-per-worker must be at least 1")
    try:
        token = int(os.environ[TOKEN_ENV])
    except (KeyError, ValueError):
        parser.error(f"the session token must be in the environment variable {TOKEN_ENV}")
    # stdout belongs to signbot train (its --json report): everything here goes to stderr.
    sys.stdout = sys.stderr
    try:
        return run(args, token)
    except KeyboardInterrupt:
        return 130
    except Exception as e:  # noqa: BLE001 - a failing cluster is reported, not a traceback
        say(f"{type(e).__name__}: {e}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
