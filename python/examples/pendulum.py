"""Gymnasium's Pendulum-v1 logged, fit without and with DaD, the multi-step error per
horizon on held-out trajectories — and the same from the command line on the CSV, to show
that the two agree.

    pip install ./python gymnasium matplotlib      # matplotlib optional
    python python/examples/pendulum.py [OUT]       # default results/pendulum-python

Writes OUT/pendulum.csv (the logged data), OUT/horizon.csv (Python's curves) and, with
matplotlib, OUT/horizon.png; then runs `dad fit` and `dad eval` (the binary at
target/release/dad, or $DAD_BIN) on the CSV and prints the largest difference between the
CLI's horizon.csv and Python's curve.
"""

import os
import pathlib
import subprocess
import sys

import numpy as np

import dad

ROOT = pathlib.Path(__file__).resolve().parents[2]


def horizon_errors(model, states, controls):
    """Mean over trajectories of ‖x_k − x̂_k‖ for k = 1 … T (the CLI's horizon.csv `error`)."""
    errs = [np.linalg.norm(model.rollout(x[0], u)[1:] - x[1:], axis=1) for x, u in zip(states, controls)]
    return np.mean(errs, axis=0)


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "results" / "pendulum-python")
    out.mkdir(parents=True, exist_ok=True)
    log = dad.gym.log("Pendulum-v1", trajectories=60, steps=60, policy="smoothed", seed=0,
                      split={"validation": 20, "test": 20})
    train, val, test = log.part("train"), log.part("validation"), log.part("test")
    fit = dad.fit(*train, validation=val, test=test)
    print(fit)
    print(f"multi-step test error: initial {fit.error('initial', 'test'):.4f}, "
          f"DaD {fit.error('dad', 'test'):.4f} (selected DaD iteration {fit.selected_iteration})")
    curves = {name: horizon_errors(m, *test) for name, m in (("initial", fit.initial), ("dad", fit.dad))}
    horizons = np.arange(1, len(curves["dad"]) + 1)
    rows = ["horizon,initial,dad"] + [f"{h},{a!r},{b!r}" for h, a, b in zip(horizons, curves["initial"], curves["dad"])]
    (out / "horizon.csv").write_text("\n".join(rows) + "\n")
    try:
        import matplotlib  # noqa: PLC0415

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: PLC0415

        fig, ax = plt.subplots(figsize=(6, 4))
        for name, curve in curves.items():
            ax.plot(horizons, curve, label=f"{name} model")
        ax.set_xlabel("horizon k (steps)")
        ax.set_ylabel("mean ‖x_k − x̂_k‖ on test trajectories")
        ax.set_yscale("log")
        ax.legend()
        ax.set_title("Pendulum-v1: multi-step error per horizon")
        fig.tight_layout()
        fig.savefig(out / "horizon.png", dpi=120)
        print(f"figure: {out / 'horizon.png'}")
    except ImportError:
        print("matplotlib not installed: no figure (the curves are in horizon.csv)")

    # The same from the command line.
    log.write_csv(out / "pendulum.csv")
    binary = pathlib.Path(os.environ.get("DAD_BIN", ROOT / "target" / "release" / "dad"))
    if not binary.exists():
        print(f"{binary}: no dad binary (cargo build --release); skipping the CLI comparison")
        return
    run = lambda *a: subprocess.run([str(binary), *map(str, a)], check=True, capture_output=True, text=True)
    run("fit", "--data", out / "pendulum.csv", "--out", out / "fit", "--force", "--quiet")
    worst = 0.0
    for name in ("initial", "dad"):
        run("eval", "--model", out / "fit" / f"{name}.model.json", "--data", out / "pendulum.csv",
            "--split", "test", "--out", out / f"eval-{name}", "--force")
        lines = (out / f"eval-{name}" / "horizon.csv").read_text().splitlines()[1:]
        cli = np.array([float(line.split(",")[1]) for line in lines])
        worst = max(worst, float(np.max(np.abs(cli - curves[name]) / np.abs(curves[name]))))
    print(f"CLI (dad fit + dad eval on {out / 'pendulum.csv'}) vs Python: largest relative "
          f"difference of the horizon curves {worst:.2e}")


if __name__ == "__main__":
    main()
