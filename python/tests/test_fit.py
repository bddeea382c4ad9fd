"""dad.fit against `dad fit` on the same data: the same numbers, bit for bit."""

import numpy as np
import pytest

import dad
from conftest import read_csv, run, write_csv


@pytest.mark.parametrize(
    "learner,settings",
    [
        (None, None),
        (None, {"dad": {"preset": "aligned", "iterations": 8}}),
        ("rff", {"learner": {"rff": {"features": 50}}, "dad": {"iterations": 5}}),
    ],
)
def test_fit_equals_the_cli_fit(tmp_path, data, dad_bin, learner, settings):
    xs, us = data
    fit = dad.fit(xs, us, learner=learner, settings=settings)
    csv = tmp_path / "d.csv"
    write_csv(csv, xs, us)
    args = ["fit", "--data", csv, "--out", tmp_path / "f", "--quiet"]
    if learner:
        args += ["--learner", learner]
    for section, keys in (settings or {}).items():
        for key, value in keys.items():
            if isinstance(value, dict):
                for k, v in value.items():
                    args += ["--set", f"{section}.{key}.{k}={v}"]
            else:
                v = f'"{value}"' if isinstance(value, str) else value
                args += ["--set", f"{section}.{key}={v}"]
    code, _, err = run(dad_bin, *args)
    assert code == 0, err
    cli = read_csv(tmp_path / "f" / "fit.csv")
    for col in ("iteration", "generated", "kept", "dataset_size"):
        assert list(fit._iterations[col]) == cli[col], col
    for col in ("validation_error", "validation_aligned_error"):
        np.testing.assert_array_equal(fit._iterations[col], np.array(cli[col], dtype=float))
    summary = read_csv(tmp_path / "f" / "summary.csv")
    np.testing.assert_array_equal(fit._summary["error"], np.array(summary["error"], dtype=float))
    assert fit.config == (tmp_path / "f" / "config.toml").read_text()
    # The CLI's saved DaD model predicts the same bits as the Python one.
    cli_model = dad.load(tmp_path / "f" / "dad.model.json")
    x, u = xs.reshape(-1, 2)[:300], np.resize(us, (300, 1))
    np.testing.assert_array_equal(cli_model.predict(x, u), fit.dad.predict(x, u))
    assert cli_model.dad_iteration == fit.selected_iteration


def test_python_model_is_read_by_dad_eval(tmp_path, data, dad_bin):
    xs, us = data
    fit = dad.fit(xs[:14], us[:14], test=(xs[14:], us[14:]))
    fit.dad.save(tmp_path / "m.json")
    write_csv(tmp_path / "t.csv", xs[14:], us[14:])
    code, _, err = run(dad_bin, "eval", "--model", tmp_path / "m.json", "--data", tmp_path / "t.csv",
                       "--out", tmp_path / "e")
    assert code == 0, err
    summary = read_csv(tmp_path / "e" / "summary.csv")
    col = next(k for k in summary if "error" in k)
    assert summary[col][0] == pytest.approx(fit.dad.multistep_error(list(xs[14:]), list(us[14:])), rel=1e-12)
    assert fit.error("dad", "test") == pytest.approx(summary[col][0], rel=1e-12)


def test_marked_validation_and_test_sets_are_used_as_given(data):
    xs, us = data
    fit = dad.fit(list(xs[:10]), list(us[:10]), validation=(xs[10:15], us[10:15]), test=(xs[15:], us[15:]))
    assert fit.validation_source == "marked validation in the data"
    assert fit.train_index == list(range(10))
    assert fit.validation_index == list(range(5))
    assert fit.test_index == list(range(5))
    # The selection metric of the initial model is its error on those five trajectories.
    assert fit.error("initial", "validation") == pytest.approx(
        fit.initial.multistep_error(list(xs[10:15]), list(us[10:15])), rel=1e-12
    )


def test_ragged_trajectories_are_accepted(data):
    xs, us = data
    states = [xs[k][: 20 + k] for k in range(12)]
    controls = [us[k][: 19 + k] for k in range(12)]
    fit = dad.fit(states, controls)
    assert np.isfinite(fit.error("initial", "train"))


def test_one_stacked_array_fits_as_the_list_of_its_trajectories(data, tmp_path):
    xs, us = data
    stacked = dad.fit(xs, us)
    listed = dad.fit(list(xs), list(us))
    # Other layouts (Fortran order, a strided view) are copied first: the same numbers again.
    converted = dad.fit(np.asfortranarray(xs), np.repeat(us, 2, axis=2)[:, :, ::2])
    for fit in (listed, converted):
        # Exactly equal (NaN where a set is empty).
        np.testing.assert_array_equal(fit.summary["error"], stacked.summary["error"])
        np.testing.assert_array_equal(
            fit.iterations["validation_error"], stacked.iterations["validation_error"]
        )
    stacked.dad.save(tmp_path / "a.json")
    listed.dad.save(tmp_path / "b.json")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    m = stacked.dad
    assert m.multistep_error(xs, us) == m.multistep_error(list(xs), list(us))
    with pytest.raises(ValueError, match=r"^controls\[0\]: shape \(49, 1\), but states\[0\] has 51 rows"):
        dad.fit(xs, us[:, 1:])


def test_dad_improves_on_the_initial_model_where_the_cli_says_so(data):
    # The selected model is the validation minimum over the evaluated iterations.
    xs, us = data
    fit = dad.fit(xs, us, settings={"dad": {"preset": "aligned"}})
    errs = np.asarray(fit._iterations["validation_error"], dtype=float)
    assert fit.selected_iteration == int(np.nanargmin(errs))
    assert fit.dad.validation_error == errs[fit.selected_iteration]
