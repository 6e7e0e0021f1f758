#!/usr/bin/env bash
# The load test of dicycle serve (docs/serve.md, "Load"): 50 clients simulating for 30 s
# on loopback, p99 latency beside the in-process solve time. Not a timed test: it prints
# figures, and fails only on an error answer.
set -euo pipefail
cd "$(dirname "$0")/.."
clients="${1:-50}"
secs="${2:-30}"
target="${CARGO_TARGET_DIR:-target}"
cargo build --release --features serve --example serve_load --bin dicycle
data="$target/serve-load-data"
rm -rf "$data"
"$target/release/dicycle" serve --port 0 --data-dir "$data" > "$target/serve-load.url" 2>/dev/null &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
for _ in $(seq 100); do
    [ -s "$target/serve-load.url" ] && break
    sleep 0.1
done
addr="$(sed -n 's|^dicycle serve: http://\(.*\)/$|\1|p' "$target/serve-load.url")"
"$target/release/examples/serve_load" "$addr" "$clients" "$secs"
