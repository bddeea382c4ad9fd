"""The authors' DaD demo job from Python, in process, the arrays already in memory:
`dad.fit` (the Rust engine) against `reference.py` (the same job in plain NumPy), timed
alternately in one run; prints medians and the ratio. When scikit-learn is installed, the
same job with scikit-learn's `Ridge` as the fit (`reference.SklearnRidge`) is timed in the
script too (5 runs, after the loop), for context: the ratio that counts is the one to the
faster NumPy reference.

    python python/bench/bench_demo.py [RUNS] [--baseline DIR]      (RUNS default 30)

`--baseline DIR` also times another build of the package (DIR: a copy of its `dad` folder,
with its compiled `_dad` module, e.g. an earlier commit's), loaded beside this one under
another name and timed in the same loop, each call right after a reference run as ours are.

The job: 50 cartpole trajectories × 50 steps (`dad.demo_data()`, the data of `dad fit`'s
demo and of `cargo bench --bench dad_demo`), half held out for validation, 25 DaD
iterations, the authors' preset. Both do the initial fit and the 25 iterations on the same
split; `dad.fit` also computes its summary errors. The script first checks that both made
the same decisions (kept counts, selected iteration, validation errors to 1e-9).
"""

import importlib.util
import statistics
import sys
import time

import numpy as np

import dad

import reference

# The job is the authors' demo: their DaD exactly (dad.fit's default is this project's variant).
AUTHORS = {"dad": {"preset": "authors"}}

try:
    import sklearn  # noqa: F401

    SKLEARN = True
except ImportError:
    SKLEARN = False


def load_baseline(folder):
    """The package in `folder` (its `__init__.py` and `_dad` module) as module `dad_baseline`."""
    spec = importlib.util.spec_from_file_location(
        "dad_baseline", f"{folder}/__init__.py", submodule_search_locations=[folder]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules["dad_baseline"] = module
    spec.loader.exec_module(module)
    return module


def main():
    args = sys.argv[1:]
    baseline = None
    if "--baseline" in args:
        at = args.index("--baseline")
        baseline = load_baseline(args[at + 1])
        del args[at : at + 2]
    runs = int(args[0]) if args else 30
    xs, us, _ = dad.demo_data()
    fit = dad.fit(xs, us, settings=AUTHORS)
    tr, va = fit.train_index, fit.validation_index
    train, validation = (xs[tr], us[tr]), (xs[va], us[va])
    best, errors, kept, _ = reference.dad(train, validation)
    ours = np.asarray(fit._iterations["validation_error"][:-1], dtype=float)
    assert list(fit._iterations["kept"][1:]) == kept, "kept counts differ"
    assert best == fit.selected_iteration, "selected iterations differ"
    np.testing.assert_allclose(ours, errors, rtol=1e-9)
    if baseline is not None:
        theirs = baseline.fit(xs, us, settings=AUTHORS)
        assert repr(theirs.summary) == repr(fit.summary), "the baseline's errors differ"
    if SKLEARN:
        sk = reference.dad(train, validation, learner=reference.SklearnRidge)
        assert (sk[0], sk[2]) == (best, kept), "the scikit-learn reference decided otherwise"
        np.testing.assert_allclose(sk[1], errors, rtol=1e-9)
    t_dad, t_ref, t_base = [], [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        dad.fit(xs, us, settings=AUTHORS)
        t1 = time.perf_counter()
        reference.dad(train, validation)
        t2 = time.perf_counter()
        t_dad.append(t1 - t0)
        t_ref.append(t2 - t1)
        if baseline is not None:
            t0 = time.perf_counter()
            baseline.fit(xs, us, settings=AUTHORS)
            t1 = time.perf_counter()
            reference.dad(train, validation)
            t_base.append(t1 - t0)
            t_ref.append(time.perf_counter() - t1)
    md, mr = statistics.median(t_dad), statistics.median(t_ref)
    print(f"same decisions: kept {sum(kept)} pairs over 25 iterations, selected iteration {best}")
    print(f"| implementation | median of {runs} runs |")
    print("|---|---|")
    print(f"| `dad.fit` (Rust engine, in process) | {md * 1e3:.2f} ms |")
    print(f"| NumPy reference (`python/bench/reference.py`) | {mr * 1e3:.2f} ms |")
    if SKLEARN:
        # After the loop, so the loop's conditions are those of the runs without it; at
        # ≈ 0.5 s a run, a cold start is lost in the noise.
        ms = median_ms(lambda: reference.dad(train, validation, learner=reference.SklearnRidge), 5) / 1e3
        print(f"| the same with scikit-learn's Ridge (`reference.SklearnRidge`) | {ms * 1e3:.2f} ms |")
    print(f"ratio reference / dad.fit: {mr / md:.1f}×")
    if SKLEARN:
        print(f"ratio scikit-learn reference / dad.fit (context only): {ms / md:.1f}×")
    if baseline is not None:
        mb = statistics.median(t_base)
        print(f"baseline dad.fit: {mb * 1e3:.2f} ms, ratio {mr / mb:.1f}×; ours {mb / md:.2f}× faster")
    # Where dad.fit's time goes: alone (warm caches), and without the DaD iterations.
    alone = median_ms(lambda: dad.fit(xs, us, settings=AUTHORS), runs)
    none = median_ms(lambda: dad.fit(xs, us, settings={"dad": {"preset": "authors", "iterations": 0}}), runs)
    print(f"dad.fit alone: {alone:.2f} ms; with 0 DaD iterations: {none:.2f} ms")
    if baseline is not None:
        alone = median_ms(lambda: baseline.fit(xs, us, settings=AUTHORS), runs)
        none = median_ms(lambda: baseline.fit(xs, us, settings={"dad": {"preset": "authors", "iterations": 0}}), runs)
        print(f"baseline alone: {alone:.2f} ms; with 0 DaD iterations: {none:.2f} ms")


def median_ms(call, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


if __name__ == "__main__":
    main()
