#!/bin/bash
# Same-run A/B of two bench_kernels binaries on a noisy machine: runs A and B alternately for
# ROUNDS rounds (1 thread, --benchmark_min_time=0.3) and prints, per binary and benchmark, the
# minimum of its ns_per_* counter (ns_per_particle, ns_per_node) over the rounds. The "same-run
# minima of 3" in commit messages and the closing notes come from this, with A = the binary before
# a change and B = the one after:
#   cp build/release/bench/bench_kernels /tmp/before   # build, apply the change, build again
#   bench/ab_compare.sh '^(p2m/3d/mp4|m2p3/3d/mp4)/simd/lattice' /tmp/before build/release/bench/bench_kernels 3
set -euo pipefail
filter=$1 a=$2 b=$3 rounds=${4:-3}
for _ in $(seq "$rounds"); do
  for bin in "$a" "$b"; do
    OMP_NUM_THREADS=1 "$bin" --benchmark_filter="$filter" --benchmark_min_time=0.3 2>/dev/null |
      awk -v bin="$bin" '{ for (i = 2; i <= NF; ++i) if ($i ~ /^ns_per_[a-z_]*=/) { v = $i; sub("ns_per_[a-z_]*=", "", v); print bin, $1, v } }'
  done
done | sort -k1,1 -k2,2 -k3,3g | awk '!seen[$1 " " $2]++'
