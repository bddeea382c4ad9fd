"""dad.fit's DaD against the NumPy re-implementation of the authors' algorithm
(`bench/reference.py`, written from the algorithm as docs/method.md states it) on the
authors' demo data, with the authors' preset."""

import pathlib
import sys

import numpy as np
import pytest

import dad

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "bench"))
import reference  # noqa: E402

# The reference is the authors' algorithm; dad.fit's default is this project's variant.
AUTHORS = {"dad": {"preset": "authors"}}


@pytest.mark.parametrize("seed", [0, 1])
def test_same_kept_counts_selection_and_errors_as_the_reference(seed):
    xs, us, split = dad.demo_data(seed)
    assert xs.shape == (50, 51, 4) and us.shape == (50, 50, 1) and set(split) == {"train"}
    fit = dad.fit(xs, us, settings=AUTHORS)
    tr, va = fit.train_index, fit.validation_index
    assert len(tr) == len(va) == 25 and not set(tr) & set(va)
    best, errors, kept, model = reference.dad((xs[tr], us[tr]), (xs[va], us[va]))
    assert list(fit._iterations["kept"][1:]) == kept
    assert fit.selected_iteration == best
    np.testing.assert_allclose(fit._iterations["validation_error"][:-1], errors, rtol=1e-9)
    x, u = xs[va].reshape(-1, 4)[:500], us[va].reshape(-1, 1)[:500]
    np.testing.assert_allclose(fit.dad.predict(x, u), model.predict(x, u), rtol=1e-9, atol=1e-9)


def test_the_reference_would_notice_a_different_filter():
    # The comparison above can fail: a changed error filter changes the kept counts.
    xs, us, _ = dad.demo_data(0)
    fit = dad.fit(xs, us, settings=AUTHORS)
    tr, va = fit.train_index, fit.validation_index
    _, _, kept, _ = reference.dad((xs[tr], us[tr]), (xs[va], us[va]), error_filter=1.4)
    assert list(fit._iterations["kept"][1:]) != kept
