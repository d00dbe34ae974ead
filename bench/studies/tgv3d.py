"""V3: Taylor–Green vortex at Re = 1600, 128³ to t = 20 on 2 threads, against the 512³ spectral DNS.

Writes docs/results/tgv3d/{diagnostics.csv, tgv3d.png, table.md} and prints the table:
total wall time, E(t) error for t ≤ 8, peak −dE/dt and its time, per-phase times.
  ./pmflow bench --study tgv3d [--cells 128] [--threads 2] [--end 20]
"""
import argparse
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _common as c  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--cells", type=int, default=128)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--end", type=float, default=20.0)
    ap.add_argument("--out", default=os.path.join(c.ROOT, "docs", "results", "tgv3d"))
    a = ap.parse_args()
    run_dir = os.path.join(a.build, "studies", f"tgv3d_{a.cells}")
    n = a.cells
    summary, wall = c.run(a.build, "drivers/scenes/taylor_green_3d.toml",
                          [f"mesh.cells=[{n},{n},{n}]", f"time.end={a.end}", "output.fields_interval=0",
                           "output.pictures=[]", "output.checkpoint_every=0"], run_dir, a.threads)
    d = c.read_csv(os.path.join(run_dir, "diagnostics.csv"))
    ref = np.loadtxt(os.path.join(c.ROOT, "drivers", "scenes", "reference", "tgv_re1600_spectral512.dat"))
    t, E, diss, Z = np.array(d["time"]), np.array(d["energy"]), np.array(d["dissipation"]), np.array(d["two_nu_enstrophy"])
    Eref = np.interp(t, ref[:, 0], ref[:, 1])
    mask = t <= 8
    e_err = np.max(np.abs(E[mask] - Eref[mask]) / Eref[mask])
    # the driver's centred estimate (least-squares parabola of E over ±0.25 around each time)
    peak, tpeak = summary["metrics"]["peak_dissipation"], summary["metrics"]["t_peak_dissipation"]
    ref_peak_i = np.argmax(ref[:, 2])
    os.makedirs(a.out, exist_ok=True)
    shutil.copy(os.path.join(run_dir, "diagnostics.csv"), os.path.join(a.out, "diagnostics.csv"))

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    ax[0].plot(ref[:, 0], ref[:, 2], "k-", lw=1.5, label="spectral 512³ −dE/dt")
    ax[0].plot(t, diss, "C0-", label=f"pmflow {n}³ −dE/dt")
    ax[0].plot(t, Z, "C1--", label=f"pmflow {n}³ 2νZ")
    ax[0].set_xlabel("t")
    ax[0].set_ylabel("dissipation rate")
    ax[0].legend()
    ax[0].set_title("Taylor–Green Re = 1600: −dE/dt and 2νZ")
    ax[1].plot(ref[:, 0], ref[:, 1], "k-", lw=1.5, label="spectral 512³")
    ax[1].plot(t, E, "C0-", label=f"pmflow {n}³")
    ax[1].set_xlabel("t")
    ax[1].set_ylabel("E = ½⟨|u|²⟩")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "tgv3d.png"), dpi=110)

    phases = sorted(summary["phases"], key=lambda p: -p["seconds"])
    lines = [f"V3 Taylor–Green Re = 1600, {n}³, {a.threads} threads, to t = {a.end}: "
             f"`./pmflow bench --study tgv3d --cells {n}` (git {summary['git_revision']})", "",
             "| quantity | pmflow | spectral 512³ | target |", "|---|---|---|---|",
             f"| total wall time | {wall / 60:.1f} min ({summary['steps']} steps) | | ≤ 15 min |",
             f"| max \\|E − E_ref\\|/E_ref, t ≤ 8 | {100 * e_err:.2f} % | | ≤ 1 % |",
             f"| peak −dE/dt | {peak:.5f} ({100 * (peak / ref[ref_peak_i, 2] - 1):+.1f} %) | {ref[ref_peak_i, 2]:.5f} | ± 7 % |",
             f"| t of peak −dE/dt | {tpeak:.2f} | {ref[ref_peak_i, 0]:.2f} | ± 0.3 |", "",
             "| phase | seconds | share |", "|---|---|---|"]
    total_phase = sum(p["seconds"] for p in phases)
    for p in phases:
        lines.append(f"| {p['name']} | {p['seconds']:.1f} | {100 * p['seconds'] / wall:.1f} % |")
    lines.append(f"| (untimed glue) | {wall - total_phase:.1f} | {100 * (wall - total_phase) / wall:.1f} % |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
