#!/usr/bin/env python3
"""End-to-end tests of rrcf batch, merge and diff through the real binary.
Usage: test_batch.py RRCF_BINARY SOURCE_DIR"""
import csv
import json
import os
import resource
import signal
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, main, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
SPEC = "configs/taxi-v3.yaml"
NET = "policies/taxi-v3/mlp-50.onnx"
TMP = tempfile.mkdtemp(prefix="rrcf-batch-")


def rrcf(*args, env=None, stdin=None, preexec=None):
    e = dict(os.environ, **(env or {}))
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, env=e, input=stdin, timeout=300,
                          preexec_fn=preexec)


def batch(out, *extra, seeds=None, policy=NET, env=None, stdin=None, preexec=None):
    return rrcf("batch", "--spec", SPEC, "--policy", policy, "--seeds", seeds or ALL, "--out", out, "--quiet", *extra,
                env=env, stdin=stdin, preexec=preexec)


def file_size_limit(limit):
    """A full disk, as far as one process can tell: every write past `limit`
    bytes of a file fails (EFBIG; SIGXFSZ ignored, as a full disk sends none)."""
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def without_timing(obj):
    if isinstance(obj, dict):
        return {k: without_timing(v) for k, v in obj.items() if not k.endswith("_s")}
    if isinstance(obj, list):
        return [without_timing(v) for v in obj]
    return obj


def outputs(d):
    """Every file of a batch directory, parsed, timing removed."""
    files = {}
    for sub in ("reports", "errors"):
        for name in sorted(os.listdir(os.path.join(d, sub))):
            check(not name.startswith("."), f"temporary file left: {sub}/{name}")
            files[f"{sub}/{name}"] = without_timing(json.load(open(os.path.join(d, sub, name))))
    rows = [without_timing(json.loads(l)) for l in open(os.path.join(d, "summary.jsonl"))]
    with open(os.path.join(d, "summary.csv"), newline="") as f:
        table = list(csv.reader(f))
    at = table[0].index("elapsed_s")
    return files, rows, [r[:at] + r[at + 1:] for r in table]


ALL = os.path.join(TMP, "all.txt")
with open(ALL, "w") as f:
    for x in range(5):
        for y in range(5):
            for p in range(5):
                for d in range(4):
                    f.write(f"{x},{y},{p},{d}\n")
LOCATIONS, DESTINATIONS = ["R", "G", "Y", "B", "InTaxi"], ["R", "G", "Y", "B"]


def taxi_id(line):
    """The id a seed without one gets: its state, readable ("x0-y1-PY-DG")."""
    x, y, p, d = line.strip().split(",")
    return f"x{x}-y{y}-P{LOCATIONS[int(p)]}-D{DESTINATIONS[int(d)]}"


# Every 7th state: the shard, crash and resume checks need seeds, not all of them.
SOME = os.path.join(TMP, "some.txt")
with open(SOME, "w") as f:
    f.write("".join(line for i, line in enumerate(open(ALL)) if i % 7 == 0))


def some_reference():
    """The unsharded, uninterrupted batch of SOME (made once)."""
    out = os.path.join(TMP, "some")
    if not os.path.exists(out):
        check(batch(out, "--jobs", "1", seeds=SOME).returncode == 0, "the batch of SOME")
    return out


@test
def batch_over_all_taxi_states_equals_explain():
    out = os.path.join(TMP, "full")
    r = batch(out, "--jobs", "2", "--materialize", "never")
    check(r.returncode == 0, r.stderr)
    files, rows, _ = outputs(out)
    check(len(files) == 500 and len(rows) == 500, f"{len(files)} reports, {len(rows)} rows")
    lines = open(ALL).read().split("\n")
    for i, row in enumerate(rows):
        check(row["position"] == i and row["id"] == taxi_id(lines[i]), row)
    for seed in (0, 1, 137, 499):
        e = rrcf("explain", "--spec", SPEC, "--policy", NET, "--state", lines[seed], "--format", "json")
        check(without_timing(json.loads(e.stdout)) == files[f"reports/{taxi_id(lines[seed])}.json"],
              f"seed {seed} differs from explain")
    # --seeds all: every valid state in index order, the same ids and reports.
    every = os.path.join(TMP, "every")
    r = batch(every, "--jobs", "2", "--materialize", "never", seeds="all")
    check(r.returncode == 0, r.stderr)
    check(outputs(every)[:2] == (files, rows), "--seeds all differs from the list of all 500 states")
    for row in rows:
        rep = files[f"reports/{row['id']}.json"]
        check(row["region_size"] == rep["region"]["size"] and row["rho"] == rep["counterfactuals"]["rho"], row)
        check(row["action"] == rep["seed"]["action_label"] and row["status"] == "ok", row)
        check(row["minimal"] == len(rep["counterfactuals"]["minimal"]), row)
    # One shared cache: the network answered each distinct state once, not once per seed.
    explored = set()
    for name, rep in files.items():
        explored |= {tuple(s) for s in rep["region"]["states"]}
        explored |= {tuple(c["state"]) for c in rep["counterfactuals"]["boundary"]}
    manifest = json.load(open(os.path.join(out, "batch.json")))
    evaluations = manifest["summary"]["policy_evaluations"]
    total = sum(row["policy_queries"] for row in rows)
    check(evaluations == len(explored), f"{evaluations} evaluations, {len(explored)} distinct states")
    check(evaluations < total / 10, f"{evaluations} evaluations vs {total} summed queries")


@test
def jobs_do_not_change_outputs():
    one, two = os.path.join(TMP, "j1"), os.path.join(TMP, "j2")
    check(batch(one, "--jobs", "1").returncode == 0, "jobs 1")
    check(batch(two, "--jobs", "2").returncode == 0, "jobs 2")
    check(outputs(one) == outputs(two), "--jobs 1 and --jobs 2 differ")


@test
def crash_then_resume_equals_uninterrupted():
    out = os.path.join(TMP, "crash")
    r = batch(out, "--jobs", "2", seeds=SOME, env={"RRCF_TEST_DIE_AFTER": "23"})
    check(r.returncode == 137, f"the hook did not stop the batch: {r.returncode} {r.stderr}")
    rows = [json.loads(l) for l in open(os.path.join(out, "summary.jsonl"))]
    check(len(rows) == 23, f"{len(rows)} rows after the crash")
    for row in rows:  # no summary row without its report
        check(os.path.exists(os.path.join(out, "reports", row["id"] + ".json")), row["id"])
    r = batch(out, "--jobs", "2", "--resume", seeds=SOME)
    check(r.returncode == 0, r.stderr)
    check(outputs(out) == outputs(some_reference()), "resumed output differs from an uninterrupted run")
    # Rerunning a finished batch does no policy work.
    r = rrcf("batch", "--spec", SPEC, "--policy", NET, "--seeds", SOME, "--out", out, "--resume", "--materialize", "never")
    check(r.returncode == 0 and "0 to explain, 72 already done" in r.stderr, r.stderr)
    check(json.load(open(os.path.join(out, "batch.json")))["summary"]["policy_evaluations"] == 0, "policy work on rerun")


@test
def a_full_disk_then_resume_equals_uninterrupted():
    """Writes fail part-way (a report cut short, a summary row torn): the batch
    stops with one error line and records no seed as failed for it; --resume,
    once there is room, ends with exactly the uninterrupted batch."""
    out = os.path.join(TMP, "disk-full")
    for limit in (2500, 9000, 20000):  # each run gets further before the "disk" fills
        r = batch(out, "--jobs", "2", *(["--resume"] if os.path.exists(out) else []), seeds=SOME,
                  preexec=file_size_limit(limit))
        lines = r.stderr.splitlines()
        check(r.returncode == 2 and len(lines) == 1 and "cannot write" in lines[0] and "--resume" in lines[0],
              f"limit {limit}: exit {r.returncode}: {r.stderr}")
        check(not json.load(open(os.path.join(out, "batch.json")))["done"], "a stopped batch is marked done")
        check(not os.listdir(os.path.join(out, "errors")), "a write failure was recorded as a seed error")
    torn = open(os.path.join(out, "summary.jsonl"), "rb").read()
    r = batch(out, "--jobs", "2", "--resume", seeds=SOME)
    check(r.returncode == 0, r.stderr)
    check(outputs(out) == outputs(some_reference()), "resumed output differs from an uninterrupted run")
    check(torn != open(os.path.join(out, "summary.jsonl"), "rb").read(), "the summary was not rewritten")


@test
def two_batches_on_one_directory_refuse():
    """A second batch on a directory a running one holds is refused, naming
    the holder; the first, which stopped itself mid-run (SIGSTOP from the
    test hook) and is then continued, ends as if alone."""
    out = os.path.join(TMP, "shared")
    first = subprocess.Popen([RRCF, "batch", "--spec", SPEC, "--policy", NET, "--seeds", SOME, "--out", out,
                              "--quiet", "--jobs", "1", "--materialize", "never"], cwd=SRC,
                             env=dict(os.environ, RRCF_TEST_SIGNAL_AFTER="100:STOP"),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for _ in range(3000):  # the first batch stops itself once it has asked 100 states
            if open(f"/proc/{first.pid}/stat").read().split(")")[1].split()[0] == "T":
                break
            check(first.poll() is None, f"the first batch ended before it stopped itself: {first.returncode}")
            subprocess.run(["sleep", "0.05"])
        else:
            check(False, "the first batch never stopped itself")
        for extra in ([], ["--resume"]):
            r = batch(out, *extra, seeds=SOME)
            check(r.returncode == 2 and f"is in use by another rrcf batch (pid {first.pid} on" in r.stderr,
                  f"exit {r.returncode}: {r.stderr}")
    finally:
        os.kill(first.pid, signal.SIGCONT)
        _, err = first.communicate(timeout=300)
    check(first.returncode == 0, err)
    check(outputs(out) == outputs(some_reference()), "the first batch's output was disturbed")
    r = batch(out, "--resume", seeds=SOME)  # the lock went with its process
    check(r.returncode == 0, r.stderr)


@test
def shards_merge_to_the_unsharded_run():
    dirs = []
    for k in range(3):
        d = os.path.join(TMP, f"shard{k}")
        check(batch(d, "--shard", f"{k}/3", seeds=SOME).returncode == 0, f"shard {k}")
        dirs.append(d)
    merged = os.path.join(TMP, "merged")
    r = rrcf("merge", *dirs, "--out", merged)
    check(r.returncode == 0, r.stderr)
    check(outputs(merged) == outputs(some_reference()), "merged shards differ from the unsharded run")
    # batch.json too: the merged manifest is the unsharded run's, but for what differs run to run.
    def manifest(d):
        m = json.load(open(os.path.join(d, "batch.json")))
        m["seeds"].pop("source", None)
        m.get("summary", {}).pop("policy_evaluations", None)  # one cache per shard asks more
        return without_timing(m)
    check(manifest(merged) == manifest(some_reference()), f"merged batch.json: {manifest(merged)}")
    r = rrcf("merge", dirs[0], dirs[2], "--out", os.path.join(TMP, "m2"))
    second = taxi_id(open(SOME).read().split("\n")[1])
    check(r.returncode == 2 and f"seed '{second}' is missing from every shard" in r.stderr, r.stderr)
    r = rrcf("merge", dirs[0], dirs[0], dirs[1], dirs[2], "--out", os.path.join(TMP, "m3"))
    check(r.returncode == 2 and "appears twice" in r.stderr, r.stderr)
    # --shard auto: Slurm job arrays and Kubernetes Indexed Jobs.
    slurm = os.path.join(TMP, "slurm")
    env = {"SLURM_ARRAY_TASK_ID": "2", "SLURM_ARRAY_TASK_MIN": "1", "SLURM_ARRAY_TASK_COUNT": "3"}
    check(batch(slurm, "--shard", "auto", seeds=SOME, env=env).returncode == 0, "slurm")
    check(outputs(slurm) == outputs(dirs[1]), "SLURM task 2 of 1..3 is not shard 1/3")
    k8s = os.path.join(TMP, "k8s")
    check(batch(k8s, "--shard", "auto", "--shard-count", "3", seeds=SOME, env={"JOB_COMPLETION_INDEX": "2"}).returncode == 0,
          "k8s")
    check(outputs(k8s) == outputs(dirs[2]), "JOB_COMPLETION_INDEX 2 is not shard 2/3")
    r = batch(os.path.join(TMP, "noenv"), "--shard", "auto")
    check(r.returncode == 2 and "auto found neither" in r.stderr, r.stderr)
    # Reruns of one task and stepped arrays: the shard is the task's, never another silently.
    rerun = os.path.join(TMP, "slurm-rerun")
    one_task = {"SLURM_ARRAY_TASK_ID": "2", "SLURM_ARRAY_TASK_MIN": "2", "SLURM_ARRAY_TASK_MAX": "2",
                "SLURM_ARRAY_TASK_COUNT": "1"}
    r = batch(rerun, "--shard", "auto", seeds=SOME, env=one_task)
    check(r.returncode == 2 and "a job array of one task (a rerun?)" in r.stderr and "--shard-count" in r.stderr,
          r.stderr)
    check(not os.path.exists(rerun), "a refused rerun wrote its directory")
    check(batch(rerun, "--shard", "auto", "--shard-count", "3", seeds=SOME, env=one_task).returncode == 0, "rerun")
    check(outputs(rerun) == outputs(dirs[2]), "a rerun of task 2 with --shard-count 3 is not shard 2/3")
    stepped = {"SLURM_ARRAY_TASK_MIN": "0", "SLURM_ARRAY_TASK_MAX": "4", "SLURM_ARRAY_TASK_STEP": "2",
               "SLURM_ARRAY_TASK_COUNT": "3"}
    for task, shard in (("0", 0), ("2", 1), ("4", 2)):
        d = os.path.join(TMP, f"stepped{task}")
        check(batch(d, "--shard", "auto", seeds=SOME, env=dict(stepped, SLURM_ARRAY_TASK_ID=task)).returncode == 0,
              f"stepped task {task}")
        check(outputs(d) == outputs(dirs[shard]), f"stepped task {task} is not shard {shard}/3")
    gapped = {"SLURM_ARRAY_TASK_ID": "3", "SLURM_ARRAY_TASK_MIN": "1", "SLURM_ARRAY_TASK_MAX": "3",
              "SLURM_ARRAY_TASK_COUNT": "2"}  # --array=1,3: a rerun of two tasks
    r = batch(os.path.join(TMP, "gapped"), "--shard", "auto", seeds=SOME, env=gapped)
    check(r.returncode == 2 and "is not one whole array" in r.stderr, r.stderr)
    # A directory of another shard: refused with the command that reruns it.
    r = batch(dirs[1], "--shard", "auto", "--shard-count", "3", "--resume", seeds=SOME,
              env={"SLURM_ARRAY_TASK_ID": "0", "SLURM_ARRAY_TASK_COUNT": "1"})
    check(r.returncode == 2 and "it holds shard 1/3, this run is 0/3; to rerun it, pass --shard 1/3 --resume"
          in r.stderr, r.stderr)


@test
def status_counts_done_failed_and_pending():
    out = os.path.join(TMP, "status-crash")
    r = batch(out, seeds=SOME, env={"RRCF_TEST_DIE_AFTER": "5"})
    check(r.returncode == 137, f"the hook did not stop the batch: {r.returncode}")
    total = sum(1 for l in open(SOME) if l.strip())
    done = len([n for n in os.listdir(os.path.join(out, "reports")) if n.endswith(".json")])  # 5 or more: threads
    check(5 <= done < total, f"{done} reports after the crash")
    r = rrcf("status", out)
    check(r.returncode == 1 and
          f"shard 0/1  {total} seeds: {done} done, 0 failed, {total - done} pending; not finished" in r.stdout,
          r.stdout + r.stderr)
    status = json.loads(rrcf("status", out, "--format", "json").stdout)
    check(status["schema"] == "rrcf.status/1" and status["total"]["pending"] == total - done and
          status["directories"][0]["finished"] is False, status)
    check(batch(out, "--resume", seeds=SOME).returncode == 0, "resume")
    r = rrcf("status", out)
    check(r.returncode == 0 and f"{total} done, 0 failed, 0 pending; finished" in r.stdout, r.stdout)
    # A results tree of shards, one of them with failed seeds; given as its parent directory.
    tree = os.path.join(TMP, "status-tree")
    seeds = os.path.join(TMP, "status-seeds.txt")
    open(seeds, "w").write("0,0,0,0\n9,9,9,9\n1,1,1,1\n2,2,2,2\n")
    for k in range(2):
        batch(os.path.join(tree, f"shard-{k}"), "--shard", f"{k}/2", seeds=seeds)
    r = rrcf("status", tree)
    lines = r.stdout.splitlines()
    check(r.returncode == 0 and len(lines) == 3 and "shard-0  shard 0/2  2 seeds: 2 done" in lines[0] and
          "shard-1  shard 1/2  2 seeds: 1 done, 1 failed, 0 pending; finished" in lines[1] and
          lines[2] == "total: 2 directories, 4 seeds: 3 done, 1 failed, 0 pending; 0 not finished", r.stdout)
    r = rrcf("status", os.path.join(TMP, "nothing-here"))
    check(r.returncode == 2 and "no such directory" in r.stderr, r.stderr)
    r = rrcf("status", os.path.dirname(SOME) + "/reports-nowhere")
    check(r.returncode == 2, r.stderr)
    empty = os.path.join(TMP, "status-empty")
    os.makedirs(empty)
    r = rrcf("status", empty)
    check(r.returncode == 2 and "holds none" in r.stderr, r.stderr)
    r = rrcf("status", out, "--format", "yaml")
    check(r.returncode == 2 and "unknown format 'yaml'" in r.stderr, r.stderr)


@test
def resume_follows_an_edited_seed_list():
    """--resume keeps a report only for the state its id now names, and drops the
    error record of a seed that now succeeds."""
    d = os.path.join(TMP, "edited")
    seeds = os.path.join(TMP, "edited.csv")
    open(seeds, "w").write("id,x,y,P,D\na,0,0,R,Y\nb,9,0,R,Y\nc,1,1,G,G\n")
    r = batch(d, seeds=seeds)
    check(r.returncode == 3 and os.path.exists(f"{d}/errors/b.json"), f"b fails first: {r.returncode} {r.stderr}")
    open(seeds, "w").write("id,x,y,P,D\na,2,3,B,R\nb,4,0,R,Y\nc,1,1,G,G\n")  # a moved, b fixed, c as it was
    r = batch(d, "--resume", seeds=seeds)
    check(r.returncode == 0, f"resume over the edited list: {r.returncode} {r.stderr}")
    check(not os.path.exists(f"{d}/errors/b.json"), "a stale error record of b is left")
    a = json.load(open(f"{d}/reports/a.json"))
    check(a["seed"]["state"] == [2, 3, "B", "R"], f"the report of a is for its old state: {a['seed']}")
    b = json.load(open(f"{d}/reports/b.json"))
    check(b["seed"]["state"] == [4, 0, "R", "Y"], b["seed"])
    rows = {row["id"]: row for row in map(json.loads, open(f"{d}/summary.jsonl"))}
    check(rows["a"]["state"] == "2,3,B,R" and rows["b"]["status"] == "ok" and len(rows) == 3, rows)
    check(rrcf("status", d).returncode == 0, "status after the resume")


@test
def seed_formats_and_failing_seeds():
    d = os.path.join(TMP, "formats")
    os.makedirs(d)
    open(f"{d}/s.csv", "w").write("id,D,P,y,x\na,Y,R,0,0\nb,G,Y,1,0\n")
    open(f"{d}/s.jsonl", "w").write('{"id": "a", "x": 0, "y": 0, "P": "R", "D": "Y"}\n[0, 1, "Y", "G"]\n')
    reference = None
    for name, seeds in (("csv", f"{d}/s.csv"), ("jsonl", f"{d}/s.jsonl")):
        out = f"{d}/out-{name}"
        r = batch(out, seeds=seeds)
        check(r.returncode == 0, r.stderr)
        rep = without_timing(json.load(open(f"{out}/reports/a.json")))
        reference = reference or rep
        check(rep == reference, f"{name}: seed a differs")
    r = batch(f"{d}/out-stdin", seeds="-", stdin="0,0,R,Y\n# a comment\n\n0,1,Y,G\n")
    check(r.returncode == 0 and sorted(os.listdir(f"{d}/out-stdin/reports")) == ["x0-y0-PR-DY.json", "x0-y1-PY-DG.json"],
          r.stderr)
    open(f"{d}/bad.txt", "w").write("0,0,R,Y\n9,0,R,Y\n0,0,Q,Y\n0,1,Y,G\n")
    out = f"{d}/out-bad"
    r = batch(out, seeds=f"{d}/bad.txt")
    check(r.returncode == 3, f"exit {r.returncode}: {r.stderr}")
    rows = [json.loads(l) for l in open(f"{out}/summary.jsonl")]
    check([row["status"] == "ok" for row in rows] == [True, False, False, True], rows)
    check("value 9 is out of domain for factor 'x'" in rows[1]["status"], rows[1])
    err = json.load(open(f"{out}/errors/line2.json"))  # a bad seed has no state to be named by: its line names it
    check(err == {"schema": "rrcf.seed-error/1", "id": "line2", "position": 1, "line": 2, "state": None,
                  "status": rows[1]["status"]}, err)
    check("'Q' is not a value of factor 'P'" in json.load(open(f"{out}/errors/line3.json"))["status"], "seed 3")
    check(sorted(os.listdir(f"{out}/reports")) == ["x0-y0-PR-DY.json", "x0-y1-PY-DG.json"],
          "failed seeds have no report")
    check(all(rows[1][k] is None for k in ("action", "region_size", "rho", "visited")), rows[1])
    csv_rows = open(f"{out}/summary.csv").read().splitlines()
    check(len(csv_rows) == 5 and csv_rows[2].startswith("line2,1,,,,,,,,,,") and "out of domain" in csv_rows[2],
          csv_rows)
    # A state listed twice: the second gets "-2" after its name; a given id is never taken.
    open(f"{d}/twice.csv", "w").write("id,x,y,P,D\n,0,0,R,Y\nx0-y0-PR-DY-2,0,1,Y,G\n,0,0,R,Y\n")
    r = batch(f"{d}/out-twice", seeds=f"{d}/twice.csv")
    check(r.returncode == 0, r.stderr)
    check(sorted(os.listdir(f"{d}/out-twice/reports")) == ["x0-y0-PR-DY-2.json", "x0-y0-PR-DY-3.json",
                                                          "x0-y0-PR-DY.json"], os.listdir(f"{d}/out-twice/reports"))
    r = batch(f"{d}/out-budget", "--max-expanded", "3", seeds=f"{d}/s.csv")
    check(r.returncode == 3, "a budget stop is not ok in a batch")
    check(json.loads(open(f"{d}/out-budget/summary.jsonl").readline())["status"] == "stopped: max_expanded", "status")


@test
def batch_refuses_bad_setups():
    d = os.path.join(TMP, "setups")
    os.makedirs(d)
    check(batch(f"{d}/a", seeds=ALL).returncode == 0, "first run")
    for args, fragment in (
        ((f"{d}/a",), "already exists (pass --resume"),
        ((f"{d}/a", "--resume", "--mode", "cutoff"), "holds a different batch"),
        ((f"{d}/b", "--shard", "3/3"), "--shard: shard 3/3 does not exist"),
        ((f"{d}/c", "--shard", "x"), "is not of the form K/N"),
    ):
        r = batch(*args)
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, (args, r.stderr))
    open(f"{d}/dup.csv", "w").write("id,x,y,P,D\na,0,0,R,Y\na,0,1,R,Y\n")
    r = batch(f"{d}/e", seeds=f"{d}/dup.csv")
    check(r.returncode == 2 and "dup.csv:3: seed id 'a' is used twice" in r.stderr, r.stderr)
    open(f"{d}/bad.jsonl", "w").write('{"x": 0, "y": 0, "P": "R", "D": "Y"}\n{"x": 0,\n')
    r = batch(f"{d}/f", seeds=f"{d}/bad.jsonl")
    check(r.returncode == 2 and "bad.jsonl:2: not a JSON value" in r.stderr, r.stderr)


@test
def diff_reports_and_directories():
    a = os.path.join(TMP, "j1")
    r = rrcf("diff", a, os.path.join(TMP, "j2"))
    check(r.returncode == 0 and "equal: 500 explanations" in r.stdout, r.stdout + r.stderr)
    b = os.path.join(TMP, "diffed")
    shutil.copytree(a, b)
    lines = open(ALL).read().split("\n")
    s1, s7, s8, s9 = (taxi_id(lines[i - 1]) for i in (1, 7, 8, 9))
    rep = json.load(open(f"{b}/reports/{s7}.json"))
    rep["region"]["states"].pop()
    rep["stats"]["elapsed_s"] = 99
    json.dump(rep, open(f"{b}/reports/{s7}.json", "w"))
    rep = json.load(open(f"{b}/reports/{s8}.json"))
    rep["counterfactuals"]["minimal"][0]["action_label"] = "DROPOFF"
    json.dump(rep, open(f"{b}/reports/{s8}.json", "w"))
    os.remove(f"{b}/reports/{s9}.json")
    r = rrcf("diff", a, b)
    check(r.returncode == 1, f"exit {r.returncode}")
    check(f"seed {s7}: region differs" in r.stdout, r.stdout)
    check(f"seed {s8}: minimal counterfactuals differ" in r.stdout, r.stdout)
    check(f"seed {s9}: missing in {b}" in r.stdout, r.stdout)
    check("3 of 500 differ" in r.stdout, r.stdout)
    r = rrcf("diff", f"{a}/reports/{s1}.json", f"{a}/reports/{s1}.json")
    check(r.returncode == 0, r.stdout)
    r = rrcf("diff", f"{a}/reports/{s7}.json", f"{b}/reports/{s7}.json")
    check(r.returncode == 1 and "region differs: " in r.stdout, r.stdout)
    # The same explanation listed and summarized: equal (unlisted sets are compared by size).
    listed, summary = os.path.join(TMP, "listed.json"), os.path.join(TMP, "summary.json")
    for out, mode in ((listed, "list"), (summary, "summary")):
        check(rrcf("explain", "--spec", SPEC, "--policy", NET, "--state", "0,1,2,1", "--region-output", mode,
                   "--output", out).returncode == 0, mode)
    r = rrcf("diff", listed, summary)
    check(r.returncode == 0 and "equal: 1 explanation" in r.stdout, r.stdout)
    r = rrcf("diff", a, f"{TMP}/nothing")
    check(r.returncode == 2 and "no such file or directory" in r.stderr, r.stderr)
    r = rrcf("diff", a, f"{a}/reports/{s1}.json")
    check(r.returncode == 2 and "not of the same kind" in r.stderr, r.stderr)


@test
def diff_names_exactly_the_changed_counterfactuals():
    base = os.path.join(TMP, "six.json")
    check(rrcf("explain", "--spec", SPEC, "--policy", "policies/taxi-v3/optimal.csv", "--state", "x=0,y=0,P=R,D=Y",
               "--output", base).returncode == 0, "explain")
    rep = json.load(open(base))
    minimal = rep["counterfactuals"]["minimal"]
    check(len(minimal) == 6, f"{len(minimal)} minimal counterfactuals")
    shown = [f"(x={m['state'][0]},y={m['state'][1]},P={m['state'][2]},D={m['state'][3]})" for m in minimal]

    def diffed(name, edit):
        other = json.loads(json.dumps(rep))
        edit(other["counterfactuals"])
        path = os.path.join(TMP, name)
        json.dump(other, open(path, "w"))
        r = rrcf("diff", base, path)
        lines = [l for l in r.stdout.splitlines() if "minimal counterfactuals differ" in l]
        return r, lines[0] if lines else ""

    # One state's action changed, both lists complete: that state alone, as a change (it was -X; +Y of another state).
    r, line = diffed("changed.json", lambda c: c["minimal"][3].update(action_label="NORTH", action=1))
    check(r.returncode == 1 and f"; ~{shown[3]} ⇒ {minimal[3]['action_label']} → NORTH" in line, r.stdout)
    check("; -" not in line and "; +" not in line and line.count(" ⇒ ") == 1, f"more than the change named: {line}")
    # A list that lost an entry, and one that gained it: the state is named.
    r, line = diffed("lost.json", lambda c: (c["minimal"].pop(5), c.update(minimal_count=5)))
    check(f"6 → 5; -{shown[5]} ⇒ {minimal[5]['action_label']}" in line and "; +" not in line, r.stdout)
    lost = os.path.join(TMP, "lost.json")
    r = rrcf("diff", lost, base)
    check(r.returncode == 1 and f"5 → 6; +{shown[5]} ⇒ {minimal[5]['action_label']}" in r.stdout, r.stdout)
    # Bounded: the first report lists 2 of 6. A change past what it lists cannot be seen (the comparison says
    # it is partial); one within it is named.
    bounded = os.path.join(TMP, "bounded.json")
    cut = json.loads(json.dumps(rep))
    cut["counterfactuals"]["minimal"] = cut["counterfactuals"]["minimal"][:2]
    json.dump(cut, open(bounded, "w"))
    r = rrcf("diff", bounded, base)  # 2 of 6 listed, with nothing saying the list was bounded: damage
    check(r.returncode == 2 and "no minimal_listed_limit saying the list was bounded" in r.stderr, r.stderr)
    cut["counterfactuals"]["minimal_listed_limit"] = 2
    json.dump(cut, open(bounded, "w"))
    later = os.path.join(TMP, "later.json")
    far = json.loads(json.dumps(rep))
    far["counterfactuals"]["minimal"][4].update(action_label="NORTH", action=1)
    json.dump(far, open(later, "w"))
    r = rrcf("diff", bounded, later)
    check("minimal counterfactuals differ" not in r.stdout and "by the states both reports list" in r.stdout, r.stdout)
    near = json.loads(json.dumps(rep))
    near["counterfactuals"]["minimal"][1].update(action_label="NORTH", action=1)
    json.dump(near, open(later, "w"))
    r = rrcf("diff", bounded, later)
    check(r.returncode == 1 and f"; ~{shown[1]} ⇒ {minimal[1]['action_label']} → NORTH" in r.stdout, r.stdout)


@test
def ci_regression_example():
    script = os.path.join(SRC, "examples/ci-regression/check.sh")
    env = dict(os.environ, RRCF=RRCF)
    r = subprocess.run([script], capture_output=True, text=True, env=env, timeout=300)
    check(r.returncode == 0 and "equal: 8 explanations" in r.stdout, r.stdout + r.stderr)
    env["POLICY"] = "policies/taxi-v3/mlp-50.onnx"
    r = subprocess.run([script], capture_output=True, text=True, env=env, timeout=300)
    check(r.returncode == 1 and "seed pickup-at-R: action PICKUP → NORTH" in r.stdout, r.stdout + r.stderr)


if __name__ == "__main__":
    main(TMP)
