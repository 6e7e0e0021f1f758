#!/usr/bin/env bash
# The Python package's CI (called by .ci/run, after the CLI is built): a venv under the
# cargo target dir with what the tests need from PyPI, the package built into it with
# maturin, then pytest (python/tests compares every function with the CLI's output).
set -euo pipefail
cd "$(dirname "$0")/.."

target="${CARGO_TARGET_DIR:-target}"
venv="$target/python-venv"
if [ ! -x "$venv/bin/python" ]; then
    # Debian's python3 keeps venv (ensurepip) in a package of its own.
    python3 -m venv "$venv" || {
        rm -rf "$venv"
        apt-get update -qq && apt-get install -y -qq python3-venv >/dev/null
        python3 -m venv "$venv"
    }
fi
# shellcheck disable=SC1091
source "$venv/bin/activate"
python -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.9.4,<2" numpy pandas pytest control scipy matplotlib
# The CLI the tests compare with (built already by `cargo test --release`).
cargo build --release --quiet
(cd python && maturin develop --release --quiet)
python -m pytest -q python/tests
