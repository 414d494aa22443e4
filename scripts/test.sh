#!/usr/bin/env bash
# The whole test suite, from a fresh clone: installs the reference tools the tests need into a
# virtual environment under target/, checks that the committed golden fixtures are what those tools
# produce, then runs formatting, lints, the API docs and every Rust test of the workspace.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# A clean run gains nothing from incremental compilation, and its caches were a third of target/.
export CARGO_INCREMENTAL=0

venv="$root/target/pyenv"
stamp="$venv/.installed-$(cat scripts/requirements-test.txt scripts/requirements-test-nodeps.txt | sha256sum | cut -c1-16)"
if [ ! -f "$stamp" ]; then
  echo "==> installing reference tools into $venv (scripts/requirements-test*.txt)"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r scripts/requirements-test.txt
  "$venv/bin/pip" install --quiet --disable-pip-version-check --no-deps -r scripts/requirements-test-nodeps.txt
  touch "$stamp"
fi
export SIGNBOT_PYTHON="$venv/bin/python"

# Real signers: the fingerspelling lexicon of spoken-to-signed (600 MediaPipe-holistic .pose
# recordings, index.csv). The tests that use it fail instead of skipping when it is missing.
SIGNBOT_FINGERSPELLING_LEXICON=$("$SIGNBOT_PYTHON" -c 'import os, spoken_to_signed; print(os.path.join(os.path.dirname(spoken_to_signed.__file__), "assets", "fingerspelling_lexicon"))')
export SIGNBOT_FINGERSPELLING_LEXICON

# MuJoCo (backends/mujoco, cargo feature `mujoco`) from the wheel in the same environment; the
# MuJoCo tests fail instead of skipping when it is missing (SIGNBOT_REQUIRE_MUJOCO).
. "$root/scripts/mujoco-env.sh"
export SIGNBOT_REQUIRE_MUJOCO=1
# Headless Chromium (Debian package `chromium`) for the episode viewer's browser test
# (viz/src/html/browser_tests.rs), which fails instead of skipping without it
# (SIGNBOT_REQUIRE_BROWSER).
if ! command -v chromium >/dev/null && ! command -v chromium-headless-shell >/dev/null; then
  echo "==> installing headless Chromium (apt-get install chromium)"
  as_root=(); [ "$(id -u)" -eq 0 ] || as_root=(sudo)
  "${as_root[@]}" apt-get install -y --no-install-recommends chromium \
    || { "${as_root[@]}" apt-get update && "${as_root[@]}" apt-get install -y --no-install-recommends chromium; }
fi
export SIGNBOT_REQUIRE_BROWSER=1
# Everything the tests cover: MuJoCo, the trainer (candle) and the chat client (HTTP), which the
# README's first command leaves out (issue 22).
mujoco_feature=(--features signbot-backend-mujoco/mujoco)
all_features=(--features signbot-backend-mujoco/mujoco,signbot-cli/train,signbot-cli/http)

echo "==> golden fixtures: regenerating with pinocchio and comparing to the committed ones"
"$SIGNBOT_PYTHON" scripts/golden/pinocchio_golden.py --check sdk/core/tests/fixtures
"$SIGNBOT_PYTHON" scripts/golden/metrics_text_golden.py --check sdk/metrics/tests/fixtures/metrics/text_extra.json

echo "==> motion fixtures: the committed files are what their script writes"
"$SIGNBOT_PYTHON" scripts/fixtures/make_motion_fixtures.py --check

echo "==> robot descriptions: the committed URDFs are what their generators write"
python3 scripts/embodiments/gen_h1.py --check
python3 scripts/embodiments/linker_hand.py --check
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 scripts/embodiments/gen_w1.py --out "$tmp/w1.urdf" >/dev/null
cmp "$tmp/w1.urdf" embodiments/w1/w1.urdf || { echo "embodiments/w1/w1.urdf is stale: run scripts/embodiments/gen_w1.py"; exit 1; }

echo "==> cargo fmt --check"
cargo fmt --all -- --check

echo "==> cargo clippy (-D warnings)"
cargo clippy --workspace --all-targets "${all_features[@]}" --quiet -- -D warnings

echo "==> cargo doc (-D warnings: every intra-doc link resolves)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps "${all_features[@]}" --quiet

echo "==> cargo test"
cargo test --workspace "${all_features[@]}" --quiet --no-fail-fast

echo "==> fuzzing the readers of untrusted files (cargo-fuzz, libFuzzer; 30 s per target, memory capped)"
scripts/fuzz.sh 30

echo "==> rapier's long tests (H1 standing, W1 on its wheels: ignored in debug builds)"
cargo test --release --quiet -p signbot-backend-rapier -- --include-ignored

echo "==> real signers: the 600 recordings retargeted onto the Linker hand and H1 (ignored in debug builds)"
cargo test --release --quiet -p signbot-retarget --test real_signers -- --include-ignored

echo "==> conformance suite: rapier and MuJoCo loaded from their plugin libraries, every embodiment"
cargo build --release --quiet -p signbot-cli -p signbot-backend-rapier-plugin \
  -p signbot-backend-mujoco-plugin "${mujoco_feature[@]}"
lib() { echo "target/release/lib$1.so"; }
target/release/signbot conformance \
  --backend "$(lib signbot_backend_rapier_plugin)" --backend "$(lib signbot_backend_mujoco_plugin)" \
  --embodiment h1 --embodiment w1 --embodiment linker_hand \
  --json target/conformance.json --markdown target/conformance.md

# With MuJoCo linked (libmujoco from the venv's wheel, on LD_LIBRARY_PATH above), so the wheel
# is for this venv: auditwheel's bundling is skipped.
echo "==> Python package (python/): the wheel built by maturin, installed into $venv, its tests (pytest; Ray on a local 2-CPU cluster)"
rm -f target/wheels/signbot-*.whl
PYO3_PYTHON="$venv/bin/python" "$venv/bin/maturin" build --release --quiet -m python/Cargo.toml \
  --features mujoco --auditwheel skip --target-dir "$root/target" --out "$root/target/wheels" \
  -i "$venv/bin/python"
"$venv/bin/pip" install --quiet --disable-pip-version-check --force-reinstall --no-deps target/wheels/signbot-*.whl
# `signbot train --ray` (python/tests/test_ray_train.py): the CLI `cargo test` built with the trainer.
export SIGNBOT_CLI="$root/target/debug/signbot"
"$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests

echo "==> target/ holds $(du -sh target 2>/dev/null | cut -f1)"
echo "==> all tests passed"
