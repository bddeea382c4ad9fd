#!/usr/bin/env bash
# The reproduction behind the README's results: every paper config at 30 paired trials, once
# with the authors' DaD (`dad.preset = "authors"`, the reproduction) and once with this
# project's variant (`"aligned"`), into OUT/<preset>/<config>/ (complete `dad run` folders;
# a finished one is kept, not recomputed), then `dad report` writes OUT/REPORT.md: the
# claims table, an overview and every experiment's paired statistics. The shipped configs
# keep the paper's 5 (3) trials.
# Usage: scripts/reproduce.sh [OUT] [TRIALS]   (defaults results/reproduce, 30); DAD=path
# runs another dad binary (default: target/release/dad, built first).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/reproduce}
trials=${2:-30}
if [ -z "${DAD:-}" ]; then
  cargo build --release --quiet --bin dad
  DAD=./target/release/dad
fi
start=$(date +%s)
for preset in authors aligned; do
  for config in cartpole cartpole_control_noise cartpole_rff helicopter helicopter_linear \
    helicopter_random_explore helicopter_no_explore erratic baxter; do
    echo "== $preset configs/$config.toml"
    "$DAD" run "configs/$config.toml" --quiet \
      --set "experiment.trials=$trials" --set "dad.preset=\"$preset\"" \
      --out "$out/$preset/$config"
  done
done
echo "reproduce: $(( $(date +%s) - start )) s"
"$DAD" report "$out" --out "$out/REPORT.md"
