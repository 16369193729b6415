#!/usr/bin/env python3
"""End-to-end tests of rrcf render, explain --render and batch --render.
Usage: test_render.py RRCF_BINARY SOURCE_DIR [--only=NAME]   (make update-golden rewrites the golden SVG)"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import golden  # noqa: E402
from harness import check, conditional, main, require_program, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
SPEC = "configs/taxi-v3.yaml"
OPTIMAL = "policies/taxi-v3/optimal.csv"
NS = "{http://www.w3.org/2000/svg}"
TMP = tempfile.mkdtemp(prefix="rrcf-render-")


def rrcf(*args):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=120)


def report(state, policy=OPTIMAL, *extra):
    path = os.path.join(TMP, f"r-{state.replace(',', '_')}-{os.path.basename(policy)}.json")
    r = rrcf("explain", "--spec", SPEC, "--policy", policy, "--state", state, "--output", path, "--overwrite", *extra)
    check(r.returncode == 0, r.stderr)
    return path, json.load(open(path))


def classes(svg_text):
    root = ET.fromstring(svg_text)  # parses as XML or raises
    counts = {}
    for e in root.iter():
        for c in e.get("class", "").split():
            counts[c] = counts.get(c, 0) + 1
    return counts


@test
def svg_counts_match_the_report():
    path, rep = report("0,1,2,1")
    for show, marker in (("both", "cf-min"), ("counterfactuals", "cf-min"), ("region", None)):
        r = rrcf("render", path, "--spec", SPEC, "--show", show)
        check(r.returncode == 0, r.stderr)
        c = classes(r.stdout)
        check(c.get("panel") == 20, f"{show}: {c.get('panel')} panels, expected 5 x 4")
        region = rep["region"]["size"] if show != "counterfactuals" else 0
        check(c.get("region", 0) == region, f"{show}: {c.get('region')} region cells, expected {region}")
        minimal = len(rep["counterfactuals"]["minimal"]) if marker else 0
        check(c.get("cf-min", 0) == minimal, f"{show}: {c.get('cf-min')} markers, expected {minimal}")
        check(c.get("seed") == 1, "one seed marker")
        boundary = len(rep["counterfactuals"]["boundary"]) if show != "counterfactuals" else 0
        check(c.get("cf-boundary", 0) == boundary, f"{show}: boundary outlines")
    check(classes(rrcf("render", path, "--spec", SPEC, "--policy", OPTIMAL).stdout).get("policy") == 500, "underlay")


@test
def counts_of_one_are_singular():
    path, rep = report("0,0,InTaxi,R")
    check(rep["region"]["size"] == 1, rep["region"]["size"])
    svg = rrcf("render", path, "--spec", SPEC).stdout
    check("region 1 state," in svg and "region 1 states" not in svg, "the title's count")
    html = os.path.join(TMP, "one.html")
    check(rrcf("render", path, "--spec", SPEC, "-o", html, "--overwrite").returncode == 0, "html")
    text = open(html).read()
    check("robustness region 1 state;" in text and "1 states" not in text, "the HTML's counts")


@test
def png_scale_sizes_the_picture():
    import re
    import struct
    path, _ = report("0,1,2,1")
    svg = rrcf("render", path, "--spec", SPEC).stdout
    width, height = (int(v) for v in re.search(r'<svg[^>]* width="(\d+)" height="(\d+)"', svg).groups())
    for scale in ("1", "2", "0.5"):
        png = os.path.join(TMP, f"scaled-{scale}.png")
        r = rrcf("render", path, "--spec", SPEC, "-o", png, "--overwrite", "--scale", scale)
        check(r.returncode == 0, r.stderr)
        data = open(png, "rb").read()
        w, h = struct.unpack(">II", data[16:24])  # the IHDR chunk
        check((w, h) == (round(width * float(scale)), round(height * float(scale))),
              f"--scale {scale}: {w}x{h}, the SVG is {width}x{height}")
    r = rrcf("render", path, "--spec", SPEC, "-o", os.path.join(TMP, "s.svg"), "--scale", "2")
    check(r.returncode == 2 and "--scale: sizes a PNG only" in r.stderr, r.stderr)
    r = rrcf("render", path, "--spec", SPEC, "-o", os.path.join(TMP, "big.png"), "--scale", "20")
    check(r.returncode == 2 and not os.path.exists(os.path.join(TMP, "big.png")), r.stderr)


def ticks(svg_text):
    root = ET.fromstring(svg_text)
    return [(e.text, e.get("text-anchor")) for e in root.iter(NS + "text") if e.get("class") == "tick"]


@test
def axes_carry_the_grid_factors_values():
    path, _ = report("0,1,2,1")
    t = ticks(rrcf("render", path, "--spec", SPEC).stdout)
    # 20 panels, each 5 column values (y) above and 5 row values (x) to its left.
    check(t.count(("0", "middle")) == 20 and t.count(("4", "end")) == 20 and len(t) == 200, t[:12])
    # A 1-row grid has no row ticks; long column values are thinned so none overlap.
    spec = os.path.join(TMP, "long.yaml")
    open(spec, "w").write("name: long\nfactors:\n  - {name: colour, kind: categorical, values: "
                          "[crimson-red, ocean-blue, forest-green, lemon-yellow]}\nactions: [a, b]\n")
    pol = os.path.join(TMP, "long.csv")
    open(pol, "w").write("colour,action\ncrimson-red,a\nocean-blue,a\nforest-green,b\nlemon-yellow,b\n")
    out = os.path.join(TMP, "long.json")
    r = rrcf("explain", "--spec", spec, "--policy", pol, "--state", "crimson-red", "-o", out, "--overwrite")
    check(r.returncode == 0, r.stderr)
    svg = rrcf("render", out, "--spec", spec).stdout
    t = ticks(svg)
    check(all(anchor == "middle" for _, anchor in t) and 1 <= len(t) < 4, t)
    import picture_check
    check(not picture_check.picture_problems(svg), picture_check.picture_problems(svg))


def delta_e(a, b):
    """CIE76 colour difference of two sRGB colours (0-255 each), through CIE Lab (D65)."""
    def lab(c):
        lin = [((u / 255 + 0.055) / 1.055) ** 2.4 if u / 255 > 0.04045 else u / 255 / 12.92 for u in c]
        x = (0.4124 * lin[0] + 0.3576 * lin[1] + 0.1805 * lin[2]) / 0.95047
        y = 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]
        z = (0.0193 * lin[0] + 0.1192 * lin[1] + 0.9505 * lin[2]) / 1.08883
        f = [t ** (1 / 3) if t > 0.008856 else 7.787 * t + 16 / 116 for t in (x, y, z)]
        return 116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])
    return sum((p - q) ** 2 for p, q in zip(lab(a), lab(b))) ** 0.5


@test
def the_first_four_action_colours_stay_apart_also_underneath():
    """A grid world's four moves get the first four colours: pairwise at least 15 (CIE76) apart at the underlay's
    25% on white (the old UP yellow and LEFT orange were 7.5), and none is the pale yellow, faint on white."""
    path, _ = report("0,1,2,1")
    root = ET.fromstring(rrcf("render", path, "--spec", SPEC).stdout)
    fills = [e.get("fill") for e in root.iter(NS + "rect") if e.get("class") == "swatch"][:4]
    rgb = [tuple(int(f[i:i + 2], 16) for i in (1, 3, 5)) for f in fills]
    under = [tuple(255 * 0.75 + v * 0.25 for v in c) for c in rgb]
    worst = min(delta_e(a, b) for i, a in enumerate(under) for b in under[i + 1:])
    check(worst >= 15, (fills, round(worst, 1)))
    check(min(delta_e(c, (255, 255, 255)) for c in rgb) > 50, (fills, "one is faint on white"))


@test
def arrows_show_each_known_action():
    path, rep = report("0,1,2,1")
    svg = rrcf("render", path, "--spec", SPEC, "--arrows").stdout
    c = classes(svg)
    # Every region state has SOUTH's arrow; the boundary and minimal states their own (PICKUP and DROPOFF none).
    names = rep["spec"]["actions"]
    compass = sum(names[b["action"]] in ("SOUTH", "NORTH", "EAST", "WEST") for b in rep["counterfactuals"]["boundary"])
    check(compass > 0 and c.get("arrow") == rep["region"]["size"] + compass, (c.get("arrow"), compass))
    # Which way each points: SOUTH down (the shape, pointing right, turned 90 degrees), WEST left (180).
    turned = {}
    for e in ET.fromstring(svg).iter(NS + "path"):
        if e.get("class") == "arrow":
            angle = (e.get("transform") or "rotate(0 ").split()[0][len("rotate("):]
            turned[angle] = turned.get(angle, 0) + 1
    boundary = [names[b["action"]] for b in rep["counterfactuals"]["boundary"]]
    check(turned.get("90") == rep["region"]["size"] + boundary.count("SOUTH") and
          turned.get("180", 0) == boundary.count("WEST") and turned.get("270", 0) == boundary.count("NORTH") and
          turned.get("0", 0) == boundary.count("EAST"), turned)
    legend = " ".join(e.text for e in ET.fromstring(svg).iter(NS + "text") if e.text)
    check("(SOUTH ↓, NORTH ↑, EAST →, WEST ←)" in legend, "the legend names each arrow")
    check("arrow" not in classes(rrcf("render", path, "--spec", SPEC).stdout), "no arrows without --arrows")
    under = classes(rrcf("render", path, "--spec", SPEC, "--arrows", "--policy", OPTIMAL).stdout)
    table = [line.split(",")[-1] for line in open(os.path.join(SRC, OPTIMAL)).read().split()[1:]]
    check(under.get("arrow") == sum(a in ("SOUTH", "NORTH", "EAST", "WEST") for a in table), "the underlay's arrows")
    # A spec whose actions name no compass direction: refused before any work, unless its render block says.
    spec = os.path.join(TMP, "turns.yaml")
    base = open(os.path.join(SRC, "configs/minigrid-empty-6x6.yaml")).read()
    open(spec, "w").write(base)
    with_arrows = os.path.join(TMP, "turns-arrows.yaml")
    open(with_arrows, "w").write(base.replace("  facets: {cols: dir}\n",
                                              "  facets: {cols: dir}\n  arrows: {forward: up, left: none}\n"))
    r = rrcf("explain", "--spec", spec, "--policy", "policies/minigrid-empty-6x6/shortest-path.csv", "--state",
             "1,1,right,4,4", "--render", os.path.join(TMP, "t.svg"), "--arrows")
    check(r.returncode == 2 and "--arrows: cannot tell which way the spec's actions point" in r.stderr
          and not os.path.exists(os.path.join(TMP, "t.svg")), r.stderr)
    r = rrcf("explain", "--spec", with_arrows, "--policy", "policies/minigrid-empty-6x6/shortest-path.csv",
             "--state", "1,1,right,4,4", "--render", os.path.join(TMP, "t.svg"), "--arrows")
    check(r.returncode == 0 and "(forward ↑)" in open(os.path.join(TMP, "t.svg")).read(), r.stderr)
    bad = os.path.join(TMP, "bad-arrows.yaml")
    open(bad, "w").write(base.replace("  facets: {cols: dir}\n", "  facets: {cols: dir}\n  arrows: {forwrd: up}\n"))
    r = rrcf("check", "--spec", bad)
    check(r.returncode == 2 and "'forwrd' is not an action of the spec (did you mean 'forward'?" in r.stderr, r.stderr)
    open(bad, "w").write(base.replace("  facets: {cols: dir}\n", "  facets: {cols: dir}\n  arrows: {forward: ahead}\n"))
    r = rrcf("check", "--spec", bad)
    check(r.returncode == 2 and "unknown direction 'ahead'" in r.stderr, r.stderr)
    r = rrcf("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1", "--arrows")
    check(r.returncode == 2 and "--arrows: draws on a picture" in r.stderr, r.stderr)
    r = rrcf("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1", "--render",
             os.path.join(TMP, "a.svg"), "--arrows", "--overwrite")
    check(r.returncode == 0 and classes(open(os.path.join(TMP, "a.svg")).read()).get("arrow") == c.get("arrow"),
          r.stderr)


@test
def golden_svg_is_byte_stable():
    path, _ = report("0,1,2,1")
    svg = rrcf("render", path, "--spec", SPEC).stdout
    check(svg == rrcf("render", path, "--spec", SPEC).stdout, "two renders differ")
    ((name, expected),) = golden.produce(RRCF, SRC, only=golden.PICTURES)
    check(expected == svg, "explain -o then render differ")
    check(open(os.path.join(SRC, golden.DIR, name)).read() == svg,
          "the SVG differs from tests/golden/taxi-optimal-0_1_2_1.svg (make update-golden rewrites it)")


@test
def html_self_contained_and_explain_render():
    html = os.path.join(TMP, "rr.html")
    r = rrcf("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1", "--render", html, "--format", "text")
    check(r.returncode == 0 and "SOUTH at" in r.stdout, r.stderr)
    text = open(html).read()
    check(text.startswith("<!DOCTYPE html>") and "<svg" in text and "<table>" in text, "html structure")
    for external in ("http://", "https://", "<script", "<link", "@import", "url("):
        check(external not in text.replace('xmlns="http://www.w3.org/2000/svg"', ""), f"external reference {external!r}")
    check("P Y→R" in text, "the minimal counterfactual's change is in the table")
    svg = os.path.join(TMP, "rr.svg")
    check(rrcf("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1", "--render", svg).returncode == 0, "svg")
    ET.parse(svg)


@test
def render_from_the_report_alone_and_errors():
    path, rep = report("0,0,0,2")
    r = rrcf("render", path)  # no --spec: the report keeps the spec's render block
    check(r.returncode == 0 and classes(r.stdout).get("region") == rep["region"]["size"], r.stderr)
    check(r.stdout == rrcf("render", path, "--spec", SPEC).stdout, "the report alone draws what the spec draws")
    check(rep["spec"]["render"]["grid"] == {"x": "y", "y": "x", "origin": "top-left"}, rep["spec"]["render"])
    bare = dict(rep)
    bare["spec"] = {k: v for k, v in rep["spec"].items() if k != "render"}
    bare_path = os.path.join(TMP, "bare.json")
    json.dump(bare, open(bare_path, "w"))
    r = rrcf("render", bare_path)  # a report without one: the default layout, columns x
    check(r.returncode == 0 and "columns x (first on the left)" in r.stdout, r.stderr)
    summary, _ = report("0,0,0,2", OPTIMAL, "--region-output", "summary")
    r = rrcf("render", summary, "--spec", SPEC)
    check(r.returncode == 2 and "does not list its region" in r.stderr, r.stderr)
    open(os.path.join(TMP, "x.json"), "w").write("{}")
    r = rrcf("render", os.path.join(TMP, "x.json"))
    check(r.returncode == 2 and "not an rrcf report" in r.stderr, r.stderr)
    r = rrcf("render", path, "--spec", SPEC, "--show", "everything")
    check(r.returncode == 2 and "--show: unknown view" in r.stderr, r.stderr)


@test
def bad_render_blocks_name_the_key():
    base = open(os.path.join(SRC, SPEC)).read().split("render:")[0]
    cases = [
        ("render:\n  grid: {x: y, y: q}\n", ":44: unknown factor 'q' in render grid y"),
        ("render:\n  grid: {x: y, y: x}\n  facets: {rows: y}\n", ":45: factor 'y' is used twice in render"),
        ("render:\n  grid: {x: y, y: x, origin: middle}\n", "unknown origin 'middle'"),
        ("render:\n  grid: {x: y, y: x}\n  colours: red\n", "unknown key 'colours' in render"),
        ("render:\n  grid: {x: y, y: x}\n  overlay: {walls: [[9, 0, 9, 1]]}\n", "wall x outside 0..5"),
    ]
    lines = base.count("\n")
    for block, fragment in cases:
        spec = os.path.join(TMP, "bad.yaml")
        open(spec, "w").write(base + block)
        r = rrcf("explain", "--spec", spec, "--policy", OPTIMAL, "--state", "0,0,0,0")
        expected = fragment.replace(":44:", f":{lines + 2}:").replace(":45:", f":{lines + 3}:")
        check(r.returncode == 2 and expected in r.stderr and len(r.stderr.splitlines()) == 1, (block, r.stderr))


@test
def batch_render_writes_one_picture_per_seed():
    seeds = os.path.join(TMP, "seeds.txt")
    open(seeds, "w").write("0,0,0,2\n0,1,2,1\n1,1,1,2\n")
    out = os.path.join(TMP, "batch")
    r = rrcf("batch", "--spec", SPEC, "--policy", OPTIMAL, "--seeds", seeds, "--out", out, "--render", "--quiet")
    check(r.returncode == 0, r.stderr)
    pictures = sorted(f for f in os.listdir(os.path.join(out, "reports")) if f.endswith(".svg"))
    check(pictures == ["x0-y0-PR-DY.svg", "x0-y1-PY-DG.svg", "x1-y1-PG-DY.svg"], pictures)
    for p in pictures:
        ET.parse(os.path.join(out, "reports", p))


@conditional
def chromium_screenshot_is_not_blank():
    browser = require_program("chromium", "scripts/install-deps.sh --with-browser")
    html = os.path.join(TMP, "shot.html")
    rrcf("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1", "--render", html)
    png = os.path.join(TMP, "shot.png")
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={TMP}/chrome",
                    "--window-size=1200,900", f"--screenshot={png}", "file://" + html],
                   capture_output=True, timeout=120)
    data = open(png, "rb").read()
    check(data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG")
    # A blank page compresses to a few kilobytes; the panels do not.
    check(len(data) > 20000, f"screenshot of {len(data)} bytes looks blank")


if __name__ == "__main__":
    main(TMP)
