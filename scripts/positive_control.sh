#!/usr/bin/env bash
# A positive control for DaD: multi-step prediction where DaD's theory says it should help —
# models learned from open-loop data (no learned policy in the loop) and judged on held-out
# open-loop trajectories. Written and committed before any of its runs.
#
# Plan, fixed before the runs:
# - Each experiment stops at DAgger iteration 0 (`experiment.iterations = 1`): every model is
#   learned from the initial data alone, roll-outs of the exploration policy, whose commands
#   do not depend on the state (open loop). No references (`experiment.references = []`).
#   The 5 held-out test trajectories per trial are driven by the same exploration policy
#   (`experiment.test_policy = "explore"`). 30 trials (trials are independent seeds of
#   data, noise and initial states), seed 0; both DaD presets; the shipped configs otherwise.
# - The cases:
#   cartpole_zero, cartpole_zero_rff: the cartpole with u = 0 (`exploration.random.std =
#     [0.0]`) from spread initial states (`system.cartpole.initial_std = [0.5, 0.5, 1.5,
#     1.0]` about the hanging state), ridge (configs/cartpole.toml) and RFF
#     (configs/cartpole_rff.toml);
#   cartpole_open_loop, cartpole_open_loop_rff: the cartpole under its random exploration
#     forces from its own initial states, ridge and RFF;
#   helicopter_open_loop: the helicopter under random open-loop controls about the trim
#     (configs/helicopter_random_explore.toml, RFF) with 10 such roll-outs as its initial data
#     and no expert roll-out;
#   erratic_kinematic: the Erratic without its hidden velocity lag and slip
#     (`system.erratic.time_constant = [0.0, 0.0]`, `system.erratic.slip_std = 0.0`), ridge,
#     under its random velocity commands.
# - The statistic: the final (here the only) iteration's test error, `trials.csv`'s
#   `test_error`, of `dagger+dad` against `dagger` and against the null control
#   `dagger_half` (DaD's own training share, no DaD iterations), paired by trial. Read from
#   the "Held-out multi-step error" table of `dad report`, which applies the verdict rule of
#   docs/method.md (Wilcoxon on per-trial log ratios, Holm over the table, the band
#   [0.95, 1.05], 30 trials).
# - The reading, fixed now: DaD "helps" in a case when its verdict against the plain fit of
#   the same data is "better": against `dagger_half` under the authors' preset (both fitted on
#   the training half) and against `dagger` under the aligned preset (nothing held out).
#   If DaD helps in some case here but its policies are not better in the DAgger loop (the
#   claims of docs/results.md), the failure is located in the loop (closed-loop data, the
#   controller's use of the model), not in DaD's multi-step learning; if it helps in none,
#   that is a finding about DaD itself on these systems.
#
# Usage: scripts/positive_control.sh [OUT]   (default results/positive_control); DAD=path runs
# another dad binary (default: target/release/dad, built first). Finished folders are kept.
# TRIALS=N and SETS="KEY=VALUE ..." (extra overrides for every run) are for smoke tests at
# tiny sizes only; the study is the defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/positive_control}
trials=${TRIALS:-30}
if [ -z "${DAD:-}" ]; then
  cargo build --release --quiet --bin dad
  DAD=./target/release/dad
fi
common=(--set experiment.iterations=1 --set 'experiment.references=[]'
  --set 'experiment.test_policy="explore"' --set "experiment.trials=$trials")
for kv in ${SETS:-}; do common+=(--set "$kv"); done
zero=(--set 'exploration.random.std=[0.0]' --set 'system.cartpole.initial_std=[0.5, 0.5, 1.5, 1.0]')
cases=(
  "cartpole_zero cartpole zero"
  "cartpole_zero_rff cartpole_rff zero"
  "cartpole_open_loop cartpole -"
  "cartpole_open_loop_rff cartpole_rff -"
  "helicopter_open_loop helicopter_random_explore heli"
  "erratic_kinematic erratic kinematic"
)
for preset in authors aligned; do
  for case in "${cases[@]}"; do
    read -r name config extra <<<"$case"
    more=()
    case $extra in
      zero) more=("${zero[@]}") ;;
      heli) more=(--set experiment.initial_rollouts=10 --set experiment.initial_random_rollouts=0
        --set experiment.initial_expert_rollouts=0) ;;
      kinematic) more=(--set 'system.erratic.time_constant=[0.0, 0.0]'
        --set system.erratic.slip_std=0.0) ;;
    esac
    echo "== $preset $name"
    "$DAD" run "configs/$config.toml" --quiet "${common[@]}" "${more[@]}" \
      --set "experiment.name=\"positive_$name\"" --set "dad.preset=\"$preset\"" \
      --out "$out/$preset/$name"
  done
done
"$DAD" report "$out" --out "$out/REPORT.md"
