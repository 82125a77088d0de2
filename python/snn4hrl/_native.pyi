"""Type stubs of the native module (crates/py)."""

import numpy as np
import numpy.typing as npt

__version__: str

class Task:
    """One environment of a task, made from a preset and `key=value` overrides as `--set`."""

    def __init__(self, preset: str, overrides: list[str] = ...) -> None: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def max_path_length(self) -> int: ...
    @property
    def sensor_dim(self) -> int: ...
    @property
    def kind(self) -> str: ...
    @property
    def com(self) -> tuple[float, float]: ...
    def reset(self, seed: int | None = None) -> npt.NDArray[np.float64]: ...
    def step(
        self, action: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], float, bool, tuple[float, float], tuple[int, int]]: ...

class TaskBatch:
    """`n` environments of one task stepped on native threads, with next-step autoreset."""

    def __init__(self, preset: str, overrides: list[str], n: int, threads: int) -> None: ...
    def __len__(self) -> int: ...
    @property
    def dims(self) -> tuple[int, int, int, int]: ...
    @property
    def kind(self) -> str: ...
    def reset(
        self, seeds: list[int] | None = None
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def step(
        self, actions: npt.NDArray[np.float64]
    ) -> tuple[
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.float64],
        npt.NDArray[np.uintp],
    ]: ...
