"""dad.gym.log on Gymnasium's Pendulum-v1: shapes, seeds, the CSV the CLI reads."""

import numpy as np
import pytest

import dad
from conftest import read_csv, run

import gymnasium  # noqa: F401  (a required test dependency: a missing one fails, not skips)


def test_pendulum_log_shapes_bounds_and_seeds():
    log = dad.gym.log("Pendulum-v1", trajectories=4, steps=30, seed=3)
    assert log.states.shape == (4, 31, 3) and log.controls.shape == (4, 30, 1)
    assert np.all(np.abs(log.controls) <= 2.0)
    again = dad.gym.log("Pendulum-v1", trajectories=4, steps=30, seed=3)
    np.testing.assert_array_equal(log.states, again.states)
    other = dad.gym.log("Pendulum-v1", trajectories=4, steps=30, seed=4)
    assert not np.array_equal(log.states, other.states)
    # The unwrapped environment is not cut by Pendulum's 200-step time limit.
    long = dad.gym.log("Pendulum-v1", trajectories=1, steps=250, seed=0)
    assert long.states.shape == (1, 251, 3)


def test_smoothed_exploration_is_correlated_and_a_callable_is_used():
    rough = dad.gym.log("Pendulum-v1", trajectories=3, steps=200, policy="random", seed=0)
    smooth = dad.gym.log("Pendulum-v1", trajectories=3, steps=200, policy="smoothed", smoothing=0.95, seed=0)
    lag1 = lambda u: np.corrcoef(u[:, :-1, 0].ravel(), u[:, 1:, 0].ravel())[0, 1]
    assert lag1(smooth.controls) > 0.8 > 0.2 > abs(lag1(rough.controls))
    zero = dad.gym.log("Pendulum-v1", trajectories=1, steps=5, policy=lambda obs: np.zeros(1))
    assert np.all(zero.controls == 0.0)


def test_split_csv_and_fit_agree_with_the_cli(tmp_path, dad_bin):
    log = dad.gym.log("Pendulum-v1", trajectories=12, steps=40, policy="smoothed", seed=1,
                      split={"validation": 3, "test": 3})
    assert log.split == ["train"] * 6 + ["validation"] * 3 + ["test"] * 3
    fit = dad.fit(*log.part("train"), validation=log.part("validation"), test=log.part("test"))
    log.write_csv(tmp_path / "p.csv")
    code, _, err = run(dad_bin, "fit", "--data", tmp_path / "p.csv", "--out", tmp_path / "f", "--quiet")
    assert code == 0, err
    cli = read_csv(tmp_path / "f" / "summary.csv")
    np.testing.assert_array_equal(fit._summary["error"], np.array(cli["error"], dtype=float))


def test_bad_environments_and_arguments():
    with pytest.raises(ValueError, match="Discrete action space; dad needs a continuous"):
        dad.gym.log("CartPole-v1", trajectories=1, steps=5)
    with pytest.raises(ValueError, match=r"^steps: 0, expected an int >= 1"):
        dad.gym.log("Pendulum-v1", trajectories=1, steps=0)
    with pytest.raises(ValueError, match="leave none of 2 to train on"):
        dad.gym.log("Pendulum-v1", trajectories=2, steps=5, split={"validation": 1, "test": 1})
    with pytest.raises(ValueError, match=r"^policy: 'greedy'"):
        dad.gym.log("Pendulum-v1", trajectories=1, steps=5, policy="greedy")


def test_mountain_car_continuous_log_reads_back_with_dad_fit(tmp_path, dad_bin):
    log = dad.gym.log("MountainCarContinuous-v0", trajectories=6, steps=80, policy="smoothed", seed=2)
    assert log.states.shape == (6, 81, 2) and log.controls.shape == (6, 80, 1)
    assert np.all(np.abs(log.controls) <= 1.0)
    again = dad.gym.log("MountainCarContinuous-v0", trajectories=6, steps=80, policy="smoothed", seed=2)
    np.testing.assert_array_equal(log.controls, again.controls)
    np.testing.assert_array_equal(log.states, again.states)
    log.write_csv(tmp_path / "m.csv")
    code, _, err = run(dad_bin, "fit", "--data", tmp_path / "m.csv", "--out", tmp_path / "f", "--quiet")
    assert code == 0, err
    fit = dad.fit(log.states, log.controls)
    cli = read_csv(tmp_path / "f" / "summary.csv")
    np.testing.assert_array_equal(fit._summary["error"], np.array(cli["error"], dtype=float))
