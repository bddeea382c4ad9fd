#!/usr/bin/env bash
# Times whole `dad run`s of one config with several dad binaries, alternating (round 1: every
# binary once, round 2: again, ...), so that a noisy shared machine loads them alike; prints
# wall and user seconds per run and, per binary, the sums and the ratio of the first binary's
# sums to each one's. Use it to compare a commit with an older one side by side.
# Usage: scripts/bench_binaries.sh CONFIG ROUNDS BINARY... [-- EXTRA dad run ARGUMENTS]
# e.g.   scripts/bench_binaries.sh configs/baxter.toml 2 /tmp/dad-old target/release/dad
set -euo pipefail
cfg=$1
rounds=$2
shift 2
bins=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  bins+=("$1")
  shift
done
[ "${1:-}" = "--" ] && shift
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
declare -A wall user
for b in "${bins[@]}"; do wall[$b]=0; user[$b]=0; done
for r in $(seq "$rounds"); do
  for b in "${bins[@]}"; do
    rm -rf "${out:?}/run"
    /usr/bin/time -f "%e %U" -o "$out/time" "$b" run "$cfg" --quiet --force --out "$out/run" "$@" \
      >/dev/null
    read -r w u <"$out/time"
    echo "round $r  $b  wall $w s  user $u s"
    wall[$b]=$(echo "${wall[$b]} + $w" | bc -l)
    user[$b]=$(echo "${user[$b]} + $u" | bc -l)
  done
done
first=${bins[0]}
for b in "${bins[@]}"; do
  printf '%s: wall %.1f s, user %.1f s; %s / this: wall %.2fx, user %.2fx\n' "$b" "${wall[$b]}" \
    "${user[$b]}" "$first" "$(echo "${wall[$first]} / ${wall[$b]}" | bc -l)" \
    "$(echo "${user[$first]} / ${user[$b]}" | bc -l)"
done
