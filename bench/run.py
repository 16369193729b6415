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


# Case 2b's runs, interleaved: (materialize, jobs).
NETWORK_RUNS = [("always", 1), ("always", 2), ("never", 1), ("never", 2)]


def case_network():
    """2b: a network over 10^6 states (bench/make_network.py: an MLP, 6 inputs, 2 x 64 hidden units).

    Materializing it (every state, in batches) with --jobs 1 and 2, and the
    queue asking only the states it opens (--materialize never), whose ratio to
    pure inference is its time over the materialized rate times the states opened."""
    os.makedirs(CACHE, exist_ok=True)
    spec, net = os.path.join(CACHE, "grid6.yaml"), os.path.join(CACHE, "net6.onnx")
    if not os.path.exists(spec):
        run([PY, "bench/make_space.py", "6", CACHE])
    if not os.path.exists(net):
        run([PY, "bench/make_network.py", "6", "64", net])
    got = {c: [] for c in NETWORK_RUNS}
    for r in range(RUNS):
        for materialize, jobs in NETWORK_RUNS:
            log(f"case 2b: --materialize {materialize} --jobs {jobs}, run {r + 1} of {RUNS}")
            got[(materialize, jobs)].append(rrcf_stats(net, "0,0,0,0,0,0", "--materialize", materialize, "--jobs",
                                                       str(jobs), "--region-output", "summary", spec=spec))
    rows = []
    for (materialize, jobs), reps in got.items():
        s = reps[0]["stats"]
        rows.append({"materialize": materialize, "jobs": jobs, "opened": s["opened"],
                     "materialize_s": median([x["stats"]["materialize_s"] for x in reps]),
                     "search_s": median([x["stats"]["elapsed_s"] for x in reps]),
                     "evaluations": s.get("evaluations")})
    return {"states": 10 ** 6, "network": os.path.relpath(net, ROOT), "rows": rows}


def peak_rss_kb(cmd):
    r = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}\n{r.stderr[-2000:]}")
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr).group(1))
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", r.stderr).group(1)
    parts = [float(p) for p in wall.split(":")]
    seconds = parts[-1] + 60 * (parts[-2] if len(parts) > 1 else 0) + 3600 * (parts[-3] if len(parts) > 2 else 0)
    return json.loads(r.stdout), rss, seconds


# Case 3's runs per size: (engine, jobs, runs). The queue is the engine before
# the fill, kept side by side up to 10^8 (fewer runs: it is no target); not at 10^9, where it took 53 s on one
# thread and 80 s on two (the bench of 2026-12-14), which make bench now spends
# on the 10^9-state atlas (bench/atlas.py) to stay within 15 minutes.
SCALE_RUNS = {6: [("queue", 1, 5), ("fill", 1, 5)], 7: [("queue", 1, 5), ("fill", 1, 5)],
              8: [("queue", 1, 3), ("queue", 2, 1), ("fill", 1, 5), ("fill", 2, 5)],
              9: [("fill", 1, 3), ("fill", 2, 3)]}


def case_scale():
    """3: exact search on synthetic 10^6..10^9-state tabular spaces, region output summary, both engines.

    The runs of one size are interleaved (one of each configuration in turn), so
    that a slow spell of this shared machine falls on all of them alike."""
    os.makedirs(CACHE, exist_ok=True)
    rows = []
    for k, configs in SCALE_RUNS.items():
        spec, table = os.path.join(CACHE, f"grid{k}.yaml"), os.path.join(CACHE, f"grid{k}.npy")
        if not os.path.exists(table):
            log(f"case 3: generating 10^{k}")
            run([PY, "bench/make_space.py", str(k), CACHE])
        results = {c: [] for c in configs}
        for r in range(max(runs for _, _, runs in configs)):
            for engine, jobs, runs in configs:
                if r >= runs:
                    continue
                log(f"case 3: 10^{k} states, {engine}, --jobs {jobs}, run {r + 1} of {runs}")
                results[(engine, jobs, runs)].append(peak_rss_kb(
                    [RRCF, "explain", "--spec", spec, "--policy", table, "--state", ",".join("0" * k), "--format",
                     "json", "--region-output", "summary", "--jobs", str(jobs), "--engine", engine]))
        for (engine, jobs, runs), got in results.items():
            reps = [r[0] for r in got]
            search = median([r["stats"]["elapsed_s"] for r in reps])
            opened = reps[0]["stats"]["opened"]
            rows.append({"states": 10 ** k, "engine": engine, "jobs": jobs, "runs": runs,
                         "region_size": reps[0]["region"]["size"],
                         "region_fraction": reps[0]["region"]["size"] / 10 ** k, "opened": opened,
                         "search_s": search, "opened_per_s": opened / search,
                         "wall_s": median([r[2] for r in got]),
                         "peak_rss_mb": median([r[1] for r in got]) / 1024,
                         "table_mb": os.path.getsize(table) / 2 ** 20})
    return rows


def case_two_at_once():
    """3b: what two cores give this machine: two independent one-thread fills at 10^8 at once, vs one alone.

    The ceiling for `--jobs 2` on memory-bound work: the slower of the pair against a run alone."""
    spec, table = os.path.join(CACHE, "grid8.yaml"), os.path.join(CACHE, "grid8.npy")
    cmd = [RRCF, "explain", "--spec", spec, "--policy", table, "--state", ",".join("0" * 8), "--format", "json",
           "--region-output", "summary", "--engine", "fill", "--jobs", "1"]
    alone, pair = [], []
    for r in range(RUNS):
        log(f"case 3b: one alone and two at once, run {r + 1} of {RUNS}")
        alone.append(json.loads(run(cmd).stdout)["stats"]["elapsed_s"])
        procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, cwd=ROOT) for _ in range(2)]
        pair.append(max(json.loads(p.communicate()[0])["stats"]["elapsed_s"] for p in procs))
    return {"alone_s": median(alone), "slower_of_two_s": median(pair),
            "throughput_of_two": 2 * median(alone) / median(pair)}


# Case 4's 500 processes take 40 s a run: medians of 3 of them keep make bench
# within 15 minutes beside the 10^9-state atlas.
PROCESS_RUNS = 3


def case_batch():
    """4: all 500 Taxi states with an ONNX policy: one batch (medians of 5) vs one explain process per seed (of 3)."""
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
        if i >= PROCESS_RUNS:
            continue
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
    c3b = results["two_at_once"]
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
    dqn = [r for r in c2 if "dqn" in r["policy"]]
    md += ["", f"Target ≤ 1.25×: {verdict(all(r['ratio'] <= 1.25 for r in c2))} for all"
           + (f"; the Taxi-v3 DQN: {verdict(all(r['ratio'] <= 1.25 for r in dqn))}" if dqn else "")
           + " (under a millisecond, rrcf's fixed costs and the states it asks beyond those visited weigh).", ""]
    net = results["network"]
    by = {(r["materialize"], r["jobs"]): r for r in net["rows"]}
    m1, m2, n1, n2 = by[("always", 1)], by[("always", 2)], by[("never", 1)], by[("never", 2)]
    per_state = m1["materialize_s"] / net["states"]
    md += ["## 2b. A network over 10^6 states", "",
           f"`{net['network']}` (bench/make_network.py) on `grid6`, seed 0,…,0, exact mode. `always`: the whole "
           "table computed first (the time given is that); `never`: the queue asks the states it opens, layer by "
           "layer (the search time).", "",
           "| materialize | jobs | opened | materialize s | search s |", "|---|---|---|---|---|"]
    for r in net["rows"]:
        md.append(f"| {r['materialize']} | {r['jobs']} | {r['opened']} | {r['materialize_s']:.3f} | "
                  f"{r['search_s']:.3f} |")
    md += ["", f"Materializing with `--jobs 2`: **{m1['materialize_s'] / m2['materialize_s']:.2f}×** `--jobs 1` "
           "(two network instances, each on one thread). The queue without materializing: "
           f"{n1['search_s']:.3f} s, {n1['search_s'] / (per_state * n1['opened']):.2f}× pure inference of the states "
           f"it opens (at the materialized rate); with `--jobs 2` {n2['search_s']:.3f} s, "
           f"**{n1['search_s'] / n2['search_s']:.2f}×** (layers opened in parallel, each thread on its own network "
           "instance, each state asked once).", "",
           "## 3. Tabular scale (exact mode, `--region-output summary`, memory-mapped uint8 .npy)", "",
           "Both engines (`--engine queue`: metric order, `fill`: the bitset flood fill that `auto` picks here); "
           "medians of the runs, interleaved. opened = region + boundary states, the same for both.", "",
           "| states | engine | jobs | runs | region | opened | search s | opened/s | wall s | peak RSS MB | table MB |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in c3:
        md.append(f"| 10^{len(str(r['states'])) - 1} | {r['engine']} | {r['jobs']} | {r['runs']} | "
                  f"{r['region_size']} ({100 * r['region_fraction']:.0f}%) | "
                  f"{r['opened']} | {r['search_s']:.2f} | {r['opened_per_s'] / 1e6:.1f} M | {r['wall_s']:.2f} | "
                  f"{r['peak_rss_mb']:.0f} | {r['table_mb']:.0f} |")

    def row(states, engine, jobs):
        return next(r for r in c3 if r["states"] == states and r["engine"] == engine and r["jobs"] == jobs)
    f8, f8j2, f9 = row(10 ** 8, "fill", 1), row(10 ** 8, "fill", 2), row(10 ** 9, "fill", 2)
    q8 = row(10 ** 8, "queue", 1)
    speedup2 = f8["search_s"] / f8j2["search_s"]
    speedup9 = row(10 ** 9, "fill", 1)["search_s"] / f9["search_s"]
    beyond9 = f9["peak_rss_mb"] - f9["table_mb"]
    md += ["", f"Targets: 10^8 on one thread ≤ 2.5 s with ≥ 30 M states/s: "
           f"{verdict(f8['search_s'] <= 2.5 and f8['opened_per_s'] >= 30e6)} ({f8['search_s']:.2f} s search, "
           f"{f8['wall_s']:.2f} s wall, {f8['opened_per_s'] / 1e6:.0f} M/s; the queue {q8['search_s']:.2f} s); "
           f"`--jobs 2` ≥ 1.6× `--jobs 1` at 10^8 and 10^9: {verdict(speedup2 >= 1.6 and speedup9 >= 1.6)} "
           f"({speedup2:.2f}× and {speedup9:.2f}×, search); "
           f"10^9 with `--jobs 2` ≤ 25 s wall: {verdict(f9['wall_s'] <= 25)} ({f9['wall_s']:.1f} s); "
           f"peak RSS at 10^9 ≤ 1 GB beyond the table: {verdict(beyond9 <= 1024)} ({beyond9:.0f} MB; RSS counts "
           f"the table pages read).", "",
           f"What two cores give here: two independent one-thread fills at 10^8 started together take "
           f"{c3b['slower_of_two_s']:.2f} s (the slower) against {c3b['alone_s']:.2f} s for one alone, so two "
           f"threads of this memory-bound work can at best do {c3b['throughput_of_two']:.2f}× the work of one; "
           f"`--jobs 2` reaches {speedup2:.2f}×.", "",
           "## 4. Batch with a shared cache vs one process per seed", "",
           f"All {c4['seeds']} Taxi-v3 states with `{c4['policy']}`: `rrcf batch` {c4['batch_s']:.2f} s vs "
           f"{c4['seeds']} `rrcf explain` processes {c4['per_seed_processes_s']:.2f} s (medians of {RUNS} and "
           f"{PROCESS_RUNS} runs): **{c4['speedup']:.0f}×**. "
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
    results["network"] = case_network()
    results["batch"] = case_batch()
    results["scale"] = case_scale()
    results["two_at_once"] = case_two_at_once()
    results["total_s"] = time.perf_counter() - started
    write(results)
    log(f"wrote bench/results.md and bench/results.json in {results['total_s']:.0f} s")


if __name__ == "__main__":
    main()
