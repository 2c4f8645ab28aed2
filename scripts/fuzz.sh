#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan + libFuzzer) in build-fuzz/ and runs their
# CTest tests (label `fuzz`): each fuzzer replays fuzz/regressions/NAME/ and then fuzzes for
# FUZZ_SECONDS (default 20) from the seed corpus. Usage: scripts/fuzz.sh [extra ctest args]
#   FUZZ_SECONDS=600 scripts/fuzz.sh          # a longer campaign
# Needs clang and its libFuzzer runtime (Debian 12: clang-14 ships libclang_rt.fuzzer in
# libclang-common-14-dev, a dependency of clang-14).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build-fuzz}
FUZZ_SECONDS=${FUZZ_SECONDS:-20}
JOBS=${JOBS:-2}
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (apt-get install clang)" >&2; exit 2; }
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ \
  -DRIGMPC_FUZZ=ON -DRIGMPC_SANITIZE=ON -DRIGMPC_FUZZ_SECONDS="$FUZZ_SECONDS"
nice ninja -C "$BUILD_DIR" -j"$JOBS" fuzz_config fuzz_scenario fuzz_codec
ctest --test-dir "$BUILD_DIR" -L fuzz --output-on-failure "$@"
