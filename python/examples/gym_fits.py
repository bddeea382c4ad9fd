"""Does `dad.fit`'s default ever return a DaD model worse than the plain one, on data this
project did not make? Gymnasium logs of five environments, both learners.

The check, fixed before it ran: for each environment, 60 trajectories × 50 steps logged with
`dad.gym.log(env, 60, 50, policy="smoothed", seed=0, split={"test": 20})` (the last 20 held
out); `dad.fit` on the other 40 at its default settings (`dad fit`'s: the aligned preset,
selecting on the training trajectories) with `learner="ridge"` and `learner="rff"`; the DaD
model's multi-step test error over the initial (plain) model's. The default passes when no
ratio exceeds 1.05. The authors' preset on the same data is printed beside it for context.

Usage: python python/examples/gym_fits.py [OUT]   (writes OUT/gym_fits.csv, default
results/gym_fits; needs `pip install "./python[gym]" "gymnasium[mujoco]"` for the MuJoCo ones).
Prints a Markdown table and exits 1 when the default fails the check.
"""

import csv
import os
import sys

import dad

ENVS = ["Pendulum-v1", "MountainCarContinuous-v0", "InvertedPendulum-v5", "Reacher-v5", "HalfCheetah-v5"]
LEARNERS = ["ridge", "rff"]
LIMIT = 1.05


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "results/gym_fits"
    os.makedirs(out, exist_ok=True)
    rows = []
    for env in ENVS:
        log = dad.gym.log(env, 60, 50, policy="smoothed", seed=0, split={"test": 20})
        train, test = log.part("train"), log.part("test")
        n = len(train[0][0][0])
        for learner in LEARNERS:
            for preset in ["aligned", "authors"]:
                settings = None if preset == "aligned" else {"dad": {"preset": "authors"}}
                fit = dad.fit(*train, learner=learner, test=test, settings=settings)
                initial, with_dad = fit.error("initial", "test"), fit.error("dad", "test")
                rows.append(
                    {
                        "env": env,
                        "n": n,
                        "learner": learner,
                        "preset": preset + (" (default)" if settings is None else ""),
                        "initial_test_error": initial,
                        "dad_test_error": with_dad,
                        "ratio": with_dad / initial,
                    }
                )
    with open(os.path.join(out, "gym_fits.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print("| environment | n | learner | preset | initial test error | DaD test error | DaD / initial |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['env']} | {r['n']} | {r['learner']} | {r['preset']} | {r['initial_test_error']:.4g} "
            f"| {r['dad_test_error']:.4g} | {r['ratio']:.3f} |"
        )
    worst = max(r["ratio"] for r in rows if r["preset"].endswith("(default)"))
    print(f"\nlargest DaD / initial at the default settings: {worst:.3f} (limit {LIMIT})")
    return 0 if worst <= LIMIT else 1


if __name__ == "__main__":
    sys.exit(main())
