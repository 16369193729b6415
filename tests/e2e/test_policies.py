#!/usr/bin/env python3
"""Bring-your-own policies through the real binary: process policies
(exec:COMMAND and .exec.yaml files, both framings, explain/batch/check/render,
--jobs, children ended on every path), the examples in examples/policies/, and
Markov games (--agent). The SB3 converter and the PyTorch example are
@conditional: they need Debian's python3-torch (and ../shared for SB3).
Usage: test_policies.py RRCF_BINARY SOURCE_DIR"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import SKIPPED, check, conditional, flood, in_ci, main, shared_dir, skip, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-policies-")
PY = sys.executable
TAXI = "configs/taxi-v3.yaml"
OPTIMAL = "policies/taxi-v3/optimal.csv"
SEEDS = ["0,1,2,1", "0,0,0,2", "3,2,InTaxi,B", "4,4,B,R"]
HELPER = os.path.join(os.path.abspath(SRC), "python")


def seed_reports(out):
    """A batch's reports in seed-list order (the summary names each seed's id)."""
    rows = sorted((json.loads(line) for line in open(os.path.join(out, "summary.jsonl"))), key=lambda r: r["position"])
    return [json.load(open(os.path.join(out, "reports", row["id"] + ".json"))) for row in rows]


def rrcf(*args, env=None, timeout=300):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, **(env or {})))


def report(*args):
    r = rrcf("explain", *args, "--format", "json")
    check(r.returncode == 0, r.stderr)
    return json.loads(r.stdout)


def answer(rep):
    """A report without what names the policy or times the run, or what only some policies have (a margin)."""
    rep = dict(rep)
    for key in ("policy", "stats"):
        rep.pop(key, None)
    rep["seed"] = {k: v for k, v in rep["seed"].items() if k not in ("margin", "tied_with")}
    return rep


def same_explanations(spec, policy_a, policy_b, seeds, *extra):
    for s in seeds:
        a = report("--spec", spec, "--policy", policy_a, "--state", s, *extra)
        b = report("--spec", spec, "--policy", policy_b, "--state", s, *extra)
        check(answer(a) == answer(b), f"{policy_a} and {policy_b} explain {s} differently")


def program(name, text):
    path = os.path.join(TMP, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def pid_log_program(log):
    """A helper-served copy of optimal.csv that logs its pid once it starts."""
    return program("logged.py", f"""
import os, sys
sys.path.insert(0, {HELPER!r})
from rrcf_policy import serve
open({log!r}, "a").write(f"{{os.getpid()}}\\n")
rows = [l.strip().split(",") for l in open({os.path.join(SRC, OPTIMAL)!r})][1:]
table = {{tuple(r[:4]): r[4] for r in rows}}
serve(lambda states, space: [table[tuple(str(v) for v in space.values(s).values())] for s in states], name="logged")
""")


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:  # a zombie is dead, but not reaped
        return f.read().split(") ")[1][0] != "Z"


@test
def a_python_program_explains_as_its_table():
    same_explanations(TAXI, OPTIMAL, f"exec:{PY} examples/policies/taxi_table.py {OPTIMAL}", SEEDS)
    # every batch size, one state per call too, and with --jobs 2
    same_explanations(TAXI, OPTIMAL, f"exec:{PY} examples/policies/taxi_table.py {OPTIMAL}", SEEDS[:2],
                      "--batch-size", "1", "--materialize", "never")
    same_explanations(TAXI, OPTIMAL, f"exec:{PY} examples/policies/taxi_table.py {OPTIMAL}", SEEDS[:2],
                      "--jobs", "2", "--materialize", "never", "--batch-size", "7")


@test
def the_report_names_the_program_and_its_settings():
    rep = report("--spec", TAXI, "--policy", f"exec:{PY} examples/policies/taxi_table.py {OPTIMAL}",
                 "--state", SEEDS[0], "--policy-timeout", "30")
    p = rep["policy"]
    check(p["format"] == "exec" and p["path"].startswith("exec:"), p)
    settings = {s["key"]: (s["value"], s["from"]) for s in p["settings"]}
    check(settings["framing"] == ("binary", "program"), settings)
    check(settings["name"] == ("taxi table optimal.csv", "program"), settings)
    check(settings["timeout_s"] == ("30", "flag"), settings)
    check(settings["command"][1] == "flag", settings)


def heuristic_table(path):
    """examples/policies/taxi_heuristic.awk's rule, in Python, as a CSV table."""
    locs = [(0, 0), (0, 4), (4, 0), (4, 3)]
    labels = ["R", "G", "Y", "B", "InTaxi"]
    actions = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]
    with open(path, "w") as f:
        f.write("x,y,P,D,action\n")
        for x in range(5):
            for y in range(5):
                for p in range(5):
                    for d in range(4):
                        tx, ty = locs[p if p < 4 else d]
                        a = (4 if p < 4 else 5) if (x, y) == (tx, ty) else 2 if y < ty else 3 if y > ty else \
                            0 if x < tx else 1
                        f.write(f"{x},{y},{labels[p]},{labels[d]},{actions[a]}\n")


@test
def an_awk_program_speaks_json_lines():
    table = os.path.join(TMP, "heuristic.csv")
    heuristic_table(table)
    awk = "exec:sh examples/policies/taxi_heuristic.sh"
    same_explanations(TAXI, table, awk, SEEDS)
    same_explanations(TAXI, table, awk, SEEDS[:1], "--materialize", "never", "--batch-size", "3", "--jobs", "2")
    settings = {s["key"]: s["value"] for s in report("--spec", TAXI, "--policy", awk, "--state", SEEDS[0])["policy"]["settings"]}
    check(settings["framing"] == "json" and settings["name"] == "taxi heuristic (awk)", settings)


@test
def a_policy_file_names_its_command_and_runs_in_its_directory():
    d = os.path.join(TMP, "filed")
    os.makedirs(d)
    with open(os.path.join(d, "table.py"), "w") as f:
        f.write(open(os.path.join(SRC, "examples/policies/taxi_table.py")).read().replace(
            '"..", "..", "python"', repr(HELPER)[1:-1].join(['"', '"'])))
    os.symlink(os.path.abspath(os.path.join(SRC, OPTIMAL)), os.path.join(d, "optimal.csv"))
    with open(os.path.join(d, "taxi.exec.yaml"), "w") as f:
        f.write(f"command: [{PY}, table.py, optimal.csv]\ntimeout: 20\n")
    same_explanations(TAXI, OPTIMAL, os.path.join(d, "taxi.exec.yaml"), SEEDS[:2])
    settings = {s["key"]: (s["value"], s["from"]) for s in
                report("--spec", TAXI, "--policy", os.path.join(d, "taxi.exec.yaml"), "--state", SEEDS[0])["policy"]["settings"]}
    check(settings["timeout_s"] == ("20", "file") and settings["command"][1] == "file", settings)


@test
def a_programs_identity_covers_the_files_it_names():
    d = tempfile.mkdtemp(dir=TMP, prefix="identity")
    script = os.path.join(d, "table.py")
    with open(script, "w") as f:
        f.write(open(os.path.join(SRC, "examples/policies/taxi_table.py")).read().replace(
            '"..", "..", "python"', repr(HELPER)))
    policy = f"exec:{PY} {script} {OPTIMAL}"
    sha = lambda p: report("--spec", TAXI, "--policy", p, "--state", SEEDS[0])["policy"]["sha256"]  # noqa: E731
    before = sha(policy)
    with open(script, "a") as f:
        f.write("# edited\n")
    check(sha(policy) != before, "editing the program's script left its identity unchanged")
    # an .exec.yaml: env for the program, files: hashed, a missing one refused
    with open(os.path.join(d, "p.exec.yaml"), "w") as f:
        f.write(f"command: [{PY}, -c, 'from rrcf_policy import serve; serve(lambda s, sp: [0] * len(s))']\n"
                f"env: {{PYTHONPATH: {HELPER}}}\nfiles: [weights.bin]\n")
    r = rrcf("explain", "--spec", TAXI, "--policy", os.path.join(d, "p.exec.yaml"), "--state", SEEDS[0])
    check(r.returncode == 2 and "p.exec.yaml:3: 'weights.bin' under files: is not a file" in r.stderr, r.stderr)
    with open(os.path.join(d, "weights.bin"), "w") as f:
        f.write("1")
    first = sha(os.path.join(d, "p.exec.yaml"))  # runs: the helper was found through env
    with open(os.path.join(d, "weights.bin"), "w") as f:
        f.write("2")
    check(sha(os.path.join(d, "p.exec.yaml")) != first, "a file under files: is not in the identity")


@test
def a_program_is_asked_only_what_the_search_needs():
    log = os.path.join(TMP, "asked.log")
    prog = program("asked.py", f"""
import sys
sys.path.insert(0, {HELPER!r})
from rrcf_policy import serve
def act(states, space):
    open({log!r}, "a").write(f"{{len(states)}}\\n")
    return [0 if space.values(s)["x"] < 2 else 1 for s in states]
serve(act)
""")
    for extra in ([], ["--max-policy-queries", "10"]):
        if os.path.exists(log):
            os.remove(log)
        rep = report("--spec", TAXI, "--policy", f"exec:{PY} {prog}", "--state", SEEDS[0], *extra)
        asked = sum(int(n) for n in open(log).read().split())
        check(asked == rep["stats"]["policy_queries"], f"{extra}: the program was asked {asked} states, the report "
              f"says {rep['stats']['policy_queries']}")
        check(asked < 500, f"{extra}: the whole space was asked")
    # a whole space asked at once (check) still goes in calls of at most --batch-size states
    os.remove(log)
    r = rrcf("check", "--spec", TAXI, "--policy", f"exec:{PY} {prog}", "--batch-size", "7")
    sizes = [int(n) for n in open(log).read().split()]
    check(r.returncode == 0 and sum(sizes) == 500 and max(sizes) == 7, f"{r.stderr} calls of {sorted(set(sizes))}")


@test
def a_silent_program_gets_a_hint_about_flushing():
    prog = program("unflushed.py", """
import sys
sys.stdin.readline()
sys.stdout.write('{"protocol": "rrcf.policy/1", "framing": "json"}\\n')  # never flushed
sys.stdin.read()
""")
    r = rrcf("explain", "--spec", TAXI, "--policy", f"exec:{PY} {prog}", "--state", SEEDS[0], "--policy-timeout", "0.5")
    check(r.returncode == 2 and "(it wrote nothing)" in r.stderr and "flush stdout after each answer" in r.stderr,
          r.stderr)


@test
def batch_check_and_render_share_one_program():
    log = os.path.join(TMP, "pids.log")
    policy = f"exec:{PY} {pid_log_program(log)}"
    seeds = os.path.join(TMP, "seeds.txt")
    with open(seeds, "w") as f:
        f.write("\n".join(SEEDS) + "\n")
    out = os.path.join(TMP, "batch-out")
    r = rrcf("batch", "--spec", TAXI, "--policy", policy, "--seeds", seeds, "--out", out, "--jobs", "2",
             "--materialize", "never")
    check(r.returncode == 0, r.stderr)
    check(len(open(log).read().split()) == 1, "batch started the program more than once")
    for s, mine in zip(SEEDS, seed_reports(out), strict=True):
        check(answer(mine) == answer(report("--spec", TAXI, "--policy", OPTIMAL, "--state", s)), s)
    r = rrcf("check", "--spec", TAXI, "--policy", policy)
    check(r.returncode == 0 and "framing" in r.stdout and "(program)" in r.stdout, r.stdout + r.stderr)
    check("PICKUP" in r.stdout and "actions over all 500 states" in r.stdout, r.stdout)
    rep = os.path.join(TMP, "r.json")
    with open(rep, "w") as f:
        f.write(rrcf("explain", "--spec", TAXI, "--policy", OPTIMAL, "--state", SEEDS[0], "--format", "json").stdout)
    a = rrcf("render", rep, "--spec", TAXI, "--policy", policy)
    b = rrcf("render", rep, "--spec", TAXI, "--policy", OPTIMAL)
    # The same colour in every cell (where the cells lie depends on the caption, which names the policy).
    underlay = [[line.split("fill=")[1] for line in r.stdout.splitlines() if 'class="policy"' in line] for r in (a, b)]
    check(a.returncode == 0 and len(underlay[0]) == 500 and underlay[0] == underlay[1],
          f"{a.stderr} {len(underlay[0])} {len(underlay[1])}")
    caption = " ".join(l.split(">", 1)[1].split("<", 1)[0] for l in a.stdout.splitlines() if 'class="caption"' in l)
    check("the actions of exec:" in caption, "the picture names the underlay's policy")


STUBBORN = """
import os, signal, sys, time
sys.path.insert(0, {helper!r})
from rrcf_policy import serve
signal.signal(signal.SIGTERM, signal.SIG_IGN)
signal.signal(signal.SIGINT, signal.SIG_IGN)
open({log!r}, "a").write(f"{{os.getpid()}}\\n")
def act(states, space):
    if {slow}:
        time.sleep(60)
    return [{answer}] * len(states)
serve(act)
while True:  # ignores the end of its input, and SIGTERM
    time.sleep(1)
"""


@test
def no_child_outlives_rrcf():
    for case, slow, answer, args, env, code in [
        ("normal end", False, 0, [], {}, 0),
        ("timeout", True, 0, ["--policy-timeout", "0.5"], {}, 2),
        ("interrupt", False, 0, ["--materialize", "never", "--batch-size", "10"], {"RRCF_TEST_SIGNAL_AFTER": "30"}, 130),
        ("time limit", False, 0, ["--materialize", "never", "--batch-size", "1", "--time-limit", "0.001"], {}, 0),
        ("bad answer", False, 99, [], {}, 2),
    ]:
        log = os.path.join(TMP, f"stubborn-{case.replace(' ', '-')}.log")
        prog = program("stubborn.py", STUBBORN.format(helper=HELPER, log=log, slow=slow, answer=answer))
        started = time.monotonic()
        r = rrcf("explain", "--spec", TAXI, "--policy", f"exec:{PY} {prog}", "--state", SEEDS[0], *args, env=env)
        took = time.monotonic() - started
        check(r.returncode == code, f"{case}: exit {r.returncode}: {r.stderr}")
        check(took < 20, f"{case}: rrcf took {took:.1f} s to end its child")
        pid = int(open(log).read().split()[0])
        check(not alive(pid), f"{case}: the program (pid {pid}) outlived rrcf")
        if case == "timeout":
            check("gave no complete answer within 0.5 s" in r.stderr, r.stderr)


INTERRUPTER = """
import os, signal, sys, time
sys.path.insert(0, {helper!r})
from rrcf_policy import serve
calls = [0]
def act(states, space):
    calls[0] += 1
    if calls[0] == 3 and not os.path.exists({marker!r}):  # a signal to rrcf while this call is in flight
        open({marker!r}, "w").close()
        os.kill(os.getppid(), signal.SIGINT)
        time.sleep({delay})
    return [0] * len(states)
serve(act)
"""


@test
def a_signal_during_a_call_is_an_interrupt():
    for delay, code, written in ((0.3, 0, True), (30, 130, False)):  # (--partial-on-interrupt writes with exit 0)
        prog = program("interrupter.py", INTERRUPTER.format(helper=HELPER, delay=delay,
                                                            marker=os.path.join(TMP, f"interrupted-{delay}")))
        out = os.path.join(TMP, f"interrupted-{delay}.json")
        started = time.monotonic()
        r = rrcf("explain", "--spec", TAXI, "--policy", f"exec:{PY} {prog}", "--state", SEEDS[0], "--materialize",
                 "never", "--batch-size", "5", "--partial-on-interrupt", "-o", out)
        check(r.returncode == code, f"delay {delay}: exit {r.returncode}: {r.stderr}")
        check(time.monotonic() - started < 15, f"delay {delay}: the interrupt took too long")
        check(os.path.exists(out) == written, f"delay {delay}: report written: {os.path.exists(out)}")
        if written:
            check(json.load(open(out))["stopped"] == "interrupted", open(out).read()[:200])
        else:
            check("was interrupted while answering" in r.stderr, r.stderr)
    # in a batch, the seeds in flight are abandoned, not recorded as failed, and --resume finishes them
    marker = os.path.join(TMP, "interrupted-batch")
    prog = program("interrupter.py", INTERRUPTER.format(helper=HELPER, delay=30, marker=marker))
    seeds = os.path.join(TMP, "seeds-int.txt")
    with open(seeds, "w") as f:
        f.write("\n".join(SEEDS) + "\n")
    out = os.path.join(TMP, "interrupted-batch-out")
    args = ["batch", "--spec", TAXI, "--policy", f"exec:{PY} {prog}", "--seeds", seeds, "--out", out,
            "--materialize", "never", "--batch-size", "5"]
    r = rrcf(*args)
    check(r.returncode == 130, f"batch: exit {r.returncode}: {r.stderr}")
    check(not os.listdir(os.path.join(out, "errors")), "an interrupted seed was recorded as failed")
    r = rrcf(*args, "--resume")
    check(r.returncode == 0 and len(os.listdir(os.path.join(out, "reports"))) == 4, f"resume: exit {r.returncode}: {r.stderr}")


FAILS_ONCE = """
import os, sys
sys.path.insert(0, {helper!r})
from rrcf_policy import serve
rows = [l.strip().split(",") for l in open({table!r})][1:]
table = {{tuple(r[:4]): r[4] for r in rows}}
calls = [0]
def act(states, space):
    calls[0] += 1
    if calls[0] == 4 and not os.path.exists({marker!r}):
        open({marker!r}, "w").close()
        sys.exit("out of memory (the first time only)")
    return [table[tuple(str(v) for v in space.values(s).values())] for s in states]
serve(act)
"""


@test
def a_failing_program_stops_a_batch_and_resume_finishes_it():
    marker = os.path.join(TMP, "failed-once")
    prog = program("fails_once.py", FAILS_ONCE.format(helper=HELPER, table=os.path.join(os.path.abspath(SRC), OPTIMAL),
                                                      marker=marker))
    seeds = os.path.join(TMP, "seeds6.txt")
    with open(seeds, "w") as f:
        f.write("\n".join(SEEDS + ["1,1,R,B", "2,3,G,Y"]) + "\n")
    out = os.path.join(TMP, "stopped-batch")
    args = ["batch", "--spec", TAXI, "--policy", f"exec:{PY} {prog}", "--seeds", seeds, "--out", out,
            "--materialize", "never", "--batch-size", "20", "--jobs", "2"]
    r = rrcf(*args)
    check(r.returncode == 2, f"exit {r.returncode}: {r.stderr}")
    check("the policy program exited with status 1; its stderr: out of memory" in r.stderr, r.stderr)
    check("seeds not done (fix the policy, then run the same command with --resume)" in r.stderr, r.stderr)
    check(not os.listdir(os.path.join(out, "errors")), "a seed was blamed for the program's failure")
    r = rrcf(*args, "--resume")
    check(r.returncode == 0, r.stderr)
    for s, mine in zip(SEEDS + ["1,1,R,B", "2,3,G,Y"], seed_reports(out), strict=True):
        check(answer(mine) == answer(report("--spec", TAXI, "--policy", OPTIMAL, "--state", s)), s)


@test
def a_program_that_never_reads_cannot_hang_rrcf():
    prog = program("deaf.sh", 'read hello\necho \'{"protocol": "rrcf.policy/1"}\'\nexec sleep 300\n')
    started = time.monotonic()
    r = rrcf("explain", "--spec", TAXI, "--policy", f"exec:sh {prog}",
             "--state", SEEDS[0], "--policy-timeout", "1", "--batch-size", "100000")
    check(r.returncode == 2 and "no complete answer within 1 s" in r.stderr, r.stderr)
    check(time.monotonic() - started < 15, "rrcf hung on a deaf program")


@test
def network_settings_and_their_sources_are_shown():
    d = os.path.join(TMP, "nosidecar")
    os.makedirs(d)
    spec = os.path.join(d, "spec.yaml")
    with open(os.path.join(SRC, "tests/fixtures/onnx/factors.yaml")) as f:
        text = f.read()
    with open(spec, "w") as f:
        f.write(text[:text.index("observation:")])
    net = os.path.join(SRC, "tests/fixtures/onnx/factors.onnx")
    # no encoding anywhere: an error, not a guess
    r = rrcf("explain", "--spec", spec, "--policy", net, "--state", "0,r,0")
    check(r.returncode == 2 and "no observation encoding is declared" in r.stderr, r.stderr)
    # the encoding from a flag, scale and offset left at their defaults: said in the report and by check
    rep = report("--spec", spec, "--policy", net, "--state", "0,r,0", "--encoding", "factors")
    settings = {s["key"]: (s["value"], s["from"]) for s in rep["policy"]["settings"]}
    check(settings["encoding"] == ("factors", "flag"), settings)
    check(settings["scale"] == ("[1, 1, 1]", "default") and settings["offset"] == ("[0, 0, 0]", "default"), settings)
    r = rrcf("check", "--spec", spec, "--policy", net, "--encoding", "factors")
    check(r.returncode == 0, r.stderr)
    check(any(l.split()[:4] == ["scale", "(default)", "[1,", "1,"] for l in r.stdout.splitlines()), r.stdout)
    # the spec's own block: scale from the spec, the encoding overridden by the flag
    rep = report("--spec", "tests/fixtures/onnx/factors.yaml", "--policy", net, "--state", "0,r,0",
                 "--encoding", "factors")
    settings = {s["key"]: (s["value"], s["from"]) for s in rep["policy"]["settings"]}
    check(settings["scale"] == ("[0.5, 1, 2]", "spec") and settings["encoding"] == ("factors", "flag"), settings)


@test
def check_validates_a_spec_alone():
    r = rrcf("check", "--spec", "configs/taxi-v3-valid.yaml")
    check(r.returncode == 0, r.stderr)
    for fragment in ("500 states", "constraint (line 16): P != D || P == InTaxi", "valid states: 400 of 500",
                     "actions: SOUTH NORTH EAST WEST PICKUP DROPOFF"):
        check(fragment in r.stdout, f"{fragment!r} not in {r.stdout}")
    check("policy" not in r.stdout, r.stdout)
    r = rrcf("check", "--spec", "configs/tag-4x4.yaml")
    check(r.returncode == 0 and "agents: predator prey" in r.stdout, r.stdout + r.stderr)
    r = rrcf("check", "--spec", "configs/minigrid-empty-6x6.yaml")
    check(r.returncode == 0 and "valid states: 960 of 1024" in r.stdout, r.stdout + r.stderr)


GAME = "configs/tag-4x4.yaml"


@test
def markov_games_explain_each_agent():
    for agent in ("predator", "prey"):
        for net in ("policies/tag-4x4/joint.onnx", "tests/fixtures/onnx/tag_per_agent.onnx"):
            same_explanations(GAME, "policies/tag-4x4/greedy.csv", net, ["0,0,3,3", "1,2,2,0", "3,1,0,1"],
                              "--agent", agent)
    a = report("--spec", GAME, "--policy", "policies/tag-4x4/greedy.csv", "--state", "0,0,3,3", "--agent", "predator")
    b = report("--spec", GAME, "--policy", "policies/tag-4x4/greedy.csv", "--state", "0,0,3,3", "--agent", "1")
    check(a["seed"]["action_label"] != b["seed"]["action_label"], "the two agents' decisions are the same")
    settings = {s["key"]: s["value"] for s in
                report("--spec", GAME, "--policy", "policies/tag-4x4/joint.onnx", "--state", "0,0,3,3",
                       "--agent", "prey")["policy"]["settings"]}
    check(settings.get("agent") == "prey", settings)
    r = rrcf("explain", "--spec", GAME, "--policy", "policies/tag-4x4/greedy.csv", "--state", "0,0,3,3")
    check(r.returncode == 2 and "say whose decision" in r.stderr, r.stderr)
    # every report names the agent, a table's too; the text report leads with it
    settings = {s["key"]: s["value"] for s in a["policy"].get("settings", [])}
    check(settings.get("agent") == "predator", a["policy"])
    r = rrcf("explain", "--spec", GAME, "--policy", "policies/tag-4x4/greedy.csv", "--state", "0,0,3,3", "--agent",
             "prey", "--format", "text")
    check(r.stdout.startswith("prey: north at (px=0,py=0,qx=3,qy=3)"), r.stdout)
    # a batch records its agent: resuming it for the other agent is refused
    seeds = os.path.join(TMP, "game-seeds.txt")
    with open(seeds, "w") as f:
        f.write("0,0,3,3\n1,2,2,0\n")
    out = os.path.join(TMP, "game-batch")
    args = ["batch", "--spec", GAME, "--policy", "policies/tag-4x4/greedy.csv", "--seeds", seeds, "--out", out]
    check(rrcf(*args, "--agent", "prey").returncode == 0, "the prey's batch failed")
    check(json.load(open(os.path.join(out, "batch.json")))["policy"]["agent"] == "prey", "batch.json lacks the agent")
    r = rrcf(*args, "--agent", "predator", "--resume")
    check(r.returncode == 2 and "its agent differs" in r.stderr, r.stderr)
    # a checkpoint names its agent
    ckpt = os.path.join(TMP, "game.ckpt")
    r = rrcf("explain", "--spec", GAME, "--policy", "policies/tag-4x4/greedy.csv", "--state", "0,0,3,3", "--agent",
             "prey", "--max-expanded", "5", "--checkpoint", ckpt, "--format", "json")
    check(r.returncode == 0 and os.path.exists(ckpt), r.stderr)
    r = rrcf("explain", "--spec", GAME, "--policy", "policies/tag-4x4/greedy.csv", "--state", "0,0,3,3", "--agent",
             "predator", "--resume-from", ckpt)
    check(r.returncode == 2 and "it is for another --agent" in r.stderr, r.stderr)
    # a program is told the agent in its handshake
    prog = program("agent.py", f"""
import sys
sys.path.insert(0, {HELPER!r})
from rrcf_policy import serve
serve(lambda states, space: [space.agent["index"]] * len(states))
""")
    for agent, label in (("predator", "stay"), ("prey", "north")):
        rep = report("--spec", GAME, "--policy", f"exec:{PY} {prog}", "--state", "0,0,3,3", "--agent", agent)
        check(rep["seed"]["action_label"] == label, rep["seed"])


def torch_or_rerun(name):
    """torch when this python has it; else runs test `name` under Debian's python3 (which has it), checks that
    run, and returns None."""
    py = torch_python()
    if py == sys.executable:
        import torch
        return torch
    r = subprocess.run([py, __file__, RRCF, SRC, f"--only={name}"], capture_output=True, text=True)
    if r.returncode == SKIPPED:  # the rerun skipped (no ../shared): so does this run, for its reason
        skip(r.stdout.strip().splitlines()[-1] if r.stdout.strip() else f"skipped under {py}")
    check(r.returncode == 0, r.stdout + r.stderr)
    return None


def torch_python():
    """Debian's python3 with torch; skips when absent, fails in CI."""
    for py in ("/usr/bin/python3", PY):
        if subprocess.run([py, "-c", "import torch, onnx"], capture_output=True).returncode == 0:
            return py
    if in_ci():
        raise AssertionError("python3-torch and python3-onnx are not installed, and CI must run this check")
    skip("python3-torch or python3-onnx is not installed (scripts/install-deps.sh installs them)")


@conditional
def a_pytorch_cnn_program_explains_as_its_table():
    py = torch_python()
    table = os.path.join(TMP, "cnn.csv")
    r = subprocess.run([py, "examples/policies/minigrid_cnn.py", "--table", table], cwd=SRC, capture_output=True,
                       text=True)
    check(r.returncode == 0, r.stderr)
    same_explanations("configs/minigrid-empty-6x6.yaml", table, f"exec:{py} examples/policies/minigrid_cnn.py",
                      ["1,1,right,4,4", "2,3,up,4,4", "4,1,down,1,4"])


TAXI_LABELS = (["R", "G", "Y", "B", "InTaxi"], ["R", "G", "Y", "B"])
TAXI_ACTIONS = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]


def every_taxi_action(policy, spec=TAXI):
    """The policy's action in each of the 500 Taxi-v3 states, by index (one batch, one step per seed)."""
    return {index: rep["seed"]["action"] for index, rep in every_taxi_report(policy, spec).items()}


def convert(py, model, out, *extra):
    return subprocess.run([py, "tools/sb3_to_onnx.py", model, out, *extra], cwd=SRC, capture_output=True, text=True)


@conditional
def sb3_models_convert_to_their_reference_maps():
    py = torch_python()
    shared = os.path.join(shared_dir(SRC), "reference", "taxi-v3")
    for model in ("dqn-0", "dqn-100"):
        out = os.path.join(TMP, f"{model}.onnx")
        r = convert(py, os.path.join(shared, "sb3", f"{model}.zip"), out)
        check(r.returncode == 0, r.stderr)
        check("encoding: one_hot_index" in open(out + ".yaml").read(), "the one-hot Box is not one_hot_index")
        mapping = {int(k): int(v) for k, v in (l.split(":") for l in open(os.path.join(
            shared, f"{model}.state_action_mapping.yaml")) if ":" in l)}
        check(every_taxi_action(out) == mapping, f"{model}: the converted network differs from its map")
        same_explanations(TAXI, out, os.path.join(shared, f"{model}.onnx"), ["0,0,0,2", "0,1,2,1", "1,1,1,2"])


def sb3_box(width, high):
    """A flat float32 Box observation space as SB3 writes it into `data`."""
    return {":type:": "<class 'gymnasium.spaces.box.Box'>", ":serialized:": "", "dtype": "float32",
            "_shape": [width], "low_repr": "0.0", "high_repr": high}


def fake_sb3_zip(path, weights, observation_space, policy_class="stable_baselines3.common.policies",
                 class_name="ActorCriticPolicy", extra=None):
    """An SB3-shaped model file (data + policy.pth) written without stable-baselines3."""
    import pickle
    import torch
    import zipfile
    import base64

    def pickled_global(module, name):  # a class reference as pickle writes it, made by hand
        body = b"\x8c" + bytes([len(module)]) + module.encode() + b"\x94\x8c" + bytes([len(name)]) + name.encode() + \
            b"\x94\x93\x94."
        return base64.b64encode(b"\x80\x04" + body).decode()

    data = {"policy_class": {":type:": "<class 'abc.ABCMeta'>", ":serialized:": pickled_global(policy_class, class_name),
                             "__module__": policy_class},
            "policy_kwargs": {},
            "observation_space": observation_space,
            "action_space": {":type:": "<class 'gymnasium.spaces.discrete.Discrete'>", ":serialized:": "", "n": 6}}
    data.update(extra or {})
    buf = __import__("io").BytesIO()
    torch.save(weights, buf)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps(data))
        z.writestr("policy.pth", buf.getvalue())
    del pickle


@conditional
def sb3_actor_critic_and_refusals():
    torch = torch_or_rerun("sb3_actor_critic_and_refusals")
    if torch is None:
        return
    py = sys.executable
    torch.manual_seed(1)
    box = sb3_box(4, "4.0")
    layers = [torch.nn.Linear(4, 16), torch.nn.Linear(16, 16), torch.nn.Linear(16, 6)]
    weights = {"mlp_extractor.policy_net.0.weight": layers[0].weight.data, "mlp_extractor.policy_net.0.bias": layers[0].bias.data,
               "mlp_extractor.policy_net.2.weight": layers[1].weight.data, "mlp_extractor.policy_net.2.bias": layers[1].bias.data,
               "mlp_extractor.value_net.0.weight": torch.zeros(16, 4), "mlp_extractor.value_net.0.bias": torch.zeros(16),
               "action_net.weight": layers[2].weight.data, "action_net.bias": layers[2].bias.data,
               "value_net.weight": torch.zeros(1, 16), "value_net.bias": torch.zeros(1)}
    model = os.path.join(TMP, "ppo.zip")
    fake_sb3_zip(model, weights, box)
    out = os.path.join(TMP, "ppo.onnx")
    r = convert(py, model, out)
    check(r.returncode == 0, r.stderr)
    sidecar = open(out + ".yaml").read()
    check("encoding: factors" in sidecar and "scale: 1" in sidecar and "output: logits" in sidecar, sidecar)
    # the same network in torch (Tanh after each policy layer, as SB3's MlpExtractor), over all 500 states
    net = torch.nn.Sequential(layers[0], torch.nn.Tanh(), layers[1], torch.nn.Tanh(), layers[2])
    states = torch.tensor([[i // 100, i // 20 % 5, i // 4 % 5, i % 4] for i in range(500)], dtype=torch.float32)
    expected = dict(enumerate(net(states).argmax(dim=1).tolist()))
    check(every_taxi_action(out) == expected, "the converted PPO network differs from torch")
    # activation_fn as SB3 pickles it (a class reference), read without unpickling
    import base64
    relu = {":type:": "<class 'abc.ABCMeta'>", ":serialized:": base64.b64encode(
        b"\x80\x04\x8c\x1btorch.nn.modules.activation\x94\x8c\x04ReLU\x94\x93\x94.").decode()}
    fake_sb3_zip(os.path.join(TMP, "relu.zip"), weights, box, extra={"policy_kwargs": {"activation_fn": relu}})
    r = convert(py, os.path.join(TMP, "relu.zip"), out)
    check(r.returncode == 0, r.stderr)
    net = torch.nn.Sequential(layers[0], torch.nn.ReLU(), layers[1], torch.nn.ReLU(), layers[2])
    expected = dict(enumerate(net(states).argmax(dim=1).tolist()))
    check(every_taxi_action(out) == expected, "the converted ReLU network differs from torch")

    def refused(name, weights, space, fragment, **kw):
        path = os.path.join(TMP, name)
        fake_sb3_zip(path, weights, space, **kw)
        r = convert(py, path, os.path.join(TMP, name + ".onnx"))
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr)

    cnn = dict(weights, **{"features_extractor.cnn.0.weight": torch.zeros(8, 3, 3, 3)})
    refused("cnn.zip", cnn, box, "a CNN policy")
    refused("cnnclass.zip", weights, box, "is not an MLP policy; run it as a process policy",
            class_name="ActorCriticCnnPolicy")
    refused("dict.zip", weights, {":type:": "<class 'gymnasium.spaces.dict.Dict'>"}, "a Dict observation space")
    refused("image.zip", weights, dict(box, _shape=[7, 7, 3]), "not a flat vector (an image?)")
    # a pickled field that would run code if unpickled: read as a name, never executed
    canary = os.path.join(TMP, "unpickled")
    evil = {":type:": "<class 'function'>",
            ":serialized:": __import__("base64").b64encode(
                f"cos\nsystem\n(S'touch {canary}'\ntR.".encode()).decode()}
    fake_sb3_zip(os.path.join(TMP, "evil.zip"), weights, box, extra={"policy_kwargs": {"activation_fn": evil},
                                                                     "lr_schedule": evil})
    r = convert(py, os.path.join(TMP, "evil.zip"), os.path.join(TMP, "evil.onnx"))
    check(not os.path.exists(canary), "a pickled field was unpickled")
    check(r.returncode == 2 and "is not supported" in r.stderr, r.stderr)
    # weights that are not a plain state dict are refused by weights_only
    import zipfile
    with zipfile.ZipFile(os.path.join(TMP, "obj.zip"), "w") as z:
        z.writestr("data", json.dumps({"policy_class": {}, "observation_space": box,
                                       "action_space": {":type:": "<class 'gymnasium.spaces.discrete.Discrete'>", "n": 6}}))
        buf = __import__("io").BytesIO()
        torch.save({"net": torch.nn.Linear(2, 2)}, buf)
        z.writestr("policy.pth", buf.getvalue())
    r = convert(py, os.path.join(TMP, "obj.zip"), os.path.join(TMP, "obj.onnx"))
    check(r.returncode == 2 and "not a plain state dict" in r.stderr, r.stderr)


@test
def check_observation_prints_what_the_network_is_fed():
    r = rrcf("check", "--spec", TAXI, "--policy", "policies/taxi-v3/mlp-0.onnx", "--observation", "0,1,2,1",
             "--observation", "4,4,InTaxi,B")
    check(r.returncode == 0, r.stderr)
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    check([row["state"] for row in rows] == ["(x=0,y=1,P=Y,D=G)", "(x=4,y=4,P=InTaxi,D=B)"], rows)
    for row, index in zip(rows, (29, 499)):  # one_hot_index: a single 1 at the state's index
        check(len(row["observation"]) == 500 and row["observation"][index] == 1 and sum(row["observation"]) == 1,
              (row["state"], index))
    r = rrcf("check", "--spec", TAXI, "--policy", "policies/taxi-v3/mlp-0.onnx", "--observation", "all")
    check(r.returncode == 0 and len(r.stdout.splitlines()) == 500, "all: one line per state")
    r = rrcf("check", "--spec", "configs/taxi-v3-valid.yaml", "--policy", "policies/taxi-v3/mlp-0.onnx",
             "--observation", "all")
    check(r.returncode == 0 and len(r.stdout.splitlines()) == 400, "all: one line per valid state (400)")
    for args, fragment in ((["--policy", OPTIMAL, "--observation", "0,1,2,1"], "--observation: shows what a network "
                                                                                  "is fed (give an .onnx policy)"),
                           (["--policy", "policies/taxi-v3/mlp-0.onnx", "--observation", "9,0,R,G"],
                            "--observation: value 9 is out of domain for factor 'x'")):
        r = rrcf("check", "--spec", TAXI, *args)
        check(r.returncode == 2 and fragment in r.stderr and not r.stdout, r.stderr)


def every_taxi_report(policy, spec=TAXI):
    """The report of each of the 500 Taxi-v3 states as a seed, by index (one step of search each)."""
    seeds = os.path.join(TMP, "all-taxi.txt")
    with open(seeds, "w") as f:
        for i in range(500):
            f.write(f"{i // 100},{i // 20 % 5},{TAXI_LABELS[0][i // 4 % 5]},{TAXI_LABELS[1][i % 4]}\n")
    out = tempfile.mkdtemp(dir=TMP)
    r = rrcf("batch", "--spec", spec, "--policy", policy, "--seeds", seeds, "--out", out, "--max-expanded", "1")
    check(r.returncode == 3, r.stderr)  # 3: every seed stopped by its budget of one step, as asked
    return {rep["seed"]["index"]: rep for rep in seed_reports(out)}


@conditional
def margins_are_the_networks_outputs_as_torch_computes_them():
    """seed.margin for every state of the three shipped networks equals the chosen output minus the best other as
    PyTorch computes it from the ONNX file's own weights (Gemm, ReLU, Gemm over the one-hot state); a network
    whose outputs tie exactly reports margin 0 and the tied actions, in the text report too."""
    torch = torch_or_rerun("margins_are_the_networks_outputs_as_torch_computes_them")
    if torch is None:
        return
    import onnx
    from onnx import numpy_helper
    for net in ("mlp-0", "mlp-50", "mlp-100"):
        path = f"policies/taxi-v3/{net}.onnx"
        weights = {i.name: torch.tensor(numpy_helper.to_array(i)) for i in onnx.load(os.path.join(SRC, path)).graph.initializer}
        logits = torch.relu(torch.eye(500) @ weights["0.weight"].T + weights["0.bias"]) @ weights["2.weight"].T + \
            weights["2.bias"]
        reports = every_taxi_report(path)
        out = os.path.join(TMP, f"margins-{net}")
        r = rrcf("atlas", "--spec", TAXI, "--policy", path, "--margins", "--out", out, "--quiet", "--batch-size", "64")
        check(r.returncode == 0, r.stderr)
        atlas_margin = numpy_load(os.path.join(out, "margin.npy"))
        check(json.load(open(os.path.join(out, "atlas.json")))["margins"] == {"states": 500, "tied": 0}, net)
        worst = 0.0
        for s, rep in reports.items():
            check(float(atlas_margin[s]) == rep["seed"]["margin"], (net, s, "atlas margin"))
            a0 = rep["seed"]["action"]
            others = torch.cat([logits[s][:a0], logits[s][a0 + 1:]])
            expected = float(logits[s][a0] - others.max())
            check(int(logits[s].argmax()) == a0 or abs(expected) < 1e-5, (net, s, "argmax"))
            worst = max(worst, abs(rep["seed"]["margin"] - expected))
            check(rep["seed"]["tied_with"] == [], (net, s, rep["seed"]))
        check(len(reports) == 500 and worst < 1e-5, (net, len(reports), worst))
    # Exact ties: zero weights, equal biases for SOUTH and EAST.
    tied = torch.nn.Linear(500, 6)
    with torch.no_grad():
        tied.weight.zero_()
        tied.bias.copy_(torch.tensor([2.0, 1.0, 2.0, 0.0, 2.0, -1.0]))
    onnx_path = os.path.join(TMP, "tied.onnx")
    torch.onnx.export(tied, torch.zeros(1, 500), onnx_path, input_names=["obs"], output_names=["q"],
                      dynamic_axes={"obs": {0: "N"}, "q": {0: "N"}}, opset_version=13)
    open(onnx_path + ".yaml", "w").write("encoding: one_hot_index\n")
    r = rrcf("explain", "--spec", TAXI, "--policy", onnx_path, "--state", "0,1,2,1", "--format", "json")
    check(r.returncode == 0, r.stderr)
    seed = json.loads(r.stdout)["seed"]
    check(seed["action_label"] == "SOUTH" and seed["margin"] == 0 and seed["tied_with"] == ["EAST", "PICKUP"], seed)
    r = rrcf("explain", "--spec", TAXI, "--policy", onnx_path, "--state", "0,1,2,1", "--format", "text")
    check("margin: 0, an exact tie with EAST, PICKUP (SOUTH taken as the first of them)" in r.stdout, r.stdout)
    out = os.path.join(TMP, "margins-tied")
    r = rrcf("atlas", "--spec", TAXI, "--policy", onnx_path, "--margins", "--out", out, "--quiet")
    check(r.returncode == 0, r.stderr)
    check(numpy_load(os.path.join(out, "margin.npy")).tolist() == [0.0] * 500, "tied atlas margins")
    check(json.load(open(os.path.join(out, "atlas.json")))["margins"] == {"states": 500, "tied": 500}, "tied count")
    out = os.path.join(TMP, "margins-table")
    r = rrcf("atlas", "--spec", TAXI, "--policy", "policies/taxi-v3/optimal.csv", "--margins", "--out", out)
    check(r.returncode == 2 and "no scores" in r.stderr and not os.path.exists(out), r.stderr)


def numpy_load(path):
    import numpy
    return numpy.load(path)


def taxi_neighbours(i):
    """Taxi-v3's unit perturbations of state index i: x, y by one, P and D to any other value."""
    x, y, p, d = i // 100, i // 20 % 5, i // 4 % 5, i % 4
    for nx, ny in ((x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)):
        if 0 <= nx < 5 and 0 <= ny < 5:
            yield ((nx * 5 + ny) * 5 + p) * 4 + d
    for q in range(5):
        if q != p:
            yield ((x * 5 + y) * 5 + q) * 4 + d
    for e in range(4):
        if e != d:
            yield ((x * 5 + y) * 5 + p) * 4 + e


def taxi_distance(i, j):
    a, b = (i // 100, i // 20 % 5, i // 4 % 5, i % 4), (j // 100, j // 20 % 5, j // 4 % 5, j % 4)
    return abs(a[0] - b[0]) + abs(a[1] - b[1]) + (a[2] != b[2]) + (a[3] != b[3])


@conditional
def min_margin_regions_hold_only_clear_winners():
    """--min-margin M: the region is the flood fill over states where the seed action wins by at least M (by the
    network's logits, computed with PyTorch from the ONNX weights), its minimal counterfactuals are the nearest
    boundary states, labelled no-clear-winner exactly where no action wins by M; verify needs the same flag, the
    atlas counts the pseudo-action, and a table is refused."""
    torch = torch_or_rerun("min_margin_regions_hold_only_clear_winners")
    if torch is None:
        return
    import onnx
    from onnx import numpy_helper
    path = "policies/taxi-v3/mlp-100.onnx"
    w = {i.name: torch.tensor(numpy_helper.to_array(i)) for i in onnx.load(os.path.join(SRC, path)).graph.initializer}
    logits = (torch.relu(torch.eye(500) @ w["0.weight"].T + w["0.bias"]) @ w["2.weight"].T + w["2.bias"]).tolist()

    def clear(s, m):
        best = max(range(6), key=lambda a: (logits[s][a], -a))
        gaps = [float(logits[s][best]) - float(logits[s][a]) for a in range(6) if a != best]
        return best if min(gaps) > 0 and min(gaps) >= m else 6

    checked, unclear_minima, clear_seeds = 0, 0, 0
    for m in (0.0, 0.5, 2.0):
        for seed in range(0, 500, 37):
            a0 = clear(seed, m)
            state = f"{seed // 100},{seed // 20 % 5},{TAXI_LABELS[0][seed // 4 % 5]},{TAXI_LABELS[1][seed % 4]}"
            report_path = os.path.join(TMP, f"margin-{m}-{seed}.json")
            r = rrcf("explain", "--spec", TAXI, "--policy", path, "--state", state, "--min-margin", str(m),
                     "--region-output", "list", "-o", report_path)
            check(r.returncode in (0, 3), (m, seed, r.returncode, r.stderr))
            rep = json.load(open(report_path))
            check(rep["seed"]["action"] == a0, (m, seed, rep["seed"]))
            region = flood(seed, taxi_neighbours, lambda t: clear(t, m) == a0)
            listed = {((x * 5 + y) * 5 + TAXI_LABELS[0].index(p)) * 4 + TAXI_LABELS[1].index(d)
                      for x, y, p, d in rep["region"]["states"]}
            check(listed == region and rep["region"]["size"] == len(region), (m, seed, "region"))
            boundary = {t for s in region for t in taxi_neighbours(s) if t not in region}
            rho = min((taxi_distance(seed, t) for t in boundary), default=None)
            minimal = {t for t in boundary if taxi_distance(seed, t) == rho}
            check(rep["counterfactuals"]["rho"] == rho, (m, seed, rep["counterfactuals"]["rho"], rho))
            check({c["index"]: c["action_label"] for c in rep["counterfactuals"]["minimal"]} ==
                  {t: (TAXI_ACTIONS + ["no-clear-winner"])[clear(t, m)] for t in minimal}, (m, seed, "minimal"))
            check(any(f"--min-margin {m:g}" in n for n in rep["notes"]), rep["notes"])
            checked += 1
            unclear_minima += sum(clear(t, m) == 6 for t in minimal)
            clear_seeds += a0 != 6
            if seed == 0:
                r = rrcf("verify", report_path, "--spec", TAXI, "--policy", path, "--min-margin", str(m))
                check(r.returncode == 0, r.stdout + r.stderr)
                r = rrcf("verify", report_path, "--spec", TAXI, "--policy", path)
                check(r.returncode == 2 and "no-clear-winner" in r.stderr, r.stderr)
    check(checked == 42 and unclear_minima >= 5 and 20 <= clear_seeds < 42, (checked, unclear_minima, clear_seeds))
    out = os.path.join(TMP, "margin-atlas")
    r = rrcf("atlas", "--spec", TAXI, "--policy", path, "--min-margin", "2", "--out", out, "--margins")
    check(r.returncode == 0, r.stderr)
    import numpy
    check(numpy.load(os.path.join(out, "action.npy")).tolist() == [clear(s, 2.0) for s in range(500)], "atlas")
    margin = numpy.load(os.path.join(out, "margin.npy"))  # none where no action wins by 2: no chosen score
    check(numpy.isnan(margin).tolist() == [clear(s, 2.0) == 6 for s in range(500)], "atlas margins' NaN")
    check(all(margin[s] >= 2.0 for s in range(500) if clear(s, 2.0) != 6), "a clear winner's margin")
    check(json.load(open(os.path.join(out, "atlas.json")))["margins"]["states"] ==
          sum(clear(s, 2.0) != 6 for s in range(500)), "atlas.json's count of margins")
    r = rrcf("explain", "--spec", TAXI, "--policy", "policies/taxi-v3/optimal.csv", "--state", "0,1,2,1",
             "--min-margin", "1")
    check(r.returncode == 2 and "gives only actions" in r.stderr and r.stdout == "", r.stderr)


@conditional
def sb3_converter_keeps_a_specs_observation_block():
    """--spec SPEC: the side-car sets no encoding, so the spec's observation block (here a template with the taxi
    row at two positions, as the thesis' MiniGrid vector holds the direction twice) is what the network is fed;
    a network of another width or action count, a spec without the block, and --spec with --encoding are refused."""
    torch = torch_or_rerun("sb3_converter_keeps_a_specs_observation_block")
    if torch is None:
        return
    py = sys.executable
    torch.manual_seed(2)
    box = sb3_box(6, "9.0")
    layers = [torch.nn.Linear(6, 16), torch.nn.Linear(16, 6)]
    weights = {"mlp_extractor.policy_net.0.weight": layers[0].weight.data,
               "mlp_extractor.policy_net.0.bias": layers[0].bias.data,
               "action_net.weight": layers[1].weight.data, "action_net.bias": layers[1].bias.data}
    model = os.path.join(TMP, "template.zip")
    fake_sb3_zip(model, weights, box)
    text = open(os.path.join(SRC, TAXI)).read()
    block = "observation:\n  encoding: template\n  base: [7, 0, 0, 0, 0, 9]\n  slots: {x: [1, 4], y: 2, P: 3}\n"
    spec = os.path.join(TMP, "taxi-template.yaml")
    open(spec, "w").write(text + block)
    out = os.path.join(TMP, "template.onnx")
    r = convert(py, model, out, "--spec", spec)
    check(r.returncode == 0, r.stderr)
    sidecar = open(out + ".yaml").read()
    check("encoding" not in sidecar.replace("# The observation", "") and "action_from: argmax" in sidecar, sidecar)
    umask = os.umask(0)
    os.umask(umask)
    for path in (out, out + ".yaml"):  # as any file the user makes, not a temporary file's 0600
        check(os.stat(path).st_mode & 0o777 == 0o666 & ~umask, (path, oct(os.stat(path).st_mode)))
    net = torch.nn.Sequential(layers[0], torch.nn.Tanh(), layers[1])
    vectors = [[7, i // 100, i // 20 % 5, i // 4 % 5, i // 100, 9] for i in range(500)]
    expected = dict(enumerate(net(torch.tensor(vectors, dtype=torch.float32)).argmax(dim=1).tolist()))
    check(every_taxi_action(out, spec) == expected, "the network is not fed the spec's template")
    for name, body, fragment in (
            ("wide.yaml", text + block.replace("9]", "9, 0]"), "the network takes 6 inputs; "),
            ("none.yaml", text, "has no observation block with an encoding"),
            ("five.yaml", text.replace(", DROPOFF]", "]") + block, "the network gives 6 actions; ")):
        path = os.path.join(TMP, name)
        open(path, "w").write(body)
        r = convert(py, model, os.path.join(TMP, "refused.onnx"), "--spec", path)
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1 and
              not os.path.exists(os.path.join(TMP, "refused.onnx")), (name, r.stderr))
    r = convert(py, model, os.path.join(TMP, "refused.onnx"), "--spec", spec, "--encoding", "factors")
    check(r.returncode == 2 and "--spec and --encoding: give one" in r.stderr, r.stderr)


@conditional
def sb3_converter_refuses_hostile_files_and_links():
    """Malformed, ambiguous or damaged model files, and planted links at OUT:
    one line on stderr, exit 2, nothing written (never a traceback)."""
    torch = torch_or_rerun("sb3_converter_refuses_hostile_files_and_links")
    if torch is None:
        return
    py = sys.executable
    import zipfile
    d = tempfile.mkdtemp(dir=TMP, prefix="hostile-sb3-")
    box = sb3_box(4, "4.0")
    good = {"q_net.q_net.0.weight": torch.ones(8, 4), "q_net.q_net.0.bias": torch.zeros(8),
            "q_net.q_net.2.weight": torch.ones(6, 8), "q_net.q_net.2.bias": torch.zeros(6)}
    discrete = {":type:": "<class 'gymnasium.spaces.discrete.Discrete'>", ":serialized:": "", "n": 6}

    def refused(path, fragment, out=None):
        out = out or os.path.join(d, "out.onnx")
        r = convert(py, path, out)
        lines = r.stderr.splitlines()
        check(r.returncode == 2 and len(lines) == 1 and lines[0].startswith("sb3_to_onnx: error: ") and
              fragment in lines[0], f"{os.path.basename(path)}: exit {r.returncode}: {r.stderr[-600:]}")
        left = [f for f in os.listdir(d) if f.startswith("out.onnx") or ".tmp" in f]
        check(not left, f"{os.path.basename(path)}: written: {left}")

    def model(name, weights=good, extra=None, **kw):
        path = os.path.join(d, name)
        fake_sb3_zip(path, weights, box, extra=extra, **kw)
        return path

    def rezip(name, source, edit):
        """A copy of `source` whose entries pass through edit(name, bytes) -> [(name, bytes, compression)]."""
        path = os.path.join(d, name)
        with zipfile.ZipFile(source) as z, zipfile.ZipFile(path, "w") as out:
            import warnings
            warnings.simplefilter("ignore")  # zipfile warns of a duplicate name: that is the point
            for info in z.infolist():
                for entry, data, how in edit(info.filename, z.read(info.filename)):
                    out.writestr(zipfile.ZipInfo(entry), data, compress_type=how)
        return path

    base = model("good.zip")
    check(convert(py, base, os.path.join(d, "ok.onnx")).returncode == 0, "the unedited model converts")
    for f in ("ok.onnx", "ok.onnx.yaml"):
        os.remove(os.path.join(d, f))
    stored = zipfile.ZIP_STORED
    refused(rezip("two-pth.zip", base, lambda n, b: [(n, b, stored)] * (2 if n == "policy.pth" else 1)),
            "the entry 'policy.pth' is in the zip twice")
    refused(rezip("two-data.zip", base, lambda n, b: [(n, b, stored)] * (2 if n == "data" else 1)),
            "the entry 'data' is in the zip twice")
    refused(rezip("extra.zip", base, lambda n, b: [(n, b, stored)] + ([("payload.py", b"x", stored)] if n == "data"
                                                                      else [])),
            "the entry 'payload.py' is not in Stable-Baselines3 model files")
    deep = json.dumps({"policy_class": {}}).replace("{}", "[" * 100000 + "]" * 100000)
    refused(rezip("deep.zip", base, lambda n, b: [(n, deep.encode() if n == "data" else b, stored)]),
            "'data' is nested too deeply")

    def damaged_deflate(n, b):
        return [(n, b, zipfile.ZIP_DEFLATED)]
    packed = rezip("deflated.zip", base, damaged_deflate)
    raw = bytearray(open(packed, "rb").read())
    at = raw.find(b"policy.pth") + len("policy.pth") + 40  # inside the first entry's compressed bytes
    raw[at:at + 64] = bytes(64)
    open(os.path.join(d, "damaged.zip"), "wb").write(bytes(raw))
    refused(os.path.join(d, "damaged.zip"), "is damaged")
    encrypted = bytearray(open(base, "rb").read())
    for sig in (b"PK\x03\x04", b"PK\x01\x02"):  # the encryption flag, in local and central headers
        at = 0
        while (at := encrypted.find(sig, at)) >= 0:
            flag = at + (6 if sig == b"PK\x03\x04" else 8)
            encrypted[flag] |= 1
            at += 4
    open(os.path.join(d, "encrypted.zip"), "wb").write(bytes(encrypted))
    refused(os.path.join(d, "encrypted.zip"), "cannot be read")
    refused(model("chain.zip", dict(good, **{"q_net.q_net.2.weight": torch.ones(6, 5)})), "the layers do not chain")
    refused(model("bias.zip", dict(good, **{"q_net.q_net.0.bias": torch.zeros(7)})),
            "q_net.q_net.0's bias has 7 values for 8 outputs")
    refused(model("no-n.zip", extra={"action_space": {":type:": discrete[":type:"]}}),
            "the action space's n is null, not a whole number")
    refused(model("shape.zip", extra={"observation_space": dict(box, _shape=["four"])}),
            "the Box observation's width is \"four\", not a whole number")
    os.mkdir(os.path.join(d, "outdir"))
    refused(base, "exists and is not a file", out=os.path.join(d, "outdir"))
    # Planted links at OUT and OUT.yaml: refused, the files behind them untouched.
    for link in ("out.onnx", "out.onnx.yaml"):
        victim = os.path.join(d, "victim.txt")
        open(victim, "w").write("precious")
        os.symlink(victim, os.path.join(d, link))
        r = convert(py, base, os.path.join(d, "out.onnx"))
        check(r.returncode == 2 and "is a symbolic link" in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr)
        check(open(victim).read() == "precious", f"{link}: the file behind the link was written")
        os.remove(os.path.join(d, link))
    check(not [f for f in os.listdir(d) if ".tmp" in f], f"temporary files left: {os.listdir(d)}")


def recipes(path):
    """[(name, file or None, code)] of each fenced block after a `<!-- recipe: NAME [file: F] -->` line."""
    import re
    text = open(path).read()
    found = []
    for m in re.finditer(r"<!-- recipe: (\S+)(?: file: (\S+))? -->\n```\w*\n(.*?)```", text, re.S):
        found.append(m.groups())
    return found


@conditional
def the_recipes_in_docs_policies_run():
    py = torch_python()
    shared = shared_dir(SRC)
    blocks = recipes(os.path.join(SRC, "docs", "policies.md"))
    check({b[0] for b in blocks} == {"sb3", "cleanrl", "process"}, f"recipes found: {blocks}")
    for name in ("sb3", "cleanrl", "process"):
        d = tempfile.mkdtemp(dir=TMP, prefix=name)
        for entry in ("configs", "python", "tools", "examples", "policies"):
            os.symlink(os.path.abspath(os.path.join(SRC, entry)), os.path.join(d, entry))
        os.makedirs(os.path.join(d, "build"))
        os.symlink(os.path.abspath(RRCF), os.path.join(d, "build", "rrcf"))
        for recipe, filename, code in blocks:
            if recipe != name:
                continue
            code = code.replace("../shared/", os.path.abspath(shared) + "/").replace("/usr/bin/python3", py)
            code = code.replace("exec:python3 ", f"exec:{py} ")
            if filename:
                with open(os.path.join(d, filename), "w") as f:
                    f.write(code)
                continue
            r = subprocess.run(["sh", "-e", "-c", code], cwd=d, capture_output=True, text=True, timeout=300)
            check(r.returncode == 0, f"recipe {name}: {r.stderr}")
            check(" at (x=0,y=1,P=Y,D=G); region " in r.stdout, f"recipe {name}: {r.stdout}")


if __name__ == "__main__":
    main(TMP)
