#!/usr/bin/env bash
# docs/results.md and docs/figures/*.svg from result folders: the one command behind the
# results page. It runs what is missing — scripts/reproduce.sh (every paper config, 30
# paired trials, both DaD presets), the sensitivity runs, `dad diagnose`, the authors' demo
# over ten hold-outs, the cartpole's noise-free refits and the second tuning stage of
# configs/cartpole_rff.toml — keeping every finished folder under RESULTS, then writes the
# page from those folders alone. Run on finished folders it recomputes nothing, and the page
# it writes is the committed one byte for byte (the commit and run times it states are the
# runs', recorded beside them).
#
# Usage: scripts/results_page.sh [RESULTS]   (default results; about 45 min on 2 cores from
# nothing, seconds on finished folders). DAD=path runs another dad binary.
set -euo pipefail
cd "$(dirname "$0")/.."
res=${1:-results}
if [ -z "${DAD:-}" ]; then
  cargo build --release --quiet --bin dad --example demo_data
  DAD=./target/release/dad
fi
DEMO_DATA=${DEMO_DATA:-./target/release/examples/demo_data}
commit=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
[ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ] && commit="$commit+changes"
side="$res/page"
mkdir -p "$side"
# $side/timing.csv: one row per step that computed something (`step,seconds,commit,date`),
# replaced when the step computes again; a kept result keeps its row.
[ -f "$side/timing.csv" ] || echo "step,seconds,commit,date" >"$side/timing.csv"
once() { # once STEP MADE COMMAND...: runs COMMAND, timed, unless the file MADE exists
  local step=$1 made=$2
  shift 2
  [ -e "$made" ] && return 0
  local t0
  t0=$(date +%s)
  "$@"
  local row="$step,$(($(date +%s) - t0)),$commit,$(date -u +%Y-%m-%d)"
  { grep -v "^$step," "$side/timing.csv" || true; echo "$row"; } >"$side/timing.csv.tmp"
  mv "$side/timing.csv.tmp" "$side/timing.csv"
}
fit_once() { # fit_once OUT ARGS...: `dad fit ARGS --out OUT` unless OUT is finished
  local out=$1
  shift
  once "fit:$out" "$out/done" "$DAD" fit "$@" --quiet --out "$out"
}

# 1. The reproduction.
DAD=$DAD scripts/reproduce.sh "$res/reproduce" >/dev/null

# 2. Sensitivity to the arbitrary numbers (authors' preset, 30 paired trials).
sensitivity() {
  local name=$1 config=$2
  shift 2
  local sets=()
  for kv in "$@"; do sets+=(--set "$kv"); done
  once "sensitivity:$name" "$res/sensitivity/$name/done" \
    "$DAD" run "configs/$config.toml" --quiet --set experiment.trials=30 \
    --set "experiment.name=\"$name\"" "${sets[@]}" --out "$res/sensitivity/$name"
}
sensitivity helicopter_cap1e4 helicopter task.cost_cap=1e4
sensitivity baxter_cap1e4 baxter task.cost_cap=1e4
sensitivity helicopter_crash30 helicopter system.helicopter.crash_radius=30
sensitivity helicopter_full helicopter dad.iterations=25 learner.rff.features=1000

# 3. Why DaD's LQR fails, on the same data (5 trials, iteration 9).
diagnose() {
  local name=$1 config=$2
  shift 2
  once "diagnose:$name" "$side/diagnose_$name.txt" bash -c \
    '"$1" diagnose "configs/$2.toml" --iteration 9 "${@:4}" >"$3.tmp" && mv "$3.tmp" "$3"' \
    _ "$DAD" "$config" "$side/diagnose_$name.txt" "$@"
}
diagnose helicopter helicopter
diagnose helicopter_aligned helicopter --set 'dad.preset="aligned"'
diagnose helicopter_random_explore helicopter_random_explore
diagnose baxter baxter

# 4. The authors' demo: 50 trajectories (half held out for the authors' preset), 50 test ones,
#    ten hold-outs, three DaDs: the authors', this project's with the same hold-out, and
#    `dad fit`'s default.
demo="$side/demo.csv"
[ -f "$demo" ] || "$DEMO_DATA" "$demo" 0 50 >/dev/null
for s in 0 1 2 3 4 5 6 7 8 9; do
  fit_once "$side/demo/authors/$s" --data "$demo" --set "fit.seed=$s" --set 'dad.preset="authors"'
  fit_once "$side/demo/aligned_holdout/$s" --data "$demo" --set "fit.seed=$s" \
    --set 'dad.preset="aligned"' --set 'dad.validation="holdout"'
  fit_once "$side/demo/default/$s" --data "$demo" --set "fit.seed=$s"
done

# 5. The linear cartpole's DaD refits on noise-free data: trial 0's ten initial roll-outs.
cart="$res/cartpole_noise_free"
once cartpole_noise_free "$cart/run/done" \
  "$DAD" run configs/cartpole.toml --quiet --save-trajectories --set experiment.trials=1 \
  --set 'experiment.methods=["dagger"]' --set 'experiment.references=[]' \
  --set 'system.cartpole.transition_noise_std=[0.0, 0.0, 0.0, 0.0]' --out "$cart/run"
python3 - "$cart/run/trajectories.csv" "$cart/initial.csv" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
keep = [r for r in rows if r["method"] == "initial" and r["trial"] == "0"]
with open(sys.argv[2], "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=[k for k in rows[0] if k not in ("trial", "method", "iteration")], extrasaction="ignore")
    w.writeheader()
    w.writerows(keep)
EOF
for p in authors aligned; do
  fit_once "$cart/fit_$p" --data "$cart/initial.csv" --set "dad.preset=\"$p\"" \
    --set 'dad.validation="train"'
done

# 6. The second, pre-registered tuning stage of configs/cartpole_rff.toml (DAgger alone).
once retune_cartpole_rff "$side/retune.txt" bash -c \
  'DAD="$1" scripts/retune_cartpole_rff.sh "$2" >"$3.tmp" && mv "$3.tmp" "$3"' \
  _ "$DAD" "$res/retune_cartpole_rff" "$side/retune.txt"

# 6b. The helicopter's RFF learner for DAgger alone (pre-registered; its pick is in the configs).
once tune_helicopter_rff "$side/tune_helicopter.txt" bash -c \
  'DAD="$1" scripts/tune_helicopter_rff.sh "$2" >"$3.tmp" && mv "$3.tmp" "$3"' \
  _ "$DAD" "$res/tune_helicopter_rff" "$side/tune_helicopter.txt"

# 7. The positive control: DaD's multi-step prediction on open-loop data (pre-registered).
once positive_control "$res/positive_control/REPORT.md" \
  env DAD="$DAD" scripts/positive_control.sh "$res/positive_control"

# 8. `dad fit`'s default on data this project did not make: Gymnasium logs of five
#    environments, both learners (python/examples/gym_fits.py; needs the Python package with
#    Gymnasium and MuJoCo: PYTHON=path/to/venv/bin/python).
py=${PYTHON:-python3}
if "$py" -c "import dad, gymnasium, mujoco" 2>/dev/null; then
  once gym_fits "$side/gym_fits.md" bash -c \
    '{ "$1" python/examples/gym_fits.py "$2" || true; } >"$3.tmp" && mv "$3.tmp" "$3"' \
    _ "$py" "$res/gym_fits" "$side/gym_fits.md"
fi

# The page.
"$DAD" report "$res/reproduce" --out "$side/report.md" --figures docs/figures >/dev/null
"$DAD" report "$res/sensitivity" --out "$side/sensitivity.md" --figures "$side/sensitivity_figures" >/dev/null
python3 - "$res" "$side" <<'EOF' >docs/results.md.tmp
import csv, os, sys

res, side = sys.argv[1], sys.argv[2]
out = []
p = out.append

def section(path, heading):
    """The lines of `path` from `heading` to the next heading of its level."""
    lines = open(path).read().splitlines()
    level = heading.split(" ")[0]
    start = next(i for i, l in enumerate(lines) if l.startswith(heading))
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith(level + " ")), len(lines))
    return lines[start:end]

timing = list(csv.DictReader(open(f"{res}/reproduce/timing.csv")))
commits = sorted({r["commit"] for r in timing})
dates = sorted({r["date"] for r in timing})
total = sum(int(r["seconds"]) for r in timing)
p("# Results")
p("")
p("<!-- Generated by scripts/results_page.sh from the result folders; do not edit. -->")
p("")
p("What `dad` measures when it runs the paper's experiments: every claim of the paper judged by a rule")
p("stated before the runs, the numbers behind each verdict, the figures, and the checks around them.")
p("")
p("**How this page was made.** `scripts/results_page.sh` runs `scripts/reproduce.sh` (every paper")
p("config at 30 paired trials, once with the authors' DaD and once with this project's variant) and")
p("the smaller runs of the later sections, keeping finished folders, then writes this page and")
p("`docs/figures/` from those folders alone. The runs were made on commit " + ", ".join(f"`{c}`" for c in commits))
p(f"({', '.join(dates)}) on a machine with {os.cpu_count()} cores; the reproduction took {total} s")
steps = list(csv.DictReader(open(f"{side}/timing.csv")))
side_s = sum(int(r["seconds"]) for r in steps)
side_commits = ", ".join(f"`{c}`" for c in sorted({r["commit"] for r in steps}))
p(f"({total / 60:.1f} min) of wall time, config by config below, and the runs of the later")
p(f"sections {side_s} s ({side_commits}; step by step in `results/page/timing.csv`):")
p("")
p("| preset | config | trials | wall time (s) |")
p("|---|---|---|---|")
for r in timing:
    p(f"| {r['preset']} | `configs/{r['config']}.toml` | {r['trials']} | {r['seconds']} |")
p("")
p("The verdict rule (docs/method.md, \"Verdicts\"), stated before any of these runs: the final fresh")
p("cost of the returned policy, paired by trial; a two-sided Wilcoxon signed-rank test on the per-trial")
p("log ratios, Holm-adjusted over the claims table, at α = 0.05; a geometric-mean ratio within")
p("[0.95, 1.05] is no practical difference whatever p says; fewer than 30 trials is underpowered;")
p("whether a trial found a stable policy is tested apart from cost (McNemar). The figures show the")
p("geometric mean over trials with its 95 % interval, on a log axis: the scale of the verdicts.")
p("")
# The report's figure links are relative to its own folder; this page's are relative to docs/.
link = os.path.relpath("docs/figures", side) + "/"
report = open(f"{side}/report.md").read().replace(link, "figures/").splitlines()
p("\n".join(report[1:]).strip())  # without the report's own title
p("")
p("## Sensitivity to the arbitrary numbers")
p("")
p("The same comparisons with the cost cap, the crash radius, or the authors' DaD and feature counts")
p("changed (authors' preset, 30 paired trials; `dad run CONFIG --set experiment.trials=30 --set")
p("KEY=VALUE`, then `dad report`):")
p("")
changes = {
    "helicopter_cap1e4": "`task.cost_cap=1e4`",
    "baxter_cap1e4": "`task.cost_cap=1e4`",
    "helicopter_crash30": "`system.helicopter.crash_radius=30`",
    "helicopter_full": "`dad.iterations=25`, `learner.rff.features=1000`",
}
for l in section(f"{side}/sensitivity.md", "## Overview")[2:]:
    cells = l.split(" | ")
    if l.startswith("| experiment"):
        l = l.replace("| experiment |", "| experiment | change |", 1)
    elif l.startswith("|---"):
        l = "|---" + l
    elif l.startswith("| ") and cells[0][2:] in changes:
        l = l.replace(f"| {cells[0][2:]} |", f"| {cells[0][2:]} | {changes[cells[0][2:]]} |", 1)
    p(l)
p("")
p("## Why DaD's LQR fails on the helicopter and the arm, on the same data")
p("")
p("`dad diagnose CONFIG --iteration 9` fits each method's own iteration-9 data set three ways — plain,")
p("DaD, and DaD with synthetic pairs from the exploration roll-outs only (`dad.sources = \"exploration\"`)")
p("— and puts each fit's LQR on the true linearisation at the goal (5 trials, the shipped configs):")
for name, what in [("helicopter", "`configs/helicopter.toml` (authors' preset)"),
                   ("helicopter_aligned", "`configs/helicopter.toml` with `--set 'dad.preset=\"aligned\"'`"),
                   ("helicopter_random_explore", "`configs/helicopter_random_explore.toml` (authors' preset)"),
                   ("baxter", "`configs/baxter.toml` (authors' preset)")]:
    p("")
    p(f"{what}:")
    p("")
    p("```text")
    p(open(f"{side}/diagnose_{name}.txt").read().rstrip())
    p("```")
p("")
p("## The authors' DaD demo, ten hold-outs")
p("")
p("The authors' demo job (docs/method.md, \"The authors' demo job\"): 50 cartpole trajectories × 50")
p("steps and 50 more for testing (`cargo run --release --example demo_data -- demo.csv 0 50`), fitted")
p("by `dad fit --set fit.seed=S` for S = 0…9 with the authors' DaD (`--set 'dad.preset=\"authors\"'`:")
p("half held out, their offset error selects), this project's variant on the same hold-out")
p("(`--set 'dad.preset=\"aligned\"' --set 'dad.validation=\"holdout\"'`), and `dad fit`'s default (the")
p("aligned preset, selecting on the training trajectories). Each cell is the DaD model's multi-step")
p("test error over the initial model's; for the authors' preset also the selected iteration and the")
p("ratio of their own validation error, which selected it:")
p("")
p("| fit.seed | authors: selected iteration | authors: own validation error, dad / initial | authors: test error, dad / initial | aligned, same hold-out | aligned (default) |")
p("|---|---|---|---|---|---|")

def summary(d):
    return {(r["model"], r["set"]): float(r["error"]) for r in csv.DictReader(open(f"{d}/summary.csv"))}

def fit_rows(d):
    return list(csv.DictReader(open(f"{d}/fit.csv")))

ratios = {"authors": [], "aligned_holdout": [], "default": []}
for s in range(10):
    cells = []
    for kind in ["authors", "aligned_holdout", "default"]:
        d = f"{side}/demo/{kind}/{s}"
        e = summary(d)
        r = e[("dad", "test")] / e[("initial", "test")]
        ratios[kind].append(r)
        if kind == "authors":
            rows = fit_rows(d)
            errs = [float(x["validation_error"]) for x in rows]
            best = min((v, i) for i, v in enumerate(errs) if v == v)[1]
            cells += [str(best), f"{errs[best] / errs[0]:.3f}"]
        cells.append(f"{r:.3f}")
    p(f"| {s} | " + " | ".join(cells) + " |")
p("| mean | | | " + " | ".join(f"{sum(v) / len(v):.3f}" for v in ratios.values()) + " |")
p("")
p("## The linear cartpole: DaD's refits on noise-free data")
p("")
p("With the linear learner no policy swings the pole up, and DaD usually returns its initial model.")
p("This is not the transition noise: with the noise off (trial 0's ten initial roll-outs of")
p("`configs/cartpole.toml` with `system.cartpole.transition_noise_std` zero, fitted by `dad fit --set")
p("'dad.validation=\"train\"'` under each preset), the aligned multi-step error on the training")
p("roll-outs of each refit (`fit.csv`'s `validation_aligned_error`; iteration 0 is the initial model):")
p("")
fits = {q: fit_rows(f"{res}/cartpole_noise_free/fit_{q}") for q in ["authors", "aligned"]}
n = max(len(v) for v in fits.values())
p("| DaD iteration | authors | aligned |")
p("|---|---|---|")
for i in list(range(min(6, n))) + [n - 1]:
    def cell(q):
        if i >= len(fits[q]):
            return ""
        v = float(fits[q][i]["validation_aligned_error"])
        return "not evaluated (the authors' last refit)" if v != v else f"{v:.3f}"
    p(f"| {fits['authors'][i]['iteration'] if i < len(fits['authors']) else i} | {cell('authors')} | {cell('aligned')} |")
p("")
p("## A positive control: DaD on open-loop data")
p("")
p("Where DaD's theory says it should help: models learned from open-loop data alone (DAgger")
p("iteration 0, the exploration policy's state-independent commands) and judged on held-out")
p("open-loop trajectories. `scripts/positive_control.sh`, committed before its runs, fixes the six")
p("cases (the cartpole with u = 0 from spread states and under random forces, ridge and RFF; the")
p("helicopter under random controls about the trim, RFF; the Erratic without its hidden lag and")
p("slip, ridge), 30 trials each, both presets, and the reading: DaD helps in a case when its test")
p("error is **better** than the plain fit of the same data — `dagger_half` under the authors'")
p("preset, `dagger` under the aligned one. The table (`dad report`'s held-out multi-step error,")
p("Holm over it):")
p("")
helps, cases = [], []
for l in section(f"{res}/positive_control/REPORT.md", "## Held-out multi-step error")[4:]:
    p(l)
    cells = [c.strip() for c in l.strip("|").split(" | ")]
    if l.startswith("| positive_") and len(cells) == 5:
        matched = cells[4] if cells[1] == "authors" else cells[3]
        cases.append(f"`{cells[0].removeprefix('positive_')}` ({cells[1]})")
        if matched.endswith("**better**"):
            helps.append(f"`{cells[0].removeprefix('positive_')}` ({cells[1]})")
p("")
# The loop's DaD-against-DAgger claims (2a, 2a (RFF), 3a): is any reproduced?
loop_rows = [l for l in report if l.startswith(("| 2a |", "| 2a (RFF) |", "| 3a |"))]
loop_better = [l for l in loop_rows if l.rstrip().endswith("**reproduced** |")]
if helps and not loop_better:
    p("By the reading fixed in the script, DaD helps in " + ", ".join(helps) + ", while none of the")
    p("loop's DaD-against-DAgger claims above (2a, 2a with RFF, 3a) is reproduced under either")
    p("preset: where DaD fails in the DAgger loop, the failure is located in the loop — the")
    p("closed-loop data and the controller's use of the model — not in DaD's multi-step learning")
    p(f"as such, for the system where it helps here. In the other {len(cases) - len(helps)} of the")
    p(f"{len(cases)} cases DaD does not predict better than the plain fit even on open-loop data:")
    p("there the null result is about DaD itself on these systems.")
elif helps:
    p("By the reading fixed in the script, DaD helps in " + ", ".join(helps) + ", and some of the")
    p("loop's DaD-against-DAgger claims above are reproduced too.")
else:
    p("By the reading fixed in the script, DaD helps in none of the cases: a finding about DaD itself")
    p("on these systems, not about the loop around it.")
p("")
p("## `dad fit`'s default on other people's data")
p("")
p("`dad fit` and `dad.fit` default to the aligned preset, whose selection keeps the initial model")
p("among the candidates on the selection set (the training trajectories). Whether that carries over")
p("to held-out data was checked on Gymnasium logs of five environments, with the rule written in")
p("`python/examples/gym_fits.py` before it ran (60 trajectories × 50 steps, smoothed random")
p("exploration, seed 0, the last 20 held out; the default passes when no DaD / initial test-error")
p("ratio exceeds 1.05; the authors' preset shown beside it):")
p("")
gym = f"{side}/gym_fits.md"
if os.path.exists(gym):
    p(open(gym).read().strip())
else:
    p("Not run here: it needs the Python package with Gymnasium and MuJoCo ([python](python.md)).")
p("")
p("## How `configs/cartpole_rff.toml`'s learner was chosen")
p("")
p("Fig. 2 cannot test the paper's claim with the linear learner (no policy swings up), so")
p("`configs/cartpole_rff.toml` is the same cartpole with random Fourier features, its settings chosen")
p("with DAgger alone before any DaD run on them: a first stage over features, bandwidth and α")
p("(`scripts/tune_cartpole_rff.sh`, 5 trials, seed 0), then a second stage written and committed")
p("before it ran (`scripts/retune_cartpole_rff.sh`: seed 1000, 10 trials, five cells, a pick rule")
p("fixed in advance, no DaD number in it). The second stage's output:")
p("")
p("```text")
p(open(f"{side}/retune.txt").read().rstrip())
p("```")
p("")
p("## How the helicopter's RFF learner was chosen")
p("")
p("The RFF helicopter's learner had never been tuned. `scripts/tune_helicopter_rff.sh`, committed")
p("before its runs, tunes it for DAgger alone with the cartpole's protocol: seed 1000, 10 trials,")
p("24 cells (features × bandwidth × α), the final fresh cost on the log scale, and a pick rule")
p("fixed in advance (the lowest geometric mean replaces the old cell only when it is below 0.95×")
p("it and lower by more than one standard error of the paired log ratios). The pick went into")
p("the three RFF helicopter configs, and the claims above are the confirmatory runs on seed 0.")
p("Its output:")
p("")
p("```text")
p(open(f"{side}/tune_helicopter.txt").read().rstrip())
p("```")
p("")

# Threats to validity: each objection, the experiment that answers it, and what it found.
def claim(figure, preset):
    row = next((l for l in report if l.startswith(f"| {figure} |") and f"| {preset} |" in l), None)
    return row.rstrip().rstrip("|").strip().split("| ")[-1].strip() if row else "not run"

def verdicts(figures):
    return "; ".join(f"{f}: {claim(f, 'authors')} (authors), {claim(f, 'aligned')} (aligned)" for f in figures)

p("## Threats to validity")
p("")
p("Each objection a referee could raise against the verdicts, the experiment on this page that")
p("answers it, the command, and what it found (the verdicts are the tables' own words):")
p("")
p("| objection | answered by | command | outcome |")
p("|---|---|---|---|")
p("| The statistics count crashes as raw cost differences, test ~20 verdicts uncorrected, and call"
  " tiny differences effects | the verdict rule: Wilcoxon on log ratios, Holm over the table, the"
  " ±5 % band, stability by McNemar | `dad report` | "
  + verdicts(["2a", "3a"]) + " |")
p("| The helicopter's RFF learner was never tuned | its tuning for DAgger alone, then the 30-trial"
  " runs on seed 0 | `scripts/tune_helicopter_rff.sh`, `scripts/reproduce.sh` | "
  + verdicts(["3a", "6a", "6b"]) + " |")
p("| DaD may fail in the loop, not as a multi-step learner | the positive control on open-loop data |"
  " `scripts/positive_control.sh` | DaD predicts better than the plain fit of the same data in "
  + (", ".join(helps) if helps else "no case") + f" of {len(cases)} cases |")
p("| DaD's selection may pick models worse than the plain fit on other data | `dad fit`'s default on"
  " the demo and on five Gymnasium environments | `python python/examples/gym_fits.py` | "
  + (open(gym).read().strip().splitlines()[-1] if os.path.exists(gym) else "not run here") + " |")
p("| The controller's view: DaD's models may fail only at the linearisation point LQR uses |"
  " `dad diagnose` (A[p,p], the true and the claimed spectral radius) | `dad diagnose CONFIG"
  " --iteration 9` | the tables of the diagnosis section above; the variants (position-free"
  " inputs, other linearisations) are not run yet |")
p("| The loop's regime differs from the paper's (DAgger-only is always stable here) | a map of the"
  " regimes over roll-out counts, noise and start radius | not run yet | — |")
p("| DaD's own knobs come from the authors' 4-D demo | a sweep over segment length, power filter"
  " and iterations | not run yet | — |")
print("\n".join(out))
EOF
mv docs/results.md.tmp docs/results.md
echo "docs/results.md"
python3 scripts/readme_tables.py "$side/report.md"
