"""snakephase for Python: geometric-phase fields, simulations, periodic
orbits, gait optimisation and the paper's figures for multi-link wheeled
snake robots with passive joints, as NumPy arrays.

Every function runs the ``snakephase`` command of the same name in this
process, with the command line's own checks, defaults and messages, and
returns what its files would hold. Keyword arguments are the command's
flags with underscores for dashes (``link_length=`` for ``--link-length``);
a flag without a value is ``True``; any flag of the command not named in a
signature can be given too. Values are written as the command line takes
them: a pair as ``(1, 2)`` or ``"1,2"``, a range as ``(-2.5, 2.5)`` or
``"-2.5:2.5"``, repeated flags (``gait``, ``init``, ``set``) as a list or
a dict ``{"a3": 0.2}``.

Bad arguments raise ``ValueError`` with the command line's message; a
failure while working raises ``RuntimeError``. Long calls release the GIL
and can be interrupted with Ctrl-C: the call raises ``KeyboardInterrupt``
at once, and the work it leaves finishes on its worker thread, unused
(the next call gets another thread).

>>> import snakephase as sp
>>> f = sp.field(links=3, res=64, cpu=True)
>>> f.values.shape
(64, 64)
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native

__all__ = [
    "Field",
    "Run",
    "field",
    "simulate_kinematic",
    "simulate_dynamic",
    "orbit_kinematic",
    "orbit_dynamic",
    "optimize_kinematic",
    "optimize_dynamic",
    "figure",
    "figure_ids",
    "compare",
    "LOG_DTYPE",
]

__version__ = "0.1.0"

#: Flags given once per value (``--gait a1=… --gait a2=…``).
_REPEATED = frozenset({"set", "gait", "init", "trajectory"})


def _number(v: Any) -> str:
    """A number as the command line reads it back exactly."""
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def _joined(v: Any, sep: str = ",") -> str:
    if isinstance(v, str):
        return v
    return sep.join(_number(x) for x in v)


def _range(v: Any) -> str:
    """``(lo, hi)`` as ``lo:hi``; ``((lo, hi), (lo, hi))`` as ``lo:hi,lo:hi``."""
    if isinstance(v, str):
        return v
    v = tuple(v)
    if len(v) == 2 and not any(isinstance(x, (tuple, list, str)) for x in v):
        return f"{_number(v[0])}:{_number(v[1])}"
    return ",".join(_range(p) for p in v)


def _res(v: Any) -> str:
    """``N`` or ``(nx, ny)`` as ``NXxNY``."""
    if isinstance(v, (str, int, np.integer)):
        return str(v)
    nx, ny = v
    return f"{nx}x{ny}"


def _assignments(v: Any) -> List[str]:
    """``"a3=0.2"``, a list of them, or ``{"a3": 0.2}`` / ``{3: 0.2}``."""
    if isinstance(v, str):
        return [v]
    if isinstance(v, Mapping):
        out = []
        for k, x in v.items():
            name = str(k) if str(k).startswith("a") else f"a{k}"
            out.append(f"{name}={x if isinstance(x, str) else _number(x)}")
        return out
    return [str(x) for x in v]


def _argv(**kw: Any) -> List[str]:
    """Keyword arguments as the command line's flags, each ``--flag=value``."""
    out: List[str] = []
    for key, v in kw.items():
        if v is None or v is False:
            continue
        flag = "--" + key.replace("_", "-")
        if v is True:
            out.append(flag)
        elif key in _REPEATED:
            out.extend(f"{flag}={item}" for item in _assignments(v))
        elif key == "range":
            out.append(f"{flag}={_range(v)}")
        elif key == "res":
            out.append(f"{flag}={_res(v)}")
        elif isinstance(v, (list, tuple)):
            out.append(f"{flag}={_joined(v)}")
        elif isinstance(v, os.PathLike):
            out.append(f"{flag}={os.fspath(v)}")
        else:
            out.append(f"{flag}={_number(v)}")
    return out


class Field:
    """One evaluated component of ``field``.

    Attributes:
        component: its name (``"dA_x"``).
        values: float64 array ``[ny, nx]`` (``[ny, nx, 2]`` for the vector
            components ``A_*`` and ``J_k``), raw (never display-scaled), NaN
            where masked.
        mask: bool array ``[ny, nx]``, True where the value is valid.
        x: the α_i coordinate of each column (rad).
        y: the α_j coordinate of each row (rad).
        meta: the JSON sidecar ``field --npy`` writes, as a dict.
    """

    __slots__ = ("component", "values", "mask", "x", "y", "meta")

    def __init__(self, d: Dict[str, Any]) -> None:
        self.component: str = d["component"]
        self.values: np.ndarray = d["values"]
        self.mask: np.ndarray = d["mask"]
        self.x: np.ndarray = d["x"]
        self.y: np.ndarray = d["y"]
        self.meta: Dict[str, Any] = json.loads(d["meta"])

    def __repr__(self) -> str:
        return (
            f"Field({self.component!r}, shape={self.values.shape}, "
            f"valid={float(self.mask.mean()):.3f})"
        )


def field(
    links: int = 3,
    commanded: Union[Tuple[int, int], str] = (1, 2),
    component: Union[str, Sequence[str]] = "dA_x",
    res: Union[int, Tuple[int, int], str] = 512,
    range: Union[Tuple[float, float], str, Sequence[Tuple[float, float]]] = (-2.5, 2.5),
    set: Union[None, str, Sequence[str], Mapping[Any, Any]] = None,
    cpu: bool = False,
    precision: str = "f32",
    backend: Optional[str] = None,
    **flags: Any,
) -> Union[Field, Dict[str, Field]]:
    """A shape-space field over a grid (``snakephase field``).

    Args:
        links: number of links m (3..=32).
        commanded: the two commanded joints (1-based): the grid's axes.
        component: one component (a :class:`Field` is returned) or several
            (a list, or names joined by commas: a dict name -> Field).
        res: points per axis, or ``(nx, ny)``.
        range: ``(lo, hi)`` of both axes (rad), or one pair per axis.
        set: slices of the joints off the axes, ``{"a3": 0.2}`` or
            ``["a3=0.5*a1"]``; others are 0.
        cpu: evaluate on the CPU (f64 reference) instead of the GPU.
        precision: GPU precision, ``"f32"`` or ``"f64"``.
        backend: GPU backend (``"vulkan"``, ``"gl"``, …); WGPU_BACKEND or
            auto when not given.
        **flags: any other flag of ``snakephase field`` (``link_length``,
            ``memory_budget_mib``, ``slice_from``, …).
    """
    if isinstance(component, str):
        names = [c.strip() for c in component.split(",")]
        many = len(names) > 1
    else:
        names = [str(c) for c in component]
        many = True
    argv = _argv(
        links=links,
        commanded=commanded,
        component=",".join(names),
        res=res,
        range=range,
        set=set,
        cpu=cpu,
        precision=precision,
        backend=backend,
        **flags,
    )
    fields = [Field(d) for d in _native.field(argv)]
    if many:
        return {f.component: f for f in fields}
    return fields[0]


class Run:
    """A finished simulation.

    Attributes:
        columns: the trajectory CSV's column names (``t, x, y, theta,
            a1, …`` and the rates ``da1, …`` where the CSV has them).
        data: float64 array ``[samples, len(columns)]``, the CSV's values.
        t: the sample times (s), ``data[:, 0]``.
        ending: how the run ended (``{"kind": "completed"}``, …).
        summary: the JSON summary ``--summary`` writes, as a dict
            (computed on first use).

    ``png()`` draws the run figure ``--png`` writes; in a notebook the run
    shows as that figure.
    """

    def __init__(self, native: Any) -> None:
        self._native = native
        self.columns: List[str] = native.columns()
        self.data: np.ndarray = native.data()
        self.t: np.ndarray = self.data[:, 0]
        self.ending: Dict[str, Any] = json.loads(native.ending())
        self._summary: Optional[Dict[str, Any]] = None
        self._png: Optional[bytes] = None

    @property
    def summary(self) -> Dict[str, Any]:
        if self._summary is None:
            self._summary = json.loads(self._native.summary())
        return self._summary

    def column(self, name: str) -> np.ndarray:
        """One column of :attr:`data` by its name (``"a3"``)."""
        return self.data[:, self.columns.index(name)]

    def png(self) -> bytes:
        """The run figure as PNG bytes."""
        if self._png is None:
            self._png = self._native.png()
        return self._png

    def _repr_png_(self) -> bytes:
        return self.png()

    def __repr__(self) -> str:
        return f"Run({len(self.t)} samples, columns={self.columns}, ending={self.ending['kind']!r})"


def simulate_kinematic(
    links: int = 3,
    commanded: Union[Tuple[int, int], str] = (1, 2),
    gait: Union[str, Sequence[str]] = (),
    init: Union[None, str, Sequence[str], Mapping[Any, Any]] = None,
    t_end: Optional[float] = None,
    dt_out: Optional[float] = None,
    frame: Optional[str] = None,
    **flags: Any,
) -> Run:
    """A kinematic run (``snakephase simulate kinematic``, §3).

    Args:
        links: number of links m.
        commanded: the two commanded joints (1-based).
        gait: one ``aK=EXPR`` per commanded joint, in t (s).
        init: initial angles of passive joints, ``{"a3": 2.8}``; others 0.
        t_end: end time, s (required).
        dt_out: output sample spacing, s (the command line's default when
            not given).
        frame: a frame besides link 1's for the summary's per-cycle numbers
            (``"link:K"`` or ``"com"``).
        **flags: any other flag (``rates=True``, ``rtol``, ``period``, …).
    """
    argv = _argv(
        links=links,
        commanded=commanded,
        gait=gait,
        init=init,
        t_end=t_end,
        dt_out=dt_out,
        frame=frame,
        **flags,
    )
    return Run(_native.simulate("kinematic", argv))


def simulate_dynamic(
    links: int = 3,
    gait: Union[str, Sequence[str]] = (),
    init: Union[None, str, Sequence[str], Mapping[Any, Any]] = None,
    t_end: Optional[float] = None,
    dt_out: Optional[float] = None,
    frame: Optional[str] = None,
    **flags: Any,
) -> Run:
    """A dynamic run (``snakephase simulate dynamic``, §4): one commanded
    joint, springs and dampers; the columns carry the joint rates.

    Args are those of :func:`simulate_kinematic` (one gait only), and any
    flag of the command (``spring``, ``damping``, ``mass_link``, …).
    """
    argv = _argv(
        links=links, gait=gait, init=init, t_end=t_end, dt_out=dt_out, frame=frame, **flags
    )
    return Run(_native.simulate("dynamic", argv))


def orbit_kinematic(
    links: int = 3,
    commanded: Union[Tuple[int, int], str] = (1, 2),
    gait: Union[str, Sequence[str]] = (),
    period: Optional[float] = None,
    init: Union[None, str, Sequence[str], Mapping[Any, Any]] = None,
    starts: int = 5,
    frame: str = "link:1",
    **flags: Any,
) -> List[Dict[str, Any]]:
    """Periodic orbits of the kinematic model (``snakephase orbit
    kinematic``): the ``orbits`` of its ``--json`` document.

    Args:
        gait: one periodic ``aK=EXPR`` per commanded joint.
        period: the gait period, s (2π when not given).
        init: the first start of the passive joints.
        starts: lattice starts per passive joint.
        frame: frame of the displacement per period.
    """
    argv = _argv(
        links=links,
        commanded=commanded,
        gait=gait,
        period=period,
        init=init,
        starts=starts,
        frame=frame,
        **flags,
    )
    return json.loads(_native.orbit("kinematic", argv))["orbits"]


def orbit_dynamic(links: int = 3, **flags: Any) -> List[Dict[str, Any]]:
    """Periodic orbits of the dynamic model (``snakephase orbit dynamic``):
    the ``orbits`` of its ``--json`` document. Flags as the command's
    (``offset``, ``amplitude``, ``omega``, ``spring``, ``damping``, …)."""
    argv = _argv(links=links, **flags)
    return json.loads(_native.orbit("dynamic", argv))["orbits"]


#: The dtype of an optimisation's log: the columns of ``--log``.
LOG_DTYPE = np.dtype(
    [
        ("iteration", np.int64),
        ("evaluations", np.int64),
        ("best", np.float64),
        ("mean", np.float64),
        ("feasible", np.int64),
        ("stage", "U6"),
    ]
)


def _optimum(model: str, argv: List[str]) -> Tuple[Dict[str, Any], np.ndarray]:
    best, log = _native.optimize(model, argv)
    return json.loads(best), np.array(log, dtype=LOG_DTYPE)


def optimize_kinematic(
    links: int,
    commanded: Union[Tuple[int, int], str],
    harmonics: int,
    amplitude_max: float,
    objective: str = "displacement",
    frame: str = "link:1",
    budget: Optional[int] = None,
    seed: int = 0,
    **flags: Any,
) -> Tuple[Dict[str, Any], np.ndarray]:
    """The best steady Fourier gait of the kinematic model (``snakephase
    optimize kinematic``).

    Returns:
        ``(best, log)``: the best-gait TOML ``--out`` writes as a dict (a
        ``simulate kinematic --config`` file), and the ``--log`` table as a
        structured array of :data:`LOG_DTYPE`.
    """
    argv = _argv(
        links=links,
        commanded=commanded,
        harmonics=harmonics,
        amplitude_max=amplitude_max,
        objective=objective,
        frame=frame,
        budget=budget,
        seed=seed,
        **flags,
    )
    return _optimum("kinematic", argv)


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
    """The best Fourier gait of a1 in the dynamic model (``snakephase
    optimize dynamic``); returns ``(best, log)`` as
    :func:`optimize_kinematic`."""
    argv = _argv(
        links=links,
        omega=omega,
        amplitude_max=amplitude_max,
        harmonics=harmonics,
        objective=objective,
        frame=frame,
        budget=budget,
        seed=seed,
        **flags,
    )
    return _optimum("dynamic", argv)


def figure_ids() -> List[str]:
    """The ids of the paper's figures (``fig04``, …, ``supp-fig1``)."""
    return list(_native.figure_ids())


def figure(id: str, **flags: Any) -> bytes:
    """Figure ``id`` of the paper as PNG bytes (``snakephase figures ID``;
    flags ``res``, ``scale``, ``quick``, ``backend``, …)."""
    return bytes(_native.figure(id, _argv(**flags)))


def compare(
    a: Union[str, "os.PathLike[str]"],
    b: Union[str, "os.PathLike[str]"],
    mean: Optional[float] = None,
    p999: Optional[float] = None,
) -> Dict[str, Any]:
    """FLIP statistics of PNG ``b`` against the reference ``a``
    (``snakephase compare``): ``mean``, ``p999``, ``within`` (both under
    the thresholds), ``limits``, ``width``, ``height``."""
    argv = [os.fspath(a), os.fspath(b)] + _argv(mean=mean, p999=p999)
    return json.loads(_native.compare(argv))
