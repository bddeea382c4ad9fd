"""Type stubs of the `dad` package."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import gym as gym
from ._dad import Model as Model
from ._dad import demo_data as demo_data
from ._dad import load as load

__version__: str

Trajectories = Union[npt.NDArray[np.float64], Sequence[npt.ArrayLike]]

class Fit:
    initial: Model
    dad: Model
    iterations: Any
    summary: Any
    selected_iteration: int
    validation_source: str
    train_index: List[int]
    validation_index: List[int]
    test_index: List[int]
    config: str
    def error(self, model: str, split: str) -> float: ...

def fit(
    states: Trajectories,
    controls: Trajectories,
    *,
    learner: Optional[str] = None,
    validation: Optional[Tuple[Trajectories, Trajectories]] = None,
    test: Optional[Tuple[Trajectories, Trajectories]] = None,
    settings: Optional[Dict[str, Any]] = None,
) -> Fit:
    """Fits a learner without and with Data as Demonstrator (Alg. 1), as `dad fit` does."""

def defaults(learner: Optional[str] = None, settings: Optional[Dict[str, Any]] = None) -> str:
    """The resolved settings (TOML text) `dad.fit` would use."""
