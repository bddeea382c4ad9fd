"""Type stubs of the Rust extension `dad._dad` (see `dad/__init__.py` for the public API)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

# One (K, T + 1, n) array, or one 2-D array per trajectory.
_Arrays = Union[npt.NDArray[np.float64], List[npt.NDArray[np.float64]]]

class Model:
    """A learned transition model x̂_{t+1} = x_t + f̂(x_t, u_t) (Eq. 5 of the paper)."""

    @property
    def state_dim(self) -> int:
        """Number of state coordinates n."""
    @property
    def control_dim(self) -> int:
        """Number of control coordinates m."""
    @property
    def learner(self) -> str:
        """'ridge' or 'rff'."""
    @property
    def method(self) -> str:
        """'initial' (the learner alone) or 'dad' (Alg. 1's selected model)."""
    @property
    def dad_iteration(self) -> int:
        """The DaD iteration the model comes from (0 = the initial model)."""
    @property
    def validation_error(self) -> float:
        """Its multi-step error on the validation trajectories when it was fitted."""
    @property
    def config(self) -> str:
        """The resolved settings it was fitted with (TOML)."""
    def predict(
        self, x: npt.NDArray[np.float64], u: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """One step for a batch: x (N, n), u (N, m) -> (N, n). No state projection."""
    def rollout(
        self, x0: npt.NDArray[np.float64], controls: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """Eq. 3 from x0 (n,) under controls (T, m) -> (T + 1, n); NaN rows after divergence."""
    def jacobians(
        self, x: npt.NDArray[np.float64], u: npt.NDArray[np.float64]
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Exact derivatives at each row: A (N, n, n) = dx'/dx, B (N, n, m) = dx'/du."""
    def multistep_error(self, states: _Arrays, controls: _Arrays) -> float:
        """Mean aligned multi-step error over trajectories ((T_k + 1, n), (T_k, m) each)."""
    def save(self, path: Union[str, PathLike[str]]) -> None:
        """Writes the CLI's model JSON (`dad eval --model PATH` reads it)."""

def load(path: Union[str, PathLike[str]]) -> Model:
    """Reads a model saved by `dad fit` or `Model.save`."""

def fit(
    train: Tuple[_Arrays, _Arrays],
    validation: Optional[Tuple[_Arrays, _Arrays]] = None,
    test: Optional[Tuple[_Arrays, _Arrays]] = None,
    learner: Optional[str] = None,
    settings: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]: ...
def defaults(learner: Optional[str] = None, settings: Optional[Dict[str, Any]] = None) -> str: ...
def demo_data(
    seed: int = 0, test: int = 0
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], List[str]]:
    """The authors' DaD demo data (50 cartpole trajectories x 50 steps), then `test` more."""
