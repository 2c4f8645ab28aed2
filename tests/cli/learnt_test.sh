#!/bin/bash
# rigmpc run --learnt FILE: the first run on a plant writes what its estimator learnt, the next one
# starts from it (and its first step from rest lands within the overshoot bound), a run that ends
# on a fault leaves the file as it was, and a malformed file stops the run before it starts (exit 2,
# the file's line and field named).
set -u
rigmpc=$1
source=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail() { echo "learnt test: FAIL: $*"; exit 1; }
run() { "$rigmpc" run --config "$source/config/rig.yaml" --clock fast --quiet --family-plant sample:49 "$@"; }
file=$work/rig/learnt.yaml

run --scenario steps_from_rest --learnt "$file" > out1.txt 2> err1.txt || { cat out1.txt err1.txt; fail "first run exited $?"; }
grep -q "does not exist yet" err1.txt || { cat err1.txt; fail "the first run did not say it starts from the config"; }
[ -f "$file" ] || fail "the first run wrote no $file"
grep -q "^command_delay_ticks: 1\.0" "$file" || grep -q "^command_delay_ticks: 0\.9" "$file" || { cat "$file"; fail "learnt no delay near the plant's 1 tick"; }

run --scenario steps_from_rest --learnt "$file" > out2.txt 2> err2.txt || { cat out2.txt err2.txt; fail "second run exited $?"; }
grep -q "learnt: starting from $file" err2.txt || { cat err2.txt; fail "the second run did not start from the file"; }
# The first step (0 -> 1 V at 0.2 s): its overshoot column [%], cold then warm.
cold=$(awk '$1 == "t" && $2 == "0.20" {print $NF}' out1.txt)
warm=$(awk '$1 == "t" && $2 == "0.20" {print $NF}' out2.txt)
echo "learnt test: sample:49's first step overshoots ${cold} % cold, ${warm} % from the learnt file"
awk -v c="$cold" -v w="$warm" 'BEGIN { exit !(c > 2.5 && w < 2.5) }' || fail "overshoot ${cold} -> ${warm} %"

cp "$file" "$work/before.yaml"
run --scenario faults/dropout_long --learnt "$file" > out3.txt 2> err3.txt
[ $? -eq 1 ] || { cat out3.txt err3.txt; fail "the dropout run did not end on a fault"; }
grep -q "left as it was" out3.txt || { cat out3.txt; fail "the fault run did not say it kept the file"; }
cmp -s "$file" "$work/before.yaml" || fail "the fault run changed $file"

printf 'command_delay_ticks: 1\ncommand_delay_std: 0.1\nshaft_fraction: 1.3\nshaft_fraction_std: 0.1\nfriction_size: 1\n' > "$work/bad.yaml"
run --scenario steps_from_rest --learnt "$work/bad.yaml" > out4.txt 2> err4.txt
[ $? -eq 2 ] || fail "a malformed learnt file did not exit 2"
grep -q "bad.yaml:3:17: shaft_fraction: must be in \[0, 1\], got 1.3" err4.txt || { cat err4.txt; fail "the error did not name the line and field"; }
echo "learnt test: ok"
