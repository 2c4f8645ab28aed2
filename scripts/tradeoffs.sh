#!/usr/bin/env bash
# The MPC's trade-offs (docs/mpc_tradeoffs.md: N, L1 or quadratic, friction feedforward),
# measured with `rigmpc sweep` on the requirement scenarios: one table per study in
# out/tradeoffs/NAME.txt, its JSON and plot beside it. About a minute on the 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
RIGMPC=${RIGMPC:-build/app/rigmpc}
OUT=${OUT:-out/tradeoffs}
mkdir -p "$OUT"
study() {
  local name=$1
  shift
  echo "== $name: rigmpc sweep $*" | tee "$OUT/$name.txt"
  "$RIGMPC" sweep "$@" --out "$OUT/$name" | tee -a "$OUT/$name.txt"
}
study horizon --set mpc.horizon=10,20,50,100,200
study motor2_penalty --set mpc.motor2_threshold=0,0.1 --set mpc.motor2_penalty=quadratic,l1
study friction_feedforward --set mpc.friction_feedforward=true,false
study standstill_band --set mpc.friction_standstill_band=0,0.05,0.2
echo "tables in $OUT/*.txt, plots in $OUT/*/sweep.png"
