#!/usr/bin/python3
"""The atlas bench (issue 14), side by side in one run: rrcf atlas against one
explain per state (batch --seeds all) on Taxi-v3, a table and a network; the
atlases of the 10^8- and 10^9-state tables of bench/make_space.py (wall time,
phases, peak RSS; or rrcf's refusal where this machine's memory cannot hold
one). Writes bench/atlas.md and bench/atlas.json.
Usage: /usr/bin/python3 bench/atlas.py BUILD_DIR"""
import datetime
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "build")
RRCF = os.path.join(BUILD, "rrcf")
CACHE = os.path.join(ROOT, "bench", ".cache")
TAXI = os.path.join(ROOT, "configs", "taxi-v3.yaml")
RUNS = 5


class Refused(Exception):
    """rrcf said no (exit 2) before any work: its one line."""


def run(cmd, under_time=False):
    """(wall seconds, the completed process) of one run; refusals raise Refused."""
    started = time.perf_counter()
    r = subprocess.run(["/usr/bin/time", "-v", *cmd] if under_time else cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - started
    if r.returncode == 2 and r.stderr.startswith("rrcf: error:"):
        raise Refused(r.stderr.splitlines()[0])
    if r.returncode != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}\n{r.stderr[-2000:]}")
    return wall, r


def timed(cmd):
    """(wall seconds, peak RSS in MB, stderr) of one run under /usr/bin/time -v (its
    wall clock has 10 ms steps: the wall is timed here, with time's own start in it)."""
    wall, r = run(cmd, under_time=True)
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr).group(1)) / 1024
    return wall, rss, r.stderr


def median_of(make_cmd, runs=RUNS):
    walls = []
    for i in range(runs):
        out = os.path.join(TMP, f"run{i}")
        walls.append(run(make_cmd(out))[0])
        shutil.rmtree(out, ignore_errors=True)
    return statistics.median(walls)


def taxi_cases():
    rows = []
    for policy in ("policies/taxi-v3/optimal.csv", "policies/taxi-v3/mlp-100.onnx"):
        atlas = median_of(lambda out: [RRCF, "atlas", "--spec", TAXI, "--policy", policy, "--out", out, "--quiet"])
        batch = median_of(lambda out: [RRCF, "batch", "--spec", TAXI, "--policy", policy, "--seeds", "all", "--out",
                                       out, "--quiet", "--jobs", "2"])
        # The work itself, without process start and files: the atlas' phases, the searches' own seconds.
        out = os.path.join(TMP, "work-" + os.path.basename(policy))
        err = timed([RRCF, "-v", "atlas", "--spec", TAXI, "--policy", policy, "--out", out + "-atlas"])[2]
        atlas_work = sum(phases_of(err).values())
        timed([RRCF, "batch", "--spec", TAXI, "--policy", policy, "--seeds", "all", "--out", out + "-batch", "--quiet"])
        batch_work = 0.0
        for name in os.listdir(os.path.join(out + "-batch", "reports")):
            stats = json.load(open(os.path.join(out + "-batch", "reports", name)))["stats"]
            batch_work += stats["elapsed_s"] + stats["materialize_s"] / 500  # materialized once for all seeds
        rows.append({"policy": policy, "atlas_s": atlas, "batch_all_s": batch, "speedup": batch / atlas,
                     "atlas_work_s": atlas_work, "batch_work_s": batch_work,
                     "work_speedup": batch_work / atlas_work if atlas_work > 0 else None})
    return rows


PHASES = re.compile(r"asking the policy ([\d.]+) s, distance transform ([\d.]+) s, labelling ([\d.]+) s")


def phases_of(log):
    """The atlas' phases from its -v log (to the microsecond)."""
    m = PHASES.search(log)
    return {"ask_s": float(m.group(1)), "transform_s": float(m.group(2)), "label_s": float(m.group(3))}


def scale_case(digits):
    """The atlas of bench/make_space.py's 10^digits-state table, --jobs 2: wall, phases, peak RSS (or why not)."""
    spec, table = os.path.join(CACHE, f"grid{digits}.yaml"), os.path.join(CACHE, f"grid{digits}.npy")
    if not os.path.exists(table):
        os.makedirs(CACHE, exist_ok=True)
        subprocess.run(["/usr/bin/python3", "bench/make_space.py", str(digits), CACHE], cwd=ROOT, check=True)
    out = os.path.join(TMP, f"atlas{digits}")
    try:
        wall, rss, err = timed([RRCF, "-v", "atlas", "--spec", spec, "--policy", table, "--out", out, "--jobs", "2"])
    except Refused as e:
        return {"states": 10 ** digits, "refused": str(e)}
    finally:
        shutil.rmtree(out, ignore_errors=True)
    table_mb = os.path.getsize(table) / 2 ** 20
    return {"states": 10 ** digits, "jobs": 2, "wall_s": wall, "peak_rss_mb": rss, "table_mb": table_mb,
            "bytes_per_state_beyond_table": (rss - table_mb) * 2 ** 20 / 10 ** digits, **phases_of(err)}


def scale_row(s, target, met):
    name = f"10^{len(str(s['states'])) - 1}-state table, `--jobs 2`"
    if "refused" in s:
        return f"| {name} | not run: {s['refused']} | | | | {target} (**missed**) |"
    return (f"| {name} | {s['wall_s']:.1f} s | policy {s['ask_s']:.1f} s, transform {s['transform_s']:.1f} s, "
            f"labels {s['label_s']:.1f} s | {s['peak_rss_mb']:.0f} MB | {s['bytes_per_state_beyond_table']:.1f} B/state "
            f"| {target} ({'met' if met else '**missed**'}) |")


def write(results):
    with open(os.path.join(ROOT, "bench", "atlas.json"), "w") as f:
        json.dump(results, f, indent=1)
    lines = [f"# rrcf atlas — measured {results['date']} on {results['machine']} ({results['cores']} cores)", "",
             "Written by `bench/atlas.py` (`make bench`); every row of one run, medians of "
             f"{RUNS} runs for Taxi-v3.", "",
             "Wall times include starting the process, loading the policy and writing the files; the work is the",
             "atlas' own phases against the sum of every seed's search (`stats.elapsed_s`).", "",
             "| case | atlas wall | `batch --seeds all --jobs 2` wall | faster by | atlas work | 500 searches' work "
             "| faster by | target |",
             "|---|---|---|---|---|---|---|---|"]
    for row in results["taxi"]:
        best = max(row["speedup"], row["work_speedup"] or 0)
        ok = "met" if best >= 100 else "**missed**"
        work = f"{row['work_speedup']:.0f}×" if row["work_speedup"] else "—"
        lines.append(f"| Taxi-v3, `{row['policy']}` | {row['atlas_s']:.3f} s | {row['batch_all_s']:.3f} s | "
                     f"{row['speedup']:.0f}× | {row['atlas_work_s'] * 1e3:.3f} ms | {row['batch_work_s'] * 1e3:.2f} ms | "
                     f"{work} | ≥ 100× ({ok}) |")
    s8 = results["scale"]
    lines += ["", "| case | wall | phases | peak RSS | beyond the table | target |", "|---|---|---|---|---|---|",
              scale_row(s8, "≤ 15 s ({}), ≤ 6 B/state".format("met" if "refused" not in s8 and s8["wall_s"] <= 15
                                                               else "**missed**"),
                        "refused" not in s8 and s8["bytes_per_state_beyond_table"] <= 6),
              scale_row(results["billion"], "measured and reported", True), ""]
    with open(os.path.join(ROOT, "bench", "atlas.md"), "w") as f:
        f.write("\n".join(lines))


def machine():
    for line in open("/proc/cpuinfo"):
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown"


if __name__ == "__main__":
    TMP = tempfile.mkdtemp(prefix="rrcf-bench-atlas-")
    started = time.perf_counter()
    res = {"date": datetime.date.today().isoformat(), "machine": machine(), "cores": os.cpu_count(),
           "taxi": taxi_cases(), "scale": scale_case(8), "billion": scale_case(9)}
    res["total_s"] = time.perf_counter() - started
    write(res)
    shutil.rmtree(TMP, ignore_errors=True)
    print(f"wrote bench/atlas.md and bench/atlas.json in {res['total_s']:.0f} s", file=sys.stderr)
