#!/bin/bash
# `cmake --install BUILD --prefix TMP`, then from an empty directory elsewhere: `rigmpc --version`
# (the VERSION file), the README's main command (`rigmpc run --log out/run.csv --plot out/run.png`:
# the MPC on the emulator, 10 s of 5 ms ticks) with the installed configuration, and $RIGMPC_CONFIG.
#   install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
source=$2
prefix=$(mktemp -d "${TMPDIR:-/tmp}/rigmpc-prefix.XXXXXX")
work=$(mktemp -d "${TMPDIR:-/tmp}/rigmpc-work.XXXXXX")
trap 'rm -rf "$prefix" "$work"' EXIT
fail() { echo "install test: FAIL: $*"; exit 1; }

cmake --install "$build" --prefix "$prefix" > /dev/null
for f in bin/rigmpc share/rigmpc/rig.yaml share/rigmpc/emulator.yaml share/rigmpc/scenarios/demo.yaml \
         share/rigmpc/plants/perturbed.yaml share/doc/rigmpc/commissioning.md; do
  [ -e "$prefix/$f" ] || fail "$f is not installed"
done
echo "install test: installed to $prefix"

cd "$work"
unset RIGMPC_CONFIG
version=$("$prefix/bin/rigmpc" --version)
[ "$version" = "rigmpc $(cat "$source/VERSION")" ] || fail "--version says '$version'"

start=$(date +%s%N)
"$prefix/bin/rigmpc" run --log out/run.csv --plot out/run.png > out.txt 2> err.txt || { cat out.txt err.txt; fail "run exited $?"; }
ms=$(( ($(date +%s%N) - start) / 1000000 ))
grep -qF "rigmpc: config $prefix/share/rigmpc/rig.yaml (installed)" err.txt || { cat err.txt; fail "run did not say it read the installed config"; }
grep -q "stopped: scenario end" out.txt || { cat out.txt; fail "the run did not reach the scenario's end"; }
[ -s out/run.csv ] && [ -s out/run.png ] || fail "no out/run.csv or out/run.png"
echo "install test: 'rigmpc run --log out/run.csv --plot out/run.png' from $work: $(wc -l < out/run.csv) log lines, ${ms} ms"

mkdir mine && cp "$prefix/share/rigmpc/rig.yaml" mine/rig.yaml
RIGMPC_CONFIG=$work/mine "$prefix/bin/rigmpc" run --clock fast --scenario steps_large > out2.txt 2> err2.txt || fail "run with RIGMPC_CONFIG"
grep -qF "rigmpc: config $work/mine/rig.yaml (RIGMPC_CONFIG)" err2.txt || { cat err2.txt; fail "RIGMPC_CONFIG was not read"; }
echo "install test: PASS"
