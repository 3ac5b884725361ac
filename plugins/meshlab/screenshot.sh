#!/bin/sh
# Take the README's screenshot: MeshLab 2020.09 (GUI, under Xvfb) showing a sealed
# bunny whose patch was moved, after "meshseal: Verify Mesh": tampered vertices red.
#
#   plugins/meshlab/screenshot.sh [OUT.png]      (default: docs/meshlab-tampered.png)
#
# Builds the prefix with make-prefix.sh (cached in <cargo target dir>/meshlab/prefix),
# runs the plugin's filters with meshlabserver (Generate Key, Seal Mesh, Verify Mesh),
# opens the verified mesh in PREFIX/bin/meshlab and grabs the X screen with xwd, all on
# one private Xvfb server.
# As root it installs x11-apps, netpbm and xdotool when missing. Uses
# $MESHSEAL_MESHES/wtt_bunny_16386.off (default <repo>/../shared/meshes), or the CLI
# demo's icosphere when it is absent.
set -eu

repo=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-$repo/docs/meshlab-tampered.png}
case $out in /*) ;; *) out=$(pwd)/$out ;; esac
target=${CARGO_TARGET_DIR:-$repo/target}
case $target in /*) ;; *) target=$repo/$target ;; esac
export CARGO_TARGET_DIR="$target"
meshes=${MESHSEAL_MESHES:-$repo/../shared/meshes}
base=$target/meshlab
prefix=$base/prefix
work=$base/screenshot

missing=
for p in x11-apps netpbm xdotool; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
    [ "$(id -u)" = 0 ] || { echo "missing Debian packages:$missing (run as root)" >&2; exit 2; }
    apt-get update -qq
    # shellcheck disable=SC2086
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=600 $missing >/dev/null
fi

mkdir -p "$base"
"$repo/plugins/meshlab/make-prefix.sh" "$prefix" >"$base/make-prefix.log" 2>&1 || { cat "$base/make-prefix.log"; exit 1; }
g++ -O2 -std=c++17 -o "$base/meshtool" "$repo/plugins/meshlab/tools/meshtool.cpp"
rm -rf "$work"
mkdir -p "$work"
cd "$work"

# One Xvfb (a free display, chosen by Xvfb itself) for meshlabserver and the GUI.
Xvfb -displayfd 3 -screen 0 1280x960x24 -nolisten tcp 3>display >xvfb.log 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true' EXIT
trap 'exit 130' INT TERM
for _ in $(seq 100); do
    [ -s display ] && break
    sleep 0.1
done
[ -s display ] || { cat xvfb.log; echo "Xvfb did not start" >&2; exit 1; }
DISPLAY=:$(cat display)
export DISPLAY
ml() {
    "$prefix/bin/meshlabserver" "$@" >>meshlabserver.log 2>&1 || { cat meshlabserver.log; exit 1; }
}
mlx() { # NAME KEY REPORT
    sed -e "s#value=\"meshseal.key.hex\"#value=\"$2\"#" -e "s#value=\"report.json\"#value=\"$3\"#" \
        "$repo/plugins/meshlab/scripts/$1.mlx" >"$1.mlx"
}

mesh=$meshes/wtt_bunny_16386.off
if [ ! -f "$mesh" ]; then
    echo "no $mesh: using the CLI demo's icosphere"
    (cd "$repo" && cargo build --release -q -p meshseal-cli --bin meshseal)
    "$target/release/meshseal" demo --out demo --level 5 >/dev/null
    mesh=$work/demo/original.ply
fi
mlx generate-key "$work/key.hex" ""
mlx seal "$work/key.hex" ""
mlx verify "$work/key.hex" "$work/report.json"
ml -s generate-key.mlx
ml -i "$mesh" -o "$work/sealed.off" -s seal.mlx
"$base/meshtool" move-patch sealed.off tampered.off front 4 0.003
ml -i "$work/tampered.off" -o "$work/tampered-verified.ply" -m vc vq -s verify.mlx
grep 'meshseal: .*TAMPERED' meshlabserver.log | grep '^LOG' | sed 's/^LOG: [0-9] //'

# The GUI: wait for its window, size it, let it render, grab the screen.
"$prefix/bin/meshlab" "$work/tampered-verified.ply" >gui.log 2>&1 &
gui=$!
w=
for _ in $(seq 60); do
    w=$(xdotool search --name '^MeshLab 20' 2>/dev/null | head -n 1 || true)
    [ -n "$w" ] && break
    sleep 0.5
done
[ -n "$w" ] || { kill $gui; cat gui.log; echo "no MeshLab window" >&2; exit 1; }
sleep 3   # a resize before MeshLab has laid out its window is lost
xdotool windowmove "$w" 0 0 windowsize "$w" 1280 960
sleep 4
xwd -root -silent | xwdtopnm 2>/dev/null | pnmtopng >"$out"
kill $gui
wait $gui 2>/dev/null || true
echo "wrote $out"
