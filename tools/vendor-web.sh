#!/usr/bin/env bash
# The front-end libraries of the lab and the 3D viewer, vendored from the npm registry
# into web/vendor/ with their licences (docs/decisions.md, "Front-end libraries").
#   bash tools/vendor-web.sh          fetch the pinned versions (npm pack), copy the files
#                                     used and each package's LICENSE, rewrite SHA256SUMS
#   bash tools/vendor-web.sh --check  verify the committed files against SHA256SUMS, no
#                                     network (CI, and tests/suite/vendor.rs does the same)
# To move to a new version: change the pin below, run without --check, look at the diff
# (the viewer and lab use only three's core, WebGLRenderer and OrbitControls, and uPlot's
# IIFE build), run tests/browser/run.sh, commit web/vendor/ with the script.
set -euo pipefail
cd "$(dirname "$0")/.."

THREE=0.187.0
UPLOT=1.6.32
# The files used, package path -> path under web/vendor/.
FILES=(
    "three@$THREE:LICENSE:three/LICENSE"
    "three@$THREE:build/three.core.js:three/three.core.js"
    "three@$THREE:build/three.module.js:three/three.module.js"
    "three@$THREE:examples/jsm/controls/OrbitControls.js:three/addons/controls/OrbitControls.js"
    "uplot@$UPLOT:LICENSE:uplot/LICENSE"
    "uplot@$UPLOT:dist/uPlot.iife.min.js:uplot/uPlot.iife.min.js"
    "uplot@$UPLOT:dist/uPlot.min.css:uplot/uPlot.min.css"
)
VENDOR=web/vendor

if [ "${1:-}" = "--check" ]; then
    cd "$VENDOR"
    sha256sum --check --strict --quiet SHA256SUMS
    # Nothing unlisted beside them.
    listed=$(awk '{print $2}' SHA256SUMS | sort)
    present=$(find . -type f ! -name SHA256SUMS | sed 's|^\./||' | sort)
    if [ "$listed" != "$present" ]; then
        echo "web/vendor/ holds files SHA256SUMS does not list, or lacks listed ones:" >&2
        diff <(echo "$listed") <(echo "$present") >&2 || true
        exit 1
    fi
    echo "web/vendor/: $(echo "$listed" | wc -l) files match SHA256SUMS"
    exit 0
fi

command -v npm >/dev/null || { echo "npm is missing (Debian: apt-get install npm)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# npm pack checks each tarball against the registry's integrity hash.
for pkg in "three@$THREE" "uplot@$UPLOT"; do
    mkdir -p "$tmp/$pkg"
    (cd "$tmp/$pkg" && npm pack "$pkg" --silent >/dev/null && tar xzf ./*.tgz)
done
rm -rf "$VENDOR"
for f in "${FILES[@]}"; do
    IFS=: read -r pkg from to <<<"$f"
    mkdir -p "$(dirname "$VENDOR/$to")"
    cp "$tmp/$pkg/package/$from" "$VENDOR/$to"
done
(cd "$VENDOR" && find . -type f | sed 's|^\./||' | sort | xargs sha256sum >SHA256SUMS)
echo "vendored three $THREE and uPlot $UPLOT into $VENDOR/:"
cat "$VENDOR/SHA256SUMS"
