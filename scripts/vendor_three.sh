#!/usr/bin/env bash
# Vendors three.js for the episode viewer (signbot-viz, `episode.html`): one minified classic
# script that defines the global `THREE` (the core, the WebGL renderer and the OrbitControls
# addon), its licence and a VERSION note, into viz/assets/three/. The viz crate embeds the file
# with include_str!, so neither the build nor the page needs npm or the network.
#
# Usage: scripts/vendor_three.sh [THREE_VERSION]   (default: the version in viz/assets/three/VERSION)
# Needs node and npm (the npm registry); the bundler is esbuild, installed into a temp folder.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="$root/viz/assets/three"
version="${1:-$(sed -n 's/^three //p' "$out/VERSION" 2>/dev/null || true)}"
version="${version:-0.187.0}"
esbuild_version=0.25.12
mkdir -p "$root/target/tmp"
work="$(mktemp -d "$root/target/tmp/vendor_three.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cd "$work"
npm init -y >/dev/null
npm install --no-audit --no-fund --save-exact "three@$version" "esbuild@$esbuild_version" >/dev/null
cat > entry.js <<'JS'
export * from 'three';
export { OrbitControls } from 'three/addons/controls/OrbitControls.js';
JS
./node_modules/.bin/esbuild entry.js --bundle --minify --format=iife --global-name=THREE \
  --target=es2020 --legal-comments=none --outfile=three.min.js
# The file is inlined into a <script> element: it must neither close it nor open an HTML
# comment (which changes how the element ends).
if grep -qi -e '</script' -e '<!--' three.min.js; then
  echo "three.min.js contains '</script' or '<!--': cannot be inlined" >&2
  exit 1
fi
mkdir -p "$out"
cp three.min.js "$out/three.min.js"
cp node_modules/three/LICENSE "$out/LICENSE"
cat > "$out/VERSION" <<TXT
three $version
source https://www.npmjs.com/package/three ($version), build/three.module.js and
  examples/jsm/controls/OrbitControls.js, bundled and minified by esbuild $esbuild_version
  as one classic script defining the global THREE (format iife)
sha256 $(sha256sum three.min.js | cut -d' ' -f1)
update scripts/vendor_three.sh [VERSION]
TXT
echo "viz/assets/three: three $version, $(wc -c < three.min.js) bytes"
