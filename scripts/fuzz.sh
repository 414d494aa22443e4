#!/usr/bin/env bash
# Fuzzes signbot's readers of untrusted files (fuzz/fuzz_targets: pickle, npz, pose, native, urdf)
# with cargo-fuzz (libFuzzer on the stable toolchain: no sanitizer, since the readers are safe Rust;
# panics, aborts, timeouts and memory past the cap are what it finds), each for a bounded time with
# its memory capped, starting from the repository's own fixtures. Usage: scripts/fuzz.sh [SECONDS_PER_TARGET]
# (default 30). A crash, a leak past the memory cap or a slow input fails the run and leaves the
# input in target/fuzz-artifacts/<target>/: copy it into fuzz/regressions/<target>/, where the
# ordinary test run replays it (sdk/*/tests/fuzz_regressions.rs), then fix the reader.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
seconds=${1:-30}
# Every target's resident memory is capped well under the machine's (-rss_limit_mb): a reader that
# allocates far past the SDK's input limits (signbot_core::limits, 512 MiB by default) is a finding.
rss_mb=1536

tools="$root/target/tools"
if [ ! -x "$tools/bin/cargo-fuzz" ]; then
  echo "==> installing cargo-fuzz into $tools"
  cargo install --quiet --locked cargo-fuzz --version 0.13.2 --root "$tools"
fi
export PATH="$tools/bin:$PATH"

fuzz_target_dir="$root/target/fuzz"
echo "==> building the fuzz targets"
cargo fuzz build --fuzz-dir fuzz -O --sanitizer none --target-dir "$fuzz_target_dir"

seed() {
  local target=$1
  shift
  local corpus="$root/target/fuzz-corpus/$target"
  mkdir -p "$corpus"
  for f in "$@"; do
    [ -f "$f" ] && cp -f "$f" "$corpus/"
  done
  # Earlier findings seed the search too.
  if [ -d "fuzz/regressions/$target" ]; then
    cp -f fuzz/regressions/"$target"/* "$corpus/" 2>/dev/null || true
  fi
  echo "$corpus"
}

motion=sdk/motion-io/tests/fixtures/motion
declare -A corpus
corpus[pickle]=$(seed pickle "$motion"/*.pkl)
corpus[npz]=$(seed npz "$motion"/*.npz)
corpus[pose]=$(seed pose "$motion"/*.pose sdk/motion-io/tests/fixtures/pose/real/*.pose)
corpus[native]=$(seed native "$motion"/*.json "$motion"/*.sbm)
corpus[urdf]=$(seed urdf sdk/core/tests/fixtures/urdf/*.urdf)

status=0
for target in pickle npz pose native urdf; do
  artifacts="$root/target/fuzz-artifacts/$target"
  mkdir -p "$artifacts"
  echo "==> fuzzing $target for ${seconds}s (memory cap ${rss_mb} MB)"
  if ! cargo fuzz run --fuzz-dir fuzz -O --sanitizer none --target-dir "$fuzz_target_dir" "$target" \
      "${corpus[$target]}" -- \
      -max_total_time="$seconds" -rss_limit_mb="$rss_mb" -malloc_limit_mb="$rss_mb" \
      -timeout=10 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$artifacts/" 2> "$artifacts/log.txt"; then
    echo "fuzz target $target found a failing input (in $artifacts/; log: $artifacts/log.txt):" >&2
    grep -E "ERROR|SUMMARY|Test unit written" "$artifacts/log.txt" | head -5 >&2 || true
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$artifacts/log.txt" | tr '\n' ' '
    echo
  fi
done
exit $status
