#!/usr/bin/env bash
# Coverage-guided fuzzing with AFL++ (cargo-afl, on the stable toolchain): each target
# for SECONDS, seeded from the bundled files and every kept regression input. A crash
# or a hang fails the script and is copied to fuzz/target/found/<target>/: keep it in
# fuzz/regressions/<target>/ once fixed (docs/fuzzing.md).
# Usage: fuzz/run.sh [SECONDS] [TARGET...]   (targets: scenario set study components)
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scenario set study components)

if ! command -v cargo-afl >/dev/null 2>&1; then
    # Builds AFL++ from the crate's bundled source (a C compiler and make are enough).
    cargo install cargo-afl --locked --version 0.18.2
fi
cargo afl build --release --locked

seeds() {
    case $1 in
        scenario) echo ../scenarios ;;
        set) echo corpus/set ;;
        study) echo ../studies ;;
        components) echo ../models ;;
        *) echo "unknown target $1" >&2; exit 2 ;;
    esac
}

status=0
for t in "${targets[@]}"; do
    in=target/afl-in/$t
    out=target/afl/$t
    rm -rf "$in" "$out"
    mkdir -p "$in" "$out" "target/found/$t"
    cp "$(seeds "$t")"/* "$in"/
    for d in corpus/$t regressions/$t; do
        if [ -d "$d" ] && [ -n "$(ls -A "$d")" ]; then cp "$d"/* "$in"/; fi
    done
    # -t: a run is capped in the harness (5 s simulated, 50,000 steps), so 20 s is a hang.
    # Memory: the harness checks resident memory (MAX_RSS); AFL's -m limits address
    # space, which rayon's thread stacks exceed, and every case then times out.
    AFL_NO_UI=1 AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 \
        cargo afl fuzz -V "$secs" -t 20000 -x toml.dict -i "$in" -o "$out" \
        "target/release/$t" >"$out.log" 2>&1 || { tail -20 "$out.log"; status=1; }
    found=$(find "$out/default/crashes" "$out/default/hangs" -name 'id:*' 2>/dev/null || true)
    execs=$(sed -n 's/^execs_done *: //p' "$out/default/fuzzer_stats" 2>/dev/null || echo 0)
    paths=$(sed -n 's/^corpus_count *: //p' "$out/default/fuzzer_stats" 2>/dev/null || echo 0)
    echo "fuzz/run.sh $t: $execs executions in $secs s, corpus $paths"
    if [ -n "$found" ]; then
        status=1
        for f in $found; do
            cp "$f" "target/found/$t/"
            echo "  FOUND ($t): $f"
            head -c 600 "$f" | sed 's/^/    /'
            echo
        done
    fi
done
exit $status
