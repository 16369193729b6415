"""The golden files of tests/golden and the commands that produce them. The
tests compare against them; only `make update-golden` (this file run as a
script) rewrites them, and it says which changed.
Usage: golden.py RRCF_BINARY SOURCE_DIR"""
import os
import re
import subprocess
import sys
import tempfile

DIR = "tests/golden"
SPEC, OPTIMAL = "configs/taxi-v3.yaml", "policies/taxi-v3/optimal.csv"
SEEDS = (("0,1,2,1", "0_1_2_1"), ("0,0,0,2", "0_0_0_2"))
REPORTS = [f"taxi-optimal-{name}.{ext}" for _, name in SEEDS for ext in ("json", "csv", "txt")]
PICTURES = ["taxi-optimal-0_1_2_1.svg"]


def normalized(report):
    """The report with its varying fields (timings) fixed."""
    return re.sub(r'"(elapsed_s|load_s|materialize_s)": [0-9.e+-]+', r'"\1": 0', report)


def produce(rrcf, src, only=None):
    """(name, content) of every golden file (or of those in `only`)."""
    def run(*args):
        r = subprocess.run([rrcf, *args], cwd=src, capture_output=True, text=True, timeout=120)
        if r.returncode != 0:
            raise AssertionError(f"rrcf {' '.join(args)}: {r.stderr}")
        return r.stdout

    wanted = set(only or REPORTS + PICTURES)
    for state, name in SEEDS:
        for fmt, ext in (("json", "json"), ("csv", "csv"), ("text", "txt")):
            file = f"taxi-optimal-{name}.{ext}"
            if file in wanted:
                out = run("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", state, "--format", fmt)
                yield file, normalized(out) if fmt == "json" else out
    if "taxi-optimal-0_1_2_1.svg" in wanted:
        with tempfile.TemporaryDirectory() as d:
            report = os.path.join(d, "r.json")
            run("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1", "--output", report)
            yield "taxi-optimal-0_1_2_1.svg", run("render", report, "--spec", SPEC)


if __name__ == "__main__":
    rrcf, src = sys.argv[1], sys.argv[2]
    changed = 0
    for name, content in produce(rrcf, src):
        path = os.path.join(src, DIR, name)
        old = open(path).read() if os.path.exists(path) else None
        if old != content:
            open(path, "w").write(content)
            changed += 1
            print(f"updated {path}")
    print(f"{changed} golden files changed")
