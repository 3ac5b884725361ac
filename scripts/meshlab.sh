#!/bin/sh
# The MeshLab plugin and the vcglib adapter, end to end, in the real MeshLab 2020.09
# (Debian's meshlab package) run headless on an Xvfb server:
#   1. plugins/meshlab/make-prefix.sh builds the plugin and the private prefix
#      (cached in <cargo target dir>/meshlab/prefix; as root it installs its apt packages);
#      the plugin's JSON number formatter writes the CLI's digits for 200000 doubles
#   2. meshlabserver lists the three filters; Generate Key writes a 0600 key and refuses
#      to overwrite it
#   3. per mesh (wtt_bunny_16386 and wtt_cut_ico_645 from $MESHSEAL_MESHES, default
#      <repo>/../shared/meshes; without them the CLI demo's generated icosphere):
#      seal in MeshLab, save binary PLY and OFF, reload each, verify: authentic, all white
#      (and the CLI agrees on MeshLab's files); move a patch, verify: the red vertices of
#      MeshLab's output PLY are exactly the CLI's invalid_vertices for the same file and
#      key, and every field of the plugin's JSON report has the value of the CLI's
#      `verify --json` (byte for byte equal when the CLI writes no other field)
#   3b. deleted vertices: unreferenced vertices spread through the mesh are refused; after
#      MeshLab's Remove Unreferenced Vertices (which only flags them deleted) the seal skips
#      them: authentic in MeshLab and for the CLI, same counts and faces as the clean seal
#   4. errors: missing key file, a mesh that is not semi-regular, float64 in a float32
#      MeshLab: MeshLab's error, exit status 255 (exit(-1)), no crash
#   5. the vcglib adapter harness (c_tests, -DMESHSEAL_VCGLIB) plain and with ASan+UBSan
# Honours CARGO_TARGET_DIR (default <repo>/target), MESHSEAL_MESHES, MESHSEAL_CACHE, JOBS.
set -eu

repo=$(cd "$(dirname "$0")/.." && pwd)
target=${CARGO_TARGET_DIR:-$repo/target}
case $target in /*) ;; *) target=$repo/$target ;; esac
export CARGO_TARGET_DIR="$target"
meshes=${MESHSEAL_MESHES:-$repo/../shared/meshes}
jobs=${JOBS:-2}
base=$target/meshlab
prefix=$base/prefix
work=$base/run
t0=$(date +%s)

step() { printf '\n==== %s (at %s s)\n' "$*" $(($(date +%s) - t0)); }
die() { echo "meshlab.sh: FAIL: $*" >&2; exit 1; }

step "1. plugin and private prefix"
mkdir -p "$base"
"$repo/plugins/meshlab/make-prefix.sh" "$prefix" >"$base/make-prefix.log" 2>&1 || { cat "$base/make-prefix.log"; die "make-prefix.sh"; }
grep -v '^MESHLAB_SOURCE=' "$base/make-prefix.log"
src=$(sed -n 's/^MESHLAB_SOURCE=//p' "$base/make-prefix.log")
[ -d "$src/vcglib" ] || die "make-prefix.sh gave no MeshLab source"
(cd "$repo" && cargo build --release -q -p meshseal-cli --bin meshseal)
cli=$target/release/meshseal
tool=$base/meshtool
if [ ! -x "$tool" ] || [ "$repo/plugins/meshlab/tools/meshtool.cpp" -nt "$tool" ] || [ "$repo/plugins/meshlab/json_number.hpp" -nt "$tool" ]; then
    g++ -O2 -std=c++17 -Wall -Wextra -Werror -o "$tool" "$repo/plugins/meshlab/tools/meshtool.cpp"
fi
rm -rf "$work"
mkdir -p "$work"
cd "$work"

# One Xvfb for the whole script (xvfb-run per call costs a server start each time, and
# its temporary-directory cleanup occasionally fails with status 5). -displayfd makes
# Xvfb pick a free display itself, so parallel runs do not collide.
Xvfb -displayfd 3 -screen 0 1024x768x24 -nolisten tcp 3>"$work/display" >"$work/xvfb.log" 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true' EXIT
trap 'exit 130' INT TERM
for _ in $(seq 100); do
    [ -s "$work/display" ] && break
    kill -0 $xvfb 2>/dev/null || { cat "$work/xvfb.log"; die "Xvfb did not start"; }
    sleep 0.1
done
[ -s "$work/display" ] || die "Xvfb gave no display number"
DISPLAY=:$(cat "$work/display")
export DISPLAY
echo "  Xvfb on $DISPLAY"
# meshlabserver on it; output in LOG, exit status in $rc (never aborts the script).
ml() {
    log=$1
    shift
    rc=0
    "$prefix/bin/meshlabserver" "$@" >"$log" 2>&1 || rc=$?
}
# An .mlx of plugins/meshlab/scripts with the key and report paths replaced.
script() { # NAME KEY [REPORT] > file
    sed -e "s#value=\"meshseal.key.hex\"#value=\"$2\"#" -e "s#value=\"report.json\"#value=\"${3:-}\"#" \
        "$repo/plugins/meshlab/scripts/$1.mlx"
}
expect_ok() { # LOG WHAT
    [ "$rc" = 0 ] || { cat "$1"; die "$2: meshlabserver exit status $rc"; }
}
expect_error() { # LOG WHAT PATTERN: MeshLab's error, exit(-1), not a signal
    [ "$rc" = 255 ] || { cat "$1"; die "$2: exit status $rc, expected 255 (MeshLab's exit(-1))"; }
    grep -q "Problem with filter" "$1" || { cat "$1"; die "$2: no MeshLab filter error"; }
    grep -q -- "$3" "$1" || { cat "$1"; die "$2: the log lacks '$3'"; }
    printf '  %-44s exit %s: %s\n' "$2" "$rc" "$(grep -m1 -o "meshseal: .*$3.*" "$1" | sed 's/^.*meshseal: //' | cut -c1-90)"
}
# Compare the plugin's JSON report with the CLI's (both pretty-printed by the same rules):
# byte for byte when they have the same fields; otherwise every field the plugin writes
# (top level and regions) must have the CLI's value, and the CLI-only fields are listed
# (they need C API accessors the plugin does not have yet).
json_top() { grep -E '^  "[a-z_]+": ' "$1" | grep -v '^  "regions": ' | sed 's/,$//'; }
json_region() { grep -E '^      "[a-z_]+": ' "$1" | sed 's/,$//'; }
json_keys() { sed 's/^ *"\([a-z_]*\)".*/\1/' "$1" | sort -u; }
compare_reports() { # PLUGIN CLI NAME
    if cmp -s "$1" "$2"; then
        echo "  $3: the plugin's JSON report is byte for byte the CLI's verify --json"
        return
    fi
    json_top "$1" >"$1.top"
    json_top "$2" >"$2.top"
    json_region "$1" >"$1.reg"
    json_region "$2" >"$2.reg"
    while IFS= read -r line; do
        grep -Fxq -- "$line" "$2.top" || die "$3: the plugin's report has [$line], the CLI's has [$(grep -F -- "$(echo "$line" | cut -d: -f1):" "$2.top")]"
    done <"$1.top"
    pattern=$(json_keys "$1.reg" | sed 's/.*/"&"/' | paste -sd '|')
    grep -E "^ *($pattern): " "$2.reg" >"$2.reg.common" || true
    cmp -s "$1.reg" "$2.reg.common" || { diff "$2.reg.common" "$1.reg" | head; die "$3: the regions differ"; }
    cat "$1.top" "$1.reg" >"$1.all"
    cat "$2.top" "$2.reg" >"$2.all"
    extra=$(json_keys "$1.all" | comm -13 - "$(json_keys "$2.all" >"$2.keys" && echo "$2.keys")" | paste -sd ' ')
    echo "  $3: the plugin's $(wc -l <"$1.top") report fields and $(json_keys "$1.reg" | wc -l) region fields have the CLI's values;"
    echo "    CLI-only fields (no C API accessor yet): $extra"
}
red() { "$tool" red-vertices "$1" 2>"$1.counts"; }
cli_invalid() { sed -n 's/^  "invalid_vertices": \[\(.*\)\],$/\1/p' "$1"; }

# The plugin's JSON numbers must be the CLI's digit for digit (a float32 coordinate
# whose exact value is a tie at 16 digits once printed ...312 in the plugin and ...313
# in the CLI, and the report comparison below failed on one run in a few dozen).
(cd "$repo" && cargo build --release -q -p meshseal-cli --example json_numbers)
"$tool" json-bits 200000 >"$base/json.bits"
"$tool" json-numbers <"$base/json.bits" >"$base/json.plugin"
"$target/release/examples/json_numbers" <"$base/json.bits" >"$base/json.cli"
cmp -s "$base/json.plugin" "$base/json.cli" || {
    paste -d ' ' "$base/json.bits" "$base/json.cli" "$base/json.plugin" | awk '$2 != $3' | head -5
    die "the plugin's JSON numbers differ from the CLI's ($(paste -d ' ' "$base/json.cli" "$base/json.plugin" | awk '$1 != $2' | wc -l) of 200000)"
}
echo "  JSON numbers: the plugin's formatter writes the CLI's digits for 200000 doubles (float32 ties, random bits, powers of two)"

step "2. filters and keys"
ml dump.log -d filters.txt
expect_ok dump.log "meshlabserver -d"
for f in "meshseal: Generate Key" "meshseal: Seal Mesh" "meshseal: Verify Mesh"; do
    grep -q "section f[0-9]* $f" filters.txt || die "the filter list lacks '$f' (plugin not loaded?)"
done
echo "  the plugin is loaded: $(grep -c 'section f[0-9]* meshseal:' filters.txt) meshseal filters of $(grep -c '^\\section' filters.txt)"
key=$work/k.hex
script generate-key "$key" >genkey.mlx
ml genkey.log -s genkey.mlx
expect_ok genkey.log "Generate Key"
[ "$(stat -c %a "$key")" = 600 ] || die "key mode $(stat -c %a "$key"), expected 600"
grep -qx '[0-9a-f]\{64\}' "$key" || die "the key file is not 64 hex digits"
sum=$(sha256sum "$key")
ml genkey2.log -s genkey.mlx
expect_error genkey2.log "Generate Key over an existing file" "never replaced"
[ "$(sha256sum "$key")" = "$sum" ] || die "the existing key file was changed"
echo "  Generate Key: $key, mode 600, 64 hex digits; a second run refuses and leaves it unchanged"

step "3. seal, save, reload, verify; move a patch, verify, compare with the CLI"
inputs=
for m in wtt_bunny_16386 wtt_cut_ico_645; do
    [ -f "$meshes/$m.off" ] && inputs="$inputs $meshes/$m.off"
done
if [ -z "$inputs" ]; then
    echo "  SKIPPED the shared meshes: none of wtt_bunny_16386.off, wtt_cut_ico_645.off in $meshes"
    echo "  (set MESHSEAL_MESHES); using the CLI demo's generated icosphere instead"
    "$cli" demo --out demo --level 5 >/dev/null
    inputs=$work/demo/original.ply
fi
script seal "$key" >seal.mlx
for input in $inputs; do
    name=$(basename "${input%.*}")
    ml "$name.seal.log" -i "$input" -o "$work/$name.sealed.ply" -o "$work/$name.sealed.off" -s seal.mlx
    expect_ok "$name.seal.log" "$name: Seal Mesh"
    echo "  $name: $(grep -m1 '^LOG: [0-9] meshseal: sealed' "$name.seal.log" | sed 's/^.*meshseal: sealed [^:]*: //')"
    echo "  $name: $(grep -m1 '^LOG: [0-9] meshseal: displacement' "$name.seal.log" | sed 's/^.*meshseal: //')"
    head -c 200 "$name.sealed.ply" | grep -q 'format binary_little_endian' || die "$name.sealed.ply is not binary PLY"
    for kind in ply off; do
        f=$work/$name.sealed.$kind
        script verify "$key" "$work/$name.sealed.$kind.json" >verify.mlx
        ml "$name.verify.$kind.log" -i "$f" -o "$work/$name.sealed.$kind.map.ply" -m vc vq -s verify.mlx
        expect_ok "$name.verify.$kind.log" "$name: Verify Mesh ($kind)"
        grep -q "is AUTHENTIC" "$name.verify.$kind.log" || { cat "$name.verify.$kind.log"; die "$name.sealed.$kind not authentic in MeshLab"; }
        reds=$(red "$name.sealed.$kind.map.ply")
        [ -z "$reds" ] && grep -q ' other 0$' "$name.sealed.$kind.map.ply.counts" ||
            die "$name.sealed.$kind: red or uncoloured vertices in MeshLab's map: $(cat "$name.sealed.$kind.map.ply.counts")"
        "$cli" verify --key "$key" "$f" >/dev/null || die "the CLI finds MeshLab's $name.sealed.$kind not authentic"
        echo "  $name.sealed.$kind (MeshLab's file, reloaded): authentic in MeshLab ($(cat "$name.sealed.$kind.map.ply.counts")) and for the CLI"
    done
    nv=$(sed -n '2s/ .*//p' "$name.sealed.off")
    patch=$("$tool" move-patch "$name.sealed.off" "$name.tampered.off" $((nv / 3)) 2 0.002)
    t=$work/$name.tampered.off
    script verify "$key" "$t.json" >verify.mlx
    ml "$name.verify.tampered.log" -i "$t" -o "$t.map.ply" -m vc vq -s verify.mlx
    expect_ok "$name.verify.tampered.log" "$name: Verify Mesh (tampered)"
    grep -q "is TAMPERED" "$name.verify.tampered.log" || die "$name.tampered.off not flagged in MeshLab"
    reds=$(red "$t.map.ply")
    rc=0
    "$cli" verify --json --key "$key" "$t" >"$t.cli.json" || rc=$?
    [ "$rc" = 1 ] || die "the CLI's exit status on $name.tampered.off is $rc, expected 1"
    [ -n "$reds" ] && [ "$reds" = "$(cli_invalid "$t.cli.json")" ] ||
        die "$name.tampered.off: MeshLab's red vertices [$reds] are not the CLI's invalid_vertices [$(cli_invalid "$t.cli.json")]"
    rc=0
    "$cli" verify --json --key "$key" "$t.map.ply" >"$t.map.cli.json" || rc=$?
    [ "$(cli_invalid "$t.map.cli.json")" = "$reds" ] || die "the CLI on MeshLab's map PLY disagrees"
    nred=$(echo "$reds" | tr ',' '\n' | wc -l)
    echo "  $name.tampered.off ($patch): MeshLab $nred red ($(cat "$t.map.ply.counts")) = CLI $nred invalid_vertices, same indices"
    echo "  $name: $(grep -m1 '^LOG: [0-9] meshseal: *region 1:' "$name.verify.tampered.log" | sed 's/^.*meshseal: *//')"
    compare_reports "$t.json" "$t.cli.json" "$name"
done

step "3b. deleted vertices inside MeshLab's vertex vector"
# shellcheck disable=SC2086
set -- $inputs
first=$1
fname=$(basename "${first%.*}")
if [ "${first##*.}" = off ]; then
    clean=$first
else
    clean=$work/$fname.off
    ml convert.log -i "$first" -o "$clean"
    expect_ok convert.log "conversion of $first to OFF"
fi
junk=$("$tool" add-junk "$clean" "$work/$fname.junk.off" 7)
ml junk-seal.log -i "$work/$fname.junk.off" -s seal.mlx
expect_error junk-seal.log "Seal Mesh, unreferenced vertices" "unreferenced"
{
    echo '<!DOCTYPE FilterScript>'
    echo '<FilterScript>'
    echo ' <filter name="Remove Unreferenced Vertices"/>'
    sed -n '/<filter/,/<\/filter>/p' seal.mlx
    script verify "$key" "$work/$fname.junk.json" | sed -n '/<filter/,/<\/filter>/p'
    echo '</FilterScript>'
} >junk.mlx
ml junk.log -i "$work/$fname.junk.off" -o "$work/$fname.junk.sealed.ply" -o "$work/$fname.junk.map.ply" -m vc -s junk.mlx
expect_ok junk.log "Remove Unreferenced Vertices + Seal + Verify"
grep -q "Removed 7 unreferenced vertices" junk.log || { cat junk.log; die "MeshLab removed no vertex"; }
grep -q "is AUTHENTIC" junk.log || { cat junk.log; die "not authentic with deleted vertices"; }
reds=$(red "$work/$fname.junk.map.ply")
[ -z "$reds" ] && grep -q ' other 0$' "$work/$fname.junk.map.ply.counts" || die "junk map: $(cat "$work/$fname.junk.map.ply.counts")"
ml clean.log -i "$clean" -o "$work/$fname.clean.sealed.ply" -s seal.mlx
expect_ok clean.log "Seal Mesh (clean)"
# Same counts and faces as the clean mesh's seal (positions may differ from seal to seal:
# each draws a fresh identity). PLY: MeshLab 2020.09's OFF writer numbers the faces by
# vertex slot, deleted vertices included (see plugins/meshlab/README.md).
for f in junk clean; do
    "$tool" faces "$work/$fname.$f.sealed.ply" >"$work/$fname.$f.connectivity"
done
cmp -s "$work/$fname.junk.connectivity" "$work/$fname.clean.connectivity" ||
    die "sealing with deleted vertices in the vector saved other counts or faces than sealing the clean mesh"
"$cli" verify --key "$key" "$work/$fname.junk.sealed.ply" >/dev/null || die "the CLI finds $fname.junk.sealed.ply not authentic"
echo "  $fname + $junk: Seal refuses them ($(grep -m1 -o 'unreferenced_vertex' junk-seal.log || echo unreferenced));"
echo "  after Remove Unreferenced Vertices (deleted, still in the vector) Seal + Verify: authentic, all white"
echo "  ($(cat "$work/$fname.junk.map.ply.counts")); the saved file has the counts and faces of the clean mesh's seal"
echo "  and the CLI finds it authentic"

step "4. errors reach MeshLab's error message, no crash"
script verify "$work/no-such-key.hex" "" >nokey.mlx
ml nokey.log -i "$work/$name.sealed.ply" -s nokey.mlx
expect_error nokey.log "Verify Mesh, missing key file" "cannot open the key file"
script seal "$work/no-such-key.hex" >nokey-seal.mlx
ml nokey-seal.log -i "$work/$name.sealed.ply" -s nokey-seal.mlx
expect_error nokey-seal.log "Seal Mesh, missing key file" "cannot open the key file"
printf 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n' >tetrahedron.off
ml tet.log -i "$work/tetrahedron.off" -s seal.mlx
expect_error tet.log "Seal Mesh, a tetrahedron" "not_semi_regular"
script seal "$key" | sed 's/name="Precision" value="0"/name="Precision" value="1"/' >seal64.mlx
ml seal64.log -i "$work/$name.sealed.ply" -s seal64.mlx
expect_error seal64.log "Seal Mesh, float64 in a float32 MeshLab" "float32"
printf 'not a key\n' >bad.hex
script verify "$work/bad.hex" "" >badkey.mlx
ml badkey.log -i "$work/$name.sealed.ply" -s badkey.mlx
expect_error badkey.log "Verify Mesh, malformed key file" "invalid_key"

step "5. the vcglib adapter harness, plain and with ASan+UBSan"
for mode in plain sanitize; do
    b=$base/vcg-$mode
    # The sanitized build is a Debug build (-O0 -g, vcglib's asserts on): under ASan+UBSan
    # it compiles in a quarter of the time of -O2 and still runs in seconds.
    san="-DMESHSEAL_SANITIZE=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo"
    [ $mode = sanitize ] && san="-DMESHSEAL_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug"
    # shellcheck disable=SC2086
    cmake -S "$repo/c_tests" -B "$b" -DMESHSEAL_OPENMESH=OFF $san -DMESHSEAL_VCGLIB="$src/vcglib" \
        -DMESHSEAL_MESHES="$meshes" -DMESHSEAL_TEST_TARGET_DIR="$target" >"$b.configure.log" 2>&1 ||
        { cat "$b.configure.log"; die "cmake ($mode)"; }
    cmake --build "$b" --target vcg_harness -j "$jobs" >"$b.build.log" 2>&1 || { cat "$b.build.log"; die "build ($mode)"; }
    if ctest --test-dir "$b" -L vcg --output-on-failure -j "$jobs" >"$b.ctest.log" 2>&1; then
        echo "  $mode: $(grep -E 'tests passed' "$b.ctest.log")"
    else
        cat "$b.ctest.log"
        die "vcglib harness ($mode)"
    fi
done
echo
echo "MeshLab plugin and vcglib adapter: all checks passed in $(($(date +%s) - t0)) s"
