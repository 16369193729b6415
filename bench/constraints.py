#!/usr/bin/env python3
"""Part of make bench: what constraints, the metric walk (--cf-search ball) and
--target cost, measured side by side on the synthetic 10^7-state table of
bench/make_space.py; medians of 5 runs. Writes bench/constraints.md and .json.
Usage: /usr/bin/python3 bench/constraints.py BUILD_DIR   (python3-numpy)
"""
import datetime
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
RRCF = os.path.join(BUILD, "rrcf")
CACHE = os.path.join(ROOT, "bench", ".cache")
RUNS = 5
K = 7
CONSTRAINTS = "constraints:\n  - c0 + c1 <= 15\n  - \"!(c4 == 9 && c5 == 9)\"\nforbid:\n  - {c2: 5, c3: 5}\n"


def explain(spec, table, *extra):
    r = subprocess.run([RRCF, "explain", "--spec", spec, "--policy", table, "--state", ",".join("0" * K), "--format", "json",
                        "--region-output", "summary", *extra], capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    return json.loads(r.stdout)


def main():
    spec, table = os.path.join(CACHE, f"grid{K}.yaml"), os.path.join(CACHE, f"grid{K}.npy")
    if not os.path.exists(table):
        subprocess.run([sys.executable, "bench/make_space.py", str(K), CACHE], check=True, cwd=ROOT)
    constrained = os.path.join(CACHE, f"grid{K}-constrained.yaml")
    with open(spec) as f, open(constrained, "w") as g:
        g.write(f.read() + CONSTRAINTS)
    cases = [
        ("exact, no constraints", spec, []),
        ("exact, 2 constraints + 1 forbid", constrained, []),
        ("exact + --cf-search ball, constrained", constrained, ["--cf-search", "ball"]),
        ("exact + --target C, constrained", constrained, ["--target", "C"]),
        ("cutoff + --target C, constrained", constrained, ["--mode", "cutoff", "--target", "C"]),
        ("cutoff + --cf-search ball, constrained", constrained, ["--mode", "cutoff", "--cf-search", "ball"]),
    ]
    rows = []
    for name, s, extra in cases:
        reps = [explain(s, table, *extra) for _ in range(RUNS)]
        walk = [r["stats"]["walk"]["elapsed_s"] for r in reps if r["stats"]["walk"]]
        r = reps[0]
        rows.append({"case": name, "search_s": statistics.median(x["stats"]["elapsed_s"] for x in reps),
                     "walk_s": statistics.median(walk) if walk else None, "region": r["region"]["size"],
                     "visited": r["stats"]["visited"], "rho": r["counterfactuals"]["rho"],
                     "metric_minimal": r["counterfactuals"]["metric_minimal"],
                     "walk_opened": r["stats"]["walk"]["opened"] if r["stats"]["walk"] else None,
                     "target": r["targets"][0]["distance"] if r["targets"] else None})
        print(rows[-1], file=sys.stderr)
    base = rows[0]["search_s"]
    lines = [f"# Constraints, metric walk and targets ({datetime.date.today()}, 10^{K} states, medians of {RUNS})", "",
             "| case | region search s | ×unconstrained | walk s | region | visited | ρ | metric-minimal | walk opened | target distance |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        walk = "—" if r["walk_s"] is None else f"{r['walk_s']:.4f}"
        lines.append(f"| {r['case']} | {r['search_s']:.3f} | {r['search_s'] / base:.2f} | {walk} | {r['region']:,} | "
                     f"{r['visited']:,} | {r['rho']} | {r['metric_minimal']} | {r['walk_opened'] or '—'} | {r['target'] or '—'} |")
    with open(os.path.join(ROOT, "bench", "constraints.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(ROOT, "bench", "constraints.json"), "w") as f:
        json.dump(rows, f, indent=1)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
