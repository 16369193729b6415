#!/usr/bin/env python3
"""make bench: what one start of rrcf costs, the binary (ONNX and PNG backends
as modules loaded on first use) beside rrcf_bench_linked (the same sources with
OpenCV and librsvg linked in, as before), interleaved round by round; medians
of ROUNDS rounds. Writes bench/start.md and bench/start.json.
Usage: /usr/bin/python3 bench/start.py BUILD_DIR"""
import datetime
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from run import machine  # bench/run.py: the processor's name

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
BINARIES = {"modules": os.path.join(BUILD, "rrcf"), "linked": os.path.join(BUILD, "bench", "rrcf_bench_linked")}
ROUNDS = 30
TMP = tempfile.mkdtemp(prefix="rrcf-bench-start-")
SPEC = "configs/taxi-v3.yaml"
REPORT = os.path.join(TMP, "report.json")

CASES = [  # (name, arguments)
    ("`rrcf --version`", ["--version"]),
    ("Taxi-v3 `explain`, `optimal.csv`", ["explain", "--spec", SPEC, "--policy", "policies/taxi-v3/optimal.csv",
                                          "--state", "0,1,2,1", "--format", "text"]),
    ("Taxi-v3 `explain`, `mlp-100.onnx`", ["explain", "--spec", SPEC, "--policy", "policies/taxi-v3/mlp-100.onnx",
                                           "--state", "0,1,2,1", "--format", "text"]),
    ("Taxi-v3 `render` to PNG", ["render", "--spec", SPEC, REPORT, "-o", os.path.join(TMP, "r.png"), "--overwrite"]),
]


def seconds_of(cmd):
    start = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if r.returncode != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}\n{r.stderr[-2000:]}")
    return elapsed


def measure():
    subprocess.run([BINARIES["modules"], *CASES[1][1][:-2], "--format", "json", "--output", REPORT], cwd=ROOT,
                   check=True)
    times = {(case, kind): [] for case, _ in CASES for kind in [*BINARIES, "floor"]}
    for r in range(ROUNDS):
        order = list(BINARIES.items()) if r % 2 == 0 else list(reversed(BINARIES.items()))
        for case, args in CASES:
            for kind, binary in order:
                times[(case, kind)].append(seconds_of([binary, *args]))
            times[(case, "floor")].append(seconds_of(["/bin/true"]))
    return {case: {kind: statistics.median(times[(case, kind)]) for kind in [*BINARIES, "floor"]} for case, _ in CASES}


def loaded_libraries(binary):
    r = subprocess.run(["ldd", binary], capture_output=True, text=True)
    return len([line for line in r.stdout.splitlines() if "=>" in line or line.strip().startswith("/")])


def write(results, libraries):
    floor = statistics.median(v["floor"] for v in results.values())
    lines = [f"# rrcf start — measured {datetime.date.today()} on {machine()} "
             f"({os.cpu_count()} cores)", "",
             f"Written by `bench/start.py` (`make bench`): wall time of one process, median of {ROUNDS} rounds, "
             "the two binaries interleaved in each round (alternating which goes first).", "",
             f"- **modules**: `build/rrcf`, which loads `lib/rrcf/rrcf-onnx.so` at its first network and "
             f"`rrcf-png.so` at its first PNG; {libraries['modules']} shared objects at start.",
             f"- **linked**: `build/bench/rrcf_bench_linked`, the same sources with both backends linked in "
             f"(the binary before the modules); {libraries['linked']} shared objects at start.",
             f"- Starting `/bin/true` takes {floor * 1e3:.1f} ms here (the floor of a process).", "",
             "| case | modules | linked | saved |", "|---|---|---|---|"]
    for case, v in results.items():
        lines.append(f"| {case} | {v['modules'] * 1e3:.1f} ms | {v['linked'] * 1e3:.1f} ms | "
                     f"{(v['linked'] - v['modules']) * 1e3:+.1f} ms |")
    lines += ["", "A network or a PNG still loads its own library when it is met; those rows save the other "
              "backend's libraries, which the linked binary loads too."]
    with open(os.path.join(ROOT, "bench", "start.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(ROOT, "bench", "start.json"), "w") as f:
        json.dump({"rounds": ROUNDS, "floor_s": floor, "libraries": libraries, "cases": results}, f, indent=1)


def main():
    for binary in BINARIES.values():
        if not os.path.exists(binary):
            raise SystemExit(f"{binary} is missing: make bench builds it")
    results = measure()
    write(results, {kind: loaded_libraries(binary) for kind, binary in BINARIES.items()})
    print(open(os.path.join(ROOT, "bench", "start.md")).read())


if __name__ == "__main__":
    main()
