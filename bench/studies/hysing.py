"""B2/B3, the Hysing et al. (2009) rising-bubble benchmark: accuracy and time per resolution.

  ./pmflow bench --study hysing [--meshes 32 64 80 128] [--case2 64] [--threads 1] [--out DIR] [--runs DIR]

Runs the real binary (BUILD/app/pmflow-app) on drivers/scenes/hysing_case1.toml at h = 1/N for every
N of --meshes, on --threads threads (default 1: the issue's comparison is one core), and on
hysing_case2.toml at the meshes of --case2 (2 threads; none with --case2 without values). Writes into
--out (default docs/results/bubbles):

  hysing.csv          one row per run: case, N, min circularity, max rise velocity, y_c(3) and their
                      relative errors against the MooNMD series (case 1), whether the run beats the
                      VOF point (both errors below the smallest its 4-digit values allow, in less
                      than its 40 s), the RMS of the three
                      curves, area drift, the area correction's total, steps, wall seconds, and the
                      share of the run in each phase (where the time goes)
  hysing_series.png   circularity, y_c and v_c against t for every mesh of case 1, the reference
                      dashed; case 2 below when run
  hysing_shapes.png   the bubble (φ = 0) at t = 3 for every mesh, case 1 | case 2

and prints the table. The reference for the comparison of the issue: a quadtree VOF code needs about
40 s on one core of the development machine for case 1 at h = 1/128 (max v_c 0.2418, y_c(3) 1.0809).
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
from _common import ROOT, read_csv, run  # noqa: E402

REF = os.path.join(ROOT, "drivers", "scenes", "reference", "hysing_case1_moonmd.txt")
# The comparison: a quadtree VOF code, case 1 at h = 1/128 on one core of this machine,
# its values given to four digits (± 0.00005: ± 0.021 % of v_c, ± 0.005 % of y_c).
VOF = {"max_rise_velocity": 0.2418, "yc_final": 1.0809, "wall_s": 40.0}
VOF_ROUNDING = 0.00005


def reference_values():
    """MooNMD (Hysing et al. 2009, case 1) from the reference series itself: min circularity, max rise
    velocity and y_c at t = 3 (linear between the samples around it). BENCHMARKS.md rounds them to
    0.9013, 0.2417, 1.0818; at the 0.05 % level where pmflow and the VOF code differ the rounding of
    0.24166 to 0.2417 alone is 0.014 %, so the errors are taken against the series."""
    d = np.loadtxt(REF)
    return {"min_circularity": float(d[:, 2].min()), "max_rise_velocity": float(d[:, 4].max()),
            "yc_final": float(np.interp(3.0, d[:, 0], d[:, 3]))}
PHASES = ["projection", "sources", "redistance", "biot_savart", "geometry", "curvature", "viscosity", "velocity",
          "p2m", "m2p", "remesh", "push", "filter", "area", "regrid", "diagnostics"]


def last_level_set(run_dir):
    """The φ field of the last output frame (t = 3)."""
    text = open(os.path.join(run_dir, "fields.xdmf")).read()
    files = re.findall(r"(fields_\d+\.h5):", text)
    return np.array(h5py.File(os.path.join(run_dir, files[-1]))["mesh/level_set"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", type=int, nargs="+", default=[32, 64, 80, 128])
    ap.add_argument("--case2", type=int, nargs="*", default=[64])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results", "bubbles"))
    ap.add_argument("--runs", default=os.path.join(ROOT, "build", "studies", "hysing"))
    ap.add_argument("--replot", action="store_true", help="only redraw the pictures from the runs in --runs")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    jobs = [("hysing_case1", n, a.threads) for n in a.meshes] + [("hysing_case2", n, 2) for n in a.case2]
    rows, runs = [], []
    REF_VALUES = reference_values()
    vof_err = {k: VOF[k] / REF_VALUES[k] - 1 for k in ("max_rise_velocity", "yc_final")}
    # the VOF code's smallest error its rounded values allow: pmflow beats it only below that
    vof_best = {k: max(abs(VOF[k] - REF_VALUES[k]) - VOF_ROUNDING, 0.0) / REF_VALUES[k] for k in vof_err}
    print("reference (MooNMD series): min c {min_circularity:.7f}, max v_c {max_rise_velocity:.7f}, "
          "y_c(3) {yc_final:.6f}".format(**REF_VALUES))
    print(f"VOF quadtree, 1/128, {VOF['wall_s']:.0f} s: max v_c {VOF['max_rise_velocity']} "
          f"({vof_err['max_rise_velocity']:+.3%}, at least {vof_best['max_rise_velocity']:.3%} given its rounding), "
          f"y_c(3) {VOF['yc_final']} ({vof_err['yc_final']:+.3%}, at least {vof_best['yc_final']:.3%})")
    for scene, n, threads in jobs:
        out = os.path.join(a.runs, f"{scene}_{n}")
        if a.replot:
            runs.append((scene, n, out))
            continue
        sets = [f"mesh.cells=[{n}, {2 * n}]", "output.fields_interval=0", 'output.fields=["level_set"]',
                "output.pictures=[]"]
        s, wall = run(a.build, f"drivers/scenes/{scene}.toml", sets, out, threads)
        m = s["metrics"]
        phases = {p["name"]: p["seconds"] for p in s.get("phases", [])}
        total = sum(phases.values()) or 1.0
        row = {"case": scene, "cells": n, "threads": threads, "min_circularity": m["min_circularity"],
               "max_rise_velocity": m["max_rise_velocity"], "yc_final": m["yc_final"]}
        for k, ref in REF_VALUES.items():
            row[f"{k}_rel_error"] = m[k] / ref - 1 if scene == "hysing_case1" else ""
        for k in ("rms_circularity", "rms_yc", "rms_rise_velocity"):
            row[k] = m.get(k, "")
        row.update({"area_drift": m["max_area_drift"], "area_correction_sum": m.get("area_correction_sum", 0.0),
                    "steps": s.get("steps", ""), "wall_s": round(wall, 2)})
        # the bar: at least the VOF code's accuracy on both quantities (whatever its
        # rounded values hide), in less time
        row["beats_vof"] = (scene == "hysing_case1" and wall < VOF["wall_s"]
                            and all(abs(row[f"{k}_rel_error"]) < e for k, e in vof_best.items()))
        for p in PHASES:
            row[f"share_{p}"] = round(phases.get(p, 0.0) / total, 4)
        rows.append(row)
        runs.append((scene, n, out))
        top = sorted(phases.items(), key=lambda kv: -kv[1])[:4]
        err = (f"  errors {row['min_circularity_rel_error']:+.3%} {row['max_rise_velocity_rel_error']:+.3%} "
               f"{row['yc_final_rel_error']:+.3%}{'  beats the VOF point' if row['beats_vof'] else ''}"
               if scene == "hysing_case1" else "")
        print(f"{scene} 1/{n:<4d} {threads}T  min c {m['min_circularity']:.4f}  max v_c {m['max_rise_velocity']:.4f}  "
              f"y_c(3) {m['yc_final']:.4f}{err}  {wall:6.1f} s  ("
              + ", ".join(f"{k} {v / total:.0%}" for k, v in top) + ")", flush=True)
    if rows:  # --replot keeps the table of the runs it redraws
        with open(os.path.join(a.out, "hysing.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)

    # time series against the reference
    ref = np.loadtxt(REF)
    cases = ["hysing_case1"] + (["hysing_case2"] if a.case2 else [])
    fig, axs = plt.subplots(len(cases), 3, figsize=(13, 3.6 * len(cases)), squeeze=False)
    for row_axes, case in zip(axs, cases):
        for scene, n, out in runs:
            if scene != case:
                continue
            d = read_csv(os.path.join(out, "diagnostics.csv"))
            for ax, key in zip(row_axes, ("circularity", "yc", "rise_velocity")):
                ax.plot(d["time"], d[key], lw=1, label=f"h = 1/{n}")
        if case == "hysing_case1":
            for ax, col in zip(row_axes, (2, 3, 4)):
                ax.plot(ref[:, 0], ref[:, col], "k--", lw=1, label="MooNMD")
        for ax, title in zip(row_axes, ("circularity", "centroid y_c", "rise velocity v_c")):
            ax.set_title(f"{'case 1' if case == 'hysing_case1' else 'case 2'}: {title}", fontsize=9)
            ax.set_xlabel("t")
            ax.grid(alpha=0.3)
        row_axes[0].legend(fontsize=7)
    plt.tight_layout()
    plt.savefig(os.path.join(a.out, "hysing_series.png"), dpi=80)
    plt.close(fig)

    # shapes at t = 3
    fig, axs = plt.subplots(1, len(cases), figsize=(3.4 * len(cases), 5.6), squeeze=False)
    for ax, case in zip(axs[0], cases):
        for k, (scene, n, out) in enumerate(runs):
            if scene != case:
                continue
            phi = last_level_set(out)
            colour = plt.cm.viridis(k / max(len(runs) - 1, 1))
            ax.contour(np.linspace(0, 1, phi.shape[1]), np.linspace(0, 2, phi.shape[0]), phi, levels=[0.0],
                       linewidths=0.9, colors=[colour])
            ax.plot([], [], color=colour, label=f"h = 1/{n}")
        ax.set_xlim(0, 1)
        ax.set_ylim(0.3, 1.6)
        ax.set_aspect("equal")
        ax.set_title(f"{'case 1' if case == 'hysing_case1' else 'case 2'}: bubble at t = 3", fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
    plt.tight_layout()
    plt.savefig(os.path.join(a.out, "hysing_shapes.png"), dpi=80)
    print(f"wrote {a.out}/hysing.csv, hysing_series.png, hysing_shapes.png")


if __name__ == "__main__":
    main()
