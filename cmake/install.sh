#!/bin/sh
# Build the release library with cargo and install it into PREFIX, through the
# top-level CMakeLists.txt (so the shell and the CMake routes install the same
# files):
#
#   LIBDIR/libmeshseal.so.X.Y.Z            the shared library, stripped (soname libmeshseal.so.0.Y)
#   LIBDIR/libmeshseal.so.0.Y -> libmeshseal.so.X.Y.Z
#   LIBDIR/libmeshseal.so     -> libmeshseal.so.X.Y.Z   (for -lmeshseal)
#   LIBDIR/.debug/libmeshseal.so.X.Y.Z.debug  its debug info (found by gdb via .gnu_debuglink)
#   LIBDIR/libmeshseal.a                   the static library, debug info stripped
#   PREFIX/include/meshseal.h, PREFIX/include/meshseal_openmesh.hpp
#   LIBDIR/cmake/meshseal/meshsealConfig.cmake, meshsealConfigVersion.cmake
#   LIBDIR/pkgconfig/meshseal.pc          (relocatable: ${pcfiledir}-based)
#
# Usage: cmake/install.sh PREFIX             install
#        cmake/install.sh --uninstall PREFIX remove what the last install into PREFIX wrote
# Environment: DESTDIR (staging root, as in `make install DESTDIR=...`), LIBDIR
# (relative to PREFIX; default GNUInstallDirs' choice: lib, or lib/<multiarch>
# for PREFIX=/usr on Debian), CARGO (the cargo to run), CARGO_TARGET_DIR,
# BUILD_DIR (the CMake build tree; default <cargo target dir>/cmake-install).
set -eu

mode=install
if [ "${1:-}" = --uninstall ]; then
    mode=uninstall
    shift
fi
if [ $# -ne 1 ] || [ -z "$1" ]; then
    echo "usage: $0 [--uninstall] PREFIX" >&2
    exit 2
fi
case $1 in
/*) prefix=$1 ;;
*) mkdir -p "$1" && prefix=$(cd "$1" && pwd) ;;
esac
repo=$(cd "$(dirname "$0")/.." && pwd)
target=${CARGO_TARGET_DIR:-$repo/target}
case $target in /*) ;; *) target=$repo/$target ;; esac
build=${BUILD_DIR:-$target/cmake-install}

set -- -DCMAKE_INSTALL_PREFIX="$prefix" -DMESHSEAL_CARGO_TARGET_DIR="$target"
if [ -n "${CARGO:-}" ]; then
    set -- "$@" -DMESHSEAL_CARGO="$(command -v "$CARGO")"
fi
if [ -n "${LIBDIR:-}" ]; then
    set -- "$@" -DCMAKE_INSTALL_LIBDIR="$LIBDIR"
fi
cmake -S "$repo" -B "$build" "$@" >/dev/null
if [ $mode = uninstall ]; then
    cmake --build "$build" --target uninstall
    echo "uninstalled meshseal from ${DESTDIR:-}$prefix"
else
    cmake --build "$build"
    cmake --install "$build"
    echo "installed meshseal into ${DESTDIR:-}$prefix"
fi
