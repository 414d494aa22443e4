"""Retargets a folder of human motion clips onto an embodiment with Ray Data.

``python -m signbot.ray.retarget --input DIR --output DIR [--embodiment h1] [--address auto]
[--workers N]``

* Every clip under ``--input`` (``.npz``, ``.pkl``, ``.json``, ``.sbm``, ``.pose``, in
  subfolders too) becomes ``<output>/<relative folder>/<stem>.sbm``, a robot reference.
* What is done is skipped: a reference is written atomically (a temporary file renamed into
  place), so an existing output is a complete one; a rerun retargets only the rest (the failed
  ones included).
* A clip that cannot be read or retargeted does not stop the job: it is recorded with its error
  in ``<output>/manifest.json`` (written atomically at the end), beside the clips done and
  skipped, the time taken and clips/s.
* ``--workers`` retargeters run as Ray actors (one CPU each); ``--address`` joins a running
  cluster (``auto``, ``ray://HOST:10001``), else a local one is started (``--num-cpus``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

#: The extensions of the clip files a folder contributes (what ``signbot.read_motion`` reads).
CLIP_EXTENSIONS = (".npz", ".pkl", ".json", ".sbm", ".pose")
MANIFEST = "manifest.json"


def plan(input_dir: Path, output_dir: Path) -> tuple[list[tuple[str, str]], list[str], list[dict[str, str]]]:
    """The clips to retarget as (input, output) relative paths, those already done, and those
    refused before any work (two clips that would write the same output)."""
    todo: list[tuple[str, str]] = []
    done: list[str] = []
    refused: list[dict[str, str]] = []
    claimed: dict[str, str] = {}
    for path in sorted(input_dir.rglob("*")):
        if not path.is_file() or path.suffix.lower() not in CLIP_EXTENSIONS:
            continue
        rel = path.relative_to(input_dir)
        out = rel.with_suffix(".sbm").as_posix()
        if out in claimed:
            refused.append(
                {
                    "input": rel.as_posix(),
                    "error": f"would write {out}, as {claimed[out]} does: give clips distinct names",
                }
            )
            continue
        claimed[out] = rel.as_posix()
        if (output_dir / out).is_file():
            done.append(rel.as_posix())
        else:
            todo.append((rel.as_posix(), out))
    return todo, done, refused


class Retargeter:
    """A Ray Data worker: loads the embodiment once, retargets a batch of clips one by one,
    writes each reference atomically and reports every clip's outcome."""

    def __init__(self, embodiment: str, input_dir: str, output_dir: str) -> None:
        import signbot

        self._signbot = signbot
        self._embodiment = signbot.Embodiment(embodiment)
        self._input = Path(input_dir)
        self._output = Path(output_dir)

    def __call__(self, batch: dict[str, Any]) -> dict[str, list[Any]]:
        signbot = self._signbot
        errors: list[str] = []
        seconds: list[float] = []
        for rel_in, rel_out in zip(batch["input"], batch["output"]):
            start = time.perf_counter()
            try:
                reference = signbot.retarget_file(self._embodiment, str(self._input / rel_in))
                out = self._output / rel_out
                out.parent.mkdir(parents=True, exist_ok=True)
                reference.write(str(out), format="binary")
                errors.append("")
            except signbot.SignbotError as e:
                errors.append(f"{type(e).__name__}: {e}")
            except OSError as e:
                errors.append(f"OSError: {e}")
            seconds.append(time.perf_counter() - start)
        return {
            "input": list(batch["input"]),
            "output": list(batch["output"]),
            "error": errors,
            "seconds": seconds,
        }


def write_json_atomically(path: Path, value: Any) -> None:
    """Writes JSON to a temporary file beside ``path`` and renames it into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(value, f, indent=2)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run(
    input_dir: str | os.PathLike[str],
    output_dir: str | os.PathLike[str],
    *,
    embodiment: str = "h1",
    workers: int = 1,
    batch_size: int = 4,
) -> dict[str, Any]:
    """Runs the job on the Ray cluster already initialised (``ray.init``); returns the manifest
    it wrote."""
    import ray

    import signbot

    inp, out = Path(input_dir).resolve(), Path(output_dir).resolve()
    if not inp.is_dir():
        raise signbot.ArgumentError(f"--input {inp}: not a directory")
    if out == inp or inp in out.parents:
        raise signbot.ArgumentError(f"--output {out} is inside --input {inp}: give another folder")
    if workers < 1 or batch_size < 1:
        raise signbot.ArgumentError(f"--workers {workers}, --batch-size {batch_size}: need at least 1")
    # Fails here, not in every worker, on an unknown embodiment.
    signbot.Embodiment(embodiment)
    out.mkdir(parents=True, exist_ok=True)
    todo, done, refused = plan(inp, out)
    start = time.perf_counter()
    results: list[dict[str, Any]] = []
    if todo:
        ds = ray.data.from_items([{"input": i, "output": o} for i, o in todo])
        ds = ds.map_batches(
            Retargeter,
            fn_constructor_args=(embodiment, str(inp), str(out)),
            batch_size=batch_size,
            concurrency=workers,
            num_cpus=1,
        )
        results = list(ds.iter_rows())
    seconds = time.perf_counter() - start
    written = sorted(r["input"] for r in results if not r["error"])
    failed = sorted(
        ({"input": r["input"], "error": r["error"]} for r in results if r["error"]),
        key=lambda f: f["input"],
    ) + refused
    manifest = {
        "embodiment": embodiment,
        "input": str(inp),
        "output": str(out),
        "workers": workers,
        "retargeted": written,
        "skipped": sorted(done),
        "failed": failed,
        "seconds": seconds,
        "clips_per_second": len(results) / seconds if results and seconds > 0 else None,
    }
    write_json_atomically(out / MANIFEST, manifest)
    return manifest


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m signbot.ray.retarget",
        description="Retarget a folder of motion clips onto an embodiment with Ray Data.",
    )
    parser.add_argument("--input", required=True, help="folder of clips (searched recursively)")
    parser.add_argument("--output", required=True, help="folder of the references and manifest.json")
    parser.add_argument("--embodiment", default="h1", help="built-in name or manifest path (h1)")
    parser.add_argument("--address", default=None, help="Ray cluster to join (auto, ray://HOST:10001); default: start a local one")
    parser.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local cluster started without --address")
    parser.add_argument("--workers", type=int, default=1, help="retargeting actors (1 CPU each)")
    parser.add_argument("--batch-size", type=int, default=4, help="clips per batch")
    args = parser.parse_args(argv)

    import ray

    import signbot

    ray.init(address=args.address, num_cpus=args.num_cpus if args.address is None else None,
             log_to_driver=False)
    try:
        manifest = run(
            args.input,
            args.output,
            embodiment=args.embodiment,
            workers=args.workers,
            batch_size=args.batch_size,
        )
    except signbot.SignbotError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    finally:
        ray.shutdown()
    rate = manifest["clips_per_second"]
    print(
        f"retargeted {len(manifest['retargeted'])}, skipped {len(manifest['skipped'])} (done), "
        f"failed {len(manifest['failed'])} in {manifest['seconds']:.2f} s"
        + (f" ({rate:.2f} clips/s)" if rate else "")
        + f"; manifest: {Path(manifest['output']) / MANIFEST}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
