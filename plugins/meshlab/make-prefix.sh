#!/bin/sh
# Build the meshseal filter plugin against the installed MeshLab and lay out a
# private prefix whose PREFIX/bin/meshlabserver and PREFIX/bin/meshlab load it,
# without writing into /usr:
#
#   plugins/meshlab/make-prefix.sh PREFIX
#
#   PREFIX/bin/meshlab, PREFIX/bin/meshlabserver      copies of /usr/bin's (MeshLab looks
#                                                      for plugins next to the real executable,
#                                                      so a symlink would load only /usr's)
#   PREFIX/lib/<multiarch>/meshlab/libmeshlab-common.so  -> the installed one
#   PREFIX/lib/<multiarch>/meshlab/plugins/             symlinks to every installed plugin,
#                                                      plus libfilter_meshseal.so
#
# As root it installs the Debian packages it needs when they are missing (apt).
# The MeshLab source of the installed version (for its headers and vcglib) is
# fetched once with `apt-get source` from a private deb-src list (the system's apt
# configuration is not touched) into $MESHSEAL_CACHE (default ~/.cache/meshseal);
# $MESHSEAL_DEBIAN_MIRROR (default http://deb.debian.org/debian) and
# $MESHSEAL_DEBIAN_SUITE (default: this system's codename) choose where from. apt checks
# the downloaded files against the signed Sources index.
# libmeshseal.a comes from `cargo build --release --lib` in $CARGO_TARGET_DIR
# (default <repo>/target). Only the plugin is compiled (incrementally, in
# PREFIX/build). Prints the MeshLab source directory as its last line:
#   MESHLAB_SOURCE=/path   (vcglib is its vcglib/ directory)
set -eu

[ $# -eq 1 ] || { echo "usage: $0 PREFIX" >&2; exit 2; }
repo=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$1"
prefix=$(cd "$1" && pwd)
target=${CARGO_TARGET_DIR:-$repo/target}
case $target in /*) ;; *) target=$repo/$target ;; esac
export CARGO_TARGET_DIR="$target"
cache=${MESHSEAL_CACHE:-${HOME:-/root}/.cache/meshseal}
jobs=${JOBS:-2}

say() { printf '  make-prefix: %s\n' "$*"; }

# ---- Debian packages
packages="meshlab qtbase5-dev libqt5opengl5-dev libglew-dev libeigen3-dev cmake g++ dpkg-dev xvfb xauth"
missing=
for p in $packages; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
    if [ "$(id -u)" != 0 ]; then
        echo "missing Debian packages:$missing; run as root, or: sudo apt-get install$missing" >&2
        exit 2
    fi
    say "installing$missing"
    apt-get update -qq
    # shellcheck disable=SC2086
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=600 $missing >/dev/null
fi

# ---- the installed MeshLab
version=$(dpkg-query -W -f='${Version}' meshlab)
common=$(dpkg -L meshlab | grep '/libmeshlab-common\.so$' | head -n 1)
[ -n "$common" ] && [ -f "$common" ] || { echo "libmeshlab-common.so not found in the meshlab package" >&2; exit 1; }
libdir=$(dirname "$common")                 # /usr/lib/<multiarch>/meshlab
sysplugins=$libdir/plugins
rel=${libdir#/usr/}                         # lib/<multiarch>/meshlab
say "MeshLab $version, $common"

# ---- its source, once
src_root=$cache/meshlab-$version
src=$src_root/src
if [ ! -f "$src/.meshseal-complete" ]; then
    say "fetching the MeshLab $version source into $src_root"
    rm -rf "$src_root"
    mkdir -p "$src_root/apt/sources.list.d" "$src_root/apt/lists/partial"
    # shellcheck disable=SC1091
    suite=${MESHSEAL_DEBIAN_SUITE:-$(. /etc/os-release && echo "${VERSION_CODENAME:-bookworm}")}
    cat >"$src_root/apt/sources.list.d/meshseal-deb-src.sources" <<EOF
Types: deb-src
URIs: ${MESHSEAL_DEBIAN_MIRROR:-http://deb.debian.org/debian}
Suites: $suite
Components: main
EOF
    aptopt="-o Dir::Etc::SourceList=/dev/null -o Dir::Etc::SourceParts=$src_root/apt/sources.list.d
            -o Dir::State::Lists=$src_root/apt/lists -o Dir::Cache::pkgcache= -o Dir::Cache::srcpkgcache=
            -o APT::Sandbox::User=root"
    # shellcheck disable=SC2086
    apt-get $aptopt update -qq
    # shellcheck disable=SC2086
    (cd "$src_root" && apt-get $aptopt source --download-only -qq "meshlab=$version" >/dev/null)
    dsc=$(ls "$src_root"/meshlab_*.dsc)
    (cd "$src_root" && dpkg-source --no-check -x "$dsc" src >/dev/null)
    rm -rf "$src_root/apt"
    [ -f "$src/src/common/interfaces.h" ] && [ -f "$src/vcglib/vcg/complex/complex.h" ] ||
        { echo "the MeshLab source in $src lacks src/common or vcglib" >&2; exit 1; }
    touch "$src/.meshseal-complete"
fi

# ---- libmeshseal.a
say "cargo build --release --lib"
(cd "$repo" && cargo build --release --lib -q)

# ---- the plugin (incremental)
build=$prefix/build
cmake -S "$repo/plugins/meshlab" -B "$build" -DMESHLAB_SOURCE="$src" -DMESHLAB_COMMON="$common" \
    -DMESHSEAL_LIBRARY="$target/release/libmeshseal.a" >"$prefix/cmake-configure.log" 2>&1 ||
    { cat "$prefix/cmake-configure.log"; exit 1; }
cmake --build "$build" -j "$jobs" >"$prefix/cmake-build.log" 2>&1 || { cat "$prefix/cmake-build.log"; exit 1; }
say "built $build/libfilter_meshseal.so"

# ---- the prefix
mkdir -p "$prefix/bin" "$prefix/$rel/plugins"
for exe in meshlab meshlabserver; do
    if ! cmp -s "/usr/bin/$exe" "$prefix/bin/$exe"; then
        rm -f "$prefix/bin/$exe"
        cp -p "/usr/bin/$exe" "$prefix/bin/$exe"
    fi
done
ln -sfn "$common" "$prefix/$rel/libmeshlab-common.so"
find "$prefix/$rel/plugins" -maxdepth 1 -type l -exec rm -f {} +
for p in "$sysplugins"/*.so; do
    ln -s "$p" "$prefix/$rel/plugins/$(basename "$p")"
done
cp -p "$build/libfilter_meshseal.so" "$prefix/$rel/plugins/libfilter_meshseal.so.tmp"
mv -f "$prefix/$rel/plugins/libfilter_meshseal.so.tmp" "$prefix/$rel/plugins/libfilter_meshseal.so"
say "prefix ready: $prefix/bin/meshlabserver, $prefix/bin/meshlab ($prefix/$rel/plugins)"
echo "MESHLAB_SOURCE=$src"
