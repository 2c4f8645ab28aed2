#!/usr/bin/env python3
"""Table, fitted exponents, crossover and log-log plot of the horizon scaling study (docs/sparse.md).

Input: the JSON of `rigmpc_bench --benchmark_filter=BM_MpcHorizon --benchmark_format=json`
(bench/sparse_bench.cpp). Prints a Markdown table and the fits; writes docs/img/sparse_scaling.png
with gnuplot. Standard library only.
"""
import json
import math
import os
import subprocess
import sys
import tempfile


def fit_exponent(points):
    """Least squares of log t = log c + p log N; returns p (None with fewer than 2 points)."""
    if len(points) < 2:
        return None
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(t) for _, t in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else "out/sparse.json"
    png = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..", "docs", "img", "sparse_scaling.png")
    rows = {}
    for b in json.load(open(src))["benchmarks"]:
        backend = b["name"].split("/")[1]
        rows.setdefault(backend, []).append(b)
    print("| backend | N | median [us] | p99 [us] | max [us] | iterations (median) | failures |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for backend, bs in rows.items():
        for b in sorted(bs, key=lambda b: b["horizon"]):
            print(f"| {backend} | {int(b['horizon'])} | {b['median_us']:.1f} | {b['p99_us']:.1f} | "
                  f"{b['max_us']:.1f} | {b['iterations_median']:.0f} | {int(b['failures'])} |")
    print()
    med = {k: {int(b["horizon"]): b["median_us"] for b in v} for k, v in rows.items()}
    for backend, m in med.items():
        all_p = fit_exponent(sorted(m.items()))
        hi_p = fit_exponent([(n, t) for n, t in sorted(m.items()) if n >= 100])
        fmt = lambda p: "n/a" if p is None else f"{p:.2f}"
        print(f"{backend}: p = {fmt(all_p)} over all N, p = {fmt(hi_p)} for N >= 100")
    if "sparse" in med and "dense" in med:
        common = sorted(set(med["sparse"]) & set(med["dense"]))
        cross = next((n for n in common if med["sparse"][n] < med["dense"][n]), None)
        if cross is None:
            print("crossover: dense is faster at every common N")
        else:
            i = common.index(cross)
            if i == 0:
                print(f"crossover: sparse already faster at N = {cross}")
            else:
                # log-log interpolation between the bracketing horizons
                n0, n1 = common[i - 1], cross
                r0 = math.log(med["sparse"][n0] / med["dense"][n0])
                r1 = math.log(med["sparse"][n1] / med["dense"][n1])
                nx = math.exp(math.log(n0) + (math.log(n1) - math.log(n0)) * r0 / (r0 - r1))
                print(f"crossover: sparse overtakes dense between N = {n0} and {n1} (about N = {nx:.0f})")
    with tempfile.TemporaryDirectory() as tmp:
        plots = []
        for backend, m in med.items():
            path = os.path.join(tmp, backend + ".dat")
            with open(path, "w") as f:
                for n, t in sorted(m.items()):
                    f.write(f"{n} {t}\n")
            plots.append(f"'{path}' using 1:2 with linespoints title '{backend}'")
        script = (f"set terminal pngcairo size 800,560\nset output '{png}'\nset logscale xy\n"
                  "set xlabel 'horizon N'\nset ylabel 'median solve time per tick [us] (thread CPU)'\n"
                  "set grid\nset key top left\n"
                  "set title 'MPC solve time vs horizon: condensed (dense, ipopt) and sparse'\n"
                  "plot " + ", ".join(plots) + ", 1000 with lines dt 2 title '1 ms'\n")
        subprocess.run(["gnuplot"], input=script, text=True, check=True)
    print(f"\nplot: {png}")


if __name__ == "__main__":
    main()
