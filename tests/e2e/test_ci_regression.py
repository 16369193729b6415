#!/usr/bin/env python3
"""End-to-end tests of examples/ci-regression/check.sh's UPDATE=1, in copies of
the tree: it rewrites a golden file only when its explanation changed (never for
timings), and the committed golden directory has the keys the tool writes now.
(check.sh's plain runs are checked by test_batch.py's ci_regression_example.)
Usage: test_ci_regression.py RRCF_BINARY SOURCE_DIR"""
import csv
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, main, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
EXAMPLE = "examples/ci-regression"
GOLDEN = f"{EXAMPLE}/golden"
TMP = tempfile.mkdtemp(prefix="rrcf-ci-")


def tree(name):
    """A copy of what check.sh reads: the spec, the Taxi policies, the example."""
    root = os.path.join(TMP, name)
    for part in ("configs", "policies/taxi-v3", EXAMPLE):
        shutil.copytree(os.path.join(SRC, part), os.path.join(root, part))
    return root


def check_sh(root, update=False, policy=None):
    env = dict(os.environ, RRCF=RRCF, **({"UPDATE": "1"} if update else {}), **({"POLICY": policy} if policy else {}))
    return subprocess.run([os.path.join(root, EXAMPLE, "check.sh")], capture_output=True, text=True, env=env,
                          timeout=300)


def hashes(root):
    golden = os.path.join(root, GOLDEN)
    found = {}
    for d, _, files in os.walk(golden):
        for f in files:
            with open(os.path.join(d, f), "rb") as h:
                found[os.path.relpath(os.path.join(d, f), golden)] = hashlib.sha256(h.read()).hexdigest()
    return found


def batch(out, policy="policies/taxi-v3/mlp-100.onnx"):
    r = subprocess.run([RRCF, "batch", "--quiet", "--spec", "configs/taxi-v3.yaml", "--policy", policy, "--seeds",
                        f"{EXAMPLE}/seeds.csv", "--out", out], cwd=SRC, capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, f"rrcf batch: {r.stderr}")


def key_paths(value, path=""):
    """Every key of a JSON value, as a path (`counterfactuals.minimal[].distance`)."""
    if isinstance(value, dict):
        return {p for k, v in value.items() for p in {f"{path}{k}"} | key_paths(v, f"{path}{k}.")}
    if isinstance(value, list):
        return {p for v in value for p in key_paths(v, f"{path}[].")}
    return set()


def header(path):
    with open(path) as f:
        return next(csv.reader(f))


def read_json(path):
    with open(path) as f:
        return json.load(f)


@test
def update_on_an_unchanged_tree_rewrites_nothing():
    root = tree("unchanged")
    before = hashes(root)
    r = check_sh(root, update=True)
    check(r.returncode == 0 and "0 files updated" in r.stdout, f"UPDATE=1: {r.stdout}{r.stderr}")
    check(hashes(root) == before, "UPDATE=1 on an unchanged tree changed golden files")
    # Timings alone are no change, whatever their values.
    for name in ("reports/corner.json", "summary.csv", "summary.jsonl", "batch.json"):
        path = os.path.join(root, GOLDEN, name)
        with open(path) as f:
            text = f.read()
        timed = re.sub(r"\d\.\d+e-\d\d", "1.5e+03", text)
        check(timed != text or name == "batch.json", f"no timing in {name} to change")
        with open(path, "w") as f:
            f.write(timed)
    before = hashes(root)
    r = check_sh(root, update=True)
    check(r.returncode == 0 and hashes(root) == before, f"UPDATE=1 rewrote files whose timings differ: {r.stdout}")


@test
def update_rewrites_a_changed_report_and_only_it():
    root = tree("changed")
    # A golden report that says another explanation: the mlp-50 network's of the same seed.
    other = os.path.join(TMP, "mlp-50")
    batch(other, policy="policies/taxi-v3/mlp-50.onnx")
    changed = os.path.join(root, GOLDEN, "reports/pickup-at-R.json")
    shutil.copyfile(os.path.join(other, "reports/pickup-at-R.json"), changed)
    r = check_sh(root)
    check(r.returncode == 1 and "seed pickup-at-R: action NORTH → PICKUP" in r.stdout, r.stdout + r.stderr)
    before = hashes(root)
    r = check_sh(root, update=True)
    check(r.returncode == 0 and f"updated {GOLDEN}/reports/pickup-at-R.json" in r.stdout, r.stdout + r.stderr)
    after = hashes(root)
    rewritten = {name for name in before if after.get(name) != before[name]}
    # That report alone, and the summaries, which follow the explanations (batch.json holds no timing).
    check(rewritten - {"batch.json"} == {"reports/pickup-at-R.json", "summary.csv", "summary.jsonl"},
          f"UPDATE=1 rewrote {sorted(rewritten)}")
    check(check_sh(root).returncode == 0, "check.sh after UPDATE=1 still sees a difference")
    r = subprocess.run([RRCF, "diff", changed, os.path.join(SRC, GOLDEN, "reports/pickup-at-R.json")],
                       capture_output=True, text=True, timeout=60)
    check(r.returncode == 0, f"the rewritten report is not the committed one's explanation: {r.stdout}")


@test
def a_failure_of_rrcf_is_not_read_as_a_regression():
    root = tree("failing")
    r = check_sh(root, policy="policies/taxi-v3/missing.onnx")
    check(r.returncode == 2 and "missing.onnx" in r.stderr, f"a missing policy: exit {r.returncode} {r.stderr}")
    env = dict(os.environ, RRCF=os.path.join(TMP, "no-such-rrcf"))
    r = subprocess.run([os.path.join(root, EXAMPLE, "check.sh")], capture_output=True, text=True, env=env, timeout=60)
    check(r.returncode not in (0, 1), f"a missing binary: exit {r.returncode} {r.stderr}")
    r = check_sh(root)
    check(r.returncode == 0, f"the unchanged policy: exit {r.returncode} {r.stdout}")


@test
def committed_golden_has_the_keys_a_fresh_run_writes():
    fresh, golden = os.path.join(TMP, "fresh"), os.path.join(SRC, GOLDEN)
    batch(fresh)
    stale = f"{GOLDEN} is stale (UPDATE=1 {EXAMPLE}/check.sh rewrites it)"
    check(list(read_json(f"{golden}/batch.json")) == list(read_json(f"{fresh}/batch.json")),
          f"{stale}: batch.json's keys differ")
    names = sorted(os.listdir(f"{fresh}/reports"))
    check(sorted(os.listdir(f"{golden}/reports")) == names, f"{stale}: the reports differ")
    for name in names:
        check(key_paths(read_json(f"{golden}/reports/{name}")) == key_paths(read_json(f"{fresh}/reports/{name}")),
              f"{stale}: reports/{name}'s keys differ")
    check(header(f"{golden}/summary.csv") == header(f"{fresh}/summary.csv"), f"{stale}: summary.csv's columns differ")
    with open(f"{golden}/summary.jsonl") as g, open(f"{fresh}/summary.jsonl") as f:
        check(list(json.loads(g.readline())) == list(json.loads(f.readline())), f"{stale}: summary.jsonl's keys differ")

if __name__ == "__main__":
    main(TMP)
