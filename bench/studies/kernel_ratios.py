"""Tuned kernels against their scalar references: every p2m, m2p, m2p3, remesh and remesh_split pair.

Runs bench_kernels at 1 thread on the chosen particle sets, takes the median of the repetitions of
each benchmark's ns_per_particle (remesh_split: ns_per_node), and prints, per pair, the tuned and
reference figures of the same run and their ratio, lowest ratio first, marking those under the
factor that issue 2 asks for (5x). Writes the Google Benchmark JSON beside, with --json.
  ./pmflow bench --study kernel-ratios [--ops p2m m2p m2p3 remesh remesh_split]
                                       [--sets lattice walls shuffled] [--repetitions 3]
                                       [--min-time 0.2] [--json FILE]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

OPS = ["p2m", "m2p", "m2p3", "remesh", "remesh_split"]
FACTOR = 5.0


def main():
    ap = argparse.ArgumentParser(prog="./pmflow bench --study kernel-ratios")
    ap.add_argument("--build", required=True)
    ap.add_argument("--ops", nargs="+", default=OPS, choices=OPS)
    ap.add_argument("--sets", nargs="+", default=["lattice", "walls", "shuffled"])
    ap.add_argument("--repetitions", type=int, default=3)
    ap.add_argument("--min-time", type=float, default=0.2)
    ap.add_argument("--json", help="keep the Google Benchmark JSON here")
    a = ap.parse_args()

    exe = os.path.join(a.build, "bench", "bench_kernels")
    regex = f"^({'|'.join(a.ops)})/[123]d/[a-z0-9]+/(simd|reference)/({'|'.join(a.sets)})"
    out = a.json or tempfile.mkstemp(suffix=".json")[1]
    cmd = [exe, f"--benchmark_filter={regex}", f"--benchmark_min_time={a.min_time}",
           f"--benchmark_repetitions={a.repetitions}", f"--benchmark_out={out}", "--benchmark_out_format=json"]
    env = dict(os.environ, OMP_NUM_THREADS="1", OMP_PROC_BIND="close")
    r = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL)
    if r.returncode != 0:
        sys.exit(f"kernel-ratios: {' '.join(cmd)} failed ({r.returncode})")
    with open(out) as f:
        data = json.load(f)
    if not a.json:
        os.unlink(out)

    runs = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        v = b.get("ns_per_particle", b.get("ns_per_node"))
        if v is not None:
            runs.setdefault(b["run_name"].replace("/real_time", ""), []).append(v)
    med = {k: statistics.median(v) for k, v in runs.items()}

    rows = []
    for name, t in med.items():
        if "/simd/" not in name:
            continue
        ref = med.get(name.replace("/simd/", "/reference/"))
        if ref and t > 0:
            rows.append((ref / t, name.replace("/simd", ""), t, ref))
    rows.sort()
    ctx = data.get("context", {})
    print(f"git {ctx.get('pmf_git_revision', '?')}, ISA {ctx.get('pmf_isa', '?')}, 1 thread, "
          f"medians of {a.repetitions}, ns per particle (remesh_split: per node, all sweeps)")
    print(f"{'benchmark':40s} {'tuned':>9s} {'reference':>10s} {'ratio':>7s}")
    for q, name, t, ref in rows:
        mark = f"  < {FACTOR:g}x" if q < FACTOR else ""
        print(f"{name:40s} {t:9.2f} {ref:10.2f} {q:6.2f}x{mark}")
    low = [r for r in rows if r[0] < FACTOR]
    print(f"{len(low)} of {len(rows)} pairs under {FACTOR:g}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
