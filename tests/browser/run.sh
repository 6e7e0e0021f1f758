#!/usr/bin/env bash
# The browser check (CI): installs Debian's chromium and playwright-core where missing,
# writes the report and animations (multibody, analytic sketch, a spatial ride) with the
# release binary, and loads them in headless Chromium (check.mjs), also at a phone's width.
# Screenshots: target/browser/*.png.
# Builds with `cargo build --release`; CARGO_PROFILE_RELEASE_* variables pass through.
set -euo pipefail
cd "$(dirname "$0")/../.."

if ! command -v chromium >/dev/null 2>&1; then
    sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    $sudo apt-get install -y chromium || { $sudo apt-get update && $sudo apt-get install -y chromium; }
fi
if ! command -v node >/dev/null 2>&1; then
    echo "node is missing: install Node.js (Debian: apt-get install nodejs npm)" >&2
    exit 1
fi
[ -d tests/browser/node_modules/playwright-core ] || npm ci --prefix tests/browser --no-audit --no-fund

out=target/browser
rm -rf "$out"
mkdir -p "$out"
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/dicycle"
"$bin" report --out "$out/report"
"$bin" simulate --scenario scenarios/fig11-simulationx-initial.toml \
    --animate "$out/fig11.html" >/dev/null
"$bin" simulate --force 294.4 --beta 0.01 --theta0 0.24 --stop handlebar \
    --animate "$out/sketch.html" >/dev/null
# A turning ride that ends over 100 m from its start (the slalom, then straight on).
"$bin" simulate --scenario scenarios/slalom.toml --set stop.t_end=40 \
    --animate "$out/spatial.html" >/dev/null
CHROMIUM="$(command -v chromium)" node tests/browser/check.mjs \
    "$out/report/index.html" "$out/fig11.html" "$out" "$out/sketch.html" "$out/spatial.html"
