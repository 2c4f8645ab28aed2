#!/usr/bin/env bash
# Installs rigmpc's Debian 12 dependencies (as root, or through sudo) and builds it into build/.
# Idempotent: a second run only rebuilds what changed.
#   BUILD_DIR=build-asan CMAKE_ARGS="-DRIGMPC_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo" scripts/bootstrap.sh
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config clang ccache
  libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  coinor-libipopt-dev libsuitesparse-dev
  gnuplot-nox libgnuplot-iostream-dev libboost-iostreams-dev libboost-filesystem-dev
  libcpp-httplib-dev libjs-dygraphs
  chromium python3-websocket   # the live console's browser test (tests/browser)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  echo "bootstrap: installing ${missing[*]}"
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_dir=${BUILD_DIR:-build}
# ccache keeps a rebuild (a second tree, a clean clone of the same sources) to the files that changed;
# the base directory makes its hashes independent of where the checkout lives.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$(dirname "$PWD")}
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
# shellcheck disable=SC2086
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" ${CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$(nproc)"
