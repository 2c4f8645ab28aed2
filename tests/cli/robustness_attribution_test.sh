#!/bin/bash
# rigmpc robustness says where the MPC misses: per requirement it fails somewhere, the pass rate of
# the plants grouped by each knob, and the steps past the overshoot bound on the most plants.
# report.json's "attribution" is checked against the same grouping done here from the report's own
# plants, verdicts and runs, and the terminal's section against report.json.
source "$(dirname "$0")/cli_test_setup.sh" "robustness attribution test" "$@"
run_or_fail "$rigmpc" robustness --config "$source/config/rig.yaml" --samples 8 --controllers mpc --no-plots --out out
python3 - out.txt out/report.json <<'PY' || { cat out.txt; fail "the attribution does not match report.json"; }
import json, re, statistics, sys
text = open(sys.argv[1]).read()
report = json.load(open(sys.argv[2]))
plants = {p["name"]: p["params"] for p in report["plants"]}
verdicts = [v for v in report["verdicts"] if v["controller"] == "mpc"]
got = report["attribution"]["mpc"]
knobs = sorted({k for params in plants.values() for k in params})

def groups(knob, req):
    carriers = [(v["plant"], plants[v["plant"]][knob], v["pass"][req]) for v in verdicts if knob in plants[v["plant"]]]
    values = sorted(x for _, x, _ in carriers)
    distinct = sorted(set(values))
    if len(distinct) <= 3:
        bins = [("= %.3g" % x, lambda y, x=x: y == x) for x in distinct]
    else:
        m = statistics.median(values)
        if m == values[0]:  # more than half at the smallest value: split from above
            bins = [("<= %.3g" % m, lambda y: y <= m), ("> %.3g" % m, lambda y: y > m)]
        else:
            bins = [("< %.3g" % m, lambda y: y < m), (">= %.3g" % m, lambda y: y >= m)]
    out = []
    for label, inside in bins:
        members = [ok for _, x, ok in carriers if inside(x)]
        if members:
            out.append((label, len(members), sum(members) / len(members)))
    return out

def chi_square(g):
    n = sum(c for _, c, _ in g)
    p = sum(c * r for _, c, r in g) / n
    if p <= 0 or p >= 1:
        return 0.0
    return sum((c * r - c * p) ** 2 / (c * p * (1 - p)) for _, c, r in g)

want = {}
for req in ["R1", "overshoot", "no_limit_cycle", "R3", "R4", "R5"]:
    if all(v["pass"][req] for v in verdicts):
        continue
    splits = [(k, groups(k, req)) for k in knobs]
    splits = [(k, g, max(r for _, _, r in g) - min(r for _, _, r in g), chi_square(g)) for k, g in splits if len(g) > 1]
    splits.sort(key=lambda s: -s[3])  # stable: ties keep the knobs' name order
    want[req] = splits
if set(want) != set(got["requirements"]):
    sys.exit(f"requirements attributed: {sorted(got['requirements'])}, want {sorted(want)}")
if not want:
    sys.exit("mpc met every requirement on every plant: nothing to check")
for req, splits in want.items():
    mine = got["requirements"][req]
    if [s[0] for s in splits] != [s["knob"] for s in mine]:
        sys.exit(f"{req}: knobs {[s['knob'] for s in mine]}, want {[s[0] for s in splits]}")
    for (knob, g, spread, chi), s in zip(splits, mine):
        if abs(s["spread"] - spread) > 1e-9 or abs(s["chi_square"] - chi) > 1e-9 * max(1.0, chi):
            sys.exit(f"{req} {knob}: spread {s['spread']} chi-square {s['chi_square']}, want {spread}, {chi}")
        if [(x["label"], x["plants"]) for x in s["groups"]] != [(l, n) for l, n, _ in g] or \
           any(abs(x["pass_rate"] - r) > 1e-9 for x, (_, _, r) in zip(s["groups"], g)):
            sys.exit(f"{req} {knob}: groups {s['groups']}, want {g}")
        if any(x["label"].split(" ", 1)[1] != "%.3g" % x["at"] for x in s["groups"]):
            sys.exit(f"{req} {knob}: a group's label is not its value or threshold: {s['groups']}")
# The steps past max(2 %, 0.025 V), counted over plants.
past = {}
for run in report["runs"]:
    if run["controller"] != "mpc":
        continue
    for st in run["metrics"]["steps"]:
        pct = st["overshoot_pct"]
        if pct is None or (pct > 2.0 and pct / 100 * abs(st["to"] - st["from"]) > 0.025):
            past.setdefault((run["scenario"], st["t"], st["from"], st["to"]), set()).add(run["plant"])
counts = sorted(len(p) for p in past.values())[::-1]
if [s["plants"] for s in got["overshoot_steps"]] != counts:
    sys.exit(f"overshoot steps {got['overshoot_steps']}, want counts {counts}")
for s in got["overshoot_steps"]:
    if len(past[(s["scenario"], s["t"], s["from"], s["to"])]) != s["plants"]:
        sys.exit(f"{s}: {len(past[(s['scenario'], s['t'], s['from'], s['to'])])} plants past it")
# The terminal: each requirement with its first three knobs, then the first five steps.
section = text.split("where mpc misses:", 1)
if len(section) != 2:
    sys.exit("no 'where mpc misses' section")
body = section[1].split("\nplants where", 1)[0]
for req, splits in want.items():
    m = re.search(r"^  " + req + r"\n((?:    .*\n)+)", body, re.M)
    if not m:
        sys.exit(f"no lines for {req}")
    rows = m.group(1).splitlines()
    shown = [s for s in splits[:3] if s[3] > 0]  # the terminal leaves out knobs that tell nothing
    if len(rows) != len(shown):
        sys.exit(f"{req}: {len(rows)} knob rows, want {len(shown)}: {rows}")
    for line, (knob, g, _, _) in zip(rows, shown):
        cells = re.findall(r"  (\S+ \S+): +(\d+) % of (\d+)", line)
        if line.split()[0] != knob or [(c[0], int(c[2])) for c in cells] != [(l, n) for l, n, _ in g] or \
           any(int(c[1]) != round(100 * r) for c, (_, _, r) in zip(cells, g)):
            sys.exit(f"{req}: '{line}' is not {knob} {g}")
steps_part = body.split("  the steps past the overshoot bound on the most plants:\n", 1)
listed = re.findall(r"^    (\w+) (-?[\d.]+) -> (-?[\d.]+) V at ([\d.]+) s: (\d+) plants?$",
                    steps_part[1] if len(steps_part) == 2 else "", re.M)
if [int(l[4]) for l in listed] != counts[:5]:
    sys.exit(f"steps listed {listed}, want the counts {counts[:5]}")
for l, s in zip(listed, got["overshoot_steps"]):
    if (l[0], float(l[1]), float(l[2]), float(l[3])) != (s["scenario"], round(s["from"], 1), round(s["to"], 1), round(s["t"], 2)):
        sys.exit(f"step listed {l} is not the report's {s}")
print(f"robustness attribution test: {len(want)} requirements attributed over {len(knobs)} knobs, "
      f"{len(past)} steps past the overshoot bound, as in report.json")
PY
