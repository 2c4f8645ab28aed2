#!/usr/bin/env bash
# The soak (docs/robustness.md): 10 million emulated ticks of random scenarios (steps,
# ramps, sines, brake steps), controllers (mpc, lqi, pi) and injected faults (every ride-through
# kind at random, and one run in ten ends in a safe stop), fast clock, Release build. Asserts no
# NaN, every tick logged (a checking sink and a RunLogger on /dev/null that drops nothing), no
# compute deadline miss (estimator + controller under Ts every tick) and no resident-set growth.
#   scripts/soak.sh                         # 10 million ticks (a few minutes on one core)
#   RIGMPC_SOAK_TICKS=1000000 scripts/soak.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
if [ ! -f "$BUILD_DIR/build.ninja" ] && [ ! -f "$BUILD_DIR/Makefile" ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$BUILD_DIR" --target test_soak
ctest --test-dir "$BUILD_DIR" -L soak --output-on-failure -V
