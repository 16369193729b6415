#!/usr/bin/env python3
"""Part of make bench: explaining a seed on one-byte tables of 10^8 states with
the fill, which takes a word of 64 states in one compare (Policy::action_word)
and asks only the boundary state by state; against the read bound, a streaming
read of the same table in the same run (NumPy's count_nonzero over the mapped
file), and, with --baseline BIN, another rrcf binary on the same tables (an
earlier commit's, built by hand). Two tables: a smooth 2-D one (10^4 x 10^4,
two actions split by a diagonal: a region of 5 * 10^7 states, a boundary of
10^4) and a noisy 4-D one (100^4, a state action 1 with probability 0.35: a
region of 6.5 * 10^7 states, a boundary of 3.5 * 10^7). Medians of 5 runs.
Writes bench/fill_words.md and bench/fill_words.json.
Usage: /usr/bin/python3 bench/fill_words.py BUILD_DIR [--baseline RRCF_BINARY]   (python3-numpy)
"""
import datetime
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith("--") else "build")
RRCF = os.path.join(BUILD, "rrcf")
BASELINE = sys.argv[sys.argv.index("--baseline") + 1] if "--baseline" in sys.argv else None
CACHE = os.path.join(ROOT, "bench", ".cache")
RUNS = 5
TARGET_READ = 8.0


def tables():
    os.makedirs(CACHE, exist_ok=True)
    cases = []
    spec, table = os.path.join(CACHE, "words2d.yaml"), os.path.join(CACHE, "words2d.npy")
    if not os.path.exists(table):
        x = np.arange(10 ** 4)
        np.save(table, (x[:, None] + x[None, :] > 10 ** 4).astype(np.uint8))
        with open(spec, "w") as f:
            f.write("name: words2d\nfactors:\n  - {name: x, kind: numeric, range: [0, 9999]}\n"
                    "  - {name: y, kind: numeric, range: [0, 9999]}\nactions: [a, b]\n")
    cases.append(("smooth 2-D, 10^8 states", spec, table, "100,100"))
    spec, table = os.path.join(CACHE, "words4d.yaml"), os.path.join(CACHE, "words4d.npy")
    if not os.path.exists(table):
        rng = np.random.default_rng(1)
        np.save(table, (rng.random((100,) * 4) < 0.35).astype(np.uint8))
        with open(spec, "w") as f:
            f.write("name: words4d\nfactors:\n" +
                    "".join(f"  - {{name: f{i}, kind: numeric, range: [0, 99]}}\n" for i in range(4)) +
                    "actions: [a, b]\n")
    cases.append(("noisy 4-D, 10^8 states", spec, table, "0,0,0,0"))
    return cases


def read_bound(table):
    data = np.load(table, mmap_mode="r")
    np.count_nonzero(data)  # in the page cache first, as the explain runs find it
    times = []
    for _ in range(RUNS):
        t0 = time.perf_counter()
        np.count_nonzero(data)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def explain(binary, spec, table, seed):
    r = subprocess.run([binary, "explain", "--spec", spec, "--policy", table, "--state", seed, "--region-output",
                        "summary", "--format", "json"], capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    rep = json.loads(r.stdout)
    return rep["stats"]["elapsed_s"], rep["region"]["size"], rep["counterfactuals"]["boundary_size"]


def main():
    rows = []
    for label, spec, table, seed in tables():
        print(f"fill_words: {label}", file=sys.stderr)
        bound = read_bound(table)
        ours, base = [], []
        for _ in range(RUNS):  # interleaved
            ours.append(explain(RRCF, spec, table, seed))
            if BASELINE:
                base.append(explain(BASELINE, spec, table, seed))
        row = {"table": label, "region": ours[0][1], "boundary": ours[0][2], "read_s": bound,
               "explain_s": statistics.median(t for t, _, _ in ours)}
        row["over_read"] = row["explain_s"] / bound
        if base:
            if (base[0][1], base[0][2]) != (ours[0][1], ours[0][2]):
                raise SystemExit(f"{label}: the baseline's answer differs")
            row["baseline_s"] = statistics.median(t for t, _, _ in base)
            row["speedup"] = row["baseline_s"] / row["explain_s"]
        rows.append(row)
    smooth = rows[0]
    md = ["# Tables 64 states at a time: the fill on one-byte tables", "",
          f"{datetime.date.today()}, {os.cpu_count()} cores, one thread (`--jobs 1`), `explain --region-output "
          "summary`, the search's `stats.elapsed_s`; medians of 5 interleaved runs. Read bound: NumPy's "
          "`count_nonzero` over the mapped table, in the same run." +
          (f" Baseline: `{BASELINE}`." if BASELINE else ""), "",
          "| table | region | boundary | read bound s | explain s | explain / read |" +
          (" baseline s | speedup |" if BASELINE else ""),
          "|---|---|---|---|---|---|" + ("---|---|" if BASELINE else "")]
    for r in rows:
        md.append(f"| {r['table']} | {r['region']} | {r['boundary']} | {r['read_s']:.4f} | {r['explain_s']:.4f} | "
                  f"{r['over_read']:.1f}× |" + (f" {r['baseline_s']:.4f} | **{r['speedup']:.2f}×** |" if base else ""))
    md += ["", f"Target: the smooth table within {TARGET_READ:g}× its read bound: "
           f"{'met' if smooth['over_read'] <= TARGET_READ else 'NOT met'} ({smooth['over_read']:.1f}×).", ""]
    with open(os.path.join(ROOT, "bench", "fill_words.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(ROOT, "bench", "fill_words.json"), "w") as f:
        json.dump({"date": str(datetime.date.today()), "baseline": BASELINE, "rows": rows}, f, indent=1)
    print("\n".join(md))


if __name__ == "__main__":
    main()
