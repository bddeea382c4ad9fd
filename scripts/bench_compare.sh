#!/usr/bin/env bash
# Times one trial of `dad run` and the numpy reference of the same work
# (scripts/bench_reference.py) alternately, ROUNDS times each, and prints the ratios of the
# medians. Usage: scripts/bench_compare.sh [DAD_BINARY] [ROUNDS] [SCALE]
#   DAD_BINARY  default target/release/dad;  ROUNDS default 3;
#   SCALE       the share of the reference's work actually run (extrapolated), default 0.02
# The cartpole's expert is capped at one iteration in dad (its 370 iterations are serial and
# reported apart; the loops do not use it); numpy gets one BLAS thread and dad one worker, so
# both compare one core's work.
set -euo pipefail
DAD=${1:-target/release/dad}
ROUNDS=${2:-3}
SCALE=${3:-0.02}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1

dad_seconds() { # config, extra --set...
    local cfg=$1; shift
    local t0 t1
    rm -rf "${OUT:?}/$cfg"
    t0=$(date +%s.%N)
    "$DAD" run "configs/$cfg.toml" --set experiment.trials=1 "$@" --threads 1 --quiet --force \
        --out "$OUT/$cfg" >/dev/null
    t1=$(date +%s.%N)
    echo "$t1 - $t0" | bc -l
}

median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }

for system in cartpole helicopter; do
    extra=()
    [[ $system == cartpole ]] && extra=(--set controller.ilqr.expert_max_iterations=1)
    : >"$OUT/dad_$system" ; : >"$OUT/np_$system"
    for _ in $(seq "$ROUNDS"); do
        dad_seconds "$system" "${extra[@]}" >>"$OUT/dad_$system"
        python3 scripts/bench_reference.py "$system" --scale "$SCALE" | awk '/^seconds/ {print $2}' \
            >>"$OUT/np_$system"
    done
    d=$(median <"$OUT/dad_$system")
    n=$(median <"$OUT/np_$system")
    printf '%-10s dad %8.3f s   numpy %9.2f s   ratio %6.1fx\n' "$system" "$d" "$n" \
        "$(echo "$n / $d" | bc -l)"
done
