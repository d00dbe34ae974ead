"""B1 two merging bubbles: with and without surface tension over meshes, merger times, the seed's Fig. 2.

  ./pmflow bench --study b1 [--meshes 64 128 256] [--picture 128] [--out DIR] [--runs DIR] [--threads 2]

Runs the real binary (BUILD/app/pmflow-app) on drivers/scenes/two_bubbles.toml and
two_bubbles_no_tension.toml at mesh.cells = [N, 2N] for every N of --meshes (fields written only
at N = --picture, every 0.25). Writes into --out (default docs/results/bubbles): b1_meshes.csv (one
row per run: scene, N, t_merge, area drift of each bubble before the merger, max asymmetry, max
|u|, steps, wall seconds), b1_density.png (density at t = 0, 0.5, 1, 1.5, 2 without | with surface
tension at N = --picture, as the seed's Fig. 2) and prints the table. 128×256 takes 3 minutes with
surface tension on 2 threads (the projection to 1e-10 of the scenes doubled it); 256×512 was 16
minutes at the former 1e-4 and is about twice that now.
"""
import argparse
import csv
import os
import re
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import ROOT, run  # noqa: E402

SCENES = [("two_bubbles_no_tension", "without surface tension"), ("two_bubbles", "with surface tension (σ = 0.05)")]


def frames(run_dir):
    """(time, file) of every field output, from the run's fields.xdmf."""
    text = open(os.path.join(run_dir, "fields.xdmf")).read()
    times = [float(v) for v in re.findall(r'Time Value="([^"]*)"', text)]
    files = []
    for f in re.findall(r"(fields_\d+\.h5):", text):
        if f not in files:
            files.append(f)
    return list(zip(times, files))


def picture(dirs, path, n):
    times = [0.0, 0.5, 1.0, 1.5, 2.0]
    fig, axs = plt.subplots(2, len(times), figsize=(2.2 * len(times), 8.4))
    for row, (run_dir, label) in zip(axs, dirs):
        fr = frames(run_dir)
        for ax, want in zip(row, times):
            t, f = min(fr, key=lambda x: abs(x[0] - want))
            rho = np.array(h5py.File(os.path.join(run_dir, f))["mesh/density"])
            ax.imshow(rho, origin="lower", extent=[0, 1, 0, 2], cmap="Blues_r", vmin=0, vmax=1)
            ax.contour(np.linspace(0, 1, rho.shape[1]), np.linspace(0, 2, rho.shape[0]), rho, levels=[0.5], colors="k",
                       linewidths=0.6)
            ax.set_title(f"t = {t:.2f}", fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
        row[0].set_ylabel(label, fontsize=9)
    fig.suptitle(f"B1: two bubbles (ρ 0.02 below, 0.1 above, in 1), ν = 0.0025, g = 2, {n}×{2 * n}: density", fontsize=10)
    plt.tight_layout()
    plt.savefig(path, dpi=80)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", required=True)
    ap.add_argument("--meshes", type=int, nargs="+", default=[64, 128, 256])
    ap.add_argument("--picture", type=int, default=128)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "bubbles"))
    ap.add_argument("--runs", default=os.path.join(ROOT, "build", "studies", "b1"))
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows, pics = [], []
    for n in a.meshes:
        for scene, label in SCENES:
            out = os.path.join(a.runs, f"{scene}_{n}")
            sets = [f"mesh.cells=[{n}, {2 * n}]", "output.pictures=[]"]
            if n != a.picture:
                sets.append("output.fields_interval=0")
            s, wall = run(a.build, f"drivers/scenes/{scene}.toml", sets, out, a.threads)
            m = s["metrics"]
            drift = m["area_drift_before_merge"]
            rows.append({"scene": scene, "cells": n, "t_merge": m["t_merge"], "area_drift_lower": drift[0],
                         "area_drift_upper": drift[1], "phase_area_drift": m["max_area_drift"],
                         "area_correction_sum": m.get("area_correction_sum", 0.0),
                         "max_asymmetry_before_merge": m.get("max_asymmetry_before_merge", 0.0),
                         "max_asymmetry": m["max_asymmetry"],
                         "max_velocity": m["max_velocity_seen"], "steps": s.get("steps", ""), "wall_s": round(wall, 1)})
            print(f"{scene:24s} {n:4d}×{2 * n:<4d} t_merge {m['t_merge']:.3f}  area before merger {drift[0]:+.2e} "
                  f"{drift[1]:+.2e}  phase {m['max_area_drift']:.1e}  asymmetry before/after {m.get('max_asymmetry_before_merge', 0.0):.1e}"
                  f"/{m['max_asymmetry']:.1e}  max|u| {m['max_velocity_seen']:.2f}  {wall:.0f} s",
                  flush=True)
            if n == a.picture:
                pics.append((out, label))
    with open(os.path.join(a.out, "b1_meshes.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    if len(pics) == 2:
        picture(pics, os.path.join(a.out, "b1_density.png"), a.picture)
    print(f"wrote {a.out}/b1_meshes.csv" + (f" and b1_density.png" if len(pics) == 2 else ""))


if __name__ == "__main__":
    main()
