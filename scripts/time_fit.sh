#!/usr/bin/env bash
# End-to-end time of `dad fit` (process start, CSV parse, both fits, outputs) on the authors'
# DaD demo data set (50 cartpole trajectories × 50 steps, `dad::demo`), release build.
# Uses hyperfine when installed (`apt-get install hyperfine`), else a shell loop.
# Usage: scripts/time_fit.sh [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-50}
cargo build --release --quiet --bin dad --example demo_data
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
./target/release/examples/demo_data "$dir/demo.csv"
cmd="./target/release/dad fit --quiet --force --data $dir/demo.csv --out $dir/fit"
echo "load: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
if command -v hyperfine >/dev/null; then
  hyperfine -N --warmup 5 --runs "$runs" "$cmd"
else
  times=()
  for i in $(seq "$runs"); do
    start=$(date +%s%N)
    $cmd
    end=$(date +%s%N)
    times+=("$(( (end - start) / 1000 ))")
  done
  printf '%s\n' "${times[@]}" | sort -n | awk '{t[NR]=$1} END {printf "dad fit: best %.1f ms, median %.1f ms over %d runs\n", t[1]/1000, t[int((NR+1)/2)]/1000, NR}'
fi
