"""DAgger system identification with Data as Demonstrator (Venkatraman et al., ISER 2016)
on NumPy arrays, with the engine of the ``dad`` command line.

>>> import numpy as np, dad
>>> fit = dad.fit(states, controls)   # settings={"dad": {"preset": "authors"}}: the authors' DaD
>>> fit.dad.predict(x, u)            # (N, n), (N, m) -> (N, n)
>>> fit.dad.save("dad.model.json")   # read by `dad eval --model dad.model.json`

``settings`` takes the keys of the CLI's ``[learner.<name>]``, ``[dad]`` and ``[fit]``
sections (``dad fit --set KEY=VALUE``), with the same defaults, presets and messages.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _dad
from ._dad import Model, demo_data, load

__all__ = ["fit", "Fit", "Model", "load", "defaults", "demo_data", "gym", "__version__"]
__version__ = _dad.__version__

ArrayLike = Any
Trajectories = Union[np.ndarray, Sequence[ArrayLike]]


def _as_list(value: Trajectories, name: str, ndim: int) -> Union[list, np.ndarray]:
    """A (K, T + 1, n) array as one C-contiguous float64 array (the engine takes it whole),
    or a sequence of (T_k + 1, n) arrays as a list of C-contiguous float64 arrays of `ndim`
    (= 2) dimensions; TypeError/ValueError naming `name`."""
    if isinstance(value, np.ndarray) and value.dtype != object:
        if value.ndim == ndim + 1:
            try:
                return np.ascontiguousarray(value, dtype=np.float64)
            except (TypeError, ValueError) as e:
                raise TypeError(f"{name}: not a numeric array ({e})") from None
        elif value.ndim == ndim:
            raise ValueError(
                f"{name}: one array of shape {value.shape}; pass a sequence of trajectories "
                f"or one array of shape (K, T + 1, n)"
            )
        else:
            raise ValueError(
                f"{name}: array of {value.ndim} dimensions, expected {ndim + 1} "
                f"(K trajectories) or a sequence of {ndim}-dimensional arrays"
            )
    else:
        if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
            raise TypeError(
                f"{name}: expected a sequence of arrays or one 3-D array, got {type(value).__name__}"
            )
        items = list(value)
    out = []
    for k, item in enumerate(items):
        try:
            a = np.asarray(item, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{name}[{k}]: not a numeric array ({e})") from None
        if a.ndim != ndim:
            raise ValueError(f"{name}[{k}]: shape {a.shape}, expected {ndim} dimensions")
        out.append(np.ascontiguousarray(a))
    return out


def _pair(value: Any, name: str) -> Tuple[list, list]:
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(f"{name}: expected a (states, controls) pair")
    return _as_list(value[0], f"{name}[0]", 2), _as_list(value[1], f"{name}[1]", 2)


_PANDAS: Any = None  # the pandas module, False when it is not installed, None before the first look


def _table(columns: Dict[str, Any]):
    """A pandas DataFrame when pandas is installed, else the dict of arrays. pandas is
    looked for once (a failed import is not cached by Python and costs ~50 µs a call)."""
    global _PANDAS
    if _PANDAS is None:
        try:
            import pandas  # noqa: PLC0415

            _PANDAS = pandas
        except ImportError:
            _PANDAS = False
    return _PANDAS.DataFrame(columns) if _PANDAS else columns


class Fit:
    """What `dad.fit` computed.

    Attributes:
        initial: the learner alone on DaD's training trajectories (`Model`).
        dad: Alg. 1's selected model (`Model`; the initial one when no refit beat it).
        iterations: `fit.csv` of the CLI: iteration, generated, kept, dataset_size,
            validation_error (the selection metric), validation_aligned_error — a pandas
            DataFrame when pandas is installed, else a dict of arrays. Row 0 = initial model.
        summary: `summary.csv`: model (initial/dad), set (train/validation/test),
            trajectories, error (mean multi-step error) — DataFrame or dict of arrays.
        selected_iteration: the DaD iteration of `dad` (0 = the initial model).
        validation_source: where the validation trajectories came from.
        train_index, validation_index, test_index: which trajectories (indices into the
            argument they came from) played each role.
        config: the resolved settings (TOML text), as saved in the model files.
    """

    def __init__(self, raw: Dict[str, Any]):
        self.initial: Model = raw["initial"]
        self.dad: Model = raw["dad"]
        self._iterations = raw["iterations"]
        self._summary = raw["summary"]
        self.iterations = _table(dict(self._iterations))
        self.summary = _table(dict(self._summary))
        self.selected_iteration: int = raw["selected_iteration"]
        self.validation_source: str = raw["validation_source"]
        self.train_index = raw["train_index"]
        self.validation_index = raw["validation_index"]
        self.test_index = raw["test_index"]
        self.config: str = raw["config"]

    def error(self, model: str, split: str) -> float:
        """The summary's mean multi-step error of `model` ('initial' or 'dad') on `split`
        ('train', 'validation' or 'test'); NaN for an empty set."""
        s = self._summary
        for m, t, e in zip(s["model"], s["set"], s["error"]):
            if m == model and t == split:
                return float(e)
        raise ValueError(f"model must be 'initial' or 'dad' and split 'train', 'validation' or 'test'")

    def __repr__(self) -> str:
        return (
            f"dad.Fit(selected_iteration={self.selected_iteration}, "
            f"validation error initial {self.error('initial', 'validation'):.6g} -> dad "
            f"{self.error('dad', 'validation'):.6g})"
        )


def fit(
    states: Trajectories,
    controls: Trajectories,
    *,
    learner: Optional[str] = None,
    validation: Optional[Tuple[Trajectories, Trajectories]] = None,
    test: Optional[Tuple[Trajectories, Trajectories]] = None,
    settings: Optional[Dict[str, Any]] = None,
) -> Fit:
    """Fits a learner without and with Data as Demonstrator (Alg. 1), as `dad fit` does.

    Args:
        states: training trajectories' states, a sequence of (T_k + 1, n) arrays or one
            (K, T + 1, n) array.
        controls: the matching controls, (T_k, m) each (row t is applied between states t
            and t + 1).
        learner: 'ridge' (the default) or 'rff', at its defaults before `settings`; None
            takes the one `settings["learner"]` names.
        validation: (states, controls) for DaD's model selection. None: the rule of the
            `[dad]` settings (the default, aligned preset selects on the training
            trajectories themselves, the initial model among the candidates; the authors'
            preset holds out a seeded half of them).
        test: (states, controls) only reported on (`Fit.summary`).
        settings: nested dict of the CLI's `[learner.<name>]`, `[dad]` and `[fit]` keys,
            e.g. {"dad": {"preset": "aligned", "iterations": 10}}.

    Raises:
        ValueError: ragged or mismatched arrays, non-finite values, a bad setting (the CLI's
            message).
        TypeError: arguments that are not arrays / dicts of scalars.
        RuntimeError: the learner failed on the data.
    """
    if settings is not None and not isinstance(settings, dict):
        raise TypeError(f"settings: expected a dict, got {type(settings).__name__}")
    if learner is not None and not isinstance(learner, str):
        raise TypeError(f"learner: expected a str, got {type(learner).__name__}")
    configured = list((settings or {}).get("learner", {}) or {})
    if learner is None and len(configured) == 1 and configured != ["ridge"]:
        # As `dad fit --learner NAME`: that learner's defaults under the settings. (Ridge is
        # the fit's own default section, which `--set learner.ridge.KEY` edits in place.)
        learner = configured[0]
    elif learner is not None and configured and configured != [learner]:
        raise ValueError(
            f"learner={learner!r} but settings['learner'] configures {configured}; "
            f"configure only the chosen learner"
        )
    train = (_as_list(states, "states", 2), _as_list(controls, "controls", 2))
    val = _pair(validation, "validation") if validation is not None else None
    tst = _pair(test, "test") if test is not None else None
    return Fit(_dad.fit(train, val, tst, learner, settings))


def defaults(learner: Optional[str] = None, settings: Optional[Dict[str, Any]] = None) -> str:
    """The resolved settings (TOML text, every key) `dad.fit` would use."""
    return _dad.defaults(learner, settings)


def __getattr__(name: str):
    # `dad.gym` on first use, so importing dad does not import gymnasium.
    if name == "gym":
        import importlib  # noqa: PLC0415

        return importlib.import_module(".gym", __name__)
    raise AttributeError(f"module 'dad' has no attribute {name!r}")
