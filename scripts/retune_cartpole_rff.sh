#!/usr/bin/env bash
# Second, pre-registered stage of choosing configs/cartpole_rff.toml's learner settings, with
# DAgger alone and on seeds no reported run uses. Written and committed before it was run.
#
# Why: the first stage (scripts/tune_cartpole_rff.sh: 5 trials, seed 0) found DAgger at 1.02x
# the expert, but the 30-trial run then had DAgger fail in 7-8 of 30 trials (mean 906 against
# the expert's 78): 5 trials were too few to see a failure rate of about a quarter. Only
# DAgger's own numbers prompted this stage; no DaD number enters it.
#
# Plan, fixed before any of its runs:
# - seed = 1000 (trials 0..9: streams disjoint from the reported seed-0 runs), 10 trials,
#   methods = ["dagger"], no references, the config's 10 DAgger iterations, authors' preset
#   (DaD is not run, so the preset does not matter).
# - cells: the current settings (f1000 b2.0 a1e-8) and four neighbours: alpha 1e-6,
#   2000 features, bandwidth 1.5, bandwidth 3.0; iLQR cap 300 throughout.
# - rule: pick the cell with the lowest mean over trials of DAgger's final best-so-far cost
#   (summary.txt's "best" for dagger); the current cell wins unless another is lower by more
#   than one standard error of the difference of the two cells' paired per-trial costs.
# - then: configs/cartpole_rff.toml takes the picked cell; scripts/reproduce.sh reruns the
#   30-trial, both-preset comparison on seed 0 (never seen by this stage), and the README
#   reports that run's verdict, whatever it is, beside the first run's.
#
# Usage: scripts/retune_cartpole_rff.sh [OUT]   (default results/retune_cartpole_rff); DAD=path
# runs another dad binary (default: target/release/dad, built first). Prints one line per cell
# and the paired comparisons with the current cell.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/retune_cartpole_rff}
if [ -z "${DAD:-}" ]; then
  cargo build --release --quiet --bin dad
  DAD=./target/release/dad
fi
cells=(
  "f1000_b2.0_a1e-8 1000 2.0 1e-8"
  "f1000_b2.0_a1e-6 1000 2.0 1e-6"
  "f2000_b2.0_a1e-8 2000 2.0 1e-8"
  "f1000_b1.5_a1e-8 1000 1.5 1e-8"
  "f1000_b3.0_a1e-8 1000 3.0 1e-8"
)
for cell in "${cells[@]}"; do
  read -r name f b a <<<"$cell"
  "$DAD" run configs/cartpole_rff.toml --quiet --out "$out/$name" \
    --set experiment.seed=1000 --set experiment.trials=10 \
    --set 'experiment.methods=["dagger"]' --set 'experiment.references=[]' \
    --set "learner.rff.features=$f" --set "learner.rff.bandwidth=$b" \
    --set "learner.rff.alpha=$a" >/dev/null
done
python3 - "$out" "${cells[@]}" <<'EOF'
import csv, math, sys

out, cells = sys.argv[1], [c.split()[0] for c in sys.argv[2:]]

def finals(name):
    rows = [r for r in csv.DictReader(open(f"{out}/{name}/trials.csv")) if r["method"] == "dagger"]
    last = max(int(r["iteration"]) for r in rows)
    return {int(r["trial"]): float(r["best_cost"]) for r in rows if int(r["iteration"]) == last}

def mean_se(xs):
    m = sum(xs) / len(xs)
    return m, math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1) / len(xs))

base = finals(cells[0])
best, best_mean = cells[0], mean_se(list(base.values()))[0]
for name in cells:
    c = finals(name)
    m, se = mean_se(list(c.values()))
    d, dse = mean_se([c[t] - base[t] for t in base])
    fails = sum(v > 1.5 * 78.0 for v in c.values())
    print(f"{name}: DAgger final best-so-far {m:.1f} ± {se:.1f} (trials above 117: {fails}/{len(c)}); "
          f"minus current {d:+.1f} ± {dse:.1f}")
    if name != cells[0] and d < -dse and m < best_mean:
        best, best_mean = name, m
print(f"picked: {best}")
EOF
