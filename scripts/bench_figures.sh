#!/usr/bin/env bash
# Times the eight paper configs of scripts/figures.sh (their own trial counts, no plots) two
# ways, alternating, with one dad binary: one `dad run` per config one after another, and
# all eight in one `dad run` on one pool (what figures.sh does). Each round starts from
# empty folders. Prints wall seconds per round and the medians.
# Usage: scripts/bench_figures.sh [DAD] [ROUNDS]   (default target/release/dad, 2)
set -euo pipefail
cd "$(dirname "$0")/.."
dad=${1:-target/release/dad}
rounds=${2:-2}
configs=(cartpole cartpole_control_noise helicopter helicopter_linear
  helicopter_random_explore helicopter_no_explore erratic baxter)
paths=()
for c in "${configs[@]}"; do paths+=("configs/$c.toml"); done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
seq_times=() joint_times=()
for r in $(seq 1 "$rounds"); do
  rm -rf "$work/seq" "$work/joint"
  t0=$(now)
  for c in "${configs[@]}"; do
    "$dad" run "configs/$c.toml" --out "$work/seq/$c" --quiet
  done
  t1=$(now)
  "$dad" run "${paths[@]}" --out "$work/joint" --quiet
  t2=$(now)
  s=$(echo "$t1 - $t0" | bc) j=$(echo "$t2 - $t1" | bc)
  seq_times+=("$s") joint_times+=("$j")
  printf 'round %d  one after another %.2f s  one run %.2f s\n' "$r" "$s" "$j"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
printf 'median: one after another %.2f s, one run %.2f s\n' "$(median "${seq_times[@]}")" "$(median "${joint_times[@]}")"
