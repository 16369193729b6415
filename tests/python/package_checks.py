#!/usr/bin/env python3
"""The installed `rrcf` package against the CLI, run by test_python.py inside the
virtual environment it installed the package into.
Usage: package_checks.py RRCF SRC"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "e2e"))
from harness import check, main, test  # noqa: E402

import numpy  # noqa: E402
import rrcf  # noqa: E402

RRCF, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
# The real environments (gymnasium, SB3), from the project's .venv/ (scripts/install-deps.sh --with-tests) when
# test_python.py passes its site packages: appended, so that this venv's rrcf comes first.
REAL_WORLD = next((a.split("=", 1)[1] for a in sys.argv[3:] if a.startswith("--real-world=")), "")
if REAL_WORLD:
    sys.path.append(REAL_WORLD)
TMP = tempfile.mkdtemp(prefix="rrcf-python-")
os.chdir(SRC)  # the reports name the policy as given: the same relative paths for both
TAXI, TABLE, NET = "configs/taxi-v3.yaml", "policies/taxi-v3/optimal.csv", "policies/taxi-v3/mlp-100.onnx"
SEEDS = ["0,1,Y,G", "2,2,R,B", "4,0,InTaxi,R", "3,3,G,G"]
TIMES = ("elapsed_s", "load_s", "materialize_s")


def cli(*args):
    r = subprocess.run([RRCF, *args], capture_output=True, text=True)
    return r


def cli_report(*args):
    r = cli("explain", *args, "--format", "json")
    check(r.returncode == 0, r.stderr)
    return json.loads(r.stdout)


def untimed(report):
    """A report without its timings (and the walk's), the only fields two runs may differ in."""
    out = json.loads(json.dumps(report))
    for key in TIMES:
        out["stats"].pop(key, None)
    if out["stats"].get("walk"):
        out["stats"]["walk"].pop("elapsed_s", None)
    return out


def answer(report):
    """What a report answers, without the policy block and the counts of asking (a callable is not cached alike)."""
    out = untimed(report)
    out.pop("policy")
    out.pop("stats")
    return out


def table_callable():
    """The optimal table as a vectorized NumPy callable over positions (Taxi's index is ((x*5+y)*5+P)*4+D)."""
    actions = numpy.zeros(500, dtype=numpy.int64)
    names = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]
    labels = (["R", "G", "Y", "B", "InTaxi"], ["R", "G", "Y", "B"])
    for line in open(TABLE).read().splitlines()[1:]:
        x, y, p, d, a = line.split(",")
        actions[((int(x) * 5 + int(y)) * 5 + labels[0].index(p)) * 4 + labels[1].index(d)] = names.index(a)
    calls = []

    def act(positions):
        calls.append(len(positions))
        check(positions.dtype == numpy.int64 and positions.shape[1] == 4, positions.shape)
        return actions[((positions[:, 0] * 5 + positions[:, 1]) * 5 + positions[:, 2]) * 4 + positions[:, 3]]
    return act, calls


@test
def explain_and_batch_give_the_clis_reports():
    spec = rrcf.Spec.load(TAXI)
    check(spec.factors == ["x", "y", "P", "D"] and spec.states == 500, spec)
    for policy in (TABLE, NET):
        for options, flags in (({}, []), ({"mode": "cutoff"}, ["--mode", "cutoff"]),
                               ({"cf_search": "ball", "target": ["NORTH", "EAST"]},
                                ["--cf-search", "ball", "--target", "NORTH", "--target", "EAST"]),
                               ({"backend": "opencv"}, ["--backend", "opencv"])):
            ours = rrcf.batch(spec, policy, SEEDS, **options)
            for seed, report in zip(SEEDS, ours):
                theirs = cli_report("--spec", TAXI, "--policy", policy, "--state", seed, *flags)
                if policy == NET:  # one cache across the batch: the counts of asking differ, the answers not
                    check(answer(report) == answer(theirs), (policy, seed, options))
                else:
                    check(untimed(report) == untimed(theirs), (policy, seed, options))
            if policy == NET:  # the runtime is a setting of the report
                backend = options.get("backend", "native")
                check(any(x == {"key": "backend", "value": backend, "from": "flag" if "backend" in options else "default"}
                          for x in ours[0]["policy"]["settings"]), (backend, ours[0]["policy"]))
            one = rrcf.explain(spec, policy, SEEDS[0], **options)
            check(untimed(one) == untimed(cli_report("--spec", TAXI, "--policy", policy, "--state", SEEDS[0], *flags)),
                  (policy, options))


@test
def a_state_is_a_dict_positions_an_index_or_text():
    spec = rrcf.Spec.load(TAXI)
    expected = rrcf.explain(spec, TABLE, "0,1,Y,G")
    for state in ({"x": 0, "y": 1, "P": "Y", "D": "G"}, {"D": "G", "P": "Y", "y": 1, "x": 0}, (0, 1, 2, 1),
                  numpy.array([0, 1, 2, 1]), 29):
        check(answer(rrcf.explain(spec, TABLE, state)) == answer(expected), state)


@test
def a_spec_from_a_dict_is_the_yaml_file():
    import yaml
    spec = rrcf.Spec.from_dict(yaml.safe_load(open(TAXI)))
    check(answer(rrcf.explain(spec, TABLE, SEEDS[1])) == answer(rrcf.explain(TAXI, TABLE, SEEDS[1])), "from_dict")


@test
def a_callable_equal_to_the_table_gives_its_answers():
    act, calls = table_callable()
    for seed in SEEDS:
        check(answer(rrcf.explain(TAXI, act, seed)) == answer(rrcf.explain(TAXI, TABLE, seed)), seed)
    calls.clear()
    rrcf.explain(TAXI, act, SEEDS[0], batch_size=7)
    check(calls and max(calls) <= 7, calls)
    labels = rrcf.explain(TAXI, lambda p: ["SOUTH"] * len(p), SEEDS[0])
    check(labels["region"]["size"] == 500 and labels["seed"]["action_label"] == "SOUTH", labels["region"]["size"])
    report = rrcf.explain(TAXI, act, SEEDS[2])
    check(report["policy"]["format"] == "python", report["policy"])
    expected = answer(rrcf.explain(TAXI, TABLE, SEEDS[3]))
    for dtype in (numpy.int64, numpy.int32, numpy.uint8, numpy.int16, numpy.uint64):  # read without a copy
        typed = rrcf.explain(TAXI, lambda p: act(p).astype(dtype), SEEDS[3])
        check(answer(typed) == expected, dtype)
    as_list = rrcf.explain(TAXI, lambda p: act(p).tolist(), SEEDS[3])
    check(answer(as_list) == expected, "a list")


@test
def the_callables_exceptions_propagate_and_leave_nothing_behind():
    def broken(positions):
        raise ZeroDivisionError("no policy here")
    try:
        rrcf.explain(TAXI, broken, SEEDS[0])
        check(False, "no exception")
    except ZeroDivisionError as e:
        check("no policy here" in str(e), e)
    for bad, words in ((lambda p: [0] * (len(p) - 1), "answered"), (lambda p: [0] * (len(p) + 1), "answered"), (lambda p: [9] * len(p), "action 9"),
                       (lambda p: numpy.full(len(p), 6, dtype=numpy.uint8), "action 6"),
                       (lambda p: numpy.full(len(p), -1, dtype=numpy.int64), "action -1"),
                       (lambda p: ["FLY"] * len(p), "FLY")):
        try:
            rrcf.explain(TAXI, bad, SEEDS[0])
            check(False, "no exception")
        except rrcf.Error as e:
            check(words in str(e), str(e))
    act, _ = table_callable()
    check(answer(rrcf.explain(TAXI, act, SEEDS[0])) == answer(rrcf.explain(TAXI, TABLE, SEEDS[0])), "after")


@test
def bad_inputs_are_rrcf_errors_with_the_clis_message():
    cases = [
        (dict(spec="configs/none.yaml", policy=TABLE, state=SEEDS[0]), ["--spec", "configs/none.yaml", "--policy",
                                                                         TABLE, "--state", SEEDS[0]]),
        (dict(spec=TAXI, policy="policies/none.csv", state=SEEDS[0]), ["--spec", TAXI, "--policy",
                                                                      "policies/none.csv", "--state", SEEDS[0]]),
        (dict(spec=TAXI, policy=TABLE, state="0,9,Y,G"), ["--spec", TAXI, "--policy", TABLE, "--state", "0,9,Y,G"]),
        (dict(spec=TAXI, policy=TABLE, state=SEEDS[0], mode="sideways"), ["--spec", TAXI, "--policy", TABLE,
                                                                          "--state", SEEDS[0], "--mode", "sideways"]),
        (dict(spec=TAXI, policy=TABLE, state=SEEDS[0], mode="radius"), ["--spec", TAXI, "--policy", TABLE,
                                                                        "--state", SEEDS[0], "--mode", "radius"]),
    ]
    for kwargs, flags in cases:
        r = cli("explain", *flags)
        check(r.returncode == 2 and r.stderr.startswith("rrcf: error: "), r.stderr)
        try:
            rrcf.explain(kwargs.pop("spec"), kwargs.pop("policy"), kwargs.pop("state"), **kwargs)
            check(False, f"no error for {flags}")
        except rrcf.Error as e:
            check(isinstance(e, ValueError) and str(e) == r.stderr.strip()[len("rrcf: error: "):], (str(e), r.stderr))
    for state in ((0, 1, 2), (0, 1, 2, 9), 500, -1):
        try:
            rrcf.explain(TAXI, TABLE, state)
            check(False, state)
        except rrcf.Error:
            pass
    try:
        rrcf.explain(TAXI, TABLE, SEEDS[0], max_distanse=2)
        check(False, "an unknown option")
    except rrcf.Error as e:
        check("max_distanse" in str(e) and "did you mean 'max_distance'" in str(e), e)
    for options in ({"time_limit": "2s"}, {"time_limit": ""}, {"max_distance": -1}, {"jobs": 2 ** 40},
                    {"min_margin": "big"}):
        try:
            rrcf.explain(TAXI, TABLE, SEEDS[0], **options)
            check(False, options)
        except rrcf.Error as e:
            check(str(e).startswith(next(iter(options))), e)


@test
def verify_checks_a_report_and_finds_a_lie():
    report = rrcf.explain(TAXI, NET, SEEDS[1], region_output="list")
    result = rrcf.verify(report, TAXI, NET)
    check(result["holds"] and result["checked"], result)
    lie = json.loads(json.dumps(report))
    lie["counterfactuals"]["minimal"][0]["action"] = report["seed"]["action"]
    lie["counterfactuals"]["minimal"][0]["action_label"] = report["seed"]["action_label"]
    result = rrcf.verify(lie, TAXI, NET)
    check(not result["holds"] and result["false_claim"], result)


def cli_atlas(policy, out, *flags):
    r = cli("atlas", "--spec", TAXI, "--policy", policy, "--out", out, "--quiet", *flags)
    check(r.returncode == 0, r.stderr)
    return out


@test
def atlas_gives_the_clis_files_as_arrays():
    act, _ = table_callable()
    for policy in (TABLE, NET):
        ours = rrcf.atlas(TAXI, policy)
        theirs = cli_atlas(policy, os.path.join(TMP, "atlas-" + os.path.basename(policy)))
        for name in rrcf.ATLAS_ARRAYS:
            expected = numpy.load(os.path.join(theirs, name + ".npy"))
            check(ours[name].dtype == expected.dtype and ours[name].tobytes() == expected.tobytes(), (policy, name))
        check(ours["summary"] == json.load(open(os.path.join(theirs, "atlas.json"))), policy)
        rows = open(os.path.join(theirs, "regions.csv")).read().splitlines()
        check(len(ours["regions"]["size"]) == len(rows) - 1 == ours["summary"]["regions"]["count"], policy)
        check(int(ours["regions"]["size"].sum()) == ours["summary"]["valid_states"], policy)
    ours = rrcf.atlas(TAXI, NET, margins=True)
    theirs = cli_atlas(NET, os.path.join(TMP, "atlas-margins"), "--margins")
    check(ours["margin"].tobytes() == numpy.load(os.path.join(theirs, "margin.npy")).tobytes(), "margins")
    try:
        rrcf.atlas(TAXI, TABLE, margins=True)
        check(False, "a table's margins")
    except rrcf.Error as e:
        check("no scores" in str(e), e)
    kept = os.path.join(TMP, "kept-atlas")
    ours = rrcf.atlas(TAXI, act, out=kept)  # a callable equal to the table: the table's arrays
    table = rrcf.atlas(TAXI, TABLE)
    for name in rrcf.ATLAS_ARRAYS:
        check(ours[name].tobytes() == table[name].tobytes(), name)
        check(open(os.path.join(kept, name + ".npy"), "rb").read() ==
              open(os.path.join(TMP, "atlas-optimal.csv", name + ".npy"), "rb").read(), name)
    try:
        rrcf.atlas(TAXI, TABLE, out=kept)
        check(False, "an existing out= replaced")
    except rrcf.Error as e:
        check("exists" in str(e) or "overwrite" in str(e), e)


@test
def compare_gives_the_clis_comparison():
    for extra, flags in (({}, []), ({"all": True}, ["--all"]), ({"cf_search": "ball"}, ["--cf-search", "ball"])):
        ours = rrcf.compare(TAXI, [TABLE, NET], SEEDS, **extra)
        r = cli("compare", "--spec", TAXI, "--policy", TABLE, "--policy", NET, "--format", "json", "--quiet",
                *[a for s in SEEDS for a in ("--state", s)], *flags)
        check(r.returncode == 0, r.stderr)
        check(ours == json.loads(r.stdout), extra)
    act, _ = table_callable()
    named = rrcf.compare(TAXI, {"table": TABLE, "callable": act}, SEEDS, all=True)
    check(named["all"]["agree"] == named["all"]["valid_states"] == 500, named.get("all"))
    check([p["name"] for p in named["policies"]] == ["table", "callable"], named["policies"])
    try:
        rrcf.compare(TAXI, [TABLE], SEEDS)
        check(False, "one policy compared")
    except rrcf.Error as e:
        check("two or more" in str(e), e)


SLOW_PROGRAM = """import os, signal, sys, time
sys.path.insert(0, {python!r})
from rrcf_policy import serve
def act(states, space):
    os.kill({pid}, signal.SIGINT)  # Ctrl-C, as a terminal sends it, while rrcf waits for this answer
    time.sleep(60)
    return ["SOUTH"] * len(states)
serve(act, name="slow")
"""


@test
def ctrl_c_interrupts_a_search_with_keyboard_interrupt():
    handler = signal.getsignal(signal.SIGINT)
    calls = []

    def interrupting(positions):
        calls.append(len(positions))
        os.kill(os.getpid(), signal.SIGINT)  # delivered while rrcf runs: its flag, not Python's handler
        return numpy.zeros(len(positions), dtype=numpy.int64)
    for run in (lambda: rrcf.explain(TAXI, interrupting, SEEDS[0], batch_size=1),
                lambda: rrcf.atlas(TAXI, interrupting, out=os.path.join(TMP, "interrupted-atlas"), batch_size=1),
                lambda: rrcf.batch(TAXI, interrupting, SEEDS, batch_size=1)):
        calls.clear()
        try:
            run()
            check(False, "not interrupted")
        except KeyboardInterrupt:
            pass
        check(1 <= len(calls) <= 2, calls)  # stopped at the next question, not at the end
        check(signal.getsignal(signal.SIGINT) is handler, "Python's handler not restored")
        check(not os.path.exists(os.path.join(TMP, "interrupted-atlas")), "an interrupted atlas left its files")
    program = os.path.join(TMP, "slow.py")
    with open(program, "w") as f:
        f.write(SLOW_PROGRAM.format(python=os.path.join(SRC, "python"), pid=os.getpid()))
    started = time.monotonic()
    try:
        rrcf.explain(TAXI, f"exec:{sys.executable} {program}", SEEDS[0])
        check(False, "not interrupted")
    except KeyboardInterrupt:
        pass
    check(time.monotonic() - started < 10, time.monotonic() - started)  # the program sleeps 60 s
    # A search of a table, no callable or program in it: SIGINT comes from rrcf's own test hook after the first
    # states are answered (RRCF_TEST_SIGNAL_AFTER, as the CLI's tests use it), and only the search's own look at
    # the flag can stop it: interrupted, the queue over 9 * 10^6 states ends in a fraction of its whole run.
    big = os.path.join(TMP, "big.yaml")
    open(big, "w").write("name: big\nfactors:\n  - {name: a, kind: numeric, range: [0, 2999]}\n"
                         "  - {name: b, kind: numeric, range: [0, 2999]}\nactions: [stay, go]\n")
    numpy.save(os.path.join(TMP, "big.npy"), numpy.zeros(9_000_000, dtype=numpy.int8))
    started = time.monotonic()
    rrcf.explain(big, os.path.join(TMP, "big.npy"), (0, 0), engine="queue", region_output="summary")
    whole = time.monotonic() - started
    os.environ["RRCF_TEST_SIGNAL_AFTER"] = "1"
    try:
        started = time.monotonic()
        rrcf.explain(big, os.path.join(TMP, "big.npy"), (0, 0), engine="queue", region_output="summary")
        check(False, "the table's search not interrupted")
    except KeyboardInterrupt:
        check(time.monotonic() - started < whole / 4, f"interrupted after {time.monotonic() - started:.3f} s of "
                                                      f"{whole:.3f} s")
    finally:
        del os.environ["RRCF_TEST_SIGNAL_AFTER"]
    check(answer(rrcf.explain(TAXI, TABLE, SEEDS[0])) == answer(cli_report("--spec", TAXI, "--policy", TABLE,
                                                                           "--state", SEEDS[0])), "after")
    try:  # and Python's own Ctrl-C still works between calls
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)
        check(False, "Python's handler did not run")
    except KeyboardInterrupt:
        pass


def needs_real_world():
    if not REAL_WORLD:
        print("    (skipped: no .venv/ with gymnasium and SB3; scripts/install-deps.sh --with-tests makes it)")
        return False
    return True


@test
def a_spec_from_gymnasiums_env_is_gym_specs():
    if not needs_real_world():
        return
    import gymnasium
    spec = rrcf.Spec.from_env(gymnasium.make("Taxi-v3"))
    check(spec.factors == ["x", "y", "P", "D"] and spec.states == 500, spec)
    check(answer(rrcf.explain(spec, TABLE, SEEDS[1])) == answer(rrcf.explain(TAXI, TABLE, SEEDS[1])), "taxi")
    out = os.path.join(TMP, "frozen.yaml")
    r = subprocess.run([sys.executable, os.path.join(SRC, "tools", "gym_spec.py"), "FrozenLake-v1", "--kwargs",
                        '{"map_name": "8x8"}', "-o", out], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=REAL_WORLD))
    check(r.returncode == 0, r.stderr)
    lake = rrcf.Spec.from_env(gymnasium.make("FrozenLake-v1", map_name="8x8"))
    check(lake._yaml == open(out).read(), "from_env and tools/gym_spec.py differ")
    try:
        rrcf.Spec.from_env(gymnasium.make("CartPole-v1"))
        check(False, "CartPole taken")
    except rrcf.Error as e:
        check("Box" in str(e), e)


@test
def adapters_for_torch_and_sb3_answer_as_the_models_do():
    import torch
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(4, 16), torch.nn.ReLU(), torch.nn.Linear(16, 6))
    policy = rrcf.torch_policy(net)
    positions = numpy.array([[x, y, p, d] for x in range(5) for y in range(5) for p in range(5) for d in range(4)])
    with torch.no_grad():
        table = net(torch.tensor(positions, dtype=torch.float32)).argmax(dim=1).numpy()
    lookup = lambda p: table[((p[:, 0] * 5 + p[:, 1]) * 5 + p[:, 2]) * 4 + p[:, 3]]  # noqa: E731
    for seed in SEEDS:
        check(answer(rrcf.explain(TAXI, policy, seed)) == answer(rrcf.explain(TAXI, lookup, seed)), seed)
    if not needs_real_world():
        return
    import gymnasium
    from stable_baselines3 import DQN
    model = DQN.load(os.path.join(SRC, "tests", "fixtures", "sb3", "dqn-frozenlake.zip"), device="cpu")
    spec = rrcf.Spec.from_env(gymnasium.make("FrozenLake-v1"))  # the 4x4 map the fixture was trained on
    check(spec.states == model.observation_space.n, (spec.states, model.observation_space))
    predicted = numpy.array([int(model.predict(s, deterministic=True)[0]) for s in range(spec.states)])
    by_index = lambda p: predicted[p[:, 0] * 4 + p[:, 1]]  # noqa: E731 - SB3 asked one state at a time
    adapted = rrcf.sb3_policy(model, spec)
    ours, expected = rrcf.atlas(spec, adapted), rrcf.atlas(spec, by_index)
    for name in rrcf.ATLAS_ARRAYS:
        check(ours[name].tobytes() == expected[name].tobytes(), name)
    valid = [(r, c) for r in range(4) for c in range(4) if expected["action"][r * 4 + c] >= 0]
    for report, theirs in zip(rrcf.batch(spec, adapted, valid), rrcf.batch(spec, by_index, valid)):
        check(answer(report) == answer(theirs), report["seed"])


@test
def the_code_blocks_of_docs_python_md_run():
    """Every ```python block of docs/python.md, run in order in one namespace as a notebook would, from the
    checkout (the callable's with a table it can load): what the page shows is what the package does."""
    text = open(os.path.join(SRC, "docs", "python.md")).read()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    check(len(blocks) >= 2, len(blocks))
    table = os.path.join(TMP, "my-actions.npy")
    act, _ = table_callable()
    numpy.save(table, act(numpy.array([[i // 100, i // 20 % 5, i // 4 % 5, i % 4] for i in range(500)])))
    namespace = {}
    for block in blocks:
        exec(compile(block.replace('"my-actions.npy"', repr(table)), "docs/python.md", "exec"), namespace)
    check(namespace["atlas"]["action"].shape == (500,) and namespace["report"]["region"]["size"] > 0, "the blocks")


@test
def the_example_runs():
    env = dict(os.environ, PYTHONPATH=REAL_WORLD) if REAL_WORLD else dict(os.environ)
    out = os.path.join(TMP, "example")
    r = subprocess.run([sys.executable, os.path.join(SRC, "examples", "python", "explain.py"), "--out", out],
                       capture_output=True, text=True, env=env, cwd=SRC)
    check(r.returncode == 0, r.stdout + r.stderr)
    check("Taxi-v3" in r.stdout and "rho" in r.stdout, r.stdout)
    if REAL_WORLD:
        check("FrozenLake" in r.stdout, r.stdout)
        check(os.path.getsize(os.path.join(out, "frozenlake-atlas.png")) > 1000, os.listdir(out))


if __name__ == "__main__":
    try:
        main()
    finally:
        shutil.rmtree(TMP, ignore_errors=True)
