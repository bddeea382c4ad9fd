#!/usr/bin/env bash
# The helicopter's RFF learner tuned for DAgger alone, with the protocol of the cartpole's
# (scripts/retune_cartpole_rff.sh). Written and committed before any of its runs.
#
# Why: configs/helicopter.toml's learner (500 features, bandwidth 1.0 × the median heuristic,
# α = 1e-6) was fixed when the learner was written, never tuned, and DAgger-RFF on the
# helicopter is itself poor, so a verdict about DaD on it may be a verdict about a bad learner.
#
# Plan, fixed before any of its runs:
# - DAgger alone (`experiment.methods = ["dagger"]`, no references), configs/helicopter.toml
#   otherwise (expert exploration, 10 DAgger iterations), seed 1000 (streams no reported run
#   uses), 10 trials. No DaD number enters it.
# - Cells: features {500, 1000} × bandwidth {0.5, 1.0, 2.0, 4.0} × α {1e-6, 1e-4, 1e-2}:
#   24 cells, the current one (500, 1.0, 1e-6) among them.
# - The statistic: each trial's final fresh cost (the returned policy on roll-outs no
#   selection saw, the verdicts' cost), on the log scale: a cell's geometric mean over trials.
# - The rule: take the cell with the lowest geometric mean; it replaces the current cell only
#   if its geometric mean is below 0.95 × the current cell's (outside the practical band)
#   and its mean per-trial log ratio to the current cell is below zero by more than one
#   standard error of those log ratios (paired by trial); otherwise the current cell stays.
# - Then: the picked cell goes into every RFF helicopter config (configs/helicopter.toml,
#   configs/helicopter_random_explore.toml, configs/helicopter_no_explore.toml), and the
#   confirmatory runs are scripts/reproduce.sh's 30 trials on seed 0 (never seen by this
#   script), both presets; docs/results.md reports them, whatever they say.
#
# Usage: scripts/tune_helicopter_rff.sh [OUT]   (default results/tune_helicopter_rff); DAD=path
# runs another dad binary (default: target/release/dad, built first); TRIALS=N and CELLS=N
# (the first N cells) are for smoke tests only. Prints one line per cell and the pick.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/tune_helicopter_rff}
trials=${TRIALS:-10}
if [ -z "${DAD:-}" ]; then
  cargo build --release --quiet --bin dad
  DAD=./target/release/dad
fi
cells=()
for f in 500 1000; do
  for b in 0.5 1.0 2.0 4.0; do
    for a in 1e-6 1e-4 1e-2; do
      cells+=("f${f}_b${b}_a${a} $f $b $a")
    done
  done
done
# The current cell first: the baseline of the rule.
cells=("f500_b1.0_a1e-6 500 1.0 1e-6" "${cells[@]/f500_b1.0_a1e-6 500 1.0 1e-6/}")
names=()
n=0
for cell in "${cells[@]}"; do
  [ -n "$cell" ] || continue
  n=$((n + 1))
  [ -n "${CELLS:-}" ] && [ "$n" -gt "$CELLS" ] && break
  read -r name f b a <<<"$cell"
  names+=("$name")
  "$DAD" run configs/helicopter.toml --quiet --out "$out/$name" \
    --set experiment.seed=1000 --set "experiment.trials=$trials" \
    --set 'experiment.methods=["dagger"]' --set 'experiment.references=[]' \
    --set "learner.rff.features=$f" --set "learner.rff.bandwidth=$b" \
    --set "learner.rff.alpha=$a" >/dev/null
done
python3 - "$out" "${names[@]}" <<'EOF'
import csv, math, sys

out, cells = sys.argv[1], sys.argv[2:]

def finals(name):
    rows = [r for r in csv.DictReader(open(f"{out}/{name}/trials.csv")) if r["method"] == "dagger"]
    last = max(int(r["iteration"]) for r in rows)
    return {int(r["trial"]): float(r["fresh_cost"]) for r in rows if int(r["iteration"]) == last}

def mean_se(xs):
    m = sum(xs) / len(xs)
    se = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1) / len(xs)) if len(xs) > 1 else float("nan")
    return m, se

base = finals(cells[0])
gm = {}
for name in cells:
    c = finals(name)
    logs = [math.log(v) for v in c.values()]
    gm[name] = math.exp(sum(logs) / len(logs))
    d, dse = mean_se([math.log(c[t] / base[t]) for t in base])
    print(f"{name}: DAgger final fresh cost, geometric mean {gm[name]:.1f} over {len(c)} trials; "
          f"log ratio to the current cell {d:+.3f} ± {dse:.3f}")
best = min(cells, key=lambda n: gm[n])
c = finals(best)
d, dse = mean_se([math.log(c[t] / base[t]) for t in base])
picked = best if best != cells[0] and gm[best] < 0.95 * gm[cells[0]] and d < -dse else cells[0]
print(f"lowest: {best}; picked: {picked}")
EOF
