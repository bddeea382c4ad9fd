#!/usr/bin/env bash
# Wall-clock time of whole `dad run`s (release build), best and median of N repeats.
# Usage: scripts/time_run.sh [CONFIG] [REPEATS]   e.g. scripts/time_run.sh configs/cartpole.toml 3
set -euo pipefail
cd "$(dirname "$0")/.."
config=${1:-configs/cartpole.toml}
repeats=${2:-3}
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
times=()
for i in $(seq "$repeats"); do
  start=$(date +%s.%N)
  ./target/release/dad run "$config" --out "$out/run$i" --quiet
  end=$(date +%s.%N)
  times+=("$(echo "$end - $start" | bc)")
done
printf '%s\n' "${times[@]}" | sort -n | awk -v c="$config" -v nproc="$(nproc)" '{t[NR]=$1} END {printf "%s: best %.2f s, median %.2f s over %d runs (%s cores)\n", c, t[1], t[int((NR+1)/2)], NR, nproc}' 
