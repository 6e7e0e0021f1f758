#!/usr/bin/env bash
# Fuzzes dicycle serve from its own OpenAPI document with schemathesis (PyPI), in a venv
# under target/: at least 2,000 requests; fails on a 5xx that is not a documented
# failure body, on a response that breaks the document, and on an error that is not
# {"error": {"kind", "key", "message"}} (tools/serve_fuzz_checks.py).
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
venv="target/serve-fuzz-venv"
if [ ! -x "$venv/bin/st" ]; then
    python3 -m venv "$venv" || {
        apt-get update -qq && apt-get install -y -qq python3-venv && python3 -m venv "$venv"
    }
    "$venv/bin/pip" install --quiet --disable-pip-version-check schemathesis
fi
cargo build --release --features serve --bin dicycle
data="$target/serve-fuzz-data"
rm -rf "$data"
"$target/release/dicycle" serve --port 0 --data-dir "$data" --max-t-end 5 --max-variants 200 > "$target/serve-fuzz.url" 2>/dev/null &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
for _ in $(seq 100); do
    [ -s "$target/serve-fuzz.url" ] && break
    sleep 0.1
done
url="$(sed -n 's|^dicycle serve: \(http://.*\)/$|\1|p' "$target/serve-fuzz.url")"
count="target/serve-fuzz.count"
rm -f "$count"
rc=0
SERVE_FUZZ_COUNT="$count" PYTHONPATH=. SCHEMATHESIS_HOOKS=tools.serve_fuzz_checks \
    "$venv/bin/st" run "$url/api/openapi.json" --url "$url" \
    --checks not_a_server_error,status_code_conformance,content_type_conformance,error_body \
    --exclude-path /api/ride --exclude-path-regex 'events$' --workers 2 \
    --max-examples 300 --phases examples,coverage,fuzzing "$@" || rc=$?
n="$(wc -l < "$count")"
echo "serve-fuzz: $n requests; by status:"
sort "$count" | uniq -c
if [ "$n" -lt 2000 ]; then
    echo "serve-fuzz: fewer than 2,000 requests" >&2
    exit 1
fi
exit "$rc"
