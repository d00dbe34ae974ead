#!/usr/bin/python3
"""Census of the batch shapes of the kernel benchmarks' 3D lattice set (kernel_bench.cpp).

Rebuilds that set's particle cells from its formula (one particle per node of the n³ periodic
mesh, moved by 0.4·h·Σ_e sin(2π(e+1)·i_e/n + d)/3 along axis d, wrapped into the box) and sorts
its batches of 8 consecutive particles, as BatchLocation::shape() sees them for an uncentred
stencil (M'4, CIC), into: lattice, spread along one or more axes (span = max − min over the lanes
of cell − lane along x, of cell along y and z), and seam (a lane wrapped across the periodic
boundary). Prints each shape's share of the batches.
  /usr/bin/python3 bench/spread_census.py [--n 128]
"""
import argparse
from collections import Counter

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=128, help="cells per axis (kernel_bench: 128)")
    n = ap.parse_args().n
    i = np.arange(n)
    # Particle order of the set: x fastest (for_each_node), so index arrays as [z, y, x].
    idx = np.meshgrid(i, i, i, indexing="ij")[::-1]  # idx[d] is the node index along axis d
    spans = []
    for d in range(3):
        s = sum(np.sin(2 * np.pi * (e + 1) * idx[e] / n + d) for e in range(3))
        x = np.mod(idx[d] + 0.4 * s / 3, n)  # in cells (h = 1), wrapped as the bench does
        cell = np.floor(x).astype(np.int64).reshape(-1, 8)
        if d == 0:
            cell = cell - np.arange(8)
        spans.append(cell.max(axis=1) - cell.min(axis=1))
    spans = np.stack(spans, axis=1)
    seam = (spans >= n // 2).any(axis=1)
    names = Counter()
    for sp, sm in zip(map(tuple, spans), seam):
        if sm:
            names["seam"] += 1
        elif sp == (0, 0, 0):
            names["lattice"] += 1
        else:
            names["spread " + "+".join(f"{a}{v}" for a, v in zip("xyz", sp) if v)] += 1
    total = len(spans)
    for name, count in names.most_common():
        print(f"{name:20s} {100 * count / total:6.2f} %")


if __name__ == "__main__":
    main()
