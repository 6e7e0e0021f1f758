#!/usr/bin/env bash
# The lab's browser check (CI): builds dicycle with the serve feature, then
# tests/browser/lab.mjs starts `dicycle serve` on a free port and drives the page in
# headless Debian Chromium (installed by run.sh, which runs first). Screenshots and the
# measured figures: target/browser/lab-*.png and the output.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ -d tests/browser/node_modules/playwright-core ] || npm ci --prefix tests/browser --no-audit --no-fund
cargo build --release --quiet --features serve
mkdir -p target/browser
CHROMIUM="$(command -v chromium)" node tests/browser/lab.mjs "${CARGO_TARGET_DIR:-target}/release/dicycle" target/browser
