#!/usr/bin/env python3
"""End-to-end tests of rrcf verify: it accepts the reports rrcf writes (the
golden files, the CI example's, and a sweep of modes, searches, budgets,
targets and constraints over the shipped specs and policies), and rejects,
naming the claim, reports edited to lie and a policy that is not the report's.
Usage: test_verify.py RRCF_BINARY SOURCE_DIR"""
import glob
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, main, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
TAXI, OPTIMAL = "configs/taxi-v3.yaml", "policies/taxi-v3/optimal.csv"
TMP = tempfile.mkdtemp(prefix="rrcf-verify-")


def rrcf(*args):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=300)


def verify(report, spec=TAXI, policy=OPTIMAL):
    return rrcf("verify", report, "--spec", spec, "--policy", policy)


def holds(report, spec=TAXI, policy=OPTIMAL):
    r = verify(report, spec, policy)
    check(r.returncode == 0 and "every claim checked holds" in r.stdout, f"{report}: {r.returncode} {r.stdout}{r.stderr}")
    return r.stdout


@test
def golden_reports_hold():
    for path in sorted(glob.glob(os.path.join(SRC, "tests/golden/*.json"))):
        out = holds(path)
        check("complete.region: none of the" in out and "tied_minima" in out, out)
    for path in sorted(glob.glob(os.path.join(SRC, "examples/ci-regression/golden/reports/*.json"))):
        holds(path, policy="policies/taxi-v3/mlp-100.onnx")


SWEEP = [
    (TAXI, OPTIMAL, ["0,1,2,1", "0,0,0,2", "1,1,1,2", "4,4,4,3"]),
    ("configs/taxi-v3-valid.yaml", OPTIMAL, ["0,1,2,1", "1,1,1,2", "0,0,4,0"]),
    (TAXI, "policies/taxi-v3/mlp-50.onnx", ["0,1,2,1", "2,2,1,3"]),
    ("configs/minigrid-empty-6x6.yaml", "policies/minigrid-empty-6x6/shortest-path.csv", ["1,1,right,4,4", "2,3,up,4,4"]),
    ("tests/fixtures/constraints/wall.yaml", None, ["0,1", "2,3"]),
]
OPTIONS = [
    [], ["--mode", "cutoff"], ["--mode", "radius", "--max-distance", "2"], ["--cf-search", "ball"],
    ["--max-expanded", "7"], ["--max-policy-queries", "11"], ["--max-depth", "2"], ["--max-distance", "1"],
    ["--target", "0", "--target", "1", "--target", "2"], ["--region-output", "summary"],
]


def wall_policy():
    path = os.path.join(TMP, "wall.csv")
    rows = ["x,y,action"] + [f"{x},{y},{'GO' if x < 3 else 'STOP' if x < 6 else 'LEFT'}"
                             for x in range(7) for y in range(4) if x != 3 or y == 3]
    open(path, "w").write("\n".join(rows) + "\n")
    return path


@test
def every_report_of_a_sweep_holds():
    count = 0
    for spec, policy, seeds in SWEEP:
        policy = policy or wall_policy()
        for seed in seeds:
            for options in OPTIONS:
                out = os.path.join(TMP, f"sweep-{count}.json")
                r = rrcf("explain", "--spec", spec, "--policy", policy, "--state", seed, "--output", out, *options)
                check(r.returncode == 0, f"{spec} {seed} {options}: {r.stderr}")
                holds(out, spec, policy)
                count += 1
    check(count == 130, count)


def lie(name, edit, claim, report="tests/golden/taxi-optimal-0_0_0_2.json"):
    rep = json.load(open(os.path.join(SRC, report)))
    edit(rep)
    path = os.path.join(TMP, f"lie-{name}.json")
    json.dump(rep, open(path, "w"))
    r = verify(path)
    check(r.returncode == 1, f"{name}: exit {r.returncode}: {r.stdout}{r.stderr}")
    false = [line for line in r.stdout.splitlines() if line.startswith("FALSE")]
    check(len(false) == 1 and claim in false[0], f"{name}: {claim!r} not in {false}")


def drop_region_state(rep):
    rep["region"]["states"].remove([0, 0, "R", "G"])
    rep["region"]["size"] -= 1


def add_region_state(rep):
    rep["region"]["states"].append(rep["counterfactuals"]["boundary"][0]["state"])
    rep["region"]["size"] += 1


def change_boundary_action(rep):
    b = rep["counterfactuals"]["boundary"][0]
    b["action"], b["action_label"] = (1, "NORTH") if b["action"] != 1 else (0, "SOUTH")


def lower_rho(rep):
    rep["counterfactuals"]["rho"] -= 1
    for m in rep["counterfactuals"]["minimal"]:
        m["distance"] -= 1


def drop_tie(rep):
    rep["counterfactuals"]["minimal"].pop()
    rep["counterfactuals"]["minimal_count"] -= 1


@test
def lies_are_named():
    lie("region-state-removed", drop_region_state, "complete.region: (x=0,y=0,P=R,D=G) takes PICKUP")
    lie("region-state-added", add_region_state, "region: ")
    lie("boundary-action-changed", change_boundary_action, "boundary (")
    lie("rho-lowered", lower_rho, "distance")
    lie("tie-dropped", drop_tie, "tied_minima: ")
    lie("count-inflated", lambda rep: rep["counterfactuals"].update(minimal_count=7, minimal_listed_limit=6),
        "the report counts 7")
    lie("seed-action", lambda rep: rep["seed"].update(action=0, action_label="SOUTH"), "seed (x=0,y=0,P=R,D=Y): takes PICKUP")


@test
def lies_about_invalid_states_are_named_without_asking_them():
    """Under constraints: an invalid state listed in the region, as a minimal or a
    boundary counterfactual is a false claim, found before the policy is asked
    about it (a table has no row for it)."""
    spec = os.path.join(SRC, "tests", "fixtures", "constraints", "wall.yaml")
    table = os.path.join(TMP, "wall.csv")
    with open(table, "w") as f:
        f.write("x,y,action\n" + "".join(f"{x},{y},{'STOP' if (x, y) == (4, 0) else 'GO'}\n"
                                         for x in range(7) for y in range(4) if not (x == 3 and y < 3)))
    path = os.path.join(TMP, "wall.json")
    check(rrcf("explain", "--spec", spec, "--policy", table, "--state", "x=2,y=0", "-o", path).returncode == 0, "")
    holds(path, spec, table)  # the true report holds
    base = json.load(open(path))

    def lied(name, edit, claim):
        rep = json.loads(json.dumps(base))
        edit(rep)
        p = os.path.join(TMP, f"wall-{name}.json")
        json.dump(rep, open(p, "w"))
        r = verify(p, spec, table)
        false = [line for line in r.stdout.splitlines() if line.startswith("FALSE")]
        check(r.returncode == 1 and len(false) == 1 and claim in false[0], f"{name}: exit {r.returncode} {r.stdout}{r.stderr}")

    def add_to_region(rep):
        rep["region"]["states"].append([3, 0])
        rep["region"]["size"] += 1
    lied("region", add_to_region, "region: (x=3,y=0) is not a valid state")
    wall = {"state": [3, 1], "index": 13, "action": 1, "action_label": "STOP", "distance": 2,
            "changes": [{"factor": "x", "from": 2, "to": 3}, {"factor": "y", "from": 0, "to": 1}]}
    def add_minimal(rep):
        rep["counterfactuals"]["minimal"].insert(0, dict(wall))
        rep["counterfactuals"]["minimal_count"] += 1
    lied("minimal", add_minimal, "(x=3,y=1): not a valid state")


@test
def a_seed_action_state_listed_as_a_counterfactual_is_named():
    ball = os.path.join(TMP, "ball.json")
    r = rrcf("explain", "--spec", TAXI, "--policy", OPTIMAL, "--state", "0,0,0,2", "--cf-search", "ball", "--output", ball)
    check(r.returncode == 0, r.stderr)
    rep = json.load(open(ball))
    rep["counterfactuals"]["minimal"].append({"state": [0, 0, "R", "G"], "index": 1, "action": 4, "action_label": "PICKUP",
                                              "distance": 1, "changes": [{"factor": "D", "from": "Y", "to": "G"}]})
    rep["counterfactuals"]["minimal_count"] += 1
    json.dump(rep, open(ball, "w"))
    r = verify(ball)
    check(r.returncode == 1 and "FALSE        minimal (x=0,y=0,P=R,D=G): takes the seed action PICKUP" in r.stdout,
          r.stdout + r.stderr)


@test
def a_retrained_policy_fails_the_claims_of_the_old_report():
    r = verify("tests/golden/taxi-optimal-0_1_2_1.json", policy="policies/taxi-v3/mlp-50.onnx")
    check(r.returncode == 1 and "FALSE" in r.stdout, r.stdout + r.stderr)


@test
def a_networks_margin_is_checked_and_a_damaged_one_refused():
    """seed.margin and seed.tied_with: verify asks the network's scores again; a margin that is not the scores' is
    a false claim, one the argmax rules out (negative, a tie without tied actions, tied actions before the one
    taken) a damaged report; a table's report has null there, and a network's margin checked against a table is
    said not checked."""
    net = "policies/taxi-v3/mlp-50.onnx"
    path = os.path.join(TMP, "margin.json")
    r = rrcf("explain", "--spec", TAXI, "--policy", net, "--state", "0,1,2,1", "--output", path, "--overwrite")
    check(r.returncode == 0, r.stderr)
    rep = json.load(open(path))
    check(rep["seed"]["margin"] > 0 and rep["seed"]["tied_with"] == [], rep["seed"])
    r = verify(path, policy=net)
    check(r.returncode == 0 and f"holds        seed: SOUTH wins by {rep['seed']['margin']:.17g}"[:40] in r.stdout,
          r.stdout)
    imitation = os.path.join(TMP, "margin-100.json")  # mlp-100 takes the optimal table's action everywhere
    r = rrcf("explain", "--spec", TAXI, "--policy", "policies/taxi-v3/mlp-100.onnx", "--state", "0,1,2,1",
             "--output", imitation, "--overwrite")
    check(r.returncode == 0, r.stderr)
    r = verify(imitation)  # checked against the table, which has no scores
    check(r.returncode == 0 and "the seed's margin (the policy gives no scores)" in r.stdout, r.stdout)
    golden = json.load(open(os.path.join(SRC, "tests/golden/taxi-optimal-0_0_0_2.json")))
    check(golden["seed"]["margin"] is None and golden["seed"]["tied_with"] is None, golden["seed"])

    def edited(name, edit):
        changed = json.loads(json.dumps(rep))
        edit(changed["seed"])
        out = os.path.join(TMP, f"margin-{name}.json")
        json.dump(changed, open(out, "w"))
        return verify(out, policy=net)
    r = edited("higher", lambda seed: seed.update(margin=seed["margin"] + 0.5))
    false = [line for line in r.stdout.splitlines() if line.startswith("FALSE")]
    check(r.returncode == 1 and len(false) == 1 and "seed: margin" in false[0], r.stdout)
    for name, edit, fragment in (
            ("negative", lambda seed: seed.update(margin=-0.25), "seed.margin: a negative margin"),
            ("zero", lambda seed: seed.update(margin=0), "seed.margin: a margin of 0 with no tied action"),
            ("before", lambda seed: seed.update(margin=0, tied_with=["SOUTH"]), "tied actions follow the one taken"),
            ("alone", lambda seed: seed.update(margin=None), "seed.tied_with: a tie without a margin")):
        r = edited(name, edit)
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, (name, r.stderr))


@test
def unlisted_regions_are_said_not_checked():
    out = os.path.join(TMP, "summary.json")
    r = rrcf("explain", "--spec", TAXI, "--policy", OPTIMAL, "--state", "0,1,2,1", "--region-output", "summary",
             "--output", out)
    check(r.returncode == 0, r.stderr)
    text = holds(out)
    check("not checked  the region and its completeness" in text, text)
    check("complete.radius: no valid state nearer than rho = 1" in text, text)


if __name__ == "__main__":
    main(TMP)
