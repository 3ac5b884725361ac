#!/bin/sh
# The C ABI checks, end to end. Needs cmake, g++, libopenmesh-dev, valgrind and
# pkg-config (apt). Honours CARGO_TARGET_DIR (default: <repo>/target),
# MESHSEAL_MESHES (default: <repo>/../shared/meshes) and BUILD_DIR (default:
# <cargo target dir>/ctest). Steps:
#   1. cargo build --release (libmeshseal.so with soname libmeshseal.so.0, libmeshseal.a)
#   2. C and C++ (OpenMesh) ctest suites, plain
#   3. the same with AddressSanitizer + UndefinedBehaviorSanitizer
#   4. the C test under valgrind memcheck (zero errors)
#   5. install into a fresh prefix; build and run the consumer with
#      find_package(meshseal CONFIG) and with pkg-config
# Exits non-zero on the first failure.
set -eu

repo=$(cd "$(dirname "$0")/.." && pwd)
target=${CARGO_TARGET_DIR:-$repo/target}
case $target in /*) ;; *) target=$repo/$target ;; esac
export CARGO_TARGET_DIR="$target"
build=${BUILD_DIR:-$target/ctest}
jobs=${JOBS:-2}
meshes=${MESHSEAL_MESHES:-$repo/../shared/meshes}

step() { printf '\n==== %s\n' "$*"; }
# Run ctest and keep only its summary lines (failures are printed in full).
run_ctest() {
    dir=$1
    shift
    log=$dir/ctest.log
    if ctest --test-dir "$dir" --output-on-failure -j "$jobs" "$@" >"$log" 2>&1; then
        grep -E 'tests passed|tests failed|Passed|Failed|Skipped|\*\*\*|Total Test time' "$log" || true
    else
        cat "$log"
        echo "ctest failed in $dir" >&2
        exit 1
    fi
}

step "1. cargo build --release"
(cd "$repo" && cargo build --release --lib && cargo build --release -p meshseal-cli --bin meshseal)
readelf -d "$target/release/libmeshseal.so" | grep -q 'SONAME.*\[libmeshseal\.so\.0\]' ||
    { echo "libmeshseal.so lacks the soname libmeshseal.so.0" >&2; exit 1; }
echo "soname: libmeshseal.so.0"

step "2. C and C++ suites (plain)"
cmake -S "$repo/c_tests" -B "$build/plain" -DMESHSEAL_MESHES="$meshes" -DMESHSEAL_CARGO_TARGET_DIR="$target" >/dev/null
cmake --build "$build/plain" -j "$jobs" >/dev/null
run_ctest "$build/plain" -LE valgrind

step "3. C and C++ suites with ASan + UBSan"
cmake -S "$repo/c_tests" -B "$build/sanitize" -DMESHSEAL_SANITIZE=ON -DMESHSEAL_MESHES="$meshes" \
    -DMESHSEAL_CARGO_TARGET_DIR="$target" >/dev/null
cmake --build "$build/sanitize" -j "$jobs" >/dev/null
run_ctest "$build/sanitize"

step "4. C test under valgrind memcheck"
run_ctest "$build/plain" -L valgrind

step "5. install + consumers"
prefix=$build/prefix
rm -rf "$prefix" "$build/consumer"
MESHSEAL_NO_BUILD=1 "$repo/cmake/install.sh" "$prefix"
cmake -S "$repo/c_tests/consumer" -B "$build/consumer" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$build/consumer" >/dev/null
"$build/consumer/consumer"
"$build/consumer/consumer_static"
echo "find_package(meshseal CONFIG): shared and static consumers passed"
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --exact-version="$(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --modversion meshseal)" meshseal
# shellcheck disable=SC2046
cc -std=c11 -Wall -Werror -o "$build/consumer/consumer_pkgconfig" "$repo/c_tests/consumer/main.c" \
    $(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs meshseal) \
    -Wl,-rpath,"$prefix/lib" -lm
"$build/consumer/consumer_pkgconfig"
# shellcheck disable=SC2046
cc -std=c11 -Wall -Werror -o "$build/consumer/consumer_pkgconfig_static" "$repo/c_tests/consumer/main.c" \
    "$prefix/lib/libmeshseal.a" $(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --static --libs-only-l meshseal | sed 's/-lmeshseal//') -lm
"$build/consumer/consumer_pkgconfig_static"
echo "pkg-config: shared and static consumers passed"

printf '\nAll C ABI checks passed.\n'
