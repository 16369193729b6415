#!/usr/bin/env python3
"""Part of make bench (when the Python package is installed, as `make test` does
into BUILD/python-venv): a Python callable asked by `rrcf.explain` beside the
same lookup as a process policy (`exec:`, python/rrcf_policy.py's serve with
NumPy arrays) and the table itself, from the CLI and from Python, on
bench/make_space.py's 10^6-state table (seed 0,...,0: a region of about 70% of
the space, every state asked once), batch 1024, interleaved, medians of ROUNDS
rounds. The rate is the states asked over the search's own time
(stats.elapsed_s). Target (issue 31): the callable at least as fast as the
process protocol and at least 4.5 M states/s; Python's explain on a table
within 10% of the CLI's search time. Writes bench/python.md and bench/python.json.
Usage: BUILD/python-venv/bin/python bench/python.py BUILD_DIR"""
import datetime
import json
import os
import statistics
import subprocess
import sys
import tempfile

import numpy as np
import rrcf

from run import machine  # bench/run.py: the processor's name

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
RRCF = os.path.join(BUILD, "rrcf")
ROUNDS = 5
TMP = tempfile.mkdtemp(prefix="rrcf-bench-python-", dir=BUILD)
SPEC, TABLE = os.path.join(TMP, "grid6.yaml"), os.path.join(TMP, "grid6.npy")
SEED = "0,0,0,0,0,0"
STRIDES = 10 ** np.arange(5, -1, -1)
PROGRAM = f"""
import sys
import numpy as np
sys.path.insert(0, {os.path.join(ROOT, 'python')!r})
from rrcf_policy import serve
table = np.load({TABLE!r})
strides = 10 ** np.arange(5, -1, -1)
serve(lambda states, space: table[states.astype(np.int64) @ strides], numpy=True)
"""


def cli(policy):
    r = subprocess.run([RRCF, "explain", "--spec", SPEC, "--policy", policy, "--state", SEED, "--format", "json",
                        "--materialize", "never"], capture_output=True, text=True, check=True)
    return json.loads(r.stdout)


def main():
    subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "bench", "make_space.py"), "6", TMP], check=True)
    table = np.load(TABLE).astype(np.int64)
    program = os.path.join(TMP, "lookup.py")
    open(program, "w").write(PROGRAM)
    spec = rrcf.Spec.load(SPEC)
    cases = {
        "callable (rrcf.explain)": lambda: rrcf.explain(spec, lambda p: table[p @ STRIDES], SEED),
        "process policy (rrcf explain exec:)": lambda: cli(f"exec:/usr/bin/python3 {program}"),
        "table (rrcf explain)": lambda: cli(TABLE),
        "table (rrcf.explain)": lambda: rrcf.explain(spec, TABLE, SEED),
    }
    seconds = {name: [] for name in cases}
    asked = {}
    for r in range(ROUNDS):
        for name in (list(cases) if r % 2 == 0 else list(reversed(cases))):
            report = cases[name]()
            seconds[name].append(report["stats"]["elapsed_s"])
            asked[name] = report["stats"]["policy_queries"]
            if name.startswith("callable"):
                answer = report["region"]["size"], report["counterfactuals"]["rho"]
            elif name.startswith("process"):
                check = report["region"]["size"], report["counterfactuals"]["rho"]
                if check != answer:
                    raise SystemExit(f"the callable and the program disagree: {answer} vs {check}")
    median = {name: statistics.median(v) for name, v in seconds.items()}
    rate = {name: asked[name] / median[name] for name in cases}
    callable_rate, process_rate = rate["callable (rrcf.explain)"], rate["process policy (rrcf explain exec:)"]
    table_ratio = median["table (rrcf.explain)"] / median["table (rrcf explain)"]
    ok = callable_rate >= max(process_rate, 4.5e6)
    lines = [f"# Python callables — measured {datetime.date.today()} on {machine()} ({os.cpu_count()} cores)", "",
             f"Written by `bench/python.py`: `explain` of seed {SEED} on bench/make_space.py's 10^6-state table, "
             f"batch 1024, the search's own time (`stats.elapsed_s`), median of {ROUNDS} interleaved rounds.", "",
             "| policy | states asked | search | states/s |", "|---|---|---|---|"]
    for name in cases:
        lines.append(f"| {name} | {asked[name]:,} | {median[name]:.3f} s | {rate[name] / 1e6:.2f} M |")
    lines += ["", f"Callable: **{callable_rate / 1e6:.2f} M states/s**, {callable_rate / process_rate:.2f}× the "
              f"process protocol (target: at least the protocol and 4.5 M/s: {'met' if ok else 'missed'}). "
              f"A table from Python: {table_ratio:.2f}× the CLI's search time (target ≤ 1.10×: "
              f"{'met' if table_ratio <= 1.10 else 'missed'})."]
    with open(os.path.join(ROOT, "bench", "python.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(ROOT, "bench", "python.json"), "w") as f:
        json.dump({"rounds": ROUNDS, "search_s": median, "states_asked": asked, "states_per_s": rate,
                   "table_ratio": table_ratio}, f, indent=1)
    print("\n".join(lines))
    for name in os.listdir(TMP):
        os.unlink(os.path.join(TMP, name))
    os.rmdir(TMP)


if __name__ == "__main__":
    main()
