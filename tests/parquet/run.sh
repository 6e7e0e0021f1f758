#!/usr/bin/env bash
# variants.parquet checked by pyarrow (PyPI, in a venv under target/) against the CSV, on
# Table 4 (classes) and the model comparison (a model axis). Needs the binary built
# with --features parquet (CI: .ci/run, after cargo test --features parquet).
set -euo pipefail
cd "$(dirname "$0")/../.."
DICYCLE=${1:-${CARGO_TARGET_DIR:-target}/release/dicycle}
VENV=${CARGO_TARGET_DIR:-target}/parquet-venv
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV" || {
        apt-get update -qq && apt-get install -y -qq python3-venv && python3 -m venv "$VENV"
    }
fi
"$VENV/bin/pip" install --quiet --disable-pip-version-check pyarrow
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0
for s in table4 comparison table5-iteration2; do
    "$DICYCLE" sweep "studies/$s.toml" --out "$T/$s" --parquet >/dev/null 2>&1 \
        || { echo "parquet/run.sh: sweep $s --parquet failed" >&2; exit 1; }
    "$VENV/bin/python" tests/parquet/check.py "$T/$s"
    n=$((n + 1))
done
echo "$n passed, 0 failed"
