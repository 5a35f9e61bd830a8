"""Type stubs of snakephase: fields, simulations, orbits, gait optimisation
and the paper's figures for wheeled snake robots with passive joints."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Pair = Union[Tuple[int, int], str]
_Assignments = Union[None, str, Sequence[str], Mapping[Any, Any]]
_Path = Union[str, "os.PathLike[str]"]

class Field:
    """One evaluated component of :func:`field`."""

    component: str
    values: npt.NDArray[np.float64]
    mask: npt.NDArray[np.bool_]
    x: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64]
    meta: Dict[str, Any]
    def __init__(self, d: Dict[str, Any]) -> None: ...

class Run:
    """A finished simulation."""

    columns: List[str]
    data: npt.NDArray[np.float64]
    t: npt.NDArray[np.float64]
    ending: Dict[str, Any]
    @property
    def summary(self) -> Dict[str, Any]: ...
    def column(self, name: str) -> npt.NDArray[np.float64]: ...
    def png(self) -> bytes: ...
    def _repr_png_(self) -> bytes: ...

LOG_DTYPE: np.dtype[Any]

def field(
    links: int = 3,
    commanded: _Pair = (1, 2),
    component: Union[str, Sequence[str]] = "dA_x",
    res: Union[int, Tuple[int, int], str] = 512,
    range: Union[Tuple[float, float], str, Sequence[Tuple[float, float]]] = (-2.5, 2.5),
    set: _Assignments = None,
    cpu: bool = False,
    precision: str = "f32",
    backend: Optional[str] = None,
    **flags: Any,
) -> Union[Field, Dict[str, Field]]:
    """A shape-space field over a grid (``snakephase field``)."""

def simulate_kinematic(
    links: int = 3,
    commanded: _Pair = (1, 2),
    gait: Union[str, Sequence[str]] = (),
    init: _Assignments = None,
    t_end: Optional[float] = None,
    dt_out: Optional[float] = None,
    frame: Optional[str] = None,
    **flags: Any,
) -> Run:
    """A kinematic run (``snakephase simulate kinematic``)."""

def simulate_dynamic(
    links: int = 3,
    gait: Union[str, Sequence[str]] = (),
    init: _Assignments = None,
    t_end: Optional[float] = None,
    dt_out: Optional[float] = None,
    frame: Optional[str] = None,
    **flags: Any,
) -> Run:
    """A dynamic run (``snakephase simulate dynamic``)."""

def orbit_kinematic(
    links: int = 3,
    commanded: _Pair = (1, 2),
    gait: Union[str, Sequence[str]] = (),
    period: Optional[float] = None,
    init: _Assignments = None,
    starts: int = 5,
    frame: str = "link:1",
    **flags: Any,
) -> List[Dict[str, Any]]:
    """Periodic orbits of the kinematic model (``snakephase orbit kinematic``)."""

def orbit_dynamic(links: int = 3, **flags: Any) -> List[Dict[str, Any]]:
    """Periodic orbits of the dynamic model (``snakephase orbit dynamic``)."""

def optimize_kinematic(
    links: int,
    commanded: _Pair,
    harmonics: int,
    amplitude_max: float,
    objective: str = "displacement",
    frame: str = "link:1",
    budget: Optional[int] = None,
    seed: int = 0,
    **flags: Any,
) -> Tuple[Dict[str, Any], np.ndarray]:
    """The best steady gait of the kinematic model and the search's log."""

def optimize_dynamic(
    links: int,
    omega: float,
    amplitude_max: float,
    harmonics: int = 1,
    objective: str = "speed",
    frame: str = "link:1",
    budget: Optional[int] = None,
    seed: int = 0,
    **flags: Any,
) -> Tuple[Dict[str, Any], np.ndarray]:
    """The best gait of a1 in the dynamic model and the search's log."""

def figure_ids() -> List[str]:
    """The ids of the paper's figures."""

def figure(id: str, **flags: Any) -> bytes:
    """Figure ``id`` of the paper as PNG bytes."""

def compare(
    a: _Path, b: _Path, mean: Optional[float] = None, p999: Optional[float] = None
) -> Dict[str, Any]:
    """FLIP statistics of PNG ``b`` against the reference ``a``."""
