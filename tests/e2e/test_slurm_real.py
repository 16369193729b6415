#!/usr/bin/env python3
"""The shipped Slurm workflow (examples/slurm/) on a real single-node Slurm
(Debian's slurm-wlm and munge, started by tests/slurm/cluster.sh under a
scratch directory, stopped by pid at the end): submit.sh over all 500 Taxi-v3
states in 4 tasks, merged equal to one batch, for the table and for a process
policy; one task of the process policy cancelled mid-run (scancel signals the
task's processes together: rrcf reports an interruption, not a broken policy),
the afterany merge refusing the unfinished shard, the task rerun as documented
and the merge then equal again; and a stepped array (--array=0-6:2).
Skipped without slurm-wlm locally; in CI (CI=true) it fails instead.
Usage: test_slurm_real.py RRCF_BINARY SOURCE_DIR"""
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import batch_reports, check, conditional, in_ci, main, skip  # noqa: E402

RRCF, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
TMP = tempfile.mkdtemp(prefix="rrcf-slurm-real-")
CLUSTER = os.path.join(SRC, "tests", "slurm", "cluster.sh")
SUBMIT = os.path.join(SRC, "examples", "slurm", "submit.sh")
TEMPLATE = os.path.join(SRC, "examples", "slurm", "rrcf.sbatch")
SPEC, TABLE = os.path.join(SRC, "configs", "taxi-v3.yaml"), os.path.join(SRC, "policies", "taxi-v3", "optimal.csv")

# The table as a program; task 2's first run holds its answer until scancel
# ends it (no sleep decides when: the test waits for the marker, then cancels).
PROGRAM = """import csv, os, sys, time
sys.path.insert(0, {python!r})
from rrcf_policy import serve
table = {{}}
for row in csv.DictReader(open({table!r})):
    action = row.pop("action")
    table[tuple(sorted(row.items()))] = action
hold = os.environ.get("SLURM_ARRAY_TASK_ID") == "2" and not os.path.exists({release!r})
def act(states, space):
    if hold:
        open({marker!r}, "w").close()
        time.sleep(600)
    return [table[tuple(sorted((k, str(v)) for k, v in space.values(s).items()))] for s in states]
serve(act, name="held table")
"""


def slurm(*args, env):
    r = subprocess.run(list(args), env=env, capture_output=True, text=True, timeout=60)
    check(r.returncode == 0, f"{' '.join(args)}: {r.stdout}{r.stderr}")
    return r.stdout


def wait_for(jobs, env, timeout=240):
    """Until none of the jobs (ids, array tasks included) is pending or running."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if not slurm("squeue", "-h", "-o", "%i", "-j", ",".join(jobs), env=env).strip():
            return
        time.sleep(0.5)
    raise AssertionError(f"jobs {jobs} still queued after {timeout} s: " + slurm("squeue", env=env))


def job_state(job, env):
    out = slurm("scontrol", "show", "job", job, env=env)
    return dict(field.split("=", 1) for field in out.split() if "=" in field)


def submit(env, out, policy, cwd):
    r = subprocess.run([SUBMIT, "--spec", SPEC, "--policy", policy, "--seeds", SEEDS, "--out", out, "--tasks", "4",
                        "--quiet"], env=env, cwd=cwd, capture_output=True, text=True, timeout=60)
    check(r.returncode == 0, r.stdout + r.stderr)
    words = r.stdout.split()
    return words[words.index("array") + 2], words[words.index("merge") + 2]


def one_batch():
    one = os.path.join(TMP, "one")
    if not os.path.exists(one):
        r = subprocess.run([RRCF, "batch", "--spec", SPEC, "--policy", TABLE, "--seeds", SEEDS, "--out", one,
                            "--quiet"], capture_output=True, text=True)
        check(r.returncode == 0, r.stderr)
    return batch_reports(one)


SEEDS = os.path.join(TMP, "all-taxi.txt")


def start_cluster():
    if shutil.which("slurmctld") is None or shutil.which("munged") is None:
        if in_ci():
            raise AssertionError("slurm-wlm and munge are not installed, and CI must run this check "
                                 "(scripts/install-deps.sh --with-tests installs them)")
        skip("slurm-wlm or munge is not installed (scripts/install-deps.sh --with-tests installs them)")
    r = subprocess.run([CLUSTER, "start", os.path.join(TMP, "cluster")], capture_output=True, text=True, timeout=120)
    if r.returncode == 77 and not in_ci():
        skip(r.stderr.strip())
    check(r.returncode == 0, r.stdout + r.stderr)
    conf = r.stdout.strip().split("=", 1)[1]
    return dict(os.environ, SLURM_CONF=conf, RRCF=RRCF)


@conditional
def the_shipped_workflow_on_a_real_slurm():
    with open(SEEDS, "w") as f:
        f.write("".join(f"{i // 100},{i // 20 % 5},{i // 4 % 5},{i % 4}\n" for i in range(500)))
    env = start_cluster()
    try:
        expected = one_batch()
        table_run(env, expected)
        cancelled_and_rerun(env, expected)
        stepped_array(env, expected)
    finally:
        subprocess.run([CLUSTER, "stop", os.path.join(TMP, "cluster")], capture_output=True, timeout=60)


def table_run(env, expected):
    work = os.path.join(TMP, "table")
    os.makedirs(work)
    array, merge = submit(env, os.path.join(work, "results"), TABLE, work)
    wait_for([array, merge], env)
    check(job_state(merge, env)["JobState"] == "COMPLETED", job_state(merge, env))
    check(batch_reports(os.path.join(work, "results", "merged")) == expected, "merged differs from one batch")
    logs = sorted(n for n in os.listdir(work) if n.endswith(".log"))
    check(len(logs) == 4, logs)


def cancelled_and_rerun(env, expected):
    work = os.path.join(TMP, "program")
    os.makedirs(work)
    marker, release = os.path.join(work, "held"), os.path.join(work, "release")
    program = os.path.join(work, "held_table.py")
    with open(program, "w") as f:
        f.write(PROGRAM.format(python=os.path.join(SRC, "python"), table=TABLE, release=release, marker=marker))
    out = os.path.join(work, "results")
    array, merge = submit(env, out, f"exec:/usr/bin/python3 {program}", work)
    end = time.monotonic() + 120
    while not os.path.exists(marker):
        check(time.monotonic() < end, "task 2 never asked its program")
        time.sleep(0.2)
    slurm("scancel", f"{array}_2", env=env)
    wait_for([array, merge], env)
    log = open(os.path.join(work, f"rrcf-{array}_2.log")).read()
    check("interrupted after" in log and "rerun with --resume" in log, log)
    check("killed by signal" not in log and "fix the policy" not in log, log)
    check(job_state(merge, env)["JobState"] == "FAILED", job_state(merge, env))  # afterany: ran, and refused
    check(not os.path.exists(os.path.join(out, "merged")), "a merge of an unfinished shard")
    open(release, "w").close()
    rerun = slurm("sbatch", "--parsable", "--array=2", "--export=ALL,RRCF_SPEC={},RRCF_POLICY={},RRCF_SEEDS={},"
                  "RRCF_OUT={},RRCF_TASKS=4,RRCF_FLAGS=--quiet".format(SPEC, f"exec:/usr/bin/python3 {program}",
                                                                      SEEDS, out), TEMPLATE, env=dict(env, PWD=work))
    wait_for([rerun.strip().split(";")[0]], env)
    check("interrupted after" in open(os.path.join(work, f"rrcf-{array}_2.log")).read(), "the log was truncated")
    r = subprocess.run([RRCF, "merge", *[os.path.join(out, f"shard-{k}") for k in range(4)], "--out",
                        os.path.join(out, "merged")], capture_output=True, text=True)
    check(r.returncode == 0, r.stderr)
    merged = batch_reports(os.path.join(out, "merged"))
    check(len(merged) == 500, len(merged))
    check({k: answer(v) for k, v in merged.items()} == {k: answer(v) for k, v in expected.items()},
          "the rerun's merge differs from one batch")


def answer(report):
    """What a report answers, without the policy block (a program's identity is not the table's)."""
    return {k: v for k, v in report.items() if k != "policy"}


def stepped_array(env, expected):
    work = os.path.join(TMP, "stepped")
    os.makedirs(work)
    out = os.path.join(work, "results")
    exports = f"ALL,RRCF={RRCF},RRCF_SPEC={SPEC},RRCF_POLICY={TABLE},RRCF_SEEDS={SEEDS},RRCF_OUT={out}," \
              "RRCF_TASKS=4,RRCF_FLAGS=--quiet"
    job = slurm("sbatch", "--parsable", "--array=0-6:2", f"--export={exports}", TEMPLATE, env=env).strip()
    wait_for([job.split(";")[0]], env)
    shards = sorted(os.listdir(out))
    check(shards == ["shard-0", "shard-2", "shard-4", "shard-6"], shards)
    r = subprocess.run([RRCF, "merge", *[os.path.join(out, s) for s in shards], "--out", os.path.join(out, "merged")],
                       capture_output=True, text=True)
    check(r.returncode == 0 and batch_reports(os.path.join(out, "merged")) == expected, r.stderr)


if __name__ == "__main__":
    try:
        main()
    finally:
        shutil.rmtree(TMP, ignore_errors=True)
