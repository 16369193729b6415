#!/usr/bin/env python3
"""Part of make bench: the bounds engine against enumeration (the queue), one
core (taskset -c 0), on the corner networks of tools/corner_network.py:
(1) a 2x64 ReLU MLP over 12 factors of 10 values (10^12 states), (2) a 2x256
Tanh MLP over 9 factors (10^9 states). Each row: rrcf --engine bounds end to
end (median of 3), and the queue on the same seed for TIME_LIMIT seconds, its
rate of states explained, and the time it would take at that rate for the
space's states it must open (the region and its boundary): enumeration cannot
be run to the end here (days on one core), so that column is a projection
from a measured rate, said so. The bounds answer is checked against the
analytic one (region = space - corner, boundary, rho). Writes bench/bounds.md
and bench/bounds.json. (3) Where boxes do not pay: a random (untrained)
7->64->64->4 ReLU MLP over 10^7 states, whose decisions change everywhere:
both engines run to the end, the same answer, the queue faster; auto gives
the bounds engine up for the queue after its trial.
Usage: /usr/bin/python3 bench/bounds.py BUILD_DIR   (python3-torch, python3-onnx)
"""
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
RRCF = os.path.join(BUILD, "rrcf")
ONE_CORE = ["taskset", "-c", "0"]
TIME_LIMIT = 20
sys.path.insert(0, os.path.join(ROOT, "tools"))
import corner_network  # noqa: E402

# (label, factors, width, activation, seed, expected rho, targets: seconds for bounds, speed-up over enumeration)
CASES = [("2x64 ReLU, 12 factors (10^12 states)", 12, 64, "relu", [3] + [2] * 11, 13, 60, None),
         ("2x256 Tanh, 9 factors (10^9 states)", 9, 256, "tanh", [5] * 9, 36, None, 20)]


def explain(spec, model, seed, engine, *extra):
    out = tempfile.mktemp(suffix=".json")
    started = time.monotonic()
    r = subprocess.run(ONE_CORE + [RRCF, "explain", "--spec", spec, "--policy", model, "--state", seed, "--engine",
                                   engine, "--materialize", "never", "--output", out, *extra],
                       capture_output=True, text=True)
    wall = time.monotonic() - started
    if r.returncode != 0:
        raise SystemExit(f"rrcf failed: {r.stderr}")
    report = json.load(open(out))
    os.remove(out)
    return report, wall


def measure(label, factors, width, act, seed, rho, bounds_target, speedup_target, work):
    d = os.path.join(work, f"{factors}-{act}")
    corner_network.write(d, factors, 10, width, act)
    spec, model, state = os.path.join(d, "corner.yaml"), os.path.join(d, "corner.onnx"), ",".join(map(str, seed))
    runs = [explain(spec, model, state, "bounds") for _ in range(3)]
    report = runs[0][0]
    region, cf = report["region"], report["counterfactuals"]
    space = 10 ** factors
    assert region["size"] == space - 2 ** factors, region["size"]
    assert cf["boundary_size"] == 2 ** factors - 1 and cf["rho"] == rho, cf
    bounds_s = statistics.median(w for _, w in runs)
    queue, queue_wall = explain(spec, model, state, "queue", "--time-limit", str(TIME_LIMIT))
    rate = queue["stats"]["opened"] / queue["stats"]["elapsed_s"]
    projected = (region["size"] + cf["boundary_size"]) / rate
    row = {"case": label, "states": space, "region": region["size"], "boxes": len(region["boxes"]),
           "boundary": cf["boundary_size"], "rho": cf["rho"], "bounds_s": round(bounds_s, 3),
           "bounds_policy_queries": report["stats"]["policy_queries"],
           "queue_states_per_s": round(rate), "queue_measured_s": round(queue_wall, 1),
           "queue_projected_s": round(projected), "speedup": round(projected / bounds_s),
           "target_bounds_s": bounds_target, "target_speedup": speedup_target}
    print(f"{label}: bounds {bounds_s:.3f} s; queue {rate:,.0f} states/s -> {projected:,.0f} s projected", file=sys.stderr)
    return row


def random_network(work):
    """(spec, model): torch's default initialization, 7 factors of 10 values."""
    import torch
    torch.manual_seed(1)
    k = 7
    net = torch.nn.Sequential(torch.nn.Linear(k, 64), torch.nn.ReLU(), torch.nn.Linear(64, 64), torch.nn.ReLU(),
                              torch.nn.Linear(64, 4))
    model, spec = os.path.join(work, "random.onnx"), os.path.join(work, "random.yaml")
    torch.onnx.export(net, torch.zeros(1, k), model, input_names=["obs"], output_names=["q"],
                      dynamic_axes={"obs": {0: "n"}, "q": {0: "n"}})
    factors = "".join(f"  - {{name: x{i}, kind: numeric, range: [0, 9]}}\n" for i in range(k))
    with open(spec, "w") as f:
        f.write(f"name: random\nfactors:\n{factors}actions: [a, b, c, d]\nobservation:\n  encoding: factors\n"
                f"  scale: [{', '.join(['0.2'] * k)}]\n  offset: [{', '.join(['-1'] * k)}]\n  input: obs\n  output: q\n")
    return spec, model


def generic(work):
    spec, model = random_network(work)
    seed = ",".join(["5"] * 7)
    times, reports = {}, {}
    for engine in ("bounds", "queue", "auto"):
        reports[engine], times[engine] = explain(spec, model, seed, engine)
    same = all(reports["bounds"][k] == reports["queue"][k] == reports["auto"][k]
               for k in ("seed", "region", "counterfactuals", "complete"))
    assert same, "the engines disagree on the random network"
    row = {"case": "random 7x64x64x4 ReLU, 7 factors (10^7 states)", "states": 10 ** 7,
           "region": reports["queue"]["region"]["size"],
           "boundary": reports["queue"]["counterfactuals"]["boundary_size"],
           "bounds_s": round(times["bounds"], 2), "queue_s": round(times["queue"], 2), "auto_s": round(times["auto"], 2),
           "bounds_policy_queries": reports["bounds"]["stats"]["policy_queries"],
           "queue_policy_queries": reports["queue"]["stats"]["policy_queries"]}
    print(f"{row['case']}: bounds {row['bounds_s']} s, queue {row['queue_s']} s, auto {row['auto_s']} s", file=sys.stderr)
    return row


def main():
    with tempfile.TemporaryDirectory() as work:
        rows = [measure(*case, work) for case in CASES]
        random_row = generic(work)
    meta = {"date": datetime.date.today().isoformat(), "machine": platform.processor() or platform.machine(),
            "cores": "one (taskset -c 0)", "rrcf": RRCF}
    with open(os.path.join(ROOT, "bench", "bounds.json"), "w") as f:
        json.dump({"meta": meta, "rows": rows, "generic": random_row}, f, indent=2)
        f.write("\n")
    lines = ["# Certified boxes (--engine bounds) against enumeration", "",
             f"{meta['date']}, one core. Enumeration ran {TIME_LIMIT} s (`--time-limit`) for its rate; the time to "
             "open the region and its boundary at that rate is a projection, not a run.", "",
             "| case | region | boxes | ρ | bounds | queue rate | queue, projected | speed-up | target |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        target = f"≤ {r['target_bounds_s']} s" if r["target_bounds_s"] else f"≥ {r['target_speedup']}×"
        lines.append(f"| {r['case']} | {r['region']:,} | {r['boxes']} | {r['rho']} | {r['bounds_s']} s | "
                     f"{r['queue_states_per_s']:,}/s | {r['queue_projected_s']:,} s | {r['speedup']:,}× | {target} |")
    g = random_row
    lines += ["", "Where boxes do not pay, both engines run to the end (one run each, same answer):", "",
              "| case | region | boundary | bounds | queue | auto |", "|---|---|---|---|---|---|",
              f"| {g['case']} | {g['region']:,} | {g['boundary']:,} | {g['bounds_s']} s | {g['queue_s']} s | "
              f"{g['auto_s']} s |"]
    with open(os.path.join(ROOT, "bench", "bounds.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
