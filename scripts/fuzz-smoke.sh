#!/usr/bin/env bash
# Run every cargo-fuzz (libFuzzer) target of fuzz/ for a while each, with
# AddressSanitizer and LeakSanitizer, on the machine's stable toolchain.
#
#   scripts/fuzz-smoke.sh                 # each target 20 s (CI)
#   FUZZ_SECONDS=600 scripts/fuzz-smoke.sh  # a longer session
#   scripts/fuzz-smoke.sh seal_verify     # only the named targets
#   FUZZ_JOBS=1 scripts/fuzz-smoke.sh     # one target at a time (default: one per core)
#
# cargo-fuzz passes nightly-only flags (-Zsanitizer=address, sancov passes);
# RUSTC_BOOTSTRAP=1 lets the stable compiler accept them, so no nightly
# toolchain is needed. cargo-fuzz is installed from crates.io if missing.
#
# The run is seeded (FUZZ_SEED, default 1): with the same corpus, a CI run
# repeats the same mutations in the same order, so its verdict is the code's,
# not the draw's; a longer session draws its own (FUZZ_SEED=0: libFuzzer
# seeds from the clock).
#
# Exit status: 0 when no target found a crash, a leak or a timeout; 1 otherwise.
# Crashing inputs are kept in fuzz/artifacts/<target>/ (reproduce one with
# `RUSTC_BOOTSTRAP=1 cargo fuzz run -a <target> fuzz/artifacts/<target>/<file>`).
set -euo pipefail

cd "$(dirname "$0")/.."
export RUSTC_BOOTSTRAP=1
seconds="${FUZZ_SECONDS:-20}"
seed="${FUZZ_SEED:-1}"
# Per-input time limit: an input slower than this is reported as a hang.
per_input="${FUZZ_TIMEOUT:-10}"

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "fuzz-smoke: installing cargo-fuzz from crates.io"
    cargo install cargo-fuzz --locked
fi

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(cd fuzz && cargo fuzz list)
fi

# Seed corpora from the generated shapes and the small shared test meshes.
if [ ! -d fuzz/corpus/mesh_buffers ] || [ -z "$(ls -A fuzz/corpus/mesh_buffers 2>/dev/null)" ]; then
    (cd fuzz && cargo run --quiet --release --example seed_corpus)
fi

# One build for all targets (debug assertions on: integer overflow panics
# instead of wrapping, so it is found too).
(cd fuzz && cargo fuzz build -a)

# The targets run FUZZ_JOBS at a time (default: the machine's cores), each
# into its own log, printed whole when it ends, so the logs do not interleave.
jobs="${FUZZ_JOBS:-$(nproc)}"
logs=fuzz/artifacts/smoke-logs
rm -rf "$logs"
mkdir -p "$logs"
run_target() {
    local t=$1
    mkdir -p "fuzz/corpus/$t"
    if (cd fuzz && cargo fuzz run -a "$t" -- \
        -max_total_time="$seconds" -timeout="$per_input" -seed="$seed" \
        -rss_limit_mb=4096 -detect_leaks=1 -print_final_stats=1) >"$logs/$t.log" 2>&1; then
        echo ok >"$logs/$t.status"
    else
        echo failed >"$logs/$t.status"
    fi
}
report_target() {
    local t=$1
    echo "=== fuzz-smoke: $t for ${seconds}s ==="
    # The run's summary (stats and any crash report), not every new-coverage line.
    grep -v -E '^#[0-9]+[[:space:]]+(NEW|REDUCE|pulse|INITED)' "$logs/$t.log" || true
    if [ "$(cat "$logs/$t.status")" = ok ]; then
        echo "=== fuzz-smoke: $t: no crash ==="
    else
        echo "=== fuzz-smoke: $t: FAILED (see fuzz/artifacts/$t/ and $logs/$t.log) ===" >&2
        failed+=("$t")
    fi
}

failed=()
pending=("${targets[@]}")
while [ ${#pending[@]} -gt 0 ]; do
    batch=("${pending[@]:0:$jobs}")
    pending=("${pending[@]:$jobs}")
    for t in "${batch[@]}"; do run_target "$t" & done
    wait
    for t in "${batch[@]}"; do report_target "$t"; done
done

if [ ${#failed[@]} -ne 0 ]; then
    echo "fuzz-smoke: ${#failed[@]} failed: ${failed[*]}" >&2
    echo "0 passed, ${#failed[@]} failed"
    exit 1
fi
echo "fuzz-smoke: all ${#targets[@]} targets ran ${seconds}s without a crash"
echo "${#targets[@]} passed, 0 failed"
