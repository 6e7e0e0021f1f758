#!/usr/bin/env bash
# Time the Table 5 iteration-1 sweep (273 variants, eq. A-B, rtol 1e-6, atol 1e-9, DP5,
# handlebar rule) in dicycle and in its peers, in one run, on 1 and 2 threads, and print
# the ratios. Peers: a numba Dormand-Prince (bench/peers/numba_sweep.py, the same
# algorithm, tolerances, events and stop rule) and scipy's solve_ivp RK45 (serial).
# Usage: bench/compare.sh
#   PYTHON=...            python interpreter for the venv (default python3)
#   PEERS_VENV=...        the peers' venv, made with numba, numpy and scipy from PyPI if
#                         missing (default target/peers-venv)
#   THREADS="1 2"         the thread counts to compare
#   SKIP_SCIPY=1          leave out the (slow) scipy peer
#   DICYCLE_TIMING_CMD=.. replaces the cargo command (for testing the parser); it runs
#                         with RAYON_NUM_THREADS set
# cargo honours CARGO_TARGET_DIR as usual.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
PEERS_VENV="${PEERS_VENV:-target/peers-venv}"
THREADS="${THREADS:-1 2}"

if ! "$PEERS_VENV/bin/python" -c 'import numba, numpy, scipy' 2>/dev/null; then
    echo "making $PEERS_VENV with numba, numpy and scipy from PyPI ..." >&2
    "$PYTHON" -m venv "$PEERS_VENV"
    "$PEERS_VENV/bin/python" -m pip install --quiet numba numpy scipy
fi
PY="$PEERS_VENV/bin/python"

if [[ -z "${DICYCLE_TIMING_CMD:-}" ]]; then
    cargo build --quiet --release --features timing --example sweep_timing
    DICYCLE_TIMING_CMD="${CARGO_TARGET_DIR:-target}/release/examples/sweep_timing"
fi
# numba compiles into its cache on the first run; this warms it outside the timed runs.
"$PY" bench/peers/numba_sweep.py --reps 1 >/dev/null

echo "== load before: $(uptime)"
num() { sed -nE "s/^$1 ([0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?) ms \(median of [0-9]+\)$/\1/p" | head -n 1; }
for n in $THREADS; do
    echo "== $n thread(s)"
    d_out="$(RAYON_NUM_THREADS=$n bash -c "$DICYCLE_TIMING_CMD")"
    printf '%s\n' "$d_out"
    d_ms="$(printf '%s\n' "$d_out" | num 'dicycle [0-9]+ variants:')"
    [[ "$n" == 1 ]] && d1_ms="$d_ms"
    n_out="$("$PY" bench/peers/numba_sweep.py --threads "$n")"
    printf '%s\n' "$n_out"
    n_ms="$(printf '%s\n' "$n_out" | num 'numba DP5 [0-9]+ variants, [0-9]+ threads?:')"
    if [[ -z "$d_ms" || -z "$n_ms" ]]; then
        echo "compare.sh: a timing line is missing ('dicycle N variants: X ms (median of N)' or the numba peer's)" >&2
        exit 1
    fi
    awk -v s="$n_ms" -v d="$d_ms" -v n="$n" 'BEGIN {
        if (d <= 0) { print "compare.sh: dicycle time is not positive" > "/dev/stderr"; exit 1 }
        printf "ratio (numba / dicycle), %d thread(s): %.2f x\n", n, s / d }'
done
if [[ -z "${SKIP_SCIPY:-}" ]]; then
    echo "== scipy peer (bench/peers/scipy_sweep.py, serial)"
    s_out="$("$PY" bench/peers/scipy_sweep.py)"
    printf '%s\n' "$s_out"
    s_ms="$(printf '%s\n' "$s_out" | num 'scipy RK45 [0-9]+ variants:')"
    if [[ -n "${d1_ms:-}" && -n "$s_ms" ]]; then
        awk -v s="$s_ms" -v d="$d1_ms" 'BEGIN { printf "ratio (scipy / dicycle), 1 thread: %.0f x\n", s / d }'
    fi
fi
echo "== load after: $(uptime)"
