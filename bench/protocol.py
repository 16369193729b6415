#!/usr/bin/env python3
"""Part of make bench: the process-policy protocol's throughput. Every state of
a 2^22-state space asked once, 1024 at a time (and at other batch sizes),
through rrcf's process policy and its cache (bench/process_protocol.cpp), of
two programs: bench/policies/trivial.py, which answers without decoding (the
protocol alone), and bench/policies/helper_constant.py, which goes through
python/rrcf_policy.py's serve() (the helper's own cost). Medians of 5 runs, each
with a fresh program. Writes bench/protocol.md and bench/protocol.json.
Usage: /usr/bin/python3 bench/protocol.py BUILD_DIR
"""
import datetime
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
BENCH = os.path.join(BUILD, "bench", "rrcf_bench_protocol")
TARGET = 20e6  # states per second at batch 1024 (issue 34; 2e6 before)


def rate(program, batch):
    r = subprocess.run([BENCH, f"exec:{sys.executable} {program}", str(batch), "5"], capture_output=True, text=True,
                       cwd=ROOT)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    return float(r.stdout)


def main():
    rows = []
    for program in ("bench/policies/trivial.py", "bench/policies/helper_constant.py"):
        for batch in (64, 1024, 16384):
            rows.append({"program": program, "batch": batch, "states_per_s": rate(program, batch)})
            print(f"protocol: {program} batch {batch}: {rows[-1]['states_per_s'] / 1e6:.1f} M states/s",
                  file=sys.stderr)
    at_target = next(r for r in rows if r["program"].endswith("trivial.py") and r["batch"] == 1024)
    ok = at_target["states_per_s"] >= TARGET
    md = ["# Process-policy protocol throughput", "",
          f"{datetime.date.today().isoformat()}, {os.cpu_count()} cores; 2^22 states (4 factors), each asked once "
          "through rrcf's process policy and its cache; medians of 5 runs. Regenerate with `make bench`.", "",
          "| program | batch | states/s | µs per state |", "|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['program']} | {r['batch']} | {r['states_per_s'] / 1e6:.1f} M | {1e6 / r['states_per_s']:.3f} |")
    md += ["", f"Target ≥ {TARGET / 1e6:.0f} M states/s ({1e6 / TARGET:.2f} µs per state) at batch 1024 with the "
           f"trivial program: {'met' if ok else '**missed**'} ({at_target['states_per_s'] / 1e6:.1f} M states/s).", ""]
    with open(os.path.join(ROOT, "bench", "protocol.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(ROOT, "bench", "protocol.json"), "w") as f:
        json.dump(rows, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
