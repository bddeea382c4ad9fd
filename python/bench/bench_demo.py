"""The authors' DaD demo job from Python, in process, the arrays already in memory:
`dad.fit` (the Rust engine) against `reference.py` (the same job in plain NumPy), timed
alternately in one run; prints medians and the ratio.

    python python/bench/bench_demo.py [RUNS]      (default 30)

The job: 50 cartpole trajectories × 50 steps (`dad.demo_data()`, the data of `dad fit`'s
demo and of `cargo bench --bench dad_demo`), half held out for validation, 25 DaD
iterations, the authors' preset. Both do the initial fit and the 25 iterations on the same
split; `dad.fit` also computes its summary errors. The script first checks that both made
the same decisions (kept counts, selected iteration, validation errors to 1e-9).
"""

import statistics
import sys
import time

import numpy as np

import dad
import reference


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    xs, us, _ = dad.demo_data()
    fit = dad.fit(xs, us)
    tr, va = fit.train_index, fit.validation_index
    train, validation = (xs[tr], us[tr]), (xs[va], us[va])
    best, errors, kept, _ = reference.dad(train, validation)
    ours = np.asarray(fit._iterations["validation_error"][:-1], dtype=float)
    assert list(fit._iterations["kept"][1:]) == kept, "kept counts differ"
    assert best == fit.selected_iteration, "selected iterations differ"
    np.testing.assert_allclose(ours, errors, rtol=1e-9)
    t_dad, t_ref = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        dad.fit(xs, us)
        t1 = time.perf_counter()
        reference.dad(train, validation)
        t2 = time.perf_counter()
        t_dad.append(t1 - t0)
        t_ref.append(t2 - t1)
    md, mr = statistics.median(t_dad), statistics.median(t_ref)
    print(f"same decisions: kept {sum(kept)} pairs over 25 iterations, selected iteration {best}")
    print(f"| implementation | median of {runs} runs |")
    print("|---|---|")
    print(f"| `dad.fit` (Rust engine, in process) | {md * 1e3:.2f} ms |")
    print(f"| NumPy reference (`python/bench/reference.py`) | {mr * 1e3:.2f} ms |")
    print(f"ratio reference / dad.fit: {mr / md:.1f}×")
    # Where dad.fit's time goes: alone (warm caches), and without the DaD iterations.
    alone = median_ms(lambda: dad.fit(xs, us), runs)
    none = median_ms(lambda: dad.fit(xs, us, settings={"dad": {"iterations": 0}}), runs)
    print(f"dad.fit alone: {alone:.2f} ms; with 0 DaD iterations: {none:.2f} ms")


def median_ms(call, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


if __name__ == "__main__":
    main()
