"""Shared fixtures: a small pendulum data set simulated in NumPy, and the `dad` binary."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def pendulum(trajectories, steps, seed):
    """Damped pendulum θ'' = −g sin θ − 0.1 θ' + u, explicit Euler at 0.05 s: states
    (K, T + 1, 2), controls (K, T, 1) uniform in [−1, 1]."""
    rng = np.random.default_rng(seed)
    xs = np.empty((trajectories, steps + 1, 2))
    us = rng.uniform(-1.0, 1.0, size=(trajectories, steps, 1))
    for k in range(trajectories):
        x = rng.normal(size=2)
        xs[k, 0] = x
        for t in range(steps):
            th, w = x
            x = np.array([th + 0.05 * w, w + 0.05 * (-9.81 * np.sin(th) - 0.1 * w + us[k, t, 0])])
            xs[k, t + 1] = x
    return xs, us


@pytest.fixture(scope="session")
def data():
    return pendulum(20, 50, seed=0)


@pytest.fixture(scope="session")
def dad_bin():
    """The command-line binary (`cargo build --release` puts it at target/release/dad;
    DAD_BIN overrides). A missing binary fails the tests that need it, never skips them."""
    path = pathlib.Path(os.environ.get("DAD_BIN", ROOT / "target" / "release" / "dad"))
    if not path.exists():
        pytest.fail(f"{path}: no dad binary; run `cargo build --release` or set DAD_BIN")
    return path


def write_csv(path, states, controls, split=None):
    """The CLI's trajectory CSV, floats in round-trip form."""
    n, m = states[0].shape[1], controls[0].shape[1]
    head = ["traj", "t"] + [f"x{i}" for i in range(n)] + [f"u{j}" for j in range(m)]
    if split is not None:
        head.append("split")
    lines = [",".join(head)]
    for k, (xs, us) in enumerate(zip(states, controls)):
        for t, x in enumerate(xs):
            cells = [str(k), str(t)] + [repr(float(v)) for v in x]
            cells += [repr(float(v)) for v in us[t]] if t < len(us) else [""] * m
            if split is not None:
                cells.append(split[k])
            lines.append(",".join(cells))
    pathlib.Path(path).write_text("\n".join(lines) + "\n")


def run(binary, *args):
    out = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
    return out.returncode, out.stdout, out.stderr


def read_csv(path):
    """A CSV as a dict of columns (floats where they parse)."""
    lines = pathlib.Path(path).read_text().splitlines()
    head = lines[0].split(",")
    cols = {h: [] for h in head}
    for line in lines[1:]:
        for h, v in zip(head, line.split(",")):
            try:
                cols[h].append(float(v))
            except ValueError:
                cols[h].append(v)
    return cols
