#!/usr/bin/env python3
"""make bench: what `--region-output mask` costs on top of the search, at 10^8
states (bench/make_space.py's table: a region of 70 million states): `explain
--region-output summary` beside `explain --region-output mask` (the 100 MB
region mask and the minimal counterfactuals' indices written and fsynced
beside the report), interleaved round by round, the page cache warm; medians of
ROUNDS rounds, and the mask phase as `-v` reports it. Target: mask within 1.2x
of summary. Writes bench/mask.md and bench/mask.json.
Usage: /usr/bin/python3 bench/mask.py BUILD_DIR"""
import datetime
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

from run import machine  # bench/run.py: the processor's name

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
RRCF = os.path.join(BUILD, "rrcf")
ROUNDS = 7
TMP = tempfile.mkdtemp(prefix="rrcf-bench-mask-", dir=os.path.join(BUILD))
TARGET = 1.2


def run(output, *extra):
    cmd = [RRCF, "explain", "--spec", os.path.join(TMP, "grid8.yaml"), "--policy", os.path.join(TMP, "grid8.npy"),
           "--state", "0,0,0,0,0,0,0,0", "--region-output", output, "-o", os.path.join(TMP, f"{output}.json"),
           "--overwrite", *extra]
    start = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if r.returncode != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}\n{r.stderr[-2000:]}")
    return elapsed, r.stderr


def mask_bytes():
    """The bytes of the .npy files the mask run wrote (the mask and the minimal indices)."""
    return sum(os.path.getsize(os.path.join(TMP, n)) for n in os.listdir(TMP) if n.startswith("mask") and
               n.endswith(".npy"))


def disk_floor(nbytes):
    """As many bytes written in 1 MiB writes and fsynced by Python: what any writer of these files pays."""
    path, block = os.path.join(TMP, "floor.bin"), bytes(1 << 20)
    start = time.perf_counter()
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    for _ in range(nbytes >> 20):
        os.write(fd, block)
    os.write(fd, bytes(nbytes & ((1 << 20) - 1)))
    os.fsync(fd)
    os.close(fd)
    elapsed = time.perf_counter() - start
    os.unlink(path)
    return elapsed


def measure():
    times = {"summary": [], "mask": [], "floor": []}
    phases = {"search": [], "mask": []}
    for r in range(ROUNDS):
        for output in (("summary", "mask") if r % 2 == 0 else ("mask", "summary")):
            if output == "mask" and r > 0:
                times["floor"].append(disk_floor(mask_bytes()))
            elapsed, log = run(output, "-v")
            times[output].append(elapsed)
            if output == "mask":
                phases["search"].append(float(re.search(r"region \d+, in ([\d.]+) s", log).group(1)))
                phases["mask"].append(float(re.search(r"mask: .* written in ([\d.]+) s", log).group(1)))
    return {k: statistics.median(v) for k, v in times.items()}, {k: statistics.median(v) for k, v in phases.items()}


def write(times, phases):
    ratio = times["mask"] / times["summary"]
    lines = [f"# `--region-output mask` — measured {datetime.date.today()} on {machine()} ({os.cpu_count()} cores)",
             "", f"Written by `bench/mask.py` (`make bench`): wall time of `rrcf explain` on bench/make_space.py's "
             f"10^8-state table (seed 0,…,0; a region of 70,366,732 states), median of {ROUNDS} rounds, the two "
             "outputs interleaved (alternating which goes first), the table in the page cache.", "",
             "| output | wall | of which, from `-v` |", "|---|---|---|",
             f"| `summary` (the report alone) | {times['summary']:.2f} s | |",
             f"| `mask` (the report, a 100 MB mask and the minimal indices, each fsynced) | {times['mask']:.2f} s | "
             f"search {phases['search']:.2f} s, mask written and fsynced {phases['mask']:.2f} s |",
             f"| the floor: as many zero bytes ({mask_bytes() / 1e6:.0f} MB) written in 1 MiB writes and fsynced "
             "(Python, same disk) | "
             f"{times['floor']:.2f} s | |", "",
             f"Mask / summary: **{ratio:.2f}×** (target ≤ {TARGET}×: {'met' if ratio <= TARGET else 'missed'}). "
             "The mask is built a megabyte at a time from the region's bit words (a byte per state, branch-free) "
             "and written in 1 MiB writes; what remains is the kernel taking 100 MB and fsync putting it on the "
             "disk, which rrcf does for every file it writes (docs/reliability.md): the mask phase is "
             f"{phases['mask'] / times['floor']:.2f}× the floor's write and fsync of the same bytes."]
    with open(os.path.join(ROOT, "bench", "mask.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(ROOT, "bench", "mask.json"), "w") as f:
        json.dump({"rounds": ROUNDS, "wall_s": times, "phases_s": phases, "ratio": ratio, "target": TARGET}, f,
                  indent=1)


def main():
    if not os.path.exists(RRCF):
        raise SystemExit(f"{RRCF} is missing: make bench builds it")
    subprocess.run([sys.executable, os.path.join(ROOT, "bench", "make_space.py"), "8", TMP], check=True)
    run("summary")  # the table into the page cache
    times, phases = measure()
    write(times, phases)
    print(open(os.path.join(ROOT, "bench", "mask.md")).read())
    for name in os.listdir(TMP):
        os.unlink(os.path.join(TMP, name))
    os.rmdir(TMP)


if __name__ == "__main__":
    main()
