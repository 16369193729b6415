#!/usr/bin/env python3
"""make coverage: line and branch coverage per layer from a --coverage build's
.gcda files, through gcovr's JSON summary, and the functions of src/ and apps/
that no test reaches.
Usage: coverage.py SOURCE_DIR BUILD_DIR"""
import json
import os
import subprocess
import sys

LAYERS = ["core", "util", "spec", "policy", "report", "render", "batch", "verify"]


def layer_of(path):
    parts = path.split("/")
    if parts[0] == "apps":
        return "apps"
    if parts[0] == "src" and len(parts) > 1 and parts[1] in LAYERS:
        return parts[1]
    if parts[0] == "include":
        return "headers"
    return None


def main():
    src, build = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    summary = subprocess.run(["gcovr", "--gcov-ignore-parse-errors", "--root", src, "--object-directory", build, "--json-summary", "-",
                              "--filter", f"{src}/src/", "--filter", f"{src}/apps/", "--filter", f"{src}/include/"],
                             capture_output=True, text=True, check=True).stdout
    files = json.loads(summary)["files"]
    totals = {}
    for f in files:
        layer = layer_of(f["filename"])
        if not layer:
            continue
        t = totals.setdefault(layer, [0, 0, 0, 0])
        t[0] += f["line_covered"]
        t[1] += f["line_total"]
        t[2] += f["branch_covered"]
        t[3] += f["branch_total"]
    print(f"{'layer':8} {'lines':>16} {'branches':>18}")
    for layer in LAYERS + ["apps", "headers"]:
        if layer in totals:
            lc, lt, bc, bt = totals[layer]
            print(f"{layer:8} {lc:6}/{lt:<6} {100 * lc / max(lt, 1):5.1f}%  {bc:6}/{bt:<6} {100 * bc / max(bt, 1):5.1f}%")
    detail = json.loads(subprocess.run(["gcovr", "--gcov-ignore-parse-errors", "--root", src, "--object-directory", build, "--json", "-",
                                        "--filter", f"{src}/src/", "--filter", f"{src}/apps/"],
                                       capture_output=True, text=True, check=True).stdout)
    unreached = []
    for f in detail["files"]:
        for fn in f.get("functions", []):
            if fn.get("execution_count", 0) == 0:
                name = fn.get("name", "?")  # template instances demangle to pages: their head is enough
                unreached.append(f"{f['file']}:{fn.get('lineno', '?')} {name if len(name) < 120 else name[:117] + '...'}")
    print(f"\nfunctions no test reaches ({len(unreached)}):")
    for line in sorted(unreached):
        print("  " + line)


if __name__ == "__main__":
    main()
