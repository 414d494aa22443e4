#!/usr/bin/env bash
# Benchmark signbot's kinematics/dynamics against pinocchio on the same 55-DoF floating-base
# humanoid and the same state, in one run:
#   1. cargo bench -p signbot-core --bench dynamics    (criterion; median of each benchmark)
#   2. scripts/bench/pinocchio_timing.py          (pin 4.1.0 via timeit, Python overhead subtracted)
#   3. a ratio table (signbot / pinocchio net)  -> target/bench_vs_pinocchio.md and stdout
#
# Usage: scripts/bench_vs_pinocchio.sh [criterion args...]
#        Extra arguments go to the criterion binary (e.g. --measurement-time 10). Run from
#        anywhere; paths are relative to the repository root (this script's parent folder).
# Env:   PYTHON (default python3) makes the venv at target/pyenv; MAX_RATIO=1.5 exits 1 when a
#        ratio is above it.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

VENV="$ROOT/target/pyenv"
PY="$VENV/bin/python"
if ! "$PY" -c 'import sys, numpy, pinocchio; sys.exit(pinocchio.__version__ != "4.1.0")' 2>/dev/null; then
    echo "== setting up $VENV (pin 4.1.0, numpy)" >&2
    "${PYTHON:-python3}" -m venv "$VENV"
    "$VENV/bin/pip" install --quiet --disable-pip-version-check pin==4.1.0 numpy
fi

TARGET_DIR="$(cargo metadata --format-version 1 --no-deps \
    | "$PY" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
CRITERION="$TARGET_DIR/criterion/humanoid55"
PIN_JSON="$TARGET_DIR/pinocchio_timing.json"
REPORT="$TARGET_DIR/bench_vs_pinocchio.md"

echo "== cargo bench -p signbot-core --bench dynamics" >&2
STARTED="$("$PY" -c 'import time; print(time.time())')"   # older estimates are stale
cargo bench -p signbot-core --bench dynamics -- "$@" >&2

echo "== pinocchio" >&2
"$PY" scripts/bench/pinocchio_timing.py > "$PIN_JSON"

"$PY" - "$CRITERION" "$PIN_JSON" "$REPORT" "$STARTED" <<'PYEOF'
import json, os, platform, sys

crit_dir, pin_json, report = sys.argv[1:4]
started = float(sys.argv[4])
with open(pin_json) as f:
    pin_t = json.load(f)
import pinocchio
names = ["forward_kinematics", "frame_jacobian", "rnea", "crba", "aba", "center_of_mass_jacobian"]
cpu = platform.processor() or platform.machine()
try:
    with open("/proc/cpuinfo") as f:
        cpu = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
except (OSError, StopIteration):
    pass
rows, worst = [], 0.0
for n in names:
    est = os.path.join(crit_dir, n, "new", "estimates.json")
    if not os.path.exists(est) or os.path.getmtime(est) < started:
        rows.append("| %s | (not run) | %.0f | | %.0f | %.0f |" % (
            n, pin_t[n]["net_ns"], pin_t[n]["raw_ns"], pin_t[n]["overhead_ns"]))
        continue
    with open(est) as f:
        ours = json.load(f)["median"]["point_estimate"]
    p = pin_t[n]
    ratio = ours / p["net_ns"]
    worst = max(worst, ratio)
    rows.append("| %s | %.0f | %.0f | %.2f | %.0f | %.0f |" % (
        n, ours, p["net_ns"], ratio, p["raw_ns"], p["overhead_ns"]))
lines = [
    "# signbot vs pinocchio: humanoid55_floating (55 DoF + free-flyer, nv = 61)",
    "",
    "CPU: %s. pinocchio %s (PyPI `pin`), timed from Python with the binding overhead "
    "subtracted (see scripts/bench/pinocchio_timing.py); signbot: criterion median "
    "(`cargo bench -p signbot-core --bench dynamics`). Ratio = signbot / pinocchio net; "
    "below 1 means signbot is faster. pinocchio calls: forwardKinematics, "
    "computeFrameJacobian(LOCAL_WORLD_ALIGNED) of the last link, rnea, crba and aba (default "
    "Convention.LOCAL), jacobianCenterOfMass." % (cpu, pinocchio.__version__),
    "",
    "| function | signbot ns | pinocchio net ns | ratio | pinocchio raw ns | overhead ns |",
    "|---|---:|---:|---:|---:|---:|",
] + rows + [""]
text = "\n".join(lines)
with open(report, "w") as f:
    f.write(text)
print(text)
max_ratio = os.environ.get("MAX_RATIO")
if max_ratio and worst > float(max_ratio):
    print("worst ratio %.2f > MAX_RATIO %s" % (worst, max_ratio), file=sys.stderr)
    sys.exit(1)
PYEOF
