"""How much longer a call takes right after the NumPy reference than back to back: each
call timed (median of RUNS) once after a call of the same job and once after a run of
`reference.py`, for `dad.fit` (25, 5, 1 and 0 DaD iterations), `Model.multistep_error`
on the 50 demo trajectories and `Model.predict` of 50 rows. The last column is that time
as a share of the 100× budget: 1/100 of the reference's median time, measured in the same
runs.

    python python/bench/cold_calls.py [RUNS]      (RUNS default 40)
"""

import statistics
import sys
import time

import dad

import reference

# The job is the authors' demo: their DaD exactly (dad.fit's default is this project's variant).
AUTHORS = {"dad": {"preset": "authors"}}


def median_ms(job, before, runs):
    """Median time of `job` (ms), each call right after `before()`."""
    times = []
    for _ in range(runs):
        before()
        t0 = time.perf_counter()
        job()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    xs, us, _ = dad.demo_data()
    fit = dad.fit(xs, us, settings=AUTHORS)
    tr, va = fit.train_index, fit.validation_index
    train, validation = (xs[tr], us[tr]), (xs[va], us[va])
    jobs = {"dad.fit": lambda: dad.fit(xs, us, settings=AUTHORS)}
    for n in (5, 1, 0):
        settings = {"dad": {"preset": "authors", "iterations": n}}
        jobs[f"dad.fit, {n} DaD iteration{'s' if n != 1 else ''}"] = lambda s=settings: dad.fit(xs, us, settings=s)
    jobs["Model.multistep_error (50 trajectories)"] = lambda: fit.dad.multistep_error(xs, us)
    jobs["Model.predict (50 rows)"] = lambda: fit.dad.predict(xs[0, :-1], us[0])
    ref_times = []

    def timed_reference():
        t0 = time.perf_counter()
        reference.dad(train, validation)
        ref_times.append(time.perf_counter() - t0)

    rows = []
    for name, job in jobs.items():
        job()
        warm = median_ms(job, job, runs)
        cold = median_ms(job, timed_reference, runs)
        rows.append((name, warm, cold))
    budget = statistics.median(ref_times) * 1e3 / 100
    print(f"reference (median of {len(ref_times)}): {budget * 100:.2f} ms; the 100x budget: {budget:.3f} ms")
    print(f"| call (median of {runs}) | back to back | right after the reference | share of the 100× budget |")
    print("|---|---|---|---|")
    for name, warm, cold in rows:
        print(f"| {name} | {warm:.3f} ms | {cold:.3f} ms | {cold / budget:.0%} |")


if __name__ == "__main__":
    main()
