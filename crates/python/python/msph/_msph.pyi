"""Type stubs of the native part of msph (use the package ``msph``, which wraps it)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Parts = Tuple[np.ndarray, np.ndarray, np.ndarray, Tuple[int, int]]

class MsphError(Exception):
    """An error of the msph library, carrying its message."""

class Cloud:
    """A cloud of particles (C-contiguous float64 arrays in)."""

    def __init__(
        self,
        positions: npt.NDArray[np.float64],
        volumes: Optional[npt.NDArray[np.float64]] = None,
        smoothing_lengths: Optional[npt.NDArray[np.float64]] = None,
    ) -> None: ...
    @property
    def dim(self) -> int: ...
    def __len__(self) -> int: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def volumes(self) -> npt.NDArray[np.float64]: ...
    @property
    def smoothing_lengths(self) -> npt.NDArray[np.float64]: ...

class CsrOwner:
    """Keeps a CSR matrix's values alive for the numpy view of them."""

class Operators:
    """The result of a build."""

    @property
    def dim(self) -> int: ...
    def __len__(self) -> int: ...
    @property
    def n_sources(self) -> int: ...
    @property
    def order(self) -> int: ...
    @property
    def n_ghosts(self) -> int: ...
    @property
    def derivatives(self) -> List[str]: ...
    def matrix_parts(self, name: str) -> _Parts: ...
    def operator_parts(
        self, name: str, parities: Sequence[Union[str, float]]
    ) -> Tuple[_Parts, npt.NDArray[np.float64]]: ...
    def raw_parts(self, name: str) -> _Parts: ...
    def ghosts(self) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]: ...
    def summary(self) -> Dict[str, Any]: ...
    def reports(self) -> Dict[str, np.ndarray]: ...

def build(
    cloud: Cloud,
    requests: List[str],
    *,
    kernel: str,
    order: int,
    moment_system: Union[None, str, Tuple[Any, ...]],
    mirrors: List[Tuple[int, float]],
    targets: Optional[npt.NDArray[np.float64]],
    target_h: Optional[npt.NDArray[np.float64]],
    support_rule: Union[None, str, Tuple[Any, ...]],
    adaptive: Union[bool, None, Tuple[float, float]],
    pair_smoothing: str,
    ill_conditioned: str,
    poor_quality: Optional[str],
    condition_limit: float,
    quality_limit: float,
    threads: Optional[int],
) -> Operators: ...
def solve(
    method: str,
    indptr: npt.NDArray[np.int64],
    indices_: npt.NDArray[np.int64],
    data: npt.NDArray[np.float64],
    shape: Tuple[int, int],
    b: npt.NDArray[np.float64],
    x0: npt.NDArray[np.float64],
    *,
    preconditioner: str,
    rtol: float,
    atol: float,
    max_iter: int,
    restart: int,
) -> Tuple[npt.NDArray[np.float64], Dict[str, Any]]: ...
