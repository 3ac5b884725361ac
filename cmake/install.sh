#!/bin/sh
# Build the release library with cargo and install it into PREFIX:
#
#   PREFIX/lib/libmeshseal.so.X.Y.Z        the shared library (soname libmeshseal.so.0)
#   PREFIX/lib/libmeshseal.so.0 -> libmeshseal.so.X.Y.Z
#   PREFIX/lib/libmeshseal.so   -> libmeshseal.so.0   (for -lmeshseal)
#   PREFIX/lib/libmeshseal.a
#   PREFIX/include/meshseal.h, PREFIX/include/meshseal_openmesh.hpp
#   PREFIX/lib/cmake/meshseal/meshsealConfig.cmake, meshsealConfigVersion.cmake
#   PREFIX/lib/pkgconfig/meshseal.pc
#
# Usage: cmake/install.sh PREFIX        (honours CARGO_TARGET_DIR and CARGO;
#                                        MESHSEAL_NO_BUILD=1 skips cargo build)
set -eu

if [ $# -ne 1 ] || [ -z "$1" ]; then
    echo "usage: $0 PREFIX" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
mkdir -p "$1"
prefix=$(cd "$1" && pwd)
cargo=${CARGO:-cargo}
target=${CARGO_TARGET_DIR:-$repo/target}
case $target in /*) ;; *) target=$repo/$target ;; esac
out=$target/release

if [ "${MESHSEAL_NO_BUILD:-0}" != 1 ]; then
    (cd "$repo" && "$cargo" build --release --lib --manifest-path "$repo/Cargo.toml")
fi
for f in "$out/libmeshseal.so" "$out/libmeshseal.a" "$repo/include/meshseal.h"; do
    [ -f "$f" ] || { echo "install.sh: $f is missing" >&2; exit 1; }
done

# The version, from the generated header (which carries Cargo.toml's).
version=$(sed -n 's/^#define MESHSEAL_VERSION_STRING "\(.*\)"$/\1/p' "$repo/include/meshseal.h")
[ -n "$version" ] || { echo "install.sh: no MESHSEAL_VERSION_STRING in meshseal.h" >&2; exit 1; }

lib=$prefix/lib
install -d "$lib" "$prefix/include" "$lib/cmake/meshseal" "$lib/pkgconfig"
install -m 755 "$out/libmeshseal.so" "$lib/libmeshseal.so.$version"
ln -sf "libmeshseal.so.$version" "$lib/libmeshseal.so.0"
ln -sf libmeshseal.so.0 "$lib/libmeshseal.so"
install -m 644 "$out/libmeshseal.a" "$lib/libmeshseal.a"
install -m 644 "$repo/include/meshseal.h" "$repo/include/meshseal_openmesh.hpp" "$prefix/include/"
install -m 644 "$here/meshsealConfig.cmake" "$lib/cmake/meshseal/meshsealConfig.cmake"
sed "s|@MESHSEAL_VERSION@|$version|g" "$here/meshsealConfigVersion.cmake.in" >"$lib/cmake/meshseal/meshsealConfigVersion.cmake"
sed -e "s|@PREFIX@|$prefix|g" -e "s|@MESHSEAL_VERSION@|$version|g" "$here/meshseal.pc.in" >"$lib/pkgconfig/meshseal.pc"
chmod 644 "$lib/cmake/meshseal/meshsealConfigVersion.cmake" "$lib/pkgconfig/meshseal.pc"
echo "installed meshseal $version into $prefix"
