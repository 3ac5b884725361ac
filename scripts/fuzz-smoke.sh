#!/usr/bin/env bash
# Run every cargo-fuzz (libFuzzer) target of fuzz/ for a while each, with
# AddressSanitizer and LeakSanitizer, on the machine's stable toolchain.
#
#   scripts/fuzz-smoke.sh                 # each target 10 s (CI)
#   FUZZ_SECONDS=600 scripts/fuzz-smoke.sh  # a longer session
#   scripts/fuzz-smoke.sh seal_verify     # only the named targets
#   FUZZ_JOBS=1 scripts/fuzz-smoke.sh     # one target at a time (default: one per core)
#
# The targets are built and run the way `cargo fuzz build -a` and `cargo fuzz
# run -a` would (the same RUSTFLAGS, target triple and ASAN_OPTIONS), but by
# cargo itself, so that a fresh machine needs no `cargo install cargo-fuzz`
# (about 1.5 minutes of CI). The sanitizer and sancov flags are nightly-only;
# RUSTC_BOOTSTRAP=1 lets the stable compiler accept them.
#
# The run is seeded (FUZZ_SEED, default 1): with the same corpus, a CI run
# repeats the same mutations in the same order, so its verdict is the code's,
# not the draw's; a longer session draws its own (FUZZ_SEED=0: libFuzzer
# seeds from the clock).
#
# Exit status: 0 when no target found a crash, a leak or a timeout; 1 otherwise.
# Crashing inputs are kept in fuzz/artifacts/<target>/; reproduce one with
# `fuzz/target/<host triple>/release/<target> fuzz/artifacts/<target>/<file>`
# after this script has built it (or with `cargo fuzz run -a <target> <file>`).
set -euo pipefail

cd "$(dirname "$0")/.."
export RUSTC_BOOTSTRAP=1
seconds="${FUZZ_SECONDS:-10}"
seed="${FUZZ_SEED:-1}"
# Per-input time limit: an input slower than this is reported as a hang.
per_input="${FUZZ_TIMEOUT:-10}"

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(sed -n 's/^name = "\(.*\)"$/\1/p' fuzz/Cargo.toml | grep -v '^meshseal-fuzz$')
fi

# cargo-fuzz's flags for `build -a` (release, AddressSanitizer, debug
# assertions on: integer overflow panics instead of wrapping, so it is found
# too). --target keeps them off the build scripts.
triple=$(rustc -vV | sed -n 's/^host: //p')
flags="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4"
flags+=" -Cllvm-args=-sanitizer-coverage-inline-8bit-counters"
flags+=" -Cllvm-args=-sanitizer-coverage-pc-table"
flags+=" -Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing"
flags+=" -Cllvm-args=-simplifycfg-branch-fold-threshold=0 -Zsanitizer=address"
flags+=" -Cllvm-args=-sanitizer-coverage-stack-depth -Cdebug-assertions"
flags+=" -Ccodegen-units=${FUZZ_CODEGEN_UNITS:-1}"
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_odr_violation=0"

# One build for all targets and the seed-corpus writer (so the library is
# compiled once, instrumented).
RUSTFLAGS="$flags ${RUSTFLAGS:-}" cargo build --quiet --manifest-path fuzz/Cargo.toml \
    --target "$triple" --release --config 'profile.release.debug="line-tables-only"' \
    --bins --example seed_corpus
bin=$(realpath "${CARGO_TARGET_DIR:-fuzz/target}/$triple/release")

# Seed corpora from the generated shapes and the small shared test meshes.
if [ ! -d fuzz/corpus/mesh_buffers ] || [ -z "$(ls -A fuzz/corpus/mesh_buffers 2>/dev/null)" ]; then
    (cd fuzz && "$bin/examples/seed_corpus")
fi

# The targets run FUZZ_JOBS at a time (default: the machine's cores), each
# into its own log, printed whole when it ends, so the logs do not interleave.
jobs="${FUZZ_JOBS:-$(nproc)}"
logs=fuzz/artifacts/smoke-logs
rm -rf "$logs"
mkdir -p "$logs"
run_target() {
    local t=$1
    mkdir -p "fuzz/corpus/$t" "fuzz/artifacts/$t"
    if (cd fuzz && "$bin/$t" -artifact_prefix="artifacts/$t/" \
        -max_total_time="$seconds" -timeout="$per_input" -seed="$seed" \
        -rss_limit_mb=4096 -detect_leaks=1 -print_final_stats=1 "corpus/$t") >"$logs/$t.log" 2>&1; then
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
