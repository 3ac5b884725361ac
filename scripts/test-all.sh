#!/usr/bin/env bash
# The whole test suite: the README's second command, and what CI runs.
# Installs the Debian packages it needs when they are missing (as root).
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(cmake g++ pkg-config valgrind libopenmesh-dev libopenmesh-apps)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    echo "== installing ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
  else
    echo "missing Debian packages: ${missing[*]}; run this script as root, or: sudo apt-get install ${missing[*]}" >&2
    exit 2
  fi
fi

# Each step prints the seconds since the start, so a slow step shows in CI's log.
start=$SECONDS
step() { echo; echo "== [$((SECONDS - start)) s] $*"; }

step "format"
cargo fmt --all -- --check
step "clippy"
cargo clippy --workspace --all-targets --release -- -D warnings
step "cargo test (library, CLI, header drift, precision acceptance)"
cargo test --workspace --release
if [ -x scripts/ctest.sh ]; then
  step "C and C++ suites (plain, ASan+UBSan, valgrind, CMake and pkg-config consumers)"
  scripts/ctest.sh
fi
if [ -x scripts/meshlab.sh ]; then
  step "MeshLab plugin"
  scripts/meshlab.sh
fi
if [ -x scripts/fuzz-smoke.sh ]; then
  step "fuzz smoke"
  scripts/fuzz-smoke.sh
fi
# The examples as `cargo test --workspace` built them: `cargo run -p` would
# resolve the features of one package and rebuild the library (about 40 s).
cargo build --workspace --release --examples --quiet
examples="${CARGO_TARGET_DIR:-target}/release/examples"
if [ -f cli/examples/evaluate.rs ]; then
  step "evaluation (small)"
  "$examples/evaluate" --quick --out target/evaluation-quick
fi
if [ -f examples/bench.rs ]; then
  step "benchmark (quick)"
  "$examples/bench" --quick
fi
echo
echo "all test suites passed in $((SECONDS - start)) s"
