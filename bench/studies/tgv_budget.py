"""Energy budget of finished V3 (3D Taylor–Green) runs: the figures of docs/vic.md.

For each run directory (from `./pmflow run drivers/scenes/taylor_green_3d.toml --out DIR --set …`)
prints, from its diagnostics.csv and summary.json:
  E error      (E − E_ref)/E_ref at t = 1 … 10 against drivers/scenes/reference/tgv_re1600_spectral512.dat
  loss ratio   (E(0) − E(t)) / ∫₀ᵗ 2νZ dt (trapezoid): 1 for a scheme without numerical dissipation,
               < 1 where the scheme injects energy
  rise         max over steps of (E − running minimum of E)/running minimum: > 0 where energy is gained
  peak         the driver's peak −dE/dt and its time (metrics.peak_dissipation)
  ./pmflow bench --study tgv-budget --runs DIR [DIR ...]
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _common as c  # noqa: E402

import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--runs", nargs="+", required=True)
    a = ap.parse_args()
    ref = np.loadtxt(os.path.join(c.ROOT, "drivers", "scenes", "reference", "tgv_re1600_spectral512.dat"))
    for run in a.runs:
        d = c.read_csv(os.path.join(run, "diagnostics.csv"))
        with open(os.path.join(run, "summary.json")) as f:
            m = json.load(f).get("metrics", {})
        t, E, Z = np.array(d["time"]), np.array(d["energy"]), np.array(d["two_nu_enstrophy"])
        lost = np.concatenate([[0.0], np.cumsum(0.5 * (Z[1:] + Z[:-1]) * np.diff(t))])
        run_min = np.minimum.accumulate(E)
        rise = (E - run_min) / run_min
        k = int(np.argmax(rise))
        print(f"{run}: {len(t) - 1} steps to t = {t[-1]:.3g}; rise {rise[k]:.2e} at t = {t[k]:.2f}; "
              f"peak −dE/dt {m.get('peak_dissipation', float('nan')):.5f} at t = {m.get('t_peak_dissipation', float('nan')):.2f}")
        print("   t   E error   loss ratio")
        for tt in range(1, 11):
            if tt > t[-1]:
                break
            e = np.interp(tt, t, E)
            err = e / np.interp(tt, ref[:, 0], ref[:, 1]) - 1
            ratio = (E[0] - e) / np.interp(tt, t, lost)
            print(f"  {tt:2d}  {100 * err:+7.2f} %  {ratio:7.3f}")


if __name__ == "__main__":
    main()
