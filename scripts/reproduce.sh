#!/usr/bin/env bash
# The reproduction behind docs/results.md: every paper config at 30 paired trials, once
# with the authors' DaD (`dad.preset = "authors"`, the reproduction) and once with this
# project's variant (`"aligned"`), into OUT/<preset>/<config>/ (complete `dad run` folders;
# a finished one is kept, not recomputed), then `dad report` writes OUT/REPORT.md: the
# claims table, an overview and every experiment's paired statistics. The shipped configs
# keep the paper's 5 (3) trials.
#
# OUT/timing.csv records, for each folder this script computed, its wall time, the commit
# it ran on and the date (`preset,config,trials,seconds,commit,date`); a folder kept from
# an earlier run keeps its row. scripts/results_page.sh prints them at the top of
# docs/results.md.
#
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
commit=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
if [ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ]; then
  commit="$commit+changes"
fi
mkdir -p "$out"
timing="$out/timing.csv"
[ -f "$timing" ] || echo "preset,config,trials,seconds,commit,date" >"$timing"
start=$(date +%s)
for preset in authors aligned; do
  for config in cartpole cartpole_control_noise cartpole_rff helicopter helicopter_linear \
    helicopter_random_explore helicopter_no_explore erratic baxter; do
    dir="$out/$preset/$config"
    echo "== $preset configs/$config.toml"
    fresh=1
    [ -f "$dir/done" ] && fresh=0
    t0=$(date +%s)
    "$DAD" run "configs/$config.toml" --quiet \
      --set "experiment.trials=$trials" --set "dad.preset=\"$preset\"" \
      --out "$dir"
    if [ "$fresh" = 1 ]; then
      row="$preset,$config,$trials,$(( $(date +%s) - t0 )),$commit,$(date -u +%Y-%m-%d)"
      { grep -v "^$preset,$config," "$timing" || true; echo "$row"; } >"$timing.tmp"
      mv "$timing.tmp" "$timing"
    fi
  done
done
echo "reproduce: $(( $(date +%s) - start )) s"
"$DAD" report "$out" --out "$out/REPORT.md"
