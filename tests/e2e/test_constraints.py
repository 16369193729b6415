#!/usr/bin/env python3
"""Constraints, --cf-search ball and --target through the real binary, the
MiniGrid specs and their pictures.
Usage: test_constraints.py RRCF_BINARY SOURCE_DIR"""
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, fetch_table, main, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-constraints-")
TAXI = ["--spec", "configs/taxi-v3-valid.yaml", "--policy", "policies/taxi-v3/optimal.csv"]
EMPTY = ["--spec", "configs/minigrid-empty-6x6.yaml", "--policy", "policies/minigrid-empty-6x6/shortest-path.csv"]


def rrcf(*args):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=300)


def report(*args):
    r = rrcf("explain", *args, "--format", "json")
    check(r.returncode == 0, r.stderr)
    return json.loads(r.stdout)


def every_state(rep):
    yield rep["seed"]["state"]
    yield from rep["region"]["states"] or []
    for key in ("minimal", "boundary"):
        yield from (c["state"] for c in rep["counterfactuals"][key] or [])
    for t in rep["targets"]:
        yield from (c["state"] for c in t["states"])


@test
def invalid_taxi_states_are_never_reported_or_counted():
    for state in ("x=0,y=0,P=R,D=Y", "x=2,y=2,P=InTaxi,D=G", "x=4,y=3,P=B,D=R"):
        rep = report(*TAXI, "--state", state, "--target", "NORTH", "--target", "DROPOFF", "--region-output", "list")
        for s in every_state(rep):
            check(s[2] != s[3] or s[2] == "InTaxi", f"{state}: invalid state {s} reported")
        check(rep["spec"]["constraints"] == ["P != D || P == InTaxi"], rep["spec"])
        plain = report("--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv", "--state", state)
        check(rep["stats"]["visited"] <= plain["stats"]["visited"], "constraints never add states")


@test
def why_pickup_and_not_north():
    rep = report(*TAXI, "--state", "x=0,y=0,P=R,D=Y", "--target", "NORTH", "--target", "DROPOFF")
    check(rep["seed"]["action_label"] == "PICKUP", rep["seed"])
    north, dropoff = rep["targets"]
    check(north["action_label"] == "NORTH" and north["status"] == "found" and north["distance"] == 1, north)
    check([c["changes"] for c in north["states"]] == [[{"factor": "x", "from": 0, "to": 1}]], north["states"])
    check(dropoff["status"] == "found" and dropoff["distance"] == 2, dropoff)
    text = rrcf("explain", *TAXI, "--state", "x=0,y=0,P=R,D=Y", "--target", "NORTH", "--format", "text").stdout
    check("why not NORTH? nearest at distance 1:" in text and "x 0→1" in text, text)
    csv = rrcf("explain", *TAXI, "--state", "x=0,y=0,P=R,D=Y", "--target", "NORTH", "--format", "csv").stdout
    check("\ntarget," in csv, csv)


@test
def a_target_never_met_within_the_bounds_is_not_found_not_an_error():
    rep = report(*TAXI, "--state", "x=0,y=0,P=R,D=Y", "--target", "DROPOFF", "--max-distance", "1")
    t = rep["targets"][0]
    check(t["status"] == "not_found" and t["distance"] is None and t["states"] == [], t)
    rep = report(*TAXI, "--state", "x=0,y=0,P=R,D=Y", "--target", "EAST", "--max-policy-queries", "3")
    check(rep["targets"][0]["status"] in ("not_found", "unknown") and rep["stats"]["walk"]["policy_queries"] <= 3, rep["targets"])




@test
def a_wall_makes_region_and_ball_differ_and_the_report_says_so():
    spec, policy = os.path.join(SRC, "tests", "fixtures", "constraints", "wall.yaml"), os.path.join(TMP, "wall.csv")
    with open(policy, "w") as f:
        f.write("x,y,action\n")
        for x in range(7):
            for y in range(4):
                if x == 3 and y < 3:
                    continue  # invalid: no row needed
                f.write(f"{x},{y},{'STOP' if (x, y) == (4, 0) else 'LEFT' if (x, y) == (3, 3) else 'GO'}\n")
    args = ["--spec", spec, "--policy", policy, "--state", "x=2,y=0"]
    region = report(*args)
    cf = region["counterfactuals"]
    check(cf["search"] == "region" and cf["rho"] == 4 and not cf["metric_minimal"] and cf["nearest_invalid"] == 1, cf)
    check(region["region"]["size"] == 12, region["region"]["size"])
    ball = report(*args, "--cf-search", "ball")
    cf = ball["counterfactuals"]
    check(cf["search"] == "ball" and cf["rho"] == 2 and cf["metric_minimal"], cf)
    check([c["state"] for c in cf["minimal"]] == [[4, 0]], cf["minimal"])
    check(ball["stats"]["walk"]["invalid"] >= 1, ball["stats"]["walk"])
    text = rrcf("explain", *args, "--format", "text").stdout
    check("not proven metric-minimal" in text and "--cf-search ball" in text, text)
    # The caveat wherever rho is shown: compare (text, markdown, CSV, JSON), the picture, batch summaries.
    pair = ["compare", "--spec", spec, "--policy", policy, "--policy", policy, "--name", "a", "--name", "b",
            "--state", "x=2,y=0"]
    shown = rrcf(*pair).stdout
    check("rho 4 (found, not metric-minimal)" in shown and "--cf-search ball" in shown, shown)
    check("not metric-minimal" in rrcf(*pair, "--format", "markdown").stdout, "markdown")
    csv_rows = list(__import__("csv").reader(rrcf(*pair, "--format", "csv").stdout.splitlines()))
    check(csv_rows[0][7] == "metric_minimal" and csv_rows[1][7] == "false", csv_rows)
    compared = json.loads(rrcf(*pair, "--format", "json").stdout)
    check(compared["cf_search"] == "region" and compared["seeds"][0]["results"][0]["metric_minimal"] is False,
          compared["seeds"][0])
    by_ball = json.loads(rrcf(*pair, "--format", "json", "--cf-search", "ball").stdout)
    result = by_ball["seeds"][0]["results"][0]
    check(by_ball["cf_search"] == "ball" and result["rho"] == 2 and result["metric_minimal"], result)
    check("not metric-minimal" not in rrcf(*pair, "--cf-search", "ball").stdout, "ball: no caveat")
    with open(os.path.join(TMP, "caveat.json"), "w") as f:
        f.write(json.dumps(region))
    svg = rrcf("render", os.path.join(TMP, "caveat.json"), "--spec", spec).stdout
    check("ρ=4 (boundary; not" in svg and "metric-minimal)" in svg, "the picture's rho has no caveat")  # wrapped
    seeds = os.path.join(TMP, "caveat-seeds.txt")
    with open(seeds, "w") as f:
        f.write("2,0\n")
    out = os.path.join(TMP, "caveat-batch")
    check(rrcf("batch", "--spec", spec, "--policy", policy, "--seeds", seeds, "--out", out).returncode == 0, "batch")
    rows = list(__import__("csv").reader(open(os.path.join(out, "summary.csv")).read().splitlines()))
    check(rows[1][rows[0].index("metric_minimal")] == "false", rows)
    row = json.loads(open(os.path.join(out, "summary.jsonl")).readline())
    check(row["metric_minimal"] is False and row["rho"] == 4, row)
    with open(os.path.join(TMP, "r.json"), "w") as f:
        f.write(json.dumps(region))
    with open(os.path.join(TMP, "b.json"), "w") as f:
        f.write(json.dumps(ball))
    r = rrcf("diff", os.path.join(TMP, "r.json"), os.path.join(TMP, "b.json"))
    check(r.returncode == 1 and "rho 4 → 2" in r.stdout, r.stdout)
    svg = rrcf("render", os.path.join(TMP, "b.json"), "--spec", spec).stdout
    check(svg.count('class="invalid"') == 3, "three wall cells drawn as invalid")
    # rrcf diff compares targets: the same seed asked "why not LEFT?" with and without a bound.
    near, far = report(*args, "--target", "LEFT", "--max-distance", "3"), report(*args, "--target", "LEFT")
    check(near["targets"][0]["status"] == "not_found" and far["targets"][0]["distance"] == 4, (near["targets"], far["targets"]))
    for name, rep in (("near.json", near), ("far.json", far)):
        with open(os.path.join(TMP, name), "w") as f:
            f.write(json.dumps(rep))
    r = rrcf("diff", os.path.join(TMP, "near.json"), os.path.join(TMP, "far.json"))
    check(r.returncode == 1 and "target LEFT status not_found → found" in r.stdout and "target LEFT distance null → 4" in r.stdout,
          r.stdout)
    r = rrcf("diff", os.path.join(TMP, "far.json"), os.path.join(TMP, "far.json"))
    check(r.returncode == 0, r.stdout)


@test
def minigrid_empty_explains_and_draws():
    seed = "x=1,y=1,dir=right,goal_x=4,goal_y=4"
    out = os.path.join(TMP, "empty.json")
    picture = os.path.join(TMP, "empty.svg")
    r = rrcf("explain", *EMPTY, "--state", seed, "--target", "left", "--output", out, "--render", picture)
    check(r.returncode == 0, r.stderr)
    rep = json.load(open(out))
    check(rep["seed"]["action_label"] == "forward", rep["seed"])
    for s in every_state(rep):
        check((s[0], s[1]) != (s[3], s[4]), f"agent on the goal reported: {s}")
        check((s[3], s[4]) == (4, 4), "the goal is frozen")
    check(rep["targets"][0]["status"] == "found", rep["targets"])
    svg = open(picture).read()
    check(svg.count('class="invalid"') == 4, "the goal cell is invalid in each of the 4 heading panels")
    check(svg.count('class="target"') == len(rep["targets"][0]["states"]), "one diamond per target state")
    check(svg.count('class="panel"') == 4 and ">goal<" in svg, "panels and the goal landmark")
    html = os.path.join(TMP, "empty.html")
    r = rrcf("render", out, "--spec", "configs/minigrid-empty-6x6.yaml", "--output", html)
    check(r.returncode == 0, r.stderr)
    text = open(html).read()
    check("<h2>Targets</h2>" in text and "why not left? d=" in text, "the HTML lists the targets")
    r = rrcf("explain", *EMPTY, "--state", "x=4,y=4,dir=up,goal_x=4,goal_y=4")
    check(r.returncode == 2 and "violates the constraint 'x != goal_x || y != goal_y'" in r.stderr, r.stderr)
    r = rrcf("check", *EMPTY)
    check(r.returncode == 0 and "(invalid, never asked) 64" in r.stdout, r.stdout)


@test
def minigrid_fetch_constraints_hold():
    table = fetch_table(os.path.join(TMP, "fetch.npy"))
    spec = ["--spec", "configs/minigrid-fetch-5x5-n2.yaml", "--policy", table]
    seed = "x=1,y=1,dir=right,o1_type=key,o1_colour=red,o1_x=3,o1_y=1,o2_type=ball,o2_colour=blue,o2_x=2,o2_y=3," \
           "target_type=ball,target_colour=blue"
    rep = report(*spec, "--state", seed, "--target", "pickup", "--max-distance", "3", "--region-output", "list")
    for s in every_state(rep):
        x, y, _, t1, c1, x1, y1, t2, c2, x2, y2, tt, tc = s
        check((x, y) != (x1, y1) and (x, y) != (x2, y2) and (x1, y1) != (x2, y2), f"two things on one cell: {s}")
        check((t1, c1) == (tt, tc) or (t2, c2) == (tt, tc), f"the mission names no object: {s}")
    check(rep["targets"][0]["status"] == "not_found", rep["targets"])
    r = rrcf("explain", *spec, "--state", seed.replace("x=1,y=1", "x=3,y=1"))
    check(r.returncode == 2 and "violates the constraint" in r.stderr, r.stderr)


@test
def batch_reports_an_invalid_seed_as_a_failed_seed():
    seeds = os.path.join(TMP, "seeds.txt")
    with open(seeds, "w") as f:
        f.write("x=0,y=0,P=R,D=Y\nx=0,y=0,P=G,D=G\n")
    out = os.path.join(TMP, "batch")
    r = rrcf("batch", *TAXI, "--seeds", seeds, "--out", out, "--quiet", "--target", "NORTH")
    check(r.returncode == 3, f"exit {r.returncode}: {r.stderr}")
    errors = os.listdir(os.path.join(out, "errors"))
    check(len(errors) == 1, errors)
    check("violates the constraint" in open(os.path.join(out, "errors", errors[0])).read(), "error record")
    reps = [n for n in os.listdir(os.path.join(out, "reports")) if n.endswith(".json")]
    check(len(reps) == 1 and json.load(open(os.path.join(out, "reports", reps[0])))["targets"][0]["distance"] == 1, reps)
    # Resuming with other questions would mix two kinds of report: refused.
    for flags, phrase in ((["--target", "SOUTH"], "its targets differ)"),
                          (["--target", "NORTH", "--cf-search", "ball"], "its cf_search differs)")):
        r = rrcf("batch", *TAXI, "--seeds", seeds, "--out", out, "--quiet", "--resume", *flags)
        check(r.returncode == 2 and phrase in r.stderr, r.stderr)


if __name__ == "__main__":
    main(TMP)
