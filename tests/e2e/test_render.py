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
    r = rrcf("render", path)  # no --spec: the report's own factors, default layout
    check(r.returncode == 0 and classes(r.stdout).get("region") == rep["region"]["size"], r.stderr)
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
