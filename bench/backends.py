#!/usr/bin/env python3
"""Part of make bench: the two network runtimes side by side, on one core
(taskset -c 0). (1) The runtimes alone (bench/backends.cpp): OpenCV DNN and
the native evaluator running each network on every state of its spec, 1024
states a call, the inputs encoded before timing. (2) rrcf with each runtime:
explaining a Taxi seed (the 500 states materialized, then the search) and
materializing the 10^6-state MLP, against the native evaluator alone on the
same states. Medians of 5 interleaved runs. Writes bench/backends.md and
bench/backends.json.
Usage: /usr/bin/python3 bench/backends.py BUILD_DIR   (python3-onnx, python3-numpy for the MLP)
"""
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
RRCF = os.path.join(BUILD, "rrcf")
BENCH = os.path.join(BUILD, "bench", "rrcf_bench_backends")
CACHE = os.path.join(ROOT, "bench", ".cache")
SHARED = os.path.join(ROOT, "..", "shared", "reference", "taxi-v3")
TAXI = os.path.join(ROOT, "configs", "taxi-v3.yaml")
RUNS = 5
ONE_CORE = ["taskset", "-c", "0"]
TARGET_SPEEDUP, TARGET_SEARCH = 3.0, 1.25


def run(cmd):
    r = subprocess.run(ONE_CORE + cmd, capture_output=True, text=True, cwd=ROOT)
    if r.returncode not in (0, 3):
        raise SystemExit(f"failed: {' '.join(cmd)}\n{r.stderr}")
    return r.stdout


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def networks():
    """(label, spec, model, a seed) of each case; the MLP is written by bench/make_network.py."""
    os.makedirs(CACHE, exist_ok=True)
    spec, net = os.path.join(CACHE, "grid6.yaml"), os.path.join(CACHE, "net6.onnx")
    if not os.path.exists(spec):
        subprocess.run([sys.executable, "bench/make_space.py", "6", CACHE], cwd=ROOT, check=True)
    if not os.path.exists(net):
        subprocess.run([sys.executable, "bench/make_network.py", "6", "64", net], cwd=ROOT, check=True)
    cases = [("MLP 6→64→64→3, 10^6 states", spec, net, "0,0,0,0,0,0"),
             ("Taxi mlp-100, 500→64→6", TAXI, os.path.join(ROOT, "policies", "taxi-v3", "mlp-100.onnx"), "0,1,2,1")]
    if os.path.exists(os.path.join(SHARED, "dqn-0.onnx")):
        cases.append(("Taxi dqn-0, 500→256→256→6", TAXI, os.path.join(SHARED, "dqn-0.onnx"), "1,1,1,2"))
    return cases


def runtimes_alone(spec, model):
    out = dict(line.split() for line in run([BENCH, spec, model, "1024", str(RUNS)]).splitlines())
    return float(out["opencv"]), float(out["native"]), float(out["max_difference"])


def rrcf_seconds(spec, model, seed, backend):
    """materialize_s + the search's elapsed_s of one explain (every state materialized first)."""
    rep = json.loads(run([RRCF, "explain", "--spec", spec, "--policy", model, "--state", seed, "--backend", backend,
                          "--materialize", "always", "--region-output", "summary", "--format", "json"]))
    return rep["stats"]["materialize_s"] + rep["stats"]["elapsed_s"]


def main():
    rows = []
    for label, spec, model, seed in networks():
        log(f"backends: {label}")
        cv, native, diff = runtimes_alone(spec, model)
        times = {"opencv": [], "native": []}
        for _ in range(RUNS):
            for backend in times:
                times[backend].append(rrcf_seconds(spec, model, seed, backend))
        rows.append({"network": label, "model": os.path.relpath(model, ROOT), "opencv_alone_s": cv,
                     "native_alone_s": native, "speedup": cv / native, "max_output_difference": diff,
                     "rrcf_opencv_s": statistics.median(times["opencv"]),
                     "rrcf_native_s": statistics.median(times["native"])})
        rows[-1]["rrcf_over_native_alone"] = rows[-1]["rrcf_native_s"] / native
    speed_ok = all(r["speedup"] >= TARGET_SPEEDUP for r in rows)
    dqn = next((r for r in rows if "dqn-0" in r["network"]), None)
    search_ok = dqn is not None and dqn["rrcf_over_native_alone"] <= TARGET_SEARCH
    md = ["# Network runtimes: OpenCV DNN and the native evaluator", "",
          f"Measured {datetime.date.today()} on {platform.machine()}, {os.cpu_count()} cores, every run pinned to "
          "core 0 (`taskset -c 0`), one thread per runtime; medians of 5 interleaved runs. *Alone*: the runtime on "
          "every state of the spec, 1024 a call, inputs encoded before timing (bench/backends.cpp). *rrcf*: one "
          "`explain --materialize always` (every state asked through the cache, then the search): "
          "`stats.materialize_s + stats.elapsed_s`.", "",
          "| network | OpenCV alone s | native alone s | speedup | rrcf, OpenCV s | rrcf, native s | rrcf / native alone "
          "| largest output difference |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['network']} | {r['opencv_alone_s']:.5f} | {r['native_alone_s']:.5f} | **{r['speedup']:.2f}×** "
                  f"| {r['rrcf_opencv_s']:.5f} | {r['rrcf_native_s']:.5f} | {r['rrcf_over_native_alone']:.2f} "
                  f"| {r['max_output_difference']:.2g} |")
    md += ["", f"Targets: native ≥ {TARGET_SPEEDUP:g}× OpenCV DNN alone on every network: "
           f"{'met' if speed_ok else 'NOT met'}; Taxi dqn-0 through rrcf within {TARGET_SEARCH}× of the native "
           f"evaluator alone: {'met' if search_ok else ('NOT met' if dqn else 'not measured (no ../shared)')}.", ""]
    with open(os.path.join(ROOT, "bench", "backends.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(ROOT, "bench", "backends.json"), "w") as f:
        json.dump({"date": str(datetime.date.today()), "rows": rows, "speed_target_met": speed_ok,
                   "search_target_met": search_ok}, f, indent=1)
    print("\n".join(md))


if __name__ == "__main__":
    main()
