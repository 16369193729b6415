#!/usr/bin/env python3
"""The shipped Slurm workflow (examples/slurm/) through the real binary, under a
stand-in `sbatch` that runs each array task in turn with the environment Slurm
gives it (SLURM_ARRAY_TASK_ID, _COUNT, _MIN, _MAX, _STEP) and then the merge:
the merged batch equals one batch over the same seeds; a rerun of one task (as
`sbatch --array=K`) finishes its own shard. It checks the files and the calls,
not Slurm itself (which CI does not run here).
Usage: test_slurm.py RRCF_BINARY SOURCE_DIR"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import batch_reports as reports, check, main, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-slurm-")
SUBMIT = os.path.join(SRC, "examples", "slurm", "submit.sh")
TEMPLATE = os.path.join(SRC, "examples", "slurm", "rrcf.sbatch")

FAKE_SBATCH = r'''#!/usr/bin/env python3
"""A stand-in for sbatch: records its arguments and runs the job at once."""
import json, os, subprocess, sys
calls = os.environ["FAKE_SBATCH_CALLS"]
args = sys.argv[1:]
with open(calls, "a") as f:
    f.write(json.dumps(args) + "\n")
job = str(1000 + sum(1 for _ in open(calls)))
opts = {a.split("=", 1)[0]: a.split("=", 1)[1] if "=" in a else True for a in args if a.startswith("--")}
if "--wrap" in args:
    with open(os.path.join(os.environ["FAKE_SBATCH_LOGS"], "merge.log"), "a") as log:
        code = subprocess.run(["bash", "-c", args[args.index("--wrap") + 1]], stdout=log, stderr=log).returncode
    with open(calls + ".exits", "a") as f:
        f.write(f"merge {code}\n")
    print(job)
else:
    script = args[-1]
    first, last = (int(x) for x in opts["--array"].split("-"))
    for task in range(first, last + 1):
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_COUNT=str(last - first + 1),
                   SLURM_ARRAY_TASK_MIN=str(first), SLURM_ARRAY_TASK_MAX=str(last), SLURM_ARRAY_TASK_STEP="1",
                   SLURM_ARRAY_JOB_ID=job, SLURM_CPUS_PER_TASK="1")
        with open(os.path.join(os.environ["FAKE_SBATCH_LOGS"], f"task-{task}.log"), "a") as log:
            code = subprocess.run(["bash", script], env=env, stdout=log, stderr=log).returncode
        with open(calls + ".exits", "a") as f:
            f.write(f"{task} {code}\n")
    print(job)
'''


def setup(name):
    d = os.path.join(TMP, name)
    os.makedirs(os.path.join(d, "bin"))
    os.makedirs(os.path.join(d, "logs"))
    sbatch = os.path.join(d, "bin", "sbatch")
    open(sbatch, "w").write(FAKE_SBATCH)
    os.chmod(sbatch, 0o755)
    env = dict(os.environ, PATH=f"{d}/bin:{os.environ['PATH']}", RRCF=os.path.abspath(RRCF),
               FAKE_SBATCH_CALLS=f"{d}/calls.jsonl", FAKE_SBATCH_LOGS=f"{d}/logs")
    seeds = os.path.join(d, "seeds.txt")
    with open(seeds, "w") as f:
        f.write("".join(f"{i // 100},{i // 20 % 5},{i // 4 % 5},{i % 4}\n" for i in range(0, 500, 7)))
    return d, env, seeds


@test
def the_shipped_workflow_merges_to_one_batch():
    d, env, seeds = setup("workflow")
    out = os.path.join(d, "results")
    r = subprocess.run([SUBMIT, "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv",
                        "--seeds", seeds, "--out", out, "--tasks", "4", "--quiet"], cwd=SRC, env=env,
                       capture_output=True, text=True, timeout=300)
    check(r.returncode == 0 and "array job 1001" in r.stdout and "merge job 1002" in r.stdout, r.stdout + r.stderr)
    calls = [json.loads(l) for l in open(f"{d}/calls.jsonl")]
    check("--array=0-3" in calls[0] and calls[0][-1].endswith("rrcf.sbatch"), calls[0])
    check("--dependency=afterany:1001" in calls[1], f"the merge is not afterany the array: {calls[1]}")
    exits = [l for l in open(f"{d}/calls.jsonl.exits").read().split("\n") if l]
    check(len(exits) == 5 and all(l.endswith(" 0") for l in exits), f"task and merge exits: {exits}")
    one = os.path.join(d, "one")
    r = subprocess.run([RRCF, "batch", "--spec", os.path.join(SRC, "configs/taxi-v3.yaml"), "--policy",
                        os.path.join(SRC, "policies/taxi-v3/optimal.csv"), "--seeds", seeds, "--out", one, "--quiet"],
                       cwd=SRC, capture_output=True, text=True)  # the paths submit.sh hands the tasks
    check(r.returncode == 0, r.stderr)
    check(reports(os.path.join(out, "merged")) == reports(one), "the merged shards differ from one batch")
    # A rerun of one task, as `sbatch --array=2`: Slurm says COUNT=1, MIN=MAX=2; the shard stays 2/4.
    shard = os.path.join(out, "shard-2")
    lost = sorted(os.listdir(os.path.join(shard, "reports")))[:3]
    for name in lost:
        os.remove(os.path.join(shard, "reports", name))
    task_env = dict(env, RRCF_SPEC=os.path.join(SRC, "configs/taxi-v3.yaml"),
                    RRCF_POLICY=os.path.join(SRC, "policies/taxi-v3/optimal.csv"), RRCF_SEEDS=seeds, RRCF_OUT=out,
                    RRCF_TASKS="4", RRCF_FLAGS="--quiet", SLURM_ARRAY_TASK_ID="2", SLURM_ARRAY_TASK_COUNT="1",
                    SLURM_ARRAY_TASK_MIN="2", SLURM_ARRAY_TASK_MAX="2", SLURM_ARRAY_TASK_STEP="1")
    r = subprocess.run(["bash", TEMPLATE], cwd=SRC, env=task_env, capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, f"the rerun of task 2: {r.stderr}")
    check(all(os.path.exists(os.path.join(shard, "reports", n)) for n in lost), "the rerun did not redo its seeds")
    shutil.rmtree(os.path.join(out, "merged"))
    r = subprocess.run([RRCF, "merge", *sorted(os.path.join(out, f"shard-{k}") for k in range(4)), "--out",
                        os.path.join(out, "merged")], capture_output=True, text=True)
    check(r.returncode == 0 and reports(os.path.join(out, "merged")) == reports(one), r.stderr)


@test
def the_template_appends_requeues_and_passes_failures_on():
    text = open(TEMPLATE).read()
    for directive in ("#SBATCH --requeue", "#SBATCH --open-mode=append"):
        check(directive in text, f"{directive} missing from the template")
    d, env, seeds = setup("failing")
    r = subprocess.run([SUBMIT, "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/missing.csv",
                        "--seeds", seeds, "--out", os.path.join(d, "results"), "--tasks", "2"], cwd=SRC, env=env,
                       capture_output=True, text=True, timeout=300)
    exits = [l for l in open(f"{d}/calls.jsonl.exits").read().split("\n") if l]
    tasks = [l for l in exits if not l.startswith("merge")]
    check(len(tasks) == 2 and all(l.endswith(" 2") for l in tasks), f"a missing policy: task exits {exits}")
    check(any(l.startswith("merge") and not l.endswith(" 0") for l in exits), "the merge of failed shards succeeded")
    r = subprocess.run([SUBMIT, "--spec", "configs/taxi-v3.yaml"], cwd=SRC, env=env, capture_output=True, text=True)
    check(r.returncode == 2 and "usage:" in r.stderr, r.stderr)
    r = subprocess.run([SUBMIT, "--spec", "configs/taxi-v3.yaml", "--policy", "p", "--seeds", seeds, "--out", "o",
                        "--tasks", "zero"], cwd=SRC, env=env, capture_output=True, text=True)
    check(r.returncode == 2 and "--tasks must be a positive number" in r.stderr, r.stderr)


if __name__ == "__main__":
    main(TMP)
