"""Bad arguments: ValueError / TypeError naming the argument, the CLI's setting messages."""

import numpy as np
import pytest

import dad
from conftest import run, write_csv


def test_mismatched_and_ragged_arrays(data):
    xs, us = data
    with pytest.raises(ValueError, match=r"^controls\[1\]: shape \(49, 1\), but states\[1\] has 51 rows"):
        dad.fit([xs[0], xs[1]], [us[0], us[1][:-1]])
    with pytest.raises(ValueError, match=r"^states holds 3 trajectories but controls holds 2"):
        dad.fit(list(xs[:3]), list(us[:2]))
    with pytest.raises(ValueError, match=r"^states\[1\] and controls\[1\] have 3 state and 1 control columns, expected 2 and 1"):
        dad.fit([xs[0], np.zeros((51, 3))], [us[0], us[1]])
    with pytest.raises(ValueError, match=r"^states\[0\]: shape \(1, 2\); a trajectory needs at least 2 states"):
        dad.fit([xs[0][:1]], [us[0][:0]])
    with pytest.raises(ValueError, match=r"^states: one array of shape \(51, 2\)"):
        dad.fit(xs[0], us[0])
    with pytest.raises(TypeError, match=r"^states\[1\]: not a numeric array"):
        dad.fit([xs[0], [[1, 2], [3]]], [us[0], us[1]])
    with pytest.raises(ValueError, match=r"^validation\[0\]\[0\] and validation\[1\]\[0\] have 3 state"):
        dad.fit(xs, us, validation=([np.zeros((5, 3))], [np.zeros((4, 1))]))


def test_non_finite_values_are_located(data):
    xs, us = data
    bad = xs.copy()
    bad[4, 7, 1] = np.nan
    with pytest.raises(ValueError, match=r"^states\[4\]\[7, 1\] = NaN is not finite"):
        dad.fit(bad, us)


def test_unknown_setting_has_the_cli_message(tmp_path, data, dad_bin):
    xs, us = data
    with pytest.raises(ValueError) as e:
        dad.fit(xs, us, settings={"learner": {"ridge": {"alphaa": 1}}})
    msg = str(e.value)
    assert msg == "settings: learner.ridge.alphaa: unknown field `alphaa`, expected one of `alpha`, `standardize`, `penalty`"
    write_csv(tmp_path / "d.csv", xs, us)
    code, _, err = run(dad_bin, "fit", "--data", tmp_path / "d.csv", "--set", "learner.ridge.alphaa=1")
    assert code == 2
    # The CLI names the --set argument where Python names `settings`; the rest is the same.
    assert err.strip().endswith(msg.removeprefix("settings: "))


@pytest.mark.parametrize(
    "kwargs,exc,pattern",
    [
        ({"settings": {"dad": {"preset": "fast"}}}, ValueError, r"^settings: dad.preset: unknown variant `fast`"),
        ({"settings": {"dad": {"iterations": -1}}}, ValueError, r"^settings: dad.iterations: invalid value"),
        ({"settings": {"dad": {"iterations": object()}}}, TypeError, r"^settings: dad.iterations: object cannot be a setting"),
        ({"settings": {"dad": {3: 1}}}, TypeError, r"^settings\[\"dad\"\]: keys must be strings"),
        ({"settings": [1]}, TypeError, r"^settings: expected a dict"),
        ({"learner": "gp"}, ValueError, r"^learner=\"gp\": unknown learner; expected one of ridge, rff"),
        ({"learner": "ridge", "settings": {"learner": {"rff": {}}}}, ValueError, r"^learner='ridge' but settings"),
    ],
)
def test_bad_settings(data, kwargs, exc, pattern):
    xs, us = data
    with pytest.raises(exc, match=pattern):
        dad.fit(xs, us, **kwargs)


def test_settings_resolve_like_the_cli(dad_bin):
    resolved = dad.defaults(settings={"dad": {"preset": "aligned"}})
    assert 'preset = "aligned"' in resolved
    assert 'selection_error = "aligned"' in resolved
    # This project's aligned preset is the default; the authors' is one setting away.
    assert 'selection_error = "aligned"' in dad.defaults()
    assert 'selection_error = "offset"' in dad.defaults(settings={"dad": {"preset": "authors"}})


def test_remembered_settings_follow_each_call(data):
    # dad.fit remembers the last settings it resolved: a repeat, a change, a bad setting
    # and a repeat after it must each resolve as alone.
    xs, us = data
    authors = {"dad": {"preset": "authors", "iterations": 2}}
    first = dad.fit(xs, us, settings=authors)
    again = dad.fit(xs, us, settings=authors)
    assert first.config == again.config and 'preset = "authors"' in again.config
    other = dad.fit(xs, us, settings={"dad": {"iterations": 2}})
    assert 'preset = "aligned"' in other.config and len(other.iterations["iteration"]) == 3
    with pytest.raises(ValueError, match=r"^settings: dad.iterations"):
        dad.fit(xs, us, settings={"dad": {"iterations": -1}})
    with pytest.raises(ValueError, match=r"^settings: dad.iterations"):
        dad.fit(xs, us, settings={"dad": {"iterations": -1}})
    assert dad.fit(xs, us, settings=authors).config == first.config


def test_a_rust_panic_is_a_runtime_error_and_the_interpreter_carries_on(monkeypatch, data):
    # DAD_PYTHON_TEST_PANIC makes the engine panic inside every GIL-released section
    # (python/src/guard.rs): the panic must surface as RuntimeError, catchable by
    # `except Exception`, and leave the module usable.
    xs, us = data
    fit = dad.fit(xs, us)
    model = fit.dad
    x, u = xs[0][:-1], us[0]
    monkeypatch.setenv("DAD_PYTHON_TEST_PANIC", "1")
    calls = {
        "fit": lambda: dad.fit(xs, us),
        "predict": lambda: model.predict(x, u),
        "rollout": lambda: model.rollout(xs[0][0], us[0]),
        "jacobians": lambda: model.jacobians(x, u),
        "multistep_error": lambda: model.multistep_error(list(xs[:2]), list(us[:2])),
    }
    for name, call in calls.items():
        try:
            call()
        except Exception as e:  # noqa: BLE001 - the point: an ordinary Exception
            assert isinstance(e, RuntimeError), name
            assert "dad: internal error (please report): DAD_PYTHON_TEST_PANIC is set" in str(e), name
        else:
            raise AssertionError(f"{name}: no exception with the panic hook set")
    monkeypatch.delenv("DAD_PYTHON_TEST_PANIC")
    again = dad.fit(xs, us)
    assert again.error("dad", "validation") == fit.error("dad", "validation")
    np.testing.assert_array_equal(again.dad.predict(x, u), model.predict(x, u))
