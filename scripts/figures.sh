#!/usr/bin/env bash
# Every figure of the paper from one command: runs the shipped configs with their own (the
# paper's) trial counts, all eight in one `dad run` on one pool, into OUT/<config>/ (a
# complete `dad run` folder each, the same bytes as a run of that config alone; a finished
# one is kept and not recomputed), then `dad plot OUT` draws OUT/<experiment>_<preset>_{best,cost,
# test_error}.svg (best-so-far cost, iteration cost and multi-step test error per DAgger
# iteration, mean ± stderr), and this script writes OUT/figures.csv (every curves.csv row
# led by config and figure).
# Usage: scripts/figures.sh [OUT]   (default results/figures; the joint run took 24.9–25.7 s on
# 2 cores on 2026-12-16, one after another 28.7–31.8 s: scripts/bench_figures.sh, README "Run time")
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/figures}
cargo build --release --quiet --bin dad
# config:figure of the paper.
figures="cartpole:2a cartpole_control_noise:2b helicopter:3a helicopter_linear:3b
  helicopter_random_explore:6a helicopter_no_explore:6b erratic:4 baxter:5"
configs=()
for pair in $figures; do
  configs+=("configs/${pair%%:*}.toml")
done
./target/release/dad run "${configs[@]}" --out "$out" --quiet
for pair in $figures; do
  config=${pair%%:*}
  echo "== configs/$config.toml"
  sed -n 1,6p "$out/$config/summary.txt"
done
./target/release/dad plot "$out"
csv="$out/figures.csv"
header=
for pair in $figures; do
  config=${pair%%:*} figure=${pair##*:}
  curves="$out/$config/curves.csv"
  [[ -z $header ]] && header=$(head -n 1 "$curves") && echo "config,figure,$header"
  tail -n +2 "$curves" | sed "s/^/$config,$figure,/"
done >"$csv.tmp"
mv "$csv.tmp" "$csv"
echo "$csv"
