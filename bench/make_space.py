#!/usr/bin/env python3
"""Writes a synthetic tabular case for the scale benchmark: a spec with K
numeric factors of size 10 (10^K states) and a structured uint8 .npy policy.

Policy: action 0 where the coordinates sum to at most 5*K ("the region" of the
all-zeros seed, ~70% of the space, connected since it is monotone), action 2 on
a sprinkling of holes inside it (c0 == c1 == 5 with odd c2), action 1 elsewhere.
Usage: /usr/bin/python3 bench/make_space.py K OUTDIR   (Debian python3-numpy)
"""
import os
import sys

import numpy as np


def main():
    k, out = int(sys.argv[1]), sys.argv[2]
    os.makedirs(out, exist_ok=True)
    name = f"grid{k}"
    with open(os.path.join(out, f"{name}.yaml"), "w") as f:
        f.write(f"name: {name}\nfactors:\n")
        for j in range(k):
            f.write(f"  - {{name: c{j}, kind: numeric, range: [0, 9]}}\n")
        f.write("actions: [A, B, C]\n")
    n = 10 ** k
    path = os.path.join(out, f"{name}.npy")
    table = np.lib.format.open_memmap(path, mode="w+", dtype=np.uint8, shape=(n,))
    chunk = 10 ** min(k, 7)  # the last 7 factors vary inside a chunk
    inner = np.indices((10,) * min(k, 7)).reshape(min(k, 7), -1)
    inner_sum = inner.sum(axis=0)
    for start in range(0, n, chunk):
        high = [(start // 10 ** (k - 1 - j)) % 10 for j in range(k - min(k, 7))]
        total = inner_sum + sum(high)
        coords = high + list(inner)
        c0 = coords[0] if isinstance(coords[0], np.ndarray) else np.full(chunk, coords[0])
        c1 = coords[1] if isinstance(coords[1], np.ndarray) else np.full(chunk, coords[1])
        c2 = coords[2] if isinstance(coords[2], np.ndarray) else np.full(chunk, coords[2])
        a = np.where(total <= 5 * k, 0, 1).astype(np.uint8)
        a[(c0 == 5) & (c1 == 5) & (c2 % 2 == 1) & (a == 0)] = 2
        table[start:start + chunk] = a
    table.flush()
    print(os.path.join(out, f"{name}.yaml"), path)


if __name__ == "__main__":
    main()
