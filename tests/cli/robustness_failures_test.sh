#!/bin/bash
# rigmpc robustness lists, under each plant that fails the overshoot bound, the steps past it: the
# scenario, the step, when, and how far past in % and in volts, the largest first; the volts agree
# with the report's metrics and each is past max(2 %, 0.025 V).
set -u
rigmpc=$1
source=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail() { echo "robustness failures test: FAIL: $*"; exit 1; }
"$rigmpc" robustness --config "$source/config/rig.yaml" --samples 0 --controllers mpc --no-plots --out out \
  > out.txt 2> err.txt || { cat out.txt err.txt; fail "robustness exited $?"; }
grep -q "^  corner:weak_slow_delayed: .*overshoot" out.txt || { cat out.txt; fail "weak_slow_delayed does not fail the overshoot bound"; }
line=$(grep -A2 "^  corner:weak_slow_delayed:" out.txt | grep "past the overshoot bound: ")
[ -n "$line" ] || { cat out.txt; fail "no steps listed past the bound"; }
echo "robustness failures test: $line"
# Each entry: SCENARIO FROM -> TO V at T s: P % (V V), by decreasing V.
echo "$line" | sed 's/.*past the overshoot bound: //; s/; [0-9]* more$//' | tr ';' '\n' | awk '
  { if (!match($0, /^ ?[a-z0-9_]+ -?[0-9.]+ -> -?[0-9.]+ V at [0-9.]+ s: [0-9.]+ % \([0-9.]+ V\)$/)) { print "bad entry: " $0; bad = 1; exit }
    split($0, a, "("); v = a[2] + 0; split($0, b, " -> "); n = split(b[1], c, " "); from = c[n] + 0; to = b[2] + 0
    pct = $0; sub(/.*s: /, "", pct); pct += 0
    step = to - from; if (step < 0) step = -step
    if (v <= 0.025 || pct <= 2.0) { print "within the bound: " $0; bad = 1 }
    if (v - pct / 100 * step > 0.001 || pct / 100 * step - v > 0.001) { print "volts and % disagree: " $0; bad = 1 }
    if (NR > 1 && v > last + 1e-9) { print "not by decreasing volts: " $0; bad = 1 }
    last = v }
  END { exit bad }' || fail "malformed list"
