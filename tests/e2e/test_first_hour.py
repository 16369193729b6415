#!/usr/bin/env python3
"""The first hour of a new user, end to end: a new spec (a 4x4 grid, a
categorical weather, a cyclic heading, forbidden cells) and a CSV policy;
explain, batch --seeds all, render SVG, HTML and PNG. The pictures are checked
by measuring their text with DejaVu Sans itself (tools/font_widths.py reads the
font files): no two text boxes overlap, nothing leaves the canvas, every mark
drawn is in the legend. Then the rough edges a newcomer meets: bounded lists,
progress on a terminal only, -v, output extensions, state syntax, check.
Usage: test_first_hour.py RRCF_BINARY SOURCE_DIR [--only=NAME]"""
import json
import os
import pty
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from harness import check, conditional, fetch_table, main, require_program, test, write_u8_npy  # noqa: E402
from picture_check import ET, picture_problems, png_pixels  # noqa: E402

RRCF, SRC = os.path.abspath(sys.argv[1]), sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-first-hour-")
NS = "{http://www.w3.org/2000/svg}"

SPEC = os.path.join(TMP, "rover.yaml")
POLICY = os.path.join(TMP, "rover.csv")
WEATHER, HEADINGS = ["sun", "rain", "fog"], ["N", "E", "S", "W"]
FORBIDDEN = [(1, 1), (2, 2)]
with open(SPEC, "w") as f:
    f.write("""name: rover-4x4
description: a rover on a 4x4 field with weather and a heading
factors:
  - {name: x, kind: numeric, range: [0, 3]}
  - {name: y, kind: numeric, range: [0, 3]}
  - {name: weather, kind: categorical, values: [sun, rain, fog]}
  - {name: heading, kind: cyclic, values: [N, E, S, W]}
actions: [forward, left, right, wait]
forbid:
  - {x: 1, y: 1}
  - {x: 2, y: 2}
""")


def rover_action(x, y, weather, heading):
    if weather == "fog" and x + y > 3:
        return "wait"
    if heading in "NE" and x < 3:
        return "forward"
    return "left" if y < 2 else "right"


with open(POLICY, "w") as f:
    f.write("x,y,weather,heading,action\n")
    for x in range(4):
        for y in range(4):
            for w in WEATHER:
                for h in HEADINGS:
                    if (x, y) not in FORBIDDEN:
                        f.write(f"{x},{y},{w},{h},{rover_action(x, y, w, h)}\n")
ROVER = ["--spec", SPEC, "--policy", POLICY]
VALID = 16 * 3 * 4 - len(FORBIDDEN) * 3 * 4


def rrcf(*args, cwd=SRC):
    return subprocess.run([RRCF, *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def on_a_terminal(*args):
    """Runs rrcf with stdout and stderr on a pseudo-terminal: (exit code, what it wrote)."""
    main_fd, sub_fd = pty.openpty()
    p = subprocess.Popen([RRCF, *args], cwd=SRC, stdin=subprocess.DEVNULL, stdout=sub_fd, stderr=sub_fd)
    os.close(sub_fd)
    out = b""
    while True:
        try:
            chunk = os.read(main_fd, 65536)
        except OSError:  # EIO: the other side closed
            break
        if not chunk:
            break
        out += chunk
    os.close(main_fd)
    return p.wait(timeout=300), out.decode("utf-8", "replace")


# --- the path a newcomer takes ------------------------------------------------

@test
def a_new_spec_and_policy_explain_batch_and_render():
    r = rrcf("check", "--spec", SPEC)
    check(r.returncode == 0 and f"valid states: {VALID} of 192" in r.stdout, r.stdout + r.stderr)
    r = rrcf("explain", *ROVER, "--state", "x=0,y=0,weather=sun,heading=N", "--format", "text")
    check(r.returncode == 0 and r.stdout.startswith("forward at (x=0,y=0,weather=sun,heading=N); region "), r.stdout)
    check("1 minimal counterfactual:\n  heading N→W ⇒ left\n" in r.stdout, r.stdout)
    out = os.path.join(TMP, "all")
    r = rrcf("batch", *ROVER, "--seeds", "all", "--out", out, "--quiet", "--jobs", "2")
    check(r.returncode == 0, r.stderr)
    rows = [json.loads(line) for line in open(os.path.join(out, "summary.jsonl"))]
    check(len(rows) == VALID and rows[0]["id"] == "x0-y0-weathersun-headingN", rows[:1])
    check(len(os.listdir(os.path.join(out, "reports"))) == VALID, "one report per valid state")
    for row in rows[::23]:  # each report equals one explain of its state
        rep = json.load(open(os.path.join(out, "reports", row["id"] + ".json")))
        e = rrcf("explain", *ROVER, "--state", row["state"], "--format", "json")
        check(e.returncode == 0, e.stderr)
        mine = json.loads(e.stdout)
        for part in (rep, mine):
            part.pop("stats")
        check(mine == rep, f"{row['id']}: batch --seeds all differs from explain")
    for x, y in FORBIDDEN:
        check(not any(r["state"].startswith(f"{x},{y},") for r in rows), "a forbidden cell was explained")
    report = os.path.join(out, "reports", "x0-y0-weathersun-headingN.json")
    for ext in ("svg", "html", "png"):
        path = os.path.join(TMP, f"rover.{ext}")
        r = rrcf("render", report, "--spec", SPEC, "--policy", POLICY, "-o", path)
        check(r.returncode == 0, r.stderr)
    svg = rrcf("render", report, "--spec", SPEC, "--policy", POLICY).stdout
    check(picture_problems(svg) == [], picture_problems(svg))
    import xml.etree.ElementTree as ET
    caption = " ".join(e.text for e in ET.fromstring(svg).iter("{http://www.w3.org/2000/svg}text")
                       if e.get("class") == "caption")
    check("underneath: the actions of " + POLICY in caption, ("underlay", caption))
    html = open(os.path.join(TMP, "rover.html")).read()
    check(svg in html and "drawn underneath: the actions of" in html, "the HTML holds the SVG and names the underlay")
    root = ET.fromstring(svg)
    w, h, colours = png_pixels(open(os.path.join(TMP, "rover.png"), "rb").read())
    check((w, h) == (int(root.get("width")), int(root.get("height"))), f"PNG {w}x{h}, SVG {root.get('width')}")
    check(len(colours) > 20, f"the PNG has {len(colours)} colours: blank?")


@test
def every_shipped_picture_lays_out_cleanly():
    """Each shipped spec's picture, and one with long names and labels, under every view."""
    long_spec = os.path.join(TMP, "long.yaml")
    with open(long_spec, "w") as f:
        f.write("""name: long-names
factors:
  - {name: position_along_the_corridor, kind: numeric, range: [0, 2]}
  - {name: y, kind: numeric, range: [0, 1]}
  - {name: the_weather_over_the_whole_field, kind: categorical, values: [sunshine_all_day, light_rain_later]}
  - {name: h, kind: cyclic, values: [north_by_northwest, south]}
actions: [go_forward_carefully, stop_and_wait_for_the_operator]
""")
    table = os.path.join(TMP, "long.csv")
    with open(table, "w") as f:
        f.write("position_along_the_corridor,y,the_weather_over_the_whole_field,h,action\n")
        for x in range(3):
            for y in range(2):
                for w in ("sunshine_all_day", "light_rain_later"):
                    for hd in ("north_by_northwest", "south"):
                        f.write(f"{x},{y},{w},{hd},{'go_forward_carefully' if x + y < 2 else 'stop_and_wait_for_the_operator'}\n")
    # MiniGrid Fetch (5 M states, a 170-character title): a table of mostly "forward", no underlay.
    fetch = fetch_table(os.path.join(TMP, "fetch.npy"))
    fetch_seed = ("x=1,y=1,dir=right,o1_type=key,o1_colour=red,o1_x=3,o1_y=1,o2_type=ball,o2_colour=blue,o2_x=2,"
                  "o2_y=3,target_type=ball,target_colour=blue")
    cases = [
        ("configs/minigrid-fetch-5x5-n2.yaml", fetch, fetch_seed, ["--max-distance", "2", "--target", "pickup"]),
        ("configs/taxi-v3.yaml", "policies/taxi-v3/optimal.csv", "0,1,2,1", ["--target", "NORTH"]),
        ("configs/minigrid-empty-6x6.yaml", "policies/minigrid-empty-6x6/shortest-path.csv",
         "x=1,y=1,dir=up,goal_x=4,goal_y=4", ["--target", "left"]),
        ("configs/tag-4x4.yaml", "policies/tag-4x4/greedy.csv", "0,0,3,3", ["--agent", "predator"]),
        (SPEC, POLICY, "x=3,y=0,weather=fog,heading=S", []),
        (long_spec, table, "0,0,0,0", []),
    ]
    for spec, policy, state, extra in cases:
        report = os.path.join(TMP, "case.json")
        r = rrcf("explain", "--spec", spec, "--policy", policy, "--state", state, "-o", report, "--overwrite", *extra)
        check(r.returncode == 0, r.stderr)
        for show in ("both", "region", "counterfactuals"):
            agent = extra[extra.index("--agent"):][:2] if "--agent" in extra else []
            underlay = ["--policy", policy, *agent] if policy != fetch else []
            svg = rrcf("render", report, "--spec", spec, "--show", show, *underlay)
            check(svg.returncode == 0, svg.stderr)
            problems = picture_problems(svg.stdout)
            check(problems == [], f"{spec} {show}: {problems}")


@test
def counterfactuals_outside_the_drawn_slice_are_counted():
    # A held factor (battery): a minimal counterfactual that changes it is not drawn, and the legend says so.
    spec = os.path.join(TMP, "battery.yaml")
    with open(spec, "w") as f:
        f.write("""name: battery
factors:
  - {name: x, kind: numeric, range: [0, 2]}
  - {name: y, kind: numeric, range: [0, 2]}
  - {name: battery, kind: numeric, range: [0, 1]}
actions: [go, charge]
render:
  grid: {x: x, y: y}
""")
    table = os.path.join(TMP, "battery.csv")
    with open(table, "w") as f:
        f.write("x,y,battery,action\n")
        for x in range(3):
            for y in range(3):
                for b in range(2):
                    f.write(f"{x},{y},{b},{'charge' if b == 0 or x + y == 4 else 'go'}\n")
    report = os.path.join(TMP, "battery.json")
    check(rrcf("explain", "--spec", spec, "--policy", table, "--state", "1,1,1", "-o", report).returncode == 0, "explain")
    rep = json.load(open(report))
    check(rep["counterfactuals"]["minimal_count"] == 1, rep["counterfactuals"])  # battery 1→0
    svg = rrcf("render", report, "--spec", spec).stdout
    check("1 of 1 not drawn: outside this slice (they change a held factor)" in svg, "not-drawn line")
    check("held at the seed: battery=1" in svg, "the caption names the held factor")
    check(picture_problems(svg) == [], picture_problems(svg))


@test
def output_extensions_are_checked_before_any_work():
    report = os.path.join(TMP, "ext.json")
    check(rrcf("explain", *ROVER, "--state", "0,0,sun,N", "-o", report).returncode == 0, "explain")
    for args, fragment in (
        (["explain", *ROVER, "--state", "0,0,sun,N", "-o", "r.md"],
         "--output: 'r.md' has the extension .md, not a report's (name it .json, .csv, .txt, or give --format"),
        (["explain", *ROVER, "--state", "0,0,sun,N", "-o", "r.csv", "--format", "json"], "json contradicts"),
        (["explain", *ROVER, "--state", "0,0,sun,N", "--render", "r.pdf"],
         "--render: 'r.pdf' has the extension .pdf, not a picture's (name it .svg, .html or .png)"),
        (["render", report, "-o", "picture.jpeg"], "--output: 'picture.jpeg' has the extension .jpeg"),
        (["render", report, "-o", "picture"], "has no extension, not a picture's"),
    ):
        r = rrcf(*args, cwd=TMP)
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, (args, r.stderr))
    check(sorted(os.listdir(TMP)).count("r.md") == 0 and not os.path.exists(os.path.join(TMP, "picture")),
          "a refused output was written")
    r = rrcf("explain", *ROVER, "--state", "0,0,sun,N", "-o", os.path.join(TMP, "r.out"), "--format", "text")
    check(r.returncode == 0 and open(os.path.join(TMP, "r.out")).read().startswith("forward at"), r.stderr)
    r = rrcf("explain", *ROVER, "--state", "0,0,sun,N", "-o", os.path.join(TMP, "plain"))
    check(r.returncode == 0 and json.load(open(os.path.join(TMP, "plain")))["schema"] == "rrcf.report/1", r.stderr)


def ties_spec():
    """Twelve binary factors; the policy changes where three are set: 220 minimal counterfactuals at rho 3."""
    spec = os.path.join(TMP, "ties.yaml")
    names = [f"b{i}" for i in range(12)]
    with open(spec, "w") as f:
        f.write("name: ties\nfactors:\n" + "".join(f"  - {{name: {n}, kind: numeric, range: [0, 1]}}\n" for n in names)
                + "actions: [low, high]\n")
    table = os.path.join(TMP, "ties.npy")
    write_u8_npy(table, bytes(int(bin(s).count("1") >= 3) for s in range(4096)))
    return ["--spec", spec, "--policy", table, "--state", ",".join("0" * 12)]


@test
def summaries_bound_every_list_and_give_the_totals():
    args = ties_spec()
    full, summary, masked = (os.path.join(TMP, f"ties-{n}.json") for n in ("list", "summary", "mask"))
    for path, mode in ((full, "list"), (summary, "summary"), (masked, "mask")):
        r = rrcf("explain", *args, "--region-output", mode, "--target", "high", "-o", path)
        check(r.returncode == 0, r.stderr)
    f, s = json.load(open(full)), json.load(open(summary))
    check(len(f["counterfactuals"]["minimal"]) == 220 and f["counterfactuals"]["minimal_count"] == 220, "list")
    check(len(s["counterfactuals"]["minimal"]) == 100 and s["counterfactuals"]["minimal_count"] == 220, "summary")
    check(s["counterfactuals"]["minimal"] == f["counterfactuals"]["minimal"][:100], "the first 100, in order")
    check(s["targets"][0]["count"] == 220 and len(s["targets"][0]["states"]) == 100, s["targets"][0]["count"])
    check("minimal counterfactuals: the first 100 of 220 listed (--region-output list lists them all)" in s["notes"],
          s["notes"])
    check(s["region"]["states"] is None and s["counterfactuals"]["boundary"] is None, "summary lists no region")
    for path in (full, summary, masked):
        r = rrcf("verify", path, *args[:4])
        check(r.returncode == 0, r.stdout + r.stderr)
    check("are counted, the 100 listed among them" in rrcf("verify", summary, *args[:4]).stdout, "partial ties")
    r = rrcf("diff", full, summary)
    check(r.returncode == 0, r.stdout)
    minimal = open(masked.replace(".json", ".minimal.npy"), "rb").read()
    check(minimal[:6] == b"\x93NUMPY" and (len(minimal) - 128) // 8 == 220, f"{len(minimal)} bytes of minimal.npy")
    indices = struct.unpack("<220Q", minimal[128:])
    check(list(indices) == sorted(m["index"] for m in f["counterfactuals"]["minimal"]), "the mask's indices")
    csv_rows = rrcf("explain", *args, "--region-output", "summary", "--format", "csv").stdout.splitlines()
    check(sum(r.startswith("minimal,") for r in csv_rows) == 100, "CSV rows bounded as the JSON")
    # A text report on a terminal: a screenful per list unless asked.
    code, text = on_a_terminal("explain", *args, "--quiet")
    check(code == 0 and text.count(" ⇒ high") == 20 and "… 200 more (--region-output list prints them all)" in text, text[:2000])
    code, text = on_a_terminal("explain", *args, "--quiet", "--region-output", "list")
    check(code == 0 and text.count(" ⇒ high") == 220, "list prints all")
    piped = rrcf("explain", *args, "--format", "text").stdout
    check(piped.count(" ⇒ high") == 220, "piped text follows --region-output")


@test
def progress_on_a_terminal_only_and_phases_with_v():
    args = ["--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/mlp-50.onnx", "--state", "0,1,2,1",
            "-o", os.path.join(TMP, "p.json"), "--overwrite"]
    code, text = on_a_terminal("explain", *args)
    check(code == 0 and "materializing the policy: 100% (500 of 500 states)" in text and "\x1b[K" in text, repr(text))
    code, text = on_a_terminal("explain", *args, "--quiet")
    check(code == 0 and text == "", repr(text))
    r = rrcf("explain", *args)
    check(r.returncode == 0 and r.stderr == "", "no progress on a pipe")
    r = rrcf("explain", *args, "-v")
    for phase in ("rrcf: spec configs/taxi-v3.yaml: 4 factors, 500 states, 6 actions",
                  "rrcf: policy policies/taxi-v3/mlp-50.onnx (onnx) loaded in", "rrcf: search: 417 opened",
                  "rrcf: json report of"):
        check(phase in r.stderr, r.stderr)
    check(rrcf("-v", "explain", *args).stderr.count("rrcf: ") == 4, "-v before the command too")
    code, text = on_a_terminal("explain", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv",
                               "--state", "0,1,2,1", "-o", os.path.join(TMP, "p2.json"), "--overwrite")
    check(code == 0 and "searching: 1 of at most 500 states" in text, repr(text))  # the space bounds the search
    # The atlas in the units of its work, then the writing; a short batch off a terminal logs no progress.
    code, text = on_a_terminal("atlas", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv",
                               "--out", os.path.join(TMP, "progress-atlas"))
    check(code == 0 and "asking the policy: 100% (500 of 500 states)" in text, repr(text))
    check("distance transform: " in text and " passes)" in text and "of 2 states" not in text, repr(text))
    check("labelling the regions: 0% (0 of 500 states)" in text and "writing " in text, repr(text))
    seeds = os.path.join(TMP, "progress-seeds.txt")
    with open(seeds, "w") as f:
        f.write("".join(f"{i % 5},{i // 5 % 5},{i % 5},{i % 4}\n" for i in range(53)))
    r = rrcf("batch", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv", "--seeds", seeds,
             "--out", os.path.join(TMP, "progress-batch"))
    check(r.returncode == 0 and "seeds/s" not in r.stderr and r.stderr.count("\n") <= 2, r.stderr)


@test
def small_rough_edges():
    taxi = ["--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv"]
    r = rrcf("explain", *taxi, "--state", "0,1,2,1", "--target", "SOUTH", "--format", "text")
    check("why not SOUTH? it is the action taken here\n" in r.stdout and "\n\n" not in r.stdout, r.stdout)
    check("1 minimal counterfactual:" in r.stdout, r.stdout)
    for state, hint in (("0 1 2 1", "separate the values with commas; e.g. 0,0,R,R or x=0,y=0,P=R,D=R"),
                        ("row:0", "write name=value, not name:value"),
                        ("0,1,2", "give values for x,y,P,D; e.g. 0,0,R,R")):
        r = rrcf("explain", *taxi, "--state", state)
        check(r.returncode == 2 and hint in r.stderr, r.stderr)
    # check: columns aligned whatever the names; a table's histogram at any size
    long_spec = os.path.join(TMP, "wide.yaml")
    with open(long_spec, "w") as f:
        f.write("name: wide\nfactors:\n  - {name: a_rather_long_factor_name, kind: numeric, range: [0, 3]}\n"
                "  - {name: c, kind: categorical, values: [p, q]}\nactions: [a, b]\n")
    table = os.path.join(TMP, "wide.csv")
    with open(table, "w") as f:
        f.write("a_rather_long_factor_name,c,action\n" + "".join(f"{x},{c},a\n" for x in range(4) for c in "pq"))
    r = rrcf("check", "--spec", long_spec, "--policy", table, "--materialize-threshold", "2")
    lines = r.stdout.splitlines()
    rows = [l for l in lines if l.startswith("  a_rather") or l.startswith("  c ") or l.startswith("  factor")]
    check(len(rows) == 3 and len({l.index("numeric") if "numeric" in l else l.index("categorical") if "categorical" in l
                                  else l.index("kind") for l in rows}) == 1, rows)
    check("actions over all 8 states:" in r.stdout and "  a 8" in r.stdout, r.stdout)
    r = rrcf("batch", "--help")
    check("mask" not in r.stdout, "batch offers --region-output mask")


@test
def ids_outputs_and_diffs_a_reviewer_broke():
    # Labels that clean up alike still give every state its own id.
    spec = os.path.join(TMP, "labels.yaml")
    with open(spec, "w") as f:
        f.write('name: labels\nfactors:\n  - {name: x, kind: numeric, range: [0, 1]}\n'
                '  - {name: c, kind: categorical, values: ["é", "ü", "a b", "a/b", "a_b", "a_20b"]}\n'
                'actions: [p, q]\n')
    table = os.path.join(TMP, "labels.csv")
    with open(table, "w") as f:
        f.write("x,c,action\n" + "".join(f'{x},"{c}",{"p" if x == 0 else "q"}\n'
                                         for x in range(2) for c in ["é", "ü", "a b", "a/b", "a_b", "a_20b"]))
    out = os.path.join(TMP, "labels-out")
    r = rrcf("batch", "--spec", spec, "--policy", table, "--seeds", "all", "--out", out, "--quiet")
    check(r.returncode == 0, r.stderr)
    ids = sorted(n[:-5] for n in os.listdir(os.path.join(out, "reports")))
    check(len(ids) == 12 and "x0-c_c3_a9" in ids and "x0-ca_20b" in ids and "x0-ca_20b-2" in ids, ids)
    # Two outputs in one file: refused before the search, nothing written.
    taxi = ["--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv", "--state", "0,1,2,1"]
    same = os.path.join(TMP, "same.json")
    for extra, fragment in ((["-o", same, "--checkpoint", same, "--max-expanded", "5"], "--checkpoint: '"),
                            (["-o", same, "--render", same.replace(".json", "/../same.json")], "--render: '"),
                            (["-o", ""], "--output: an empty file name"),
                            (["--render", ""], "--render: an empty file name")):
        r = rrcf("explain", *taxi, *extra)
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, (extra, r.stderr))
        check(not os.path.exists(same), "a refused output was written")
    r = rrcf("explain", *taxi[:-2], "--state", "0,1,2,1,")
    check(r.returncode == 2 and "a comma too many?" in r.stderr, r.stderr)
    # Summaries say what they leave out, and diff says when it compared only part.
    args = ties_spec()
    a, b = os.path.join(TMP, "sum-a.json"), os.path.join(TMP, "sum-b.json")
    for path in (a, b):
        check(rrcf("explain", *args, "--region-output", "summary", "-o", path).returncode == 0, "summary")
    notes = json.load(open(a))["notes"]
    check(any(n.startswith("region of 79 states not listed (--region-output summary") for n in notes), notes)
    r = rrcf("diff", a, b)
    check(r.returncode == 0 and "(in 1 a list was compared only by its size, or by the states both reports list"
          in r.stdout, r.stdout)
    rep = json.load(open(b))
    rep["counterfactuals"]["minimal"][0]["action_label"] = "low"
    json.dump(rep, open(b, "w"))
    r = rrcf("diff", a, b)
    check(r.returncode == 1 and "minimal counterfactuals differ" in r.stdout, r.stdout)
    r = rrcf("batch", *ROVER, "--seeds", "all", "--out", os.path.join(TMP, "no-render"), "--render",
             "--region-output", "summary")
    check(r.returncode == 2 and "a picture needs the region" in r.stderr, r.stderr)
    check(not os.path.exists(os.path.join(TMP, "no-render")), "a refused batch made its directory")


@conditional
def chromium_screenshot_of_the_first_hour_page():
    browser = require_program("chromium", "scripts/install-deps.sh --with-browser")
    html = os.path.join(TMP, "shot.html")
    r = rrcf("explain", *ROVER, "--state", "x=0,y=0,weather=sun,heading=N", "--render", html)
    check(r.returncode == 0, r.stderr)
    png = os.path.join(TMP, "shot.png")
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={TMP}/chrome",
                    "--window-size=1000,900", f"--screenshot={png}", "file://" + html],
                   capture_output=True, timeout=120)
    w, h, colours = png_pixels(open(png, "rb").read())
    check((w, h) == (1000, 900) and len(colours) > 20, f"screenshot {w}x{h} with {len(colours)} colours: blank?")


if __name__ == "__main__":
    main(TMP)
