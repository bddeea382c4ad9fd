#!/usr/bin/env bash
# Every figure of the paper from one command: runs each shipped config with its own (the
# paper's) trial count into OUT/<config>/ (a complete `dad run` folder each; a finished one
# is kept and not recomputed), then draws OUT/fig<N>_<config>.svg (normalised best-so-far
# cost per DAgger iteration, mean ± stderr) and writes OUT/figures.csv (every curves.csv row
# led by config and figure).
# Usage: scripts/figures.sh [OUT]   (default results/figures; about 2 minutes on 2 idle cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/figures}
cargo build --release --quiet --bin dad --example plot_curves
for config in cartpole cartpole_control_noise helicopter helicopter_linear \
  helicopter_random_explore helicopter_no_explore erratic baxter; do
  echo "== configs/$config.toml"
  ./target/release/dad run "configs/$config.toml" --out "$out/$config" --quiet
  sed -n 1,6p "$out/$config/summary.txt"
done
./target/release/examples/plot_curves "$out"
