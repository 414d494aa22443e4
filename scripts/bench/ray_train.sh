#!/usr/bin/env bash
# `signbot train --ray` throughput (issue 24): env steps/s of the local trainer against the same
# training with its rollouts on 1 and 2 Ray workers (a local cluster started by the driver),
# same seed and total environments, H1 on MuJoCo, release build, in one run of this script.
#
#   scripts/bench/ray_train.sh [ENVS] [ITERATIONS]      (default 8 environments, 4 iterations)
#
# Env steps/s = env steps / collection time (the rollouts: actor, critic and noise in the
# learner, the env steps wherever they run), over the iterations after the first (warm-up),
# from the checkpoint's history; whole-iteration steps/s (collection + PPO update, what
# `signbot train` prints) beside it. Needs the venv of scripts/test.sh (target/pyenv, with ray
# and maturin); builds the CLI and the wheel (with MuJoCo) and installs the wheel there. Prints
# the machine's load before and after.
# Every run's training.csv is compared with the local one's (all but the timing columns).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
envs=${1:-8}
iterations=${2:-4}
venv="$root/target/pyenv"
. "$root/scripts/mujoco-env.sh"
cargo build --release --quiet -p signbot-cli --features train,signbot-backend-mujoco/mujoco
# The workers' wheel from the same tree (the learner refuses workers whose robot differs), built
# and installed as scripts/test.sh does.
rm -f target/wheels/signbot-*.whl
PYO3_PYTHON="$venv/bin/python" "$venv/bin/maturin" build --release --quiet -m python/Cargo.toml \
  --features mujoco --auditwheel skip --target-dir "$root/target" --out "$root/target/wheels" \
  -i "$venv/bin/python"
"$venv/bin/pip" install --quiet --disable-pip-version-check --force-reinstall --no-deps target/wheels/signbot-*.whl
bin="$root/target/release/signbot"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "load before: $(uptime)"
run() {
  local name=$1; shift
  "$bin" train --embodiment h1 --backend mujoco --out "$out/$name" --iterations "$iterations" \
    --envs "$envs" --random-motions 4 --signed-sentences 0 --seed 3 --json "$@" > "$out/$name.json"
}
run local
run ray1 --ray auto --ray-workers 1 --python "$venv/bin/python"
run ray2 --ray auto --ray-workers 2 --python "$venv/bin/python"
echo "load after: $(uptime)"
"$venv/bin/python" - "$out" "$iterations" "$envs" <<'PY'
import csv, json, sys
from pathlib import Path
out, iterations, envs = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
timing = {"steps_per_second", "wall_seconds"}
def rows(name):
    with open(out / name / "training.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k not in timing} for r in csv.DictReader(f)]
base = rows("local")
print(f"H1 on MuJoCo, {envs} environments, {iterations} iterations (the first is warm-up)")
print(f"{'run':<22}{'env steps/s':>14}{'iteration steps/s':>20}{'same training.csv':>20}")
rates = {}
for name, label in [("local", "local (rayon, 2 cores)"), ("ray1", "--ray, 1 worker"), ("ray2", "--ray, 2 workers")]:
    history = json.loads((out / name / f"model_{iterations}.json").read_text())["history"][1:]
    per = 24 * envs * len(history)
    collect = sum(h["collection_seconds"] for h in history)
    whole = sum(h["collection_seconds"] + h["learning_seconds"] for h in history)
    rates[name] = per / collect
    print(f"{label:<22}{per / collect:>14.0f}{per / whole:>20.0f}{str(rows(name) == base):>20}")
    print(f"RESULT ray_train {name} {envs} {per / collect:.1f} {per / whole:.1f} {rows(name) == base}")
print(f"scaling 1 → 2 workers: {rates['ray2'] / rates['ray1']:.2f}×; 2 workers / local: {rates['ray2'] / rates['local']:.2f}×")
PY
