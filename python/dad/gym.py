"""Trajectories from any Gymnasium environment with a continuous (Box) action space, in the
arrays `dad.fit` takes and the trajectory CSV the command line reads.

>>> log = dad.gym.log("Pendulum-v1", trajectories=40, steps=100, policy="smoothed", seed=0,
...                   split={"validation": 10, "test": 10})
>>> fit = dad.fit(*log.part("train"), validation=log.part("validation"), test=log.part("test"))
>>> log.write_csv("pendulum.csv")     # dad fit --data pendulum.csv

The environment is stepped through `env.unwrapped`, so wrappers' time limits and episode
ends do not cut trajectories unless `stop_on_termination=True` (the unwrapped environment's
own `terminated` flag then ends a trajectory early). Gymnasium is imported only here.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import numpy as np

SPLITS = ("train", "validation", "test")
Policy = Union[str, Callable[..., Any]]


@dataclass
class Log:
    """Logged trajectories.

    Attributes:
        states: (K, T + 1, n) array, or a list of (T_k + 1, n) arrays when
            `stop_on_termination` made them ragged.
        controls: (K, T, m) array, or a list of (T_k, m) arrays.
        split: K labels, 'train', 'validation' or 'test'.
        env_id: the environment.
    """

    states: Any
    controls: Any
    split: List[str] = field(default_factory=list)
    env_id: str = ""

    def __iter__(self):
        # `states, controls = dad.gym.log(...)`
        return iter((self.states, self.controls))

    def part(self, name: str):
        """(states, controls) lists of the trajectories labelled `name`."""
        if name not in SPLITS:
            raise ValueError(f"name: {name!r}, expected one of {', '.join(SPLITS)}")
        keep = [k for k, s in enumerate(self.split) if s == name]
        if not keep:
            raise ValueError(f"no trajectory is labelled {name!r}")
        return [self.states[k] for k in keep], [self.controls[k] for k in keep]

    def write_csv(self, path: str) -> None:
        """The trajectory CSV of the README ("Bring your own data"): traj, t, x0…, u0…,
        split; the last row of a trajectory has empty controls. Floats in round-trip form."""
        n = np.asarray(self.states[0]).shape[1]
        m = np.asarray(self.controls[0]).shape[1]
        header = ["traj", "t"] + [f"x{i}" for i in range(n)] + [f"u{j}" for j in range(m)]
        header.append("split")
        lines = [",".join(header)]
        for k, (xs, us) in enumerate(zip(self.states, self.controls)):
            for t, x in enumerate(xs):
                u = us[t] if t < len(us) else [None] * m
                cells = [str(k), str(t)] + [repr(float(v)) for v in x]
                cells += ["" if v is None else repr(float(v)) for v in u]
                cells.append(self.split[k])
                lines.append(",".join(cells))
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")


def _labels(split: Any, k: int) -> List[str]:
    if split is None:
        return ["train"] * k
    if isinstance(split, dict):
        bad = [s for s in split if s not in ("validation", "test")]
        if bad:
            raise ValueError(f"split: unknown key {bad[0]!r}; give counts for 'validation' and 'test'")
        n_val, n_test = int(split.get("validation", 0)), int(split.get("test", 0))
        if n_val < 0 or n_test < 0 or n_val + n_test >= k:
            raise ValueError(
                f"split: {n_val} validation + {n_test} test trajectories leave none of {k} to train on"
            )
        return ["train"] * (k - n_val - n_test) + ["validation"] * n_val + ["test"] * n_test
    labels = list(split)
    if len(labels) != k or any(s not in SPLITS for s in labels):
        raise ValueError(f"split: expected {k} labels from {SPLITS}, or a dict of counts")
    return labels


def _policy(policy: Policy, low: np.ndarray, high: np.ndarray, smoothing: float, rng):
    """A function (observation, t) -> action."""
    if callable(policy):
        try:
            two = len(inspect.signature(policy).parameters) >= 2
        except (TypeError, ValueError):
            two = False
        return (lambda obs, t: policy(obs, t)) if two else (lambda obs, t: policy(obs))
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        raise ValueError(
            "policy: random exploration needs a bounded action space; pass a callable policy"
        )
    mid, half = (high + low) / 2, (high - low) / 2
    if policy == "random":
        return lambda obs, t: mid + half * rng.uniform(-1.0, 1.0, size=low.shape)
    if policy == "smoothed":
        if not 0.0 <= smoothing < 1.0:
            raise ValueError(f"smoothing: {smoothing}, expected 0 <= smoothing < 1")
        state = {"z": rng.uniform(-1.0, 1.0, size=low.shape)}

        def smoothed(obs, t):
            # AR(1) in the normalised box: z_t = ρ z_{t-1} + √(1 − ρ²) ξ_t, ξ ~ U[−1, 1].
            if t == 0:
                state["z"] = rng.uniform(-1.0, 1.0, size=low.shape)
            else:
                xi = rng.uniform(-1.0, 1.0, size=low.shape)
                state["z"] = smoothing * state["z"] + np.sqrt(1 - smoothing**2) * xi
            return mid + half * np.clip(state["z"], -1.0, 1.0)

        return smoothed
    raise ValueError(f"policy: {policy!r}, expected 'random', 'smoothed' or a callable")


def log(
    env_id: str,
    trajectories: int,
    steps: int,
    policy: Policy = "random",
    seed: int = 0,
    split: Optional[Union[Dict[str, int], Sequence[str]]] = None,
    smoothing: float = 0.9,
    stop_on_termination: bool = False,
    env_kwargs: Optional[Dict[str, Any]] = None,
) -> Log:
    """Rolls out `policy` in `env_id` for `trajectories` × `steps` steps.

    Args:
        env_id: a registered Gymnasium id, e.g. 'Pendulum-v1'.
        trajectories: K ≥ 1 trajectories, trajectory k reset with seed `seed + k`.
        steps: T ≥ 1 steps each (T + 1 states).
        policy: 'random' (uniform in the action box), 'smoothed' (AR(1) with coefficient
            `smoothing`, clipped to the box) or a callable `policy(obs)` / `policy(obs, t)`
            returning an action.
        seed: seeds the resets and the exploration's generator.
        split: None (all 'train'), a dict of counts {'validation': a, 'test': b} (the last
            trajectories), or K labels.
        stop_on_termination: end a trajectory when the environment reports `terminated`.
        env_kwargs: passed to `gymnasium.make`.
    """
    try:
        import gymnasium  # noqa: PLC0415
    except ImportError as e:
        raise ImportError("dad.gym needs gymnasium: pip install gymnasium") from e
    if not isinstance(trajectories, int) or trajectories < 1:
        raise ValueError(f"trajectories: {trajectories!r}, expected an int >= 1")
    if not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps: {steps!r}, expected an int >= 1")
    labels = _labels(split, trajectories)
    env = gymnasium.make(env_id, **(env_kwargs or {}))
    space = env.action_space
    if not isinstance(space, gymnasium.spaces.Box):
        env.close()
        raise ValueError(
            f"env_id: {env_id} has a {type(space).__name__} action space; dad needs a continuous (Box) one"
        )
    low = np.asarray(space.low, dtype=np.float64).ravel()
    high = np.asarray(space.high, dtype=np.float64).ravel()
    rng = np.random.default_rng(seed)
    act = _policy(policy, low, high, smoothing, rng)
    raw = env.unwrapped
    xs_all, us_all = [], []
    try:
        for k in range(trajectories):
            obs, _ = raw.reset(seed=seed + k)
            xs = [np.asarray(obs, dtype=np.float64).ravel()]
            us = []
            for t in range(steps):
                a = np.asarray(act(xs[-1], t), dtype=np.float64).reshape(space.shape)
                obs, _, terminated, _, _ = raw.step(a.astype(space.dtype))
                us.append(a.ravel())
                xs.append(np.asarray(obs, dtype=np.float64).ravel())
                if stop_on_termination and terminated:
                    break
            xs_all.append(np.array(xs))
            us_all.append(np.array(us))
    finally:
        env.close()
    if len({len(u) for u in us_all}) == 1:
        return Log(np.stack(xs_all), np.stack(us_all), labels, env_id)
    return Log(xs_all, us_all, labels, env_id)
