#!/usr/bin/env python3
"""make bench: every case measured in this one run, beside its comparison, on
this machine; medians of 5 runs. Writes bench/results.md and bench/results.json.
Usage: /usr/bin/python3 bench/run.py BUILD_DIR   (python3-torch, python3-onnx, python3-numpy)
"""
import datetime
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
RRCF = os.path.join(BUILD, "rrcf")
INFER = os.path.join(BUILD, "bench", "rrcf_bench_inference")
CACHE = os.path.join(ROOT, "bench", ".cache")
SHARED = os.path.join(ROOT, "..", "shared", "reference", "taxi-v3")
SPEC = os.path.join(ROOT, "configs", "taxi-v3.yaml")
RUNS = 5
PY = sys.executable


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, **kw)
    if r.returncode not in (0, 3):
        raise SystemExit(f"failed: {' '.join(cmd)}\n{r.stderr}")
    return r


def median(values):
    return statistics.median(values)


def rrcf_stats(policy, state, *extra, spec=SPEC):
    r = run([RRCF, "explain", "--spec", spec, "--policy", policy, "--state", state, "--format", "json", *extra])
    return json.loads(r.stdout)


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def case_baseline():
    """1: the per-state Python baseline vs rrcf, same network, same seed, same work."""
    seed = "1,1,1,2"
    nets = [os.path.join(ROOT, "policies", "taxi-v3", f"mlp-{n}.onnx") for n in (0, 50, 100)]
    if os.path.exists(os.path.join(SHARED, "dqn-0.onnx")):
        nets.append(os.path.join(SHARED, "dqn-0.onnx"))
    rows = []
    for net in nets:
        log(f"case 1: {os.path.basename(net)}")
        base = [json.loads(run([PY, "bench/baseline_per_state.py", net, seed]).stdout) for _ in range(RUNS)]
        reps = [rrcf_stats(net, seed) for _ in range(RUNS)]
        never = [rrcf_stats(net, seed, "--materialize", "never") for _ in range(RUNS)]
        b = median([x["search_s"] for x in base])
        r = median([x["stats"]["materialize_s"] + x["stats"]["elapsed_s"] for x in reps])
        n = median([x["stats"]["elapsed_s"] for x in never])
        same = base[0]["region_size"] == reps[0]["region"]["size"] and base[0]["opened"] == reps[0]["stats"]["opened"]
        rows.append({"policy": os.path.relpath(net, ROOT), "states_opened": reps[0]["stats"]["opened"],
                     "region_size": reps[0]["region"]["size"], "same_result": same, "baseline_s": b,
                     "rrcf_s": r, "rrcf_never_materialize_s": n, "speedup": b / r, "speedup_never_materialize": b / n})
    # Tabular: rrcf on a table vs the baseline on the same policy as a network.
    pairs = [(os.path.join(ROOT, "policies", "taxi-v3", "mlp-100.onnx"), os.path.join(ROOT, "policies", "taxi-v3", "optimal.csv"))]
    if os.path.exists(os.path.join(SHARED, "dqn-0.onnx")):
        pairs.append((os.path.join(SHARED, "dqn-0.onnx"), os.path.join(SHARED, "dqn-0.state_action_mapping.yaml")))
    tabular = []
    for net, table in pairs:
        log(f"case 1: table {os.path.basename(table)}")
        base = median([json.loads(run([PY, "bench/baseline_per_state.py", net, seed]).stdout)["search_s"] for _ in range(RUNS)])
        tab = median([rrcf_stats(table, seed)["stats"]["elapsed_s"] for _ in range(RUNS)])
        tabular.append({"network": os.path.relpath(net, ROOT), "table": os.path.relpath(table, ROOT),
                        "baseline_network_s": base, "rrcf_s": tab, "speedup": base / tab})
    return {"seed": seed, "networks": rows, "tabular": tabular}


def case_inference():
    """2: rrcf's policy evaluation + search vs OpenCV DNN alone on the same visited states."""
    rows = []
    nets = [os.path.join(ROOT, "policies", "taxi-v3", "mlp-50.onnx")]
    if os.path.exists(os.path.join(SHARED, "dqn-0.onnx")):
        nets.append(os.path.join(SHARED, "dqn-0.onnx"))
    labels_p, labels_d = ["R", "G", "Y", "B", "InTaxi"], ["R", "G", "Y", "B"]
    for net in nets:
        log(f"case 2: {os.path.basename(net)}")
        rep = rrcf_stats(net, "1,1,1,2", "--region-output", "list")
        states = rep["region"]["states"] + [c["state"] for c in rep["counterfactuals"]["boundary"]]
        with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
            for s in states:
                f.write(f"{((s[0] * 5 + s[1]) * 5 + labels_p.index(s[2])) * 4 + labels_d.index(s[3])}\n")
            path = f.name
        pure = median([float(run([INFER, net, path, "1024", "7"]).stdout) for _ in range(RUNS)])
        os.unlink(path)
        reps = [rrcf_stats(net, "1,1,1,2") for _ in range(RUNS)]
        r = median([x["stats"]["materialize_s"] + x["stats"]["elapsed_s"] for x in reps])
        rows.append({"policy": os.path.relpath(net, ROOT), "visited": len(states), "inference_only_s": pure,
                     "rrcf_s": r, "ratio": r / pure})
    return rows


def peak_rss_kb(cmd):
    r = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}\n{r.stderr[-2000:]}")
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr).group(1))
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", r.stderr).group(1)
    parts = [float(p) for p in wall.split(":")]
    seconds = parts[-1] + 60 * (parts[-2] if len(parts) > 1 else 0) + 3600 * (parts[-3] if len(parts) > 2 else 0)
    return json.loads(r.stdout), rss, seconds


def case_scale():
    """3: exact search on synthetic 10^6..10^9-state tabular spaces, region output summary."""
    os.makedirs(CACHE, exist_ok=True)
    rows = []
    for k in (6, 7, 8, 9):
        spec, table = os.path.join(CACHE, f"grid{k}.yaml"), os.path.join(CACHE, f"grid{k}.npy")
        if not os.path.exists(table):
            log(f"case 3: generating 10^{k}")
            run([PY, "bench/make_space.py", str(k), CACHE])
        for jobs in ((1,) if k < 8 else (1, 2)):
            runs = RUNS if k < 9 else 3
            log(f"case 3: 10^{k} states, --jobs {jobs}, {runs} runs")
            results = [peak_rss_kb([RRCF, "explain", "--spec", spec, "--policy", table, "--state", ",".join("0" * k),
                                    "--format", "json", "--region-output", "summary", "--jobs", str(jobs)])
                       for _ in range(runs)]
            reps = [r[0] for r in results]
            search = median([r["stats"]["elapsed_s"] for r in reps])
            opened = reps[0]["stats"]["opened"]
            rows.append({"states": 10 ** k, "jobs": jobs, "runs": runs, "region_size": reps[0]["region"]["size"],
                         "region_fraction": reps[0]["region"]["size"] / 10 ** k, "opened": opened,
                         "search_s": search, "opened_per_s": opened / search,
                         "wall_s": median([r[2] for r in results]),
                         "peak_rss_mb": median([r[1] for r in results]) / 1024,
                         "table_mb": os.path.getsize(table) / 2 ** 20})
    return rows


def case_batch():
    """4: all 500 Taxi states with an ONNX policy: one batch vs one explain process per seed."""
    net = "policies/taxi-v3/mlp-50.onnx"
    seeds = [f"{x},{y},{p},{d}" for x in range(5) for y in range(5) for p in range(5) for d in range(4)]
    tmp = tempfile.mkdtemp()
    with open(os.path.join(tmp, "seeds.txt"), "w") as f:
        f.write("\n".join(seeds) + "\n")
    batch_times, process_times = [], []
    for i in range(RUNS):
        log(f"case 4: run {i + 1}/{RUNS}")
        out = os.path.join(tmp, f"out{i}")
        t = time.perf_counter()
        run([RRCF, "batch", "--spec", SPEC, "--policy", net, "--seeds", os.path.join(tmp, "seeds.txt"), "--out", out, "--quiet"])
        batch_times.append(time.perf_counter() - t)
        t = time.perf_counter()
        for s in seeds:
            run([RRCF, "explain", "--spec", SPEC, "--policy", net, "--state", s, "--format", "json",
                 "--output", os.path.join(tmp, "one.json"), "--overwrite"])
        process_times.append(time.perf_counter() - t)
    shutil.rmtree(tmp)
    b, p = median(batch_times), median(process_times)
    return {"policy": net, "seeds": len(seeds), "batch_s": b, "per_seed_processes_s": p, "speedup": p / b}


def verdict(ok):
    return "met" if ok else "**missed**"


def write(results):
    c1, c2, c3, c4 = results["baseline"], results["inference"], results["scale"], results["batch"]
    md = [f"# rrcf benchmark results", "",
          f"{results['date']} on {results['machine']}, {results['cores']} cores; medians of {RUNS} runs "
          "(3 for 10^9), all cases measured in this one run. Regenerate with `make bench`.", "",
          f"## 1. Per-state baseline vs rrcf (Taxi-v3, seed {c1['seed']})", "",
          "The baseline is a Python BFS asking the network (torch, from the ONNX weights) once per dequeued state, "
          "like the reference implementation. rrcf: policy evaluation (materialization) + search, after loading; "
          "`never`: no materialization, every layer's states asked in the search.", "",
          "| policy | opened | same result | baseline s | rrcf s | speedup | rrcf never s | speedup |", "|---|---|---|---|---|---|---|---|"]
    for r in c1["networks"]:
        md.append(f"| {r['policy']} | {r['states_opened']} | {r['same_result']} | {r['baseline_s']:.4f} | {r['rrcf_s']:.5f} | "
                  f"{r['speedup']:.0f}× | {r['rrcf_never_materialize_s']:.5f} | {r['speedup_never_materialize']:.0f}× |")
    md += ["", "Tabular: rrcf's search on a table vs the baseline on the same policy as a network:", "",
           "| table | network | baseline s | rrcf s | speedup |", "|---|---|---|---|---|"]
    for t in c1["tabular"]:
        md.append(f"| {t['table']} | {t['network']} | {t['baseline_network_s']:.4f} | {t['rrcf_s'] * 1e6:.0f} µs | {t['speedup']:.0f}× |")
    md += ["", f"Targets: ONNX ≥ 25×: {verdict(all(r['speedup'] >= 25 for r in c1['networks']))}; "
           f"tabular ≥ 1000×: {verdict(all(t['speedup'] >= 1000 for t in c1['tabular']))}.", "",
           "## 2. Overhead over pure inference", "",
           "rrcf (policy evaluation + search) vs OpenCV DNN alone on the same visited states in batches of 1024.", "",
           "| policy | states | inference only s | rrcf s | ratio |", "|---|---|---|---|---|"]
    for r in c2:
        md.append(f"| {r['policy']} | {r['visited']} | {r['inference_only_s']:.5f} | {r['rrcf_s']:.5f} | {r['ratio']:.2f} |")
    md += ["", f"Target ≤ 1.25×: {verdict(all(r['ratio'] <= 1.25 for r in c2))}.", "",
           "## 3. Tabular scale (exact mode, `--region-output summary`, memory-mapped uint8 .npy)", "",
           "| states | jobs | region | opened | search s | opened/s | wall s | peak RSS MB | table MB |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in c3:
        md.append(f"| 10^{len(str(r['states'])) - 1} | {r['jobs']} | {r['region_size']} ({100 * r['region_fraction']:.0f}%) | "
                  f"{r['opened']} | {r['search_s']:.2f} | {r['opened_per_s'] / 1e6:.1f} M | {r['wall_s']:.2f} | "
                  f"{r['peak_rss_mb']:.0f} | {r['table_mb']:.0f} |")
    e8 = next(r for r in c3 if r["states"] == 10 ** 8 and r["jobs"] == 1)
    e9 = next(r for r in c3 if r["states"] == 10 ** 9 and r["jobs"] == 2)
    md += ["", f"Targets: ≥ 20 M opened/s on one thread at 10^8: {verdict(e8['opened_per_s'] >= 20e6)} "
           f"({e8['opened_per_s'] / 1e6:.1f} M/s); 10^9 exact in ≤ 120 s wall with `--jobs 2`: {verdict(e9['wall_s'] <= 120)} "
           f"({e9['wall_s']:.0f} s); peak RSS ≤ 2 GB beyond the table: {verdict(e9['peak_rss_mb'] - e9['table_mb'] <= 2048)} "
           f"({e9['peak_rss_mb'] - e9['table_mb']:.0f} MB; RSS counts the table pages read).", "",
           "## 4. Batch with a shared cache vs one process per seed", "",
           f"All {c4['seeds']} Taxi-v3 states with `{c4['policy']}`: `rrcf batch` {c4['batch_s']:.2f} s vs "
           f"{c4['seeds']} `rrcf explain` processes {c4['per_seed_processes_s']:.2f} s: **{c4['speedup']:.0f}×**. "
           f"Target ≥ 10×: {verdict(c4['speedup'] >= 10)}.", ""]
    with open(os.path.join(ROOT, "bench", "results.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(ROOT, "bench", "results.json"), "w") as f:
        json.dump(results, f, indent=2)
        f.write("\n")


def machine():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main():
    started = time.perf_counter()
    results = {"date": datetime.date.today().isoformat(), "machine": machine(), "cores": os.cpu_count()}
    results["baseline"] = case_baseline()
    results["inference"] = case_inference()
    results["batch"] = case_batch()
    results["scale"] = case_scale()
    results["total_s"] = time.perf_counter() - started
    write(results)
    log(f"wrote bench/results.md and bench/results.json in {results['total_s']:.0f} s")


if __name__ == "__main__":
    main()
