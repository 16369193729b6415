#!/usr/bin/env python3
"""Limits and interruption through the real binary: --max-memory, --time-limit,
SIGINT/SIGTERM during explain and batch, and determinism across runs with --jobs 2.
Signals come from the test hook RRCF_TEST_SIGNAL_AFTER=N[:TERM] (the process
signals itself once the policy has answered N states), never after a sleep: a
run that ends without being interrupted fails the test.
Usage: test_limits.py RRCF_BINARY SOURCE_DIR"""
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
TMP = tempfile.mkdtemp(prefix="rrcf-limits-")


def rrcf(*args, signal_after=None):
    env = dict(os.environ, RRCF_TEST_SIGNAL_AFTER=signal_after) if signal_after else None
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=300, env=env)


def space(k, constant=True):
    """A spec of k numeric factors of size 10 and a uint8 .npy table: all zeros
    (one region of the whole space), or action 1 where the first factor is 9."""
    spec = os.path.join(TMP, f"g{k}{'c' if constant else 'b'}.yaml")
    table = spec[:-5] + ".npy"
    if not os.path.exists(table):
        with open(spec, "w") as f:
            f.write(f"name: g{k}\nfactors:\n" + "".join(f"  - {{name: c{j}, kind: numeric, range: [0, 9]}}\n" for j in range(k)))
            f.write("actions: [A, B]\n")
        n = 10 ** k
        header = "{'descr': '|u1', 'fortran_order': False, 'shape': (%d,), }" % n
        header += " " * (63 - (10 + len(header)) % 64) + "\n"
        with open(table, "wb") as f:
            f.write(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode())
            block = n // 10
            for first in range(10):
                f.write((b"\x01" if first == 9 and not constant else b"\x00") * block)
    return spec, table


def untimed(text):
    return re.sub(r'"(elapsed_s|load_s|materialize_s)": [0-9.e+-]+', "", text)


@test
def memory_and_time_limits_stop_cleanly():
    spec, table = space(6)
    seed = ",".join("0" * 6)
    for flag, value, name in (("--max-memory", "64K", "memory"), ("--time-limit", "0", "time")):
        r = rrcf("explain", "--spec", spec, "--policy", table, "--state", seed, flag, value, "--format", "json")
        check(r.returncode == 0, r.stderr)
        rep = json.loads(r.stdout)
        check(rep["stopped"] == name, f"{flag}: stopped {rep['stopped']}")
        check(not rep["complete"]["region"] and rep["counterfactuals"]["status"] == "unknown", rep["complete"])
        check(rep["stats"]["opened"] < 10 ** 6, "it stopped early")
    # rho certified before a budget stopped the region: the text report still says why the run stopped.
    r = rrcf("explain", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv", "--state",
             "x=0,y=0,P=R,D=Y", "--max-expanded", "10", "--format", "text")
    check(r.returncode == 0 and "ρ=1" in r.stdout and r.stdout.rstrip().endswith("; stopped by max_expanded"), r.stdout)
    r = rrcf("explain", "--spec", spec, "--policy", table, "--state", seed, "--max-memory", "lots")
    check(r.returncode == 2 and "--max-memory: 'lots' is not a size" in r.stderr, r.stderr)
    r = rrcf("explain", "--spec", spec, "--policy", table, "--state", seed, "--max-memory", "1G", "--format", "json")
    check(json.loads(r.stdout)["stopped"] is None, "1G is enough for 10^6 states")


@test
def max_memory_bounds_the_visited_set_before_it_is_allocated():
    """A 2^33-state space: its visited bitset alone would be 1 GiB. Under
    --max-memory 1M the search keeps a hashed set and stops on memory, and the
    process stays far below the bitset's size (it reached 1 GB before)."""
    spec = os.path.join(TMP, "big33.yaml")
    with open(spec, "w") as f:
        f.write("name: big\nfactors:\n  - {name: a, kind: numeric, range: [0, 65535]}\n"
                "  - {name: b, kind: numeric, range: [0, 131071]}\nactions: [x, y]\nobservation: {encoding: factors}\n")
    r = subprocess.run([sys.executable, "-c", "import resource, subprocess, sys; "
                        "r = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
                        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, r.returncode); "
                        "print(r.stdout); print(r.stderr, file=sys.stderr)",
                        RRCF, "explain", "--spec", spec, "--policy", "tests/fixtures/onnx/diagonal.onnx",
                        "--state", "100,50", "--max-memory", "1M", "--format", "json"],
                       cwd=SRC, capture_output=True, text=True, timeout=300)
    first, _, report = r.stdout.partition("\n")
    max_rss_kb, code = map(int, first.split())
    check(code == 0, r.stderr)
    check(json.loads(report)["stopped"] == "memory", "the search did not stop on memory")
    check(max_rss_kb < 256 * 1024, f"peak memory {max_rss_kb} KB under --max-memory 1M")


@test
def budgets_that_do_not_fit_are_refused():
    spec, table = space(2)
    for flag, value, message in (("--max-memory", "18446744073709551616", "2^64 bytes or more"),
                                 ("--max-memory", "nan", "is not a size"), ("--max-memory", "1e3", "is not a size"),
                                 ("--time-limit", "nan", "finite number")):
        r = rrcf("explain", "--spec", spec, "--policy", table, "--state", "0,0", flag, value)
        check(r.returncode == 2 and message in r.stderr and r.stderr.count("\n") == 1, f"{flag} {value}: {r.stderr}")
    r = rrcf("explain", "--spec", spec, "--policy", table, "--state", "0,0", "--max-memory", "18446744073709551615")
    check(r.returncode == 0, r.stderr)


@test
def sigterm_during_explain_writes_nothing_or_a_marked_partial():
    spec, table = space(6)
    seed = ",".join("0" * 6)
    out = os.path.join(TMP, "big.json")
    for partial, signal in ((False, "TERM"), (True, "TERM"), (False, "INT")):
        args = ["explain", "--spec", spec, "--policy", table, "--state", seed, "--region-output", "summary",
                "--output", out, "--overwrite"] + (["--partial-on-interrupt"] if partial else [])
        if os.path.exists(out):
            os.remove(out)
        r = rrcf(*args, signal_after=f"50000:{signal}")
        if partial:
            check(r.returncode == 0, f"exit {r.returncode}: {r.stderr}")
            rep = json.load(open(out))
            check(rep["stopped"] == "interrupted" and not rep["complete"]["region"], rep["stopped"])
            check(50000 <= rep["stats"]["policy_queries"] < 10 ** 6, rep["stats"])
        else:
            check(r.returncode == 130 and "interrupted; nothing written" in r.stderr, f"exit {r.returncode}: {r.stderr}")
            check(not os.path.exists(out), "a report was written")
        check(not [n for n in os.listdir(TMP) if ".tmp." in n], "temporary files left")


@test
def a_signal_after_the_search_leaves_no_output():
    """SIGTERM on the search's last policy answer: the search may end, but the
    report, the picture and the mask are renamed into place only when no signal
    came (this seed asks 375 states)."""
    base = ["explain", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv", "--state",
            "0,1,2,1", "--output", os.path.join(TMP, "late.json")]
    for extra, outs in ((["--render", os.path.join(TMP, "late.svg")], ["late.json", "late.svg"]),
                        (["--region-output", "mask"], ["late.json", "late.region.npy"])):
        paths = [os.path.join(TMP, o) for o in outs]
        r = rrcf(*base, *extra, signal_after="375:TERM")
        check(r.returncode == 130 and "nothing written" in r.stderr, f"exit {r.returncode}: {r.stderr}")
        check(not [p for p in paths if os.path.exists(p)], f"{extra}: an output was written")
        check(not [n for n in os.listdir(TMP) if ".tmp." in n], "temporary files left")
        r = rrcf(*base, *extra)
        check(r.returncode == 0 and all(os.path.exists(p) for p in paths), r.stderr)
        for p in paths:
            os.remove(p)


@test
def sigterm_during_batch_then_resume():
    spec, table = space(5, constant=False)
    seeds = os.path.join(TMP, "seeds.txt")
    with open(seeds, "w") as f:
        for i in range(8):
            f.write(",".join([str(i)] + ["0"] * 4) + "\n")
    full, cut = os.path.join(TMP, "full"), os.path.join(TMP, "cut")
    base = ["batch", "--spec", spec, "--policy", table, "--seeds", seeds, "--jobs", "2", "--quiet", "--region-output", "summary"]
    check(rrcf(*base, "--out", full).returncode == 0, "uninterrupted batch")
    r = rrcf(*base, "--out", cut, signal_after="250000:TERM")  # 8 seeds of 10^5 states: 2.5 of them
    check(r.returncode == 130 and "rerun with --resume" in r.stderr, f"exit {r.returncode}: {r.stderr}")
    check(json.load(open(os.path.join(cut, "batch.json")))["done"] is False, "an interrupted batch is not done")
    rows = [json.loads(l) for l in open(os.path.join(cut, "summary.jsonl"))]
    check(0 < len(rows) < 8, f"{len(rows)} seeds committed before the signal")
    for row in rows:  # the summary never runs ahead of the reports
        check(os.path.exists(os.path.join(cut, "reports", row["id"] + ".json")), row["id"])
    for name in os.listdir(os.path.join(cut, "reports")):
        check(not name.startswith("."), f"torn file {name}")
    r = rrcf(*base, "--out", cut, "--resume")
    check(r.returncode == 0, r.stderr)
    for name in sorted(os.listdir(os.path.join(full, "reports"))):
        a = untimed(open(os.path.join(full, "reports", name)).read())
        b = untimed(open(os.path.join(cut, "reports", name)).read())
        check(a == b, f"{name} differs after resume")
    strip = lambda p: [re.sub(r',"elapsed_s":[^,]*', "", l) for l in open(p)]
    check(strip(os.path.join(full, "summary.jsonl")) == strip(os.path.join(cut, "summary.jsonl")), "summaries differ")


def without_limits(text):
    rep = json.loads(text)
    for key in ("elapsed_s", "load_s", "materialize_s"):
        rep["stats"].pop(key, None)
    rep.pop("limits", None)
    rep.pop("notes", None)
    return rep


@test
def checkpoint_and_resume_end_with_the_uninterrupted_report():
    spec, table = space(5, constant=False)
    seed = ",".join("0" * 5)
    base = ["explain", "--spec", spec, "--policy", table, "--state", seed, "--format", "json", "--region-output", "list"]
    whole = rrcf(*base)
    check(whole.returncode == 0, whole.stderr)
    ck = os.path.join(TMP, "search.ckpt")
    # Three steps by a growing budget, one by a time limit of zero (stops at once), then to the end.
    steps = [["--max-expanded", "1000"], ["--max-policy-queries", "20000"], ["--time-limit", "0"], ["--max-expanded", "70000"], []]
    resume = []
    for i, flags in enumerate(steps):
        r = rrcf(*base, *flags, *resume, "--checkpoint", ck, "--overwrite")
        check(r.returncode == 0, r.stderr)
        rep = json.loads(r.stdout)
        if i < len(steps) - 1:
            check(rep["stopped"] is not None and "checkpoint" in r.stderr and os.path.exists(ck), f"step {i}: {r.stderr}")
        else:
            check(rep["stopped"] is None and "no checkpoint written" in r.stderr, r.stderr)
        resume = ["--resume-from", ck]
    check(without_limits(r.stdout) == without_limits(whole.stdout), "the resumed report differs from the uninterrupted one")

    # Another question is refused in one line, naming what differs.
    r = rrcf(*base, "--max-expanded", "10", "--checkpoint", ck, "--overwrite")
    for flags, what in ((["--state", "1" + seed[1:]], "another seed state"), (["--mode", "cutoff"], "another --mode"),
                        (["--max-distance", "3"], "another --max-distance")):
        args = base + flags if flags[0] != "--state" else base[:5] + flags + base[7:]
        r = rrcf(*args, "--resume-from", ck)
        check(r.returncode == 2 and what in r.stderr and r.stderr.count("\n") == 1, r.stderr)
    other = os.path.join(TMP, "other.npy")
    shutil.copy(table, other)
    with open(other, "r+b") as f:
        f.seek(-1, 2)
        f.write(b"\x00")
    r = rrcf(*[other if a == table else a for a in base], "--resume-from", ck)
    check(r.returncode == 2 and "policy file differs" in r.stderr, r.stderr)
    r = rrcf(*base, "--resume-from", table)
    check(r.returncode == 2 and "not an rrcf checkpoint" in r.stderr, r.stderr)
    r = rrcf(*base, "--max-expanded", "10", "--checkpoint", ck)
    check(r.returncode == 2 and "already exists" in r.stderr, r.stderr)


@test
def sigterm_with_a_checkpoint_resumes_to_the_same_report():
    spec, table = space(6, constant=False)
    seed = ",".join("0" * 6)
    base = ["explain", "--spec", spec, "--policy", table, "--state", seed, "--format", "json", "--region-output", "summary"]
    ck = os.path.join(TMP, "term.ckpt")
    r = rrcf(*base, "--checkpoint", ck, signal_after="100000:TERM")
    check(r.returncode == 130 and os.path.exists(ck), f"exit {r.returncode}: {r.stderr}")
    r = rrcf(*base, "--resume-from", ck)
    check(r.returncode == 0, r.stderr)
    check(without_limits(r.stdout) == without_limits(rrcf(*base).stdout), "resumed after SIGTERM differs")


@test
def twenty_runs_with_two_threads_are_identical():
    spec, table = space(6, constant=False)
    seed = ",".join("0" * 6)
    reports = set()
    for _ in range(20):
        r = rrcf("explain", "--spec", spec, "--policy", table, "--state", seed, "--jobs", "2", "--format", "json",
                 "--batch-size", "64", "--max-expanded", "123457", "--region-output", "list")
        check(r.returncode == 0, r.stderr)
        reports.add(untimed(r.stdout))
    check(len(reports) == 1, f"{len(reports)} different reports from 20 runs")
    one = untimed(rrcf("explain", "--spec", spec, "--policy", table, "--state", seed, "--format", "json",
                       "--batch-size", "64", "--max-expanded", "123457", "--region-output", "list").stdout)
    check(one in reports, "--jobs 1 differs from --jobs 2")


if __name__ == "__main__":
    main(TMP)
