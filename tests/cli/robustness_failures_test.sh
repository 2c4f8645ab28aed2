#!/bin/bash
# rigmpc robustness lists, under each plant that fails the overshoot bound, the steps furthest past
# it: the scenario, the step, when, how far past in % and in volts, largest first, and how many
# more. The list is checked against report.json: the same steps, the same order and count, every
# one past max(2 %, 0.025 V), and a list under every plant the report fails on overshoot.
source "$(dirname "$0")/cli_test_setup.sh" "robustness failures test" "$@"
run_or_fail "$rigmpc" robustness --config "$source/config/rig.yaml" --samples 2 --controllers mpc --no-plots --out out
python3 - out.txt out/report.json <<'PY' || { cat out.txt; fail "the list does not match report.json"; }
import json, re, sys
text = open(sys.argv[1]).read().splitlines()
report = json.load(open(sys.argv[2]))
listed = {}
for i, line in enumerate(text):
    m = re.match(r"^    past the overshoot bound: (.*)$", line)
    if not m:
        continue
    plant = next(re.match(r"^  (\S+): ", text[j]).group(1) for j in range(i - 1, -1, -1) if re.match(r"^  \S+: ", text[j]))
    listed[plant] = m.group(1)
failing = [v["plant"] for v in report["verdicts"] if v["controller"] == "mpc" and not v["pass"]["overshoot"] and not v["stop"]]
if not failing:
    sys.exit("no plant fails the overshoot bound: nothing to check")
entry = re.compile(r"^(\w+) (-?[\d.]+) -> (-?[\d.]+) V at ([\d.]+) s: ([\d.]+) % \(([\d.]+) V\)$")
for plant in failing:
    if plant not in listed:
        sys.exit(f"{plant} fails the overshoot bound and has no list")
    past = []
    for run in report["runs"]:
        if run["plant"] != plant or run["controller"] != "mpc":
            continue
        for st in run["metrics"]["steps"]:
            volts = st["overshoot_pct"] / 100 * abs(st["to"] - st["from"])
            if st["overshoot_pct"] > 2.0 and volts > 0.025:
                past.append((volts, run["scenario"], st))
    past.sort(key=lambda p: -p[0])
    parts = listed[plant].split("; ")
    more = 0
    if re.match(r"^\d+ more$", parts[-1]):
        more = int(parts.pop().split()[0])
    if len(parts) != min(3, len(past)) or more != len(past) - len(parts):
        sys.exit(f"{plant}: {len(parts)} listed and {more} more, report has {len(past)}: {listed[plant]}")
    for text_entry, (volts, scenario, st) in zip(parts, past):
        m = entry.match(text_entry)
        if not m:
            sys.exit(f"{plant}: malformed entry '{text_entry}'")
        got = (m.group(1), float(m.group(2)), float(m.group(3)), float(m.group(4)), float(m.group(5)), float(m.group(6)))
        want = (scenario, st["from"], st["to"], st["t"], st["overshoot_pct"], volts)
        close = lambda a, b, tol: abs(a - b) <= tol
        if got[0] != want[0] or not all(close(g, w, t) for g, w, t in zip(got[1:], want[1:], (0.05, 0.05, 0.005, 0.05, 0.0005))):
            sys.exit(f"{plant}: '{text_entry}' is not the report's {want}")
print(f"robustness failures test: {len(failing)} plants past the overshoot bound, each listed as in report.json")
PY
