"""dad.Model: batched prediction, roll-outs, exact Jacobians, files."""

import numpy as np
import pytest

import dad


@pytest.fixture(scope="module", params=["ridge", "rff"])
def model(request, data):
    xs, us = data
    settings = {"learner": {"rff": {"features": 80}}} if request.param == "rff" else None
    return dad.fit(xs, us, learner=request.param, settings=settings, ).initial


def test_predict_rows_are_independent(model, data):
    xs, us = data
    x, u = xs[0, :-1], us[0]
    batch = model.predict(x, u)
    assert batch.shape == x.shape
    for i in (0, 7, len(x) - 1):
        np.testing.assert_array_equal(batch[i], model.predict(x[i : i + 1], u[i : i + 1])[0])


def test_rollout_iterates_predict(model, data):
    xs, us = data
    path = model.rollout(xs[1, 0], us[1])
    assert path.shape == xs[1].shape
    x = xs[1, :1]
    for t in range(len(us[1])):
        x = model.predict(x, us[1, t : t + 1])
        np.testing.assert_array_equal(path[t + 1], x[0])


def test_jacobians_match_central_differences(model, data):
    xs, us = data
    x, u = xs[2, :5], us[2, :5]
    a, b = model.jacobians(x, u)
    assert a.shape == (5, 2, 2) and b.shape == (5, 2, 1)
    h = 1e-6
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        fd = (model.predict(x + e, u) - model.predict(x - e, u)) / (2 * h)
        np.testing.assert_allclose(a[:, :, i], fd, rtol=1e-6, atol=1e-7)
    fd = (model.predict(x, u + h) - model.predict(x, u - h)) / (2 * h)
    np.testing.assert_allclose(b[:, :, 0], fd, rtol=1e-6, atol=1e-7)


def test_save_and_load_round_trip_bit_for_bit(model, data, tmp_path):
    xs, us = data
    model.save(tmp_path / "m.json")
    back = dad.load(tmp_path / "m.json")
    assert (back.learner, back.state_dim, back.control_dim) == (model.learner, 2, 1)
    np.testing.assert_array_equal(back.predict(xs[3, :-1], us[3]), model.predict(xs[3, :-1], us[3]))


def test_a_diverging_rollout_is_nan_padded_not_an_error():
    # x' = 1.5 x + u: an unstable linear system, learnt exactly, overflows within 2000 steps.
    rng = np.random.default_rng(1)
    us = rng.uniform(-1, 1, size=(6, 20, 1))
    xs = np.zeros((6, 21, 1))
    xs[:, 0, 0] = rng.normal(size=6)
    for t in range(20):
        xs[:, t + 1] = 1.5 * xs[:, t] + us[:, t]
    model = dad.fit(xs, us).initial
    path = model.rollout(np.array([1.0]), np.zeros((2000, 1)))
    assert path.shape == (2001, 1)
    assert np.isfinite(path[0]).all() and np.isnan(path[-1]).all()
    first_bad = int(np.argmin(np.isfinite(path[:, 0])))
    assert 1000 < first_bad < 2000  # 1.5^t passes 1.8e308 near t = 1750
    assert model.multistep_error([np.ones((2001, 1))], [np.zeros((2000, 1))]) == float("inf")


def test_bad_shapes_and_files_name_the_argument(model, tmp_path):
    with pytest.raises(ValueError, match=r"^x: shape \(3, 5\), expected \(N, 2\)"):
        model.predict(np.zeros((3, 5)), np.zeros((3, 1)))
    with pytest.raises(ValueError, match=r"^x has 3 rows but u has 2"):
        model.predict(np.zeros((3, 2)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"^u\[1, 0\] = inf is not finite"):
        model.predict(np.zeros((3, 2)), np.array([[0.0], [np.inf], [0.0]]))
    with pytest.raises(ValueError, match=r"^x0: shape \(3,\), expected \(2,\)"):
        model.rollout(np.zeros(3), np.zeros((4, 1)))
    with pytest.raises(OSError, match="cannot read"):
        dad.load(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text('{"format": "dad-model", "version": 7}')
    with pytest.raises(ValueError, match="model file version 7"):
        dad.load(tmp_path / "bad.json")
