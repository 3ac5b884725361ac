#!/bin/sh
# The C ABI checks, end to end. Needs cmake, g++, libopenmesh-dev, valgrind and
# pkg-config (apt). Honours CARGO_TARGET_DIR (default: <repo>/target),
# MESHSEAL_MESHES (default: <repo>/../shared/meshes), BUILD_DIR (default:
# <cargo target dir>/ctest) and JOBS (default 2). Steps:
#   1. cargo build --release (libmeshseal.so with soname libmeshseal.so.<ABI>, the CLI)
#   2. C and C++ (OpenMesh) ctest suites, plain (against a library built with the
#      cargo feature test-panic, in <target>/test-panic)
#   3. the same with AddressSanitizer + UndefinedBehaviorSanitizer
#   4. the C tests under valgrind memcheck (zero errors)
#   5. install with DESTDIR staging into /usr with a multiarch libdir; check the
#      installed files (soname, stripped size under 2 MB, split debug info, no test
#      symbols); build and run consumers with find_package(meshseal CONFIG), with
#      pkg-config (shared and static) and a LANGUAGES NONE configure with version
#      ranges; then uninstall and check that nothing is left
#   6. consumers with add_subdirectory() of the repository and with FetchContent
# Exits non-zero on the first failure.
set -eu

repo=$(cd "$(dirname "$0")/.." && pwd)
target=${CARGO_TARGET_DIR:-$repo/target}
case $target in /*) ;; *) target=$repo/$target ;; esac
export CARGO_TARGET_DIR="$target"
build=${BUILD_DIR:-$target/ctest}
jobs=${JOBS:-2}
meshes=${MESHSEAL_MESHES:-$repo/../shared/meshes}
start=$(date +%s)

step() { printf '\n==== %s (at %s s)\n' "$*" $(($(date +%s) - start)); }
fail() {
    echo "ctest.sh: $*" >&2
    exit 1
}
# Run ctest and keep only its summary lines (failures are printed in full).
run_ctest() {
    dir=$1
    shift
    log=$dir/ctest.log
    if ctest --test-dir "$dir" --output-on-failure -j "$jobs" "$@" >"$log" 2>&1; then
        grep -E 'tests passed|tests failed|Passed|Failed|Skipped|\*\*\*|Total Test time' "$log" || true
    else
        cat "$log"
        fail "ctest failed in $dir"
    fi
}
# Configure and build a CMake project quietly (its log is printed on failure).
cmake_build() {
    src=$1
    dir=$2
    shift 2
    mkdir -p "$dir"
    if ! { cmake -S "$src" -B "$dir" "$@" && cmake --build "$dir" -j "$jobs"; } >"$dir.log" 2>&1; then
        cat "$dir.log"
        fail "building $src failed"
    fi
}

abi=$(sed -n 's/^#define MESHSEAL_ABI_VERSION "\(.*\)"$/\1/p' "$repo/include/meshseal.h")
version=$(sed -n 's/^#define MESHSEAL_VERSION_STRING "\(.*\)"$/\1/p' "$repo/include/meshseal.h")
[ -n "$abi" ] && [ -n "$version" ] || fail "no MESHSEAL_ABI_VERSION / MESHSEAL_VERSION_STRING in meshseal.h"
soname=libmeshseal.so.$abi

step "1. cargo build --release"
(cd "$repo" && cargo build --release --lib && cargo build --release -p meshseal-cli --bin meshseal)
readelf -d "$target/release/libmeshseal.so" | grep -q "SONAME.*\[$soname\]" ||
    fail "libmeshseal.so lacks the soname $soname"
echo "soname: $soname"

step "2. C and C++ suites (plain)"
cmake_build "$repo/c_tests" "$build/plain" -DMESHSEAL_MESHES="$meshes" -DMESHSEAL_TEST_TARGET_DIR="$target"
run_ctest "$build/plain" -LE valgrind

step "3. C and C++ suites with ASan + UBSan"
cmake_build "$repo/c_tests" "$build/sanitize" -DMESHSEAL_SANITIZE=ON -DMESHSEAL_MESHES="$meshes" \
    -DMESHSEAL_TEST_TARGET_DIR="$target"
run_ctest "$build/sanitize"

step "4. C tests under valgrind memcheck"
run_ctest "$build/plain" -L valgrind

step "5. install (DESTDIR, multiarch libdir), consumers, uninstall"
stage=$build/stage
libdir=lib/x86_64-linux-gnu
lib=$stage/usr/$libdir
rm -rf "$stage" "$build/consumer" "$build/consumer_none"
DESTDIR=$stage LIBDIR=$libdir BUILD_DIR=$build/install "$repo/cmake/install.sh" /usr >"$build/install.log" 2>&1 ||
    { cat "$build/install.log"; fail "install failed"; }
for f in "$lib/libmeshseal.so.$version" "$lib/$soname" "$lib/libmeshseal.so" "$lib/libmeshseal.a" \
    "$lib/.debug/libmeshseal.so.$version.debug" "$stage/usr/include/meshseal.h" \
    "$stage/usr/include/meshseal_openmesh.hpp" "$lib/cmake/meshseal/meshsealConfig.cmake" \
    "$lib/cmake/meshseal/meshsealConfigVersion.cmake" "$lib/pkgconfig/meshseal.pc"; do
    [ -e "$f" ] || fail "not installed: $f"
done
[ "$(readlink "$lib/$soname")" = "libmeshseal.so.$version" ] || fail "$soname is not a link to libmeshseal.so.$version"
readelf -d "$lib/libmeshseal.so.$version" | grep -q "SONAME.*\[$soname\]" || fail "installed library lacks soname $soname"
so_bytes=$(wc -c <"$lib/libmeshseal.so.$version")
[ "$so_bytes" -lt 2000000 ] || fail "installed shared library is $so_bytes bytes (limit 2 MB)"
readelf -S "$lib/libmeshseal.so.$version" | grep -q '\.debug_info' && fail "installed shared library has debug info"
readelf -p .gnu_debuglink "$lib/libmeshseal.so.$version" 2>/dev/null | grep -q "libmeshseal.so.$version.debug" ||
    fail "installed shared library has no .gnu_debuglink to its .debug file"
nm -D --defined-only "$lib/libmeshseal.so.$version" | grep -q meshseal_test_panic &&
    fail "the installed library exports meshseal_test_panic"
grep -q 'prefix=${pcfiledir}' "$lib/pkgconfig/meshseal.pc" || fail "meshseal.pc is not relocatable"
echo "installed into DESTDIR $stage, prefix /usr, libdir $libdir: soname $soname," \
    "$so_bytes bytes stripped (debug info in .debug/), $(wc -c <"$lib/libmeshseal.a") bytes static"

cmake_build "$repo/c_tests/consumer" "$build/consumer" -DCMAKE_PREFIX_PATH="$stage/usr"
"$build/consumer/consumer"
"$build/consumer/consumer_static"
echo "find_package(meshseal CONFIG) from the DESTDIR tree: shared and static consumers passed"
mkdir -p "$build/consumer_none"
# Without a language CMake searches no <prefix>/lib*/cmake: name the package directory.
cmake -S "$repo/c_tests/consumer_none" -B "$build/consumer_none" -DCMAKE_PREFIX_PATH="$lib/cmake/meshseal" \
    -DMESHSEAL_EXPECT_VERSION="$version" >"$build/consumer_none.log" 2>&1 ||
    { cat "$build/consumer_none.log"; fail "the LANGUAGES NONE consumer failed"; }
grep -c 'as expected' "$build/consumer_none.log" | sed 's/^/LANGUAGES NONE consumer: version checks passed: /'

export PKG_CONFIG_PATH="$lib/pkgconfig"
pkg-config --exact-version="$version" meshseal || fail "pkg-config does not see meshseal $version"
case $(pkg-config --variable=libdir meshseal) in "$stage"/*) ;; *) fail "meshseal.pc does not relocate to the DESTDIR tree" ;; esac
# shellcheck disable=SC2046
cc -std=c99 -Wall -Werror -o "$build/consumer/consumer_pkgconfig" "$repo/c_tests/consumer/main.c" \
    $(pkg-config --cflags --libs meshseal) -Wl,-rpath,"$lib" -lm
"$build/consumer/consumer_pkgconfig"
# shellcheck disable=SC2046
cc -std=c99 -Wall -Werror -o "$build/consumer/consumer_pkgconfig_static" "$repo/c_tests/consumer/main.c" \
    "$lib/libmeshseal.a" $(pkg-config --cflags --static --libs-only-l meshseal | sed 's/-lmeshseal//') -lm
"$build/consumer/consumer_pkgconfig_static"
unset PKG_CONFIG_PATH
echo "pkg-config from the DESTDIR tree: shared and static consumers passed"

DESTDIR=$stage LIBDIR=$libdir BUILD_DIR=$build/install "$repo/cmake/install.sh" --uninstall /usr >"$build/uninstall.log" 2>&1 ||
    { cat "$build/uninstall.log"; fail "uninstall failed"; }
left=$(find "$stage" \( -type f -o -type l \) | wc -l)
[ "$left" -eq 0 ] || { find "$stage" \( -type f -o -type l \); fail "uninstall left $left files"; }
echo "uninstall: nothing left under $stage"

step "6. add_subdirectory() and FetchContent consumers"
cmake_build "$repo/c_tests/consumer_subdir" "$build/consumer_subdir" -DMESHSEAL_CARGO_TARGET_DIR="$target"
"$build/consumer_subdir/consumer"
"$build/consumer_subdir/consumer_static"
cmake_build "$repo/c_tests/consumer_fetch" "$build/consumer_fetch" -DMESHSEAL_CARGO_TARGET_DIR="$target"
"$build/consumer_fetch/consumer"
echo "add_subdirectory (shared, static) and FetchContent consumers passed"

printf '\nAll C ABI checks passed in %ss.\n' "$(($(date +%s) - start))"
