#!/usr/bin/env bash
# The README's first command from a fresh clone, timed: clones REV (default HEAD) of this
# repository into a temporary folder and runs `cargo build --release --example h1_sign` there with
# an empty target/ (the registry's download cache is shared, so downloads are not timed). Prints
# the wall and CPU time and the number of crates compiled. Run it on an otherwise idle machine:
#   scripts/bench/first_build.sh [REV]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
rev=${1:-HEAD}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
git clone -q "$root" "$dir/repo"
git -C "$dir/repo" checkout -q "$rev"
cd "$dir/repo"
start=$(date +%s.%N)
/usr/bin/time -f "%U %S" -o "$dir/cpu" cargo build --release --example h1_sign 2> "$dir/log"
end=$(date +%s.%N)
read -r user sys < "$dir/cpu"
crates=$(grep -c "^ *Compiling " "$dir/log" || true)
printf 'rev %s: %d crates compiled, wall %.0f s, CPU %.0f s (user %.0f + sys %.0f), nproc %s\n' \
  "$(git rev-parse --short HEAD)" "$crates" "$(echo "$end - $start" | bc)" \
  "$(echo "$user + $sys" | bc)" "$user" "$sys" "$(nproc)"
