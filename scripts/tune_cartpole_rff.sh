#!/usr/bin/env bash
# How configs/cartpole_rff.toml's learner and plan settings were chosen: with DAgger alone
# (methods = ["dagger"], no references, 5 trials, seed 0), before any DaD run on the config.
# Grid: features {300, 1000} × bandwidth {0.25, 0.5, 1, 1.5, 2, 3} × alpha {1e-8 | 1e-6 | 1e-4},
# iLQR cap 100 (cartpole.toml's); then the best cell with the plan's cap raised to 300.
# Writes OUT/<cell>/ (dad run folders) and prints one line per cell: best-so-far, iteration
# and fresh cost of the last iteration (mean ± stderr). About 1 h on 2 cores.
# Usage: scripts/tune_cartpole_rff.sh [OUT]   (default results/tune_cartpole_rff)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/tune_cartpole_rff}
cargo build --release --quiet --bin dad
run() {
  local cell=$1
  shift
  ./target/release/dad run configs/cartpole_rff.toml --quiet --out "$out/$cell" \
    --set 'experiment.methods=["dagger"]' --set 'experiment.references=[]' "$@" >/dev/null
  echo "$cell $(sed -n 3p "$out/$cell/summary.txt")"
}
for f in 300 1000; do
  for b in 0.25 0.5 1.0 1.5 2.0 3.0; do
    case $b in 0.25 | 0.5 | 1.0) alphas="1e-6 1e-4" ;; *) alphas="1e-8 1e-6" ;; esac
    for a in $alphas; do
      run "f${f}_b${b}_a${a}_ilqr100" --set "learner.rff.features=$f" \
        --set "learner.rff.bandwidth=$b" --set "learner.rff.alpha=$a" \
        --set controller.ilqr.max_iterations=100
    done
  done
done
run f1000_b2.0_a1e-8_ilqr300 --set learner.rff.features=1000 --set learner.rff.bandwidth=2.0 \
  --set learner.rff.alpha=1e-8 --set controller.ilqr.max_iterations=300
