#!/bin/bash
# rigmpc run --learnt FILE: the first run on a plant writes what its estimator learnt, the next one
# starts from it (and its first step from rest lands within the overshoot bound), a run that ends
# on a fault leaves the file as it was, and a malformed file, one learnt at another sample time or
# an unwritable place stop the run before it starts (exit 2, the cause named). rigmpc robustness
# --warm runs the warm-up first, demo without a value.
source "$(dirname "$0")/cli_test_setup.sh" "learnt test" "$@"
run() { "$rigmpc" run --config "$source/config/rig.yaml" --clock fast --quiet --family-plant sample:19 "$@"; }
file=$work/rig/learnt.yaml

run --scenario steps_from_rest --learnt "$file" --json run1.json --log run1.csv > out1.txt 2> err1.txt
rc=$?; [ $rc -eq 0 ] || { cat out1.txt err1.txt; fail "first run exited $rc"; }
grep -q "does not exist yet" err1.txt || { cat err1.txt; fail "the first run did not say it starts from the config"; }
[ -f "$file" ] || fail "the first run wrote no $file"
delay=$(awk '$1 == "command_delay_ticks:" {print $2}' "$file")
awk -v d="$delay" 'BEGIN { exit !(d > 0.75 && d < 1.25) }' || { cat "$file"; fail "learnt a delay of $delay ticks, the plant's is 1"; }
# The run's JSON and the log's last row say what the file says.
python3 - "$delay" <<'PY' || fail "run --json / the log's learnt columns disagree with the learnt file"
import csv, json, sys
learnt = json.load(open("run1.json"))["learnt"]
last = list(csv.DictReader(open("run1.csv")))[-1]
ok = abs(learnt["command_delay_ticks"] - float(sys.argv[1])) < 1e-4
for key, column in [("command_delay_ticks", "delay_hat"), ("shaft_fraction", "shaft_fraction_hat"),
                    ("friction_size", "friction_size_hat")]:
    ok = ok and abs(learnt[key] - float(last[column])) < 1e-9
print("learnt test: json", learnt, "last row", {k: last[k] for k in ("delay_hat", "shaft_fraction_hat", "friction_size_hat")})
sys.exit(0 if ok else 1)
PY

# With nothing learnt, the JSON says what the file says: the widest stds, not a std of 0.
run --scenario steps_from_rest --set estimator.command_delay_std=0 --set estimator.friction_structure_std=0 \
  --set estimator.learn_friction_size=false --learnt "$work/none.yaml" --json none.json > /dev/null 2>&1 ||
  fail "the run with nothing learnt exited $?"
python3 - "$work/none.yaml" <<'PY' || fail "run --json's learnt differs from the learnt file's with nothing learnt"
import json, sys
learnt = json.load(open("none.json"))["learnt"]
written = {}
for line in open(sys.argv[1]):
    key, _, value = line.split("#")[0].partition(":")
    if value.strip(): written[key.strip()] = float(value)
keys = ["command_delay_ticks", "command_delay_std", "shaft_fraction", "shaft_fraction_std", "friction_size"]
bad = [k for k in keys if abs(learnt[k] - written[k]) > 1e-4]
print("learnt test: nothing learnt:", {k: learnt[k] for k in keys})
sys.exit(1 if bad or learnt["command_delay_std"] != 2 or learnt["shaft_fraction_std"] != 1 else 0)
PY

run --scenario steps_from_rest --learnt "$file" > out2.txt 2> err2.txt
rc=$?; [ $rc -eq 0 ] || { cat out2.txt err2.txt; fail "second run exited $rc"; }
grep -q "learnt: starting from $file" err2.txt || { cat err2.txt; fail "the second run did not start from the file"; }
# The first step (0 -> 1 V at 0.2 s): its overshoot column [%], cold then warm.
cold=$(awk '$1 == "t" && $2 == "0.20" {print $NF}' out1.txt)
warm=$(awk '$1 == "t" && $2 == "0.20" {print $NF}' out2.txt)
echo "learnt test: sample:19's first step overshoots ${cold} % cold, ${warm} % from the learnt file"
awk -v c="$cold" -v w="$warm" 'BEGIN { exit !(c > 2.5 && w < 2.5) }' || fail "overshoot ${cold} -> ${warm} %"

cp "$file" "$work/before.yaml"
run --scenario faults/dropout_long --learnt "$file" > out3.txt 2> err3.txt
rc=$?; [ $rc -eq 1 ] || { cat out3.txt err3.txt; fail "the dropout run exited $rc, not 1 (a fault)"; }
grep -q "left as it was" out3.txt || { cat out3.txt; fail "the fault run did not say it kept the file"; }
cmp -s "$file" "$work/before.yaml" || fail "the fault run changed $file"

expect_refused() {  # FILE PATTERN: the run refuses FILE before it starts
  run --scenario steps_from_rest --learnt "$1" > out4.txt 2> err4.txt
  rc=$?; [ $rc -eq 2 ] || { cat err4.txt; fail "--learnt $1 exited $rc, not 2"; }
  grep -q "$2" err4.txt || { cat err4.txt; fail "--learnt $1: no '$2'"; }
  ! grep -q "^ticks " out4.txt || fail "--learnt $1: the run started"
}
good='ts: 0.005\ncommand_delay_ticks: 1\ncommand_delay_std: 0.1\nshaft_fraction: 0.5\nshaft_fraction_std: 0.1\n'
printf "${good}friction_size: 2\n" > "$work/bad.yaml"
expect_refused "$work/bad.yaml" "bad.yaml:6:16: friction_size: must be in \[0.25, 1.5\], got 2"
printf "${good}friction_size: 1\n" | sed 's/^ts: 0.005/ts: 0.01/' > "$work/slow.yaml"
expect_refused "$work/slow.yaml" "ts: learnt at 0.0100 s ticks, plant.ts is 0.0050 s"
expect_refused "$work/before.yaml/learnt.yaml" "cannot write to $work/before.yaml"

"$rigmpc" robustness --config "$source/config/rig.yaml" --samples 0 --controllers mpc --warm --no-plots \
  --out "$work/rob" > rob.txt 2> roberr.txt
rc=$?; [ $rc -eq 0 ] || { cat rob.txt roberr.txt; fail "robustness --warm exited $rc"; }
grep -q "each warm from .*scenarios/demo.yaml" roberr.txt || { cat roberr.txt; fail "robustness --warm did not warm from demo"; }
grep -q '"warm": ".*demo.yaml"' "$work/rob/report.json" || fail "report.json does not name the warm-up"
"$rigmpc" robustness --config "$source/config/rig.yaml" --samples 0 --controllers mpc --warm steps_small --no-plots \
  --out "$work/rob2" > rob.txt 2> roberr.txt || fail "robustness --warm steps_small exited $?"
grep -q "each warm from .*scenarios/steps_small.yaml" roberr.txt || { cat roberr.txt; fail "--warm steps_small"; }
echo "learnt test: ok"
