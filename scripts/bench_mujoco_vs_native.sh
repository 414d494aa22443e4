#!/usr/bin/env bash
# H1 (55 DoF) steps per second through the MuJoCo backend against a plain C program stepping the
# same MJCF with MuJoCo (compiled here with gcc against the PyPI wheel's library and headers), in
# the same run; plus rapier (signbot-backend-rapier) in the same scenarios if it builds.
#
#   scripts/bench_mujoco_vs_native.sh [STEPS [REPS]]     (defaults 4000 steps, 5 repetitions)
#
# Env: RAPIER_STEPS / RAPIER_REPS (defaults 1000 / 3; rapier is much slower), SKIP_RAPIER=1, CC.
# Needs the wheel mujoco==3.17.0 in target/pyenv and target/mujoco/lib (scripts/test.sh sets up
# both). The bench is backends/mujoco/benches/h1_vs_native.rs; the C program is
# scripts/bench/mujoco_native.c; scenarios: backends/mujoco/benches/support/scenario.rs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
steps=${1:-4000}
reps=${2:-5}
rapier_steps=${RAPIER_STEPS:-1000}
rapier_reps=${RAPIER_REPS:-3}

py="$root/target/pyenv/bin/python"
mj_lib="$root/target/mujoco/lib"
if [ ! -x "$py" ] || [ ! -e "$mj_lib/libmujoco.so" ]; then
  echo "MuJoCo is not set up: run scripts/test.sh once (it installs mujoco==3.17.0 into target/pyenv" >&2
  echo "and makes $mj_lib)" >&2
  exit 1
fi
mj_pkg=$("$py" -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))')
export MUJOCO_DYNAMIC_LINK_DIR="$mj_lib"
export LD_LIBRARY_PATH="$mj_lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export MUJOCO_INCLUDE_DIR="$mj_pkg/include"

log=$(mktemp)
trap 'rm -f "$log"' EXIT

echo "==> MuJoCo backend vs native C ($steps steps x $reps, interleaved)"
cargo bench -q -p signbot-backend-mujoco --features mujoco --bench h1_vs_native -- \
  --steps "$steps" --reps "$reps" | tee -a "$log"

rapier_status="skipped (SKIP_RAPIER=1)"
if [ "${SKIP_RAPIER:-0}" != 1 ]; then
  # A throw-away crate under target/ so that the MuJoCo backend does not depend on the rapier one.
  crate="$root/target/bench-rapier-h1"
  mkdir -p "$crate"
  cat >"$crate/Cargo.toml" <<TOML
[package]
name = "bench-rapier-h1"
version = "0.0.0"
edition = "2021"
publish = false

[workspace]

[[bin]]
name = "rapier_h1"
path = "$root/backends/mujoco/benches/support/rapier_h1.rs"

[dependencies]
signbot = { path = "$root/sdk/signbot" }
signbot-backend-rapier = { path = "$root/backends/rapier" }
TOML
  cp Cargo.lock "$crate/Cargo.lock"
  echo "==> rapier ($rapier_steps steps x $rapier_reps)"
  if CARGO_TARGET_DIR="$root/target" cargo build -q --release --manifest-path "$crate/Cargo.toml" \
    2>"$crate/build.log"; then
    "$root/target/release/rapier_h1" embodiments/h1/h1.toml "$rapier_steps" "$rapier_reps" | tee -a "$log"
    rapier_status=ok
  else
    rapier_status="does not build (see $crate/build.log)"
    echo "signbot-backend-rapier does not build: $crate/build.log" >&2
    tail -20 "$crate/build.log" >&2
  fi
fi

echo
echo "H1 steps/s (dt 5 ms; medians), $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) CPUs"
awk -v rapier_status="$rapier_status" '
  $1 == "RESULT" && $2 == "mujoco" { order[++n] = $3; b[$3] = $4; nat[$3] = $5; r[$3] = $6; dq[$3] = $7 }
  $1 == "RESULT" && $2 == "rapier" { rap[$3] = $4 }
  END {
    printf "| %-8s | %14s | %14s | %14s | %10s | %14s | %12s |\n", "scenario", "backend", "native C", "backend/native", "final |dq|", "rapier", "rapier/mujoco"
    printf "| %-8s | %14s | %14s | %14s | %10s | %14s | %12s |\n", "---", "---", "---", "---", "---", "---", "---"
    for (i = 1; i <= n; i++) {
      s = order[i]
      if (s in rap) { rs = sprintf("%.0f", rap[s]); rr = sprintf("%.4f", rap[s] / b[s]) } else { rs = "n/a"; rr = "n/a" }
      printf "| %-8s | %14.0f | %14.0f | %13.3fx | %10s | %14s | %12s |\n", s, b[s], nat[s], r[s], dq[s], rs, rr
      if (r[s] < 0.95) slow = 1
    }
    print ""
    print "rapier: " rapier_status
    if (slow) print "below the goal: backend/native < 0.95 in a scenario"; else print "goal met: backend >= 0.95x native in every scenario"
  }' "$log"
