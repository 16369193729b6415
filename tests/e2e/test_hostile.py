#!/usr/bin/env python3
"""Hostile inputs, round three, where a case file (tests/bad-inputs/) cannot say
it: planted links inside a batch being resumed, standard input that never ends,
a disk that fails between the renames of a set of outputs (an LD_PRELOAD shim,
tests/fault/fault_shim.c), a policy program's processes when rrcf itself is
SIGKILLed, and terminal escapes in a spec's labels.
Usage: test_hostile.py RRCF_BINARY SOURCE_DIR FAULT_SHIM"""
import json
import os
import shutil
import stat
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, main, test  # noqa: E402

RRCF, SRC, SHIM = sys.argv[1], sys.argv[2], sys.argv[3]
TMP = tempfile.mkdtemp(prefix="rrcf-hostile-")
SPEC, TABLE = "configs/taxi-v3.yaml", "policies/taxi-v3/optimal.csv"
PY = "/usr/bin/python3"


def rrcf(*args, env=None, stdin=None, timeout=120):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, **(env or {})), stdin=stdin)


def one_error(r, fragment, what):
    lines = r.stderr.splitlines()
    check(r.returncode == 2 and len(lines) == 1 and lines[0].startswith("rrcf: error: ") and fragment in lines[0],
          f"{what}: exit {r.returncode}, stderr {r.stderr!r}")


def scratch(name):
    d = os.path.join(TMP, name)
    os.makedirs(d)
    return d


def seeds_file(d, n=5):
    path = os.path.join(d, "seeds.txt")
    with open(path, "w") as f:
        f.write("".join(f"{i % 5},{i // 5 % 5},{i % 4},{(i + 1) % 4}\n" for i in range(n)))
    return path


@test
def resume_refuses_planted_links_inside_the_batch():
    d = scratch("links")
    seeds = seeds_file(d)
    out = os.path.join(d, "b")
    r = rrcf("batch", "--spec", SPEC, "--policy", TABLE, "--seeds", seeds, "--out", out)
    check(r.returncode == 0, r.stderr)
    elsewhere = os.path.join(d, "elsewhere")
    os.makedirs(elsewhere)
    for sub in ("reports", "errors"):
        moved = os.path.join(d, sub + ".real")
        os.rename(os.path.join(out, sub), moved)
        os.symlink(elsewhere, os.path.join(out, sub))
        one_error(rrcf("batch", "--spec", SPEC, "--policy", TABLE, "--seeds", seeds, "--out", out, "--resume"),
                  f"{sub}: is a symbolic link", f"a planted {sub}/ link")
        check(os.listdir(elsewhere) == [], f"written through the {sub}/ link: {os.listdir(elsewhere)}")
        os.remove(os.path.join(out, sub))
        os.rename(moved, os.path.join(out, sub))
    for name in ("summary.csv", "summary.jsonl", "batch.json"):
        victim = os.path.join(d, "victim-" + name)
        path = os.path.join(out, name)
        if not os.path.exists(path):
            continue
        os.rename(path, victim)
        os.symlink(victim, path)
        before = open(victim, "rb").read()
        r = rrcf("batch", "--spec", SPEC, "--policy", TABLE, "--seeds", seeds, "--out", out, "--resume")
        check(open(victim, "rb").read() == before, f"{name}: the file behind the link was written")
        one_error(r, "is a symbolic link", f"a planted {name} link")
        os.remove(path)
        os.rename(victim, path)
    r = rrcf("batch", "--spec", SPEC, "--policy", TABLE, "--seeds", seeds, "--out", out, "--resume")
    check(r.returncode == 0, f"the repaired batch resumes: {r.stderr}")


@test
def seeds_from_a_device_on_stdin_are_refused_at_once():
    d = scratch("stdin")
    started = time.monotonic()
    with open("/dev/zero", "rb") as zero:
        r = rrcf("batch", "--spec", SPEC, "--policy", TABLE, "--seeds", "-", "--out", os.path.join(d, "b"),
                 stdin=zero, timeout=30)
    one_error(r, "<stdin>: is a device", "/dev/zero as the seed list")
    check(time.monotonic() - started < 20, "reading /dev/zero took too long")
    with open(seeds_file(d), "rb") as f:  # a file on stdin still works
        r = rrcf("batch", "--spec", SPEC, "--policy", TABLE, "--seeds", "-", "--out", os.path.join(d, "c"), stdin=f)
    check(r.returncode == 0, r.stderr)


def shim_env(**faults):
    # ASan insists on coming first among the libraries; the shim does not need it to.
    asan = os.environ.get("ASAN_OPTIONS", "")
    return dict({k: str(v) for k, v in faults.items()}, LD_PRELOAD=SHIM,
                ASAN_OPTIONS=(asan + ":" if asan else "") + "verify_asan_link_order=0")


def leftovers(d, keep):
    return sorted(set(os.listdir(d)) - set(keep))


@test
def a_failed_rename_part_way_leaves_none_of_the_outputs():
    d = scratch("renames")
    explain = ("explain", "--spec", SPEC, "--policy", TABLE, "--state", "0,1,2,1")
    sets = {
        "report and picture": (explain + ("-o", f"{d}/r.json", "--render", f"{d}/r.svg"), ["r.json", "r.svg"]),
        "report and mask": (explain + ("-o", f"{d}/m.json", "--region-output", "mask"),
                            ["m.json", "m.region.npy", "m.minimal.npy"]),
        "comparison and picture": (("compare", "--spec", SPEC, "--policy", TABLE, "--policy",
                                    "policies/taxi-v3/mlp-100.onnx", "--seeds", seeds_file(d, 3), "-o",
                                    f"{d}/c.json", "--render", f"{d}/c.html"), ["c.json", "c.html"]),
    }
    for what, (args, files) in sets.items():
        before = leftovers(d, [])
        for n in range(1, len(files) + 1):  # the n-th rename fails: none of the files is left
            r = rrcf(*args, env=shim_env(RRCF_FAIL_RENAME=n))
            one_error(r, "cannot write", f"{what}, rename {n} failing")
            check(leftovers(d, before) == [], f"{what}, rename {n} failing: left {leftovers(d, before)}")
        r = rrcf(*args, env=shim_env(RRCF_FAIL_FSYNC=1))
        one_error(r, "cannot write", f"{what}, fsync failing")
        check(leftovers(d, before) == [], f"{what}, fsync failing: left {leftovers(d, before)}")
        r = rrcf(*args)
        check(r.returncode == 0, f"{what}: a clean rerun after the failures: {r.stderr}")
        check(leftovers(d, before) == sorted(files), f"{what}: {leftovers(d, before)}")
        # With --overwrite, a failure part-way puts back every file it had replaced.
        old = {f: open(os.path.join(d, f), "rb").read() for f in files}
        for f in files:
            open(os.path.join(d, f), "ab").write(b"\nold")
            old[f] += b"\nold"
        for n in range(1, len(files) + 1):
            r = rrcf(*args, "--overwrite", env=shim_env(RRCF_FAIL_RENAME=n))
            one_error(r, "cannot write", f"{what} --overwrite, rename {n} failing")
            now = {f: open(os.path.join(d, f), "rb").read() for f in files}
            check(now == old, f"{what} --overwrite, rename {n} failing: files not as they were")
            check(leftovers(d, before) == sorted(files), f"{what}: left {leftovers(d, before)}")
        for f in files:
            os.remove(os.path.join(d, f))


def fails_until_it_succeeds(variable, args, target, what):
    """Runs args with the Nth call of `variable`'s function failing, N = 1, 2, ... until a run succeeds: each
    failing run is one error line with nothing at `target` and no staging left beside it. Returns how many
    calls failed before."""
    parent = os.path.dirname(target)
    before = leftovers(parent, [])
    for n in range(1, 60):
        r = rrcf(*args, env=shim_env(**{variable: n}))
        if r.returncode == 0:
            check(os.path.exists(target), f"{what}: exit 0 and no {target}")
            return n - 1
        one_error(r, "cannot", f"{what}, {variable}={n}")
        check(not os.path.exists(target), f"{what}, {variable}={n}: {target} was left")
        check(leftovers(parent, before) == [], f"{what}, {variable}={n}: left {leftovers(parent, before)}")
    raise AssertionError(f"{what}: still failing at the 60th call")


@test
def atlases_shards_merges_and_checkpoints_write_nothing_when_a_fsync_or_rename_fails():
    """Every fsync and every rename of the directory writers (atlas, atlas shard, merge) and of a checkpoint,
    failing in turn: one error line, nothing at the target, nothing staged beside it; then 0644 files."""
    d = scratch("directories")
    shard_dirs = []
    for k in range(2):
        shard_dirs.append(os.path.join(d, f"keep-{k}"))
        r = rrcf("atlas", "--spec", SPEC, "--policy", TABLE, "--shard", f"{k}/2", "--out", shard_dirs[-1], "--quiet")
        check(r.returncode == 0, r.stderr)
    cases = {
        "atlas": (("atlas", "--spec", SPEC, "--policy", TABLE, "--out", f"{d}/atlas", "--quiet"), f"{d}/atlas"),
        "atlas shard": (("atlas", "--spec", SPEC, "--policy", TABLE, "--shard", "1/2", "--out", f"{d}/shard",
                         "--quiet"), f"{d}/shard"),
        "merge": (("merge", *shard_dirs, "--spec", SPEC, "--out", f"{d}/merged", "--quiet"), f"{d}/merged"),
        # the checkpoint alone (the report on stdout): it is written first, on its own (docs/reliability.md)
        "checkpoint": (("explain", "--spec", SPEC, "--policy", TABLE, "--state", "0,1,2,1", "--max-expanded", "3",
                        "--checkpoint", f"{d}/c.ckpt"), f"{d}/c.ckpt"),
    }
    for what, (args, target) in cases.items():
        fsyncs = fails_until_it_succeeds("RRCF_FAIL_FSYNC", args, target, what)
        check(fsyncs >= 1, f"{what}: no fsync was made before it succeeded")
        shutil.rmtree(target) if os.path.isdir(target) else os.remove(target)
        renames = fails_until_it_succeeds("RRCF_FAIL_RENAME", args, target, what)
        check(renames >= 1, f"{what}: no rename was made before it succeeded")
        files = [os.path.join(target, n) for n in os.listdir(target)] if os.path.isdir(target) else [target]
        for f in files:
            check(stat.S_IMODE(os.stat(f).st_mode) == 0o644, f"{what}: {f} has mode {oct(os.stat(f).st_mode)}")


PROGRAM = r'''
import os, subprocess, sys
sys.path.insert(0, os.path.join(sys.argv[1], "python"))
child = subprocess.Popen(["sleep", "300"])  # the program's own child, in its process group
open(sys.argv[2], "w").write(f"{os.getpid()} {child.pid}\n")
sys.stdin.readline()  # the handshake
sys.stdout.write('{"protocol": "rrcf.policy/1", "framing": "json"}\n'); sys.stdout.flush()
sys.stdin.readline()  # the first request: never answered, so rrcf waits here
open(sys.argv[2] + ".asked", "w").write("asked\n")
sys.stdin.read()
'''


def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie is dead (init reaps it later)
    except OSError:
        return False


@test
def no_process_of_a_program_outlives_rrcf_killed():
    d = scratch("sigkill")
    prog = os.path.join(d, "policy program.py")
    open(prog, "w").write(PROGRAM)
    commands = {
        "a quoted argument": f'exec:{PY} "{prog}" {SRC} {d}/pids-quoted',
        "a shell list": f'exec:cd {d} && {PY} "{prog}" {SRC} {d}/pids-list',
        "a plain command": None,
    }
    plain = os.path.join(d, "plain.py")
    open(plain, "w").write(PROGRAM)
    commands["a plain command"] = f"exec:{PY} {plain} {SRC} {d}/pids-plain"
    for what, command in commands.items():
        pids = command.rsplit(" ", 1)[1]
        p = subprocess.Popen([RRCF, "explain", "--spec", SPEC, "--policy", command, "--state", "0,1,2,1",
                              "--policy-timeout", "600"], cwd=SRC, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 60
        while not os.path.exists(pids + ".asked") and time.monotonic() < deadline and p.poll() is None:
            time.sleep(0.02)  # waits for the program to be asked; what is tested does not depend on it
        check(os.path.exists(pids + ".asked"), f"{what}: the program was never asked (rrcf exit {p.poll()})")
        program, grandchild = (int(x) for x in open(pids).read().split())
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        deadline = time.monotonic() + 10
        while (alive(program) or alive(grandchild)) and time.monotonic() < deadline:
            time.sleep(0.02)
        left = [n for n, pid in (("program", program), ("its child", grandchild)) if alive(pid)]
        for pid in (program, grandchild):
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        check(not left, f"{what}: {', '.join(left)} outlived rrcf killed by SIGKILL")


@test
def a_signal_to_rrcf_and_its_program_together_is_an_interruption():
    """As scancel, a time limit or preemption signal every process of a job: the
    program may die first, and that must not read as the program's failure."""
    d = scratch("scancel")
    prog = os.path.join(d, "p.py")
    serving = ("import os, sys\nsys.path.insert(0, os.path.join(sys.argv[1], 'python'))\n"
               "if os.path.exists(sys.argv[2] + '.serve'):\n"
               "    from rrcf_policy import serve\n"
               "    serve(lambda states, space: [0] * len(states))\n"
               "    sys.exit(0)\n")
    open(prog, "w").write(serving + PROGRAM)  # the same program (and identity) answers once the flag file exists
    seeds = seeds_file(d, 3)
    for what, args in (("explain", ["explain", "--state", "0,1,2,1"]),
                       ("batch", ["batch", "--seeds", seeds, "--out", os.path.join(d, "b")])):
        pids = os.path.join(d, f"pids-{what}")
        p = subprocess.Popen([RRCF, *args, "--spec", SPEC, "--policy", f"exec:{PY} {prog} {SRC} {pids}",
                              "--policy-timeout", "600"], cwd=SRC, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        deadline = time.monotonic() + 60
        while not os.path.exists(pids + ".asked") and time.monotonic() < deadline and p.poll() is None:
            time.sleep(0.02)
        check(os.path.exists(pids + ".asked"), f"{what}: the program was never asked")
        program, grandchild = (int(x) for x in open(pids).read().split())
        os.kill(program, signal.SIGTERM)  # the program first: the worst order
        os.kill(p.pid, signal.SIGTERM)
        out, err = p.communicate(timeout=60)
        os.kill(grandchild, signal.SIGKILL) if alive(grandchild) else None
        check(p.returncode == 130, f"{what}: exit {p.returncode}, expected 130 (interrupted): {err}")
        check("fix the program" not in err and "killed by signal" not in err, f"{what}: the program blamed: {err}")
    check(not os.path.exists(os.path.join(d, "b", "errors")) or os.listdir(os.path.join(d, "b", "errors")) == [],
          "the interrupted seed was recorded as failed")
    for f in ("pids-batch", "pids-batch.asked"):  # as before the first run: a file the command names is hashed
        os.remove(os.path.join(d, f))
    open(os.path.join(d, "pids-batch.serve"), "w").write("serve\n")
    r = rrcf("batch", "--seeds", seeds, "--out", os.path.join(d, "b"), "--resume", "--spec", SPEC,
             "--policy", f"exec:{PY} {prog} {SRC} {d}/pids-batch", "--policy-timeout", "600")
    check(r.returncode == 0, f"--resume after the interruption: {r.stderr}")


@test
def labels_with_terminal_escapes_are_printed_escaped():
    d = scratch("escapes")
    spec = os.path.join(d, "s.yaml")
    with open(spec, "w") as f:
        f.write('name: "esc\\e[2J"\n'
                'factors:\n'
                '  - {name: x, kind: numeric, range: [0, 3]}\n'
                '  - {name: c, kind: categorical, values: [plain, "\\e[2Jwiped", "\\u009b31mred"]}\n'
                'actions: ["\\e]52;c;SGVsbG8=\\a", "\\u202eevil", plain]\n')
    table = os.path.join(d, "t.csv")
    with open(table, "w") as f:
        f.write("x,c,action\n" + "".join(f"{x},{c},{0 if x < 2 else 2}\n" for x in range(4) for c in range(3)))
    for args, shown in ((("explain", "--spec", spec, "--policy", table, "--state", "1,2", "--format", "text"),
                         ("\\x1b]52;c;SGVsbG8=\\x07 at", "c=\\u009b31mred")),
                        (("check", "--spec", spec, "--policy", table),
                         ("spec esc\\x1b[2J", "\\x1b[2Jwiped", "\\u202eevil"))):
        r = rrcf(*args)
        check(r.returncode == 0, r.stderr)
        raw = [c for c in ("\x1b", "\x07", "\u009b", "\u202e") if c in r.stdout]
        check(not raw, f"{args[0]} printed raw {raw!r}: {r.stdout!r}")
        missing = [t for t in shown if t not in r.stdout]
        check(not missing, f"{args[0]}: the labels are not shown escaped ({missing}): {r.stdout!r}")
    report = json.loads(rrcf("explain", "--spec", spec, "--policy", table, "--state", "1,2",
                             "--format", "json").stdout)  # JSON keeps the labels as they are
    check(report["seed"]["action_label"] == "\x1b]52;c;SGVsbG8=\x07", report["seed"])
    stored = os.path.join(d, "r.json")
    check(rrcf("explain", "--spec", spec, "--policy", table, "--state", "1,2", "-o", stored).returncode == 0, "")
    other = os.path.join(d, "t2.csv")
    with open(other, "w") as f:
        f.write("x,c,action\n" + "".join(f"{x},{c},{0 if x < 1 else 2}\n" for x in range(4) for c in range(3)))
    stored2 = os.path.join(d, "r2.json")
    check(rrcf("explain", "--spec", spec, "--policy", other, "--state", "0,2", "-o", stored2).returncode == 0, "")
    for args in (("verify", stored, "--spec", spec, "--policy", table),
                 ("compare", "--spec", spec, "--policy", table, "--policy", other, "--state", "1,2", "--format", "text"),
                 ("compare", "--spec", spec, "--policy", table, "--policy", other, "--state", "1,2",
                  "--format", "markdown"),
                 ("diff", stored, stored2)):
        r = rrcf(*args)
        check(r.returncode in (0, 1), f"{args[0]}: {r.stderr}")
        raw = [c for c in ("\x1b", "\x07", "\u009b", "\u202e") if c in r.stdout]
        check(not raw, f"{' '.join(args[:2])} printed raw {raw!r}: {r.stdout!r}")
        check("\\x1b" in r.stdout or "\\u009b" in r.stdout, f"{args[0]}: no label shown: {r.stdout!r}")


if __name__ == "__main__":
    main(TMP)
