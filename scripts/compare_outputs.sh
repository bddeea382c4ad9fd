#!/usr/bin/env bash
# Byte-compares what two `dad` binaries write: a small run of every shipped config
# (2 trials, 2 DAgger iterations, short horizons), a small sweep, `dad fit`/`eval`/`predict`/
# `simulate` on a demo file, `list`, `validate`, every `--help`, and a few bad inputs (their
# stderr and exit code). Only the `seconds` column of trials.csv (wall time) is dropped.
#
#   scripts/compare_outputs.sh BEFORE AFTER [WORKDIR]
#
# BEFORE and AFTER are `dad` binaries (e.g. a build of the commit before a refactor and
# target/release/dad). Exit 0 when every output is identical, 1 with the differing files.
set -uo pipefail
before=${1:?usage: compare_outputs.sh BEFORE AFTER [WORKDIR]}
after=${2:?usage: compare_outputs.sh BEFORE AFTER [WORKDIR]}
work=${3:-$(mktemp -d)}
repo=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$work"
# Both run as `dad` (clap's usage lines name the binary).
for side in before after; do
    mkdir -p "$work/bin-$side"
    cp "${!side}" "$work/bin-$side/dad"
done
before=$work/bin-before/dad
after=$work/bin-after/dad

# The same demo data set for both (the authors' 50 trajectories, seed 0, 20 test ones),
# written once per WORKDIR by the `demo_data` example ($DEMO_DATA: a built one).
demo="$work/demo.csv"
if [ ! -f "$demo" ]; then
    if [ -n "${DEMO_DATA:-}" ]; then
        "$DEMO_DATA" "$demo" 0 20 >/dev/null
    else
        (cd "$repo" && cargo run --quiet --release --example demo_data -- "$demo" 0 20 >/dev/null)
    fi || { echo "cannot write the demo data" >&2; exit 2; }
fi

small=(--set experiment.trials=2 --set experiment.iterations=2 --set task.horizon=30
    --set dad.iterations=3)

# run LABEL ARGS...: stdout, stderr and the exit code of `dad ARGS` in $out/LABEL.*
run() {
    local label=$1
    shift
    (cd "$out" && "$bin" "$@" >"$out/$label.stdout" 2>"$out/$label.stderr"
        echo $? >"$out/$label.rc")
}

for side in before after; do
    bin=${!side}
    out="$work/$side"
    rm -rf "$out"
    mkdir -p "$out"
    cp -r "$repo/configs" "$out/configs"
    cp "$demo" "$out/demo.csv"
    for cfg in "$repo"/configs/*.toml; do
        name=$(basename "$cfg" .toml)
        run "run-$name" run "configs/$name.toml" --out "res/$name" --threads 2 "${small[@]}"
        run "validate-$name" validate "configs/$name.toml"
    done
    run run-default run --out res/default --threads 1 "${small[@]}" --save-trajectories
    run run-again run --out res/default --threads 1 "${small[@]}" --save-trajectories
    run sweep sweep configs/cartpole.toml --seeds 0..2 --grid dad.iterations=2,3 --out res/sweep \
        --threads 2 --set experiment.trials=1 --set experiment.iterations=2 --set task.horizon=20
    run merge merge res/sweep
    run list list
    run fit fit --data demo.csv --out res/fit --set dad.iterations=5
    run fit-rff fit --data demo.csv --out res/fit-rff --learner rff --set dad.iterations=3 \
        --set learner.rff.features=20
    run eval eval --model res/fit/dad.model.json --data demo.csv --out res/eval
    run eval-test eval --model res/fit-rff/initial.model.json --data demo.csv --split test
    run predict predict --model res/fit/dad.model.json --data demo.csv
    run simulate simulate --system cartpole --data demo.csv
    run report report res/cartpole res/erratic res/helicopter --out res/REPORT.md
    run plot plot res/default --out res/plots
    run diagnose diagnose configs/helicopter_linear.toml "${small[@]}"
    run diagnose-bad diagnose configs/cartpole_rff.toml
    # Bad input: the message and the exit code.
    run bad-key run configs/cartpole.toml --set learner.ridge.lamda=1 --out res/bad
    run bad-value run configs/cartpole.toml --set task.horizon=0 --out res/bad
    run bad-kind validate configs/cartpole.toml --set learner.gp.x=1
    run bad-threads run configs/cartpole.toml --threads 0 --out res/bad
    run bad-data fit --data configs/cartpole.toml --out res/bad-fit
    run bad-model eval --model demo.csv --data demo.csv
    run bad-split eval --model res/fit/dad.model.json --data demo.csv --split nope
    run bad-sweep sweep configs/cartpole.toml --grid nope --out res/bad-sweep
    run bad-merge merge res/nope
    run help --help
    for c in run list validate sweep merge fit eval predict simulate report diagnose plot; do
        run "help-$c" "$c" --help
    done
    # Wall time is not an output: drop trials.csv's last column (`seconds`).
    find "$out/res" -name trials.csv | while read -r f; do
        cut -d, -f1-11 "$f" >"$f.noseconds" && rm "$f"
    done
    find "$out/res" -name '*.lock*' -delete
done

status=0
if ! diff -r "$work/before" "$work/after" >"$work/diff.txt"; then
    status=1
    echo "DIFFERENT (see $work/diff.txt):"
    grep -E '^(diff|Only in|Files)' "$work/diff.txt" | head -40
else
    n=$(find "$work/after" -type f | wc -l)
    echo "identical: $n files ($work/before vs $work/after)"
fi
exit $status
