"""What a continuation run takes and what it gives back: the records of a branch.

A run (:func:`vesicle.numerics.continuation.continue_branch`) takes a :class:`System`, the
equations F(x, λ) = 0 with their sparse Jacobian, and its :class:`Settings`; it gives back a
:class:`Branch`: the converged :class:`Point` s (solution, tangent, F_x and F_λ, and the
test-function values, each computed when first read: :class:`PointTests`) and the located
:class:`SpecialPoint` s.  The callbacks a run accepts have the types :data:`TestFunction`,
:data:`Check` and :data:`Reduce`.  Nothing here knows about vesicles, and no equation of
the paper enters (the method is in ``docs/continuation.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from vesicle.numerics.bordered import ScaledLU

__all__ = [
    "BRANCH_STATUSES",
    "CALLBACK_ERRORS",
    "LOCATE_STATUSES",
    "Branch",
    "Check",
    "Point",
    "PointTests",
    "Reduce",
    "Settings",
    "SpecialPoint",
    "System",
    "TestFunction",
    "max_abs",
]

#: errors a residual or Jacobian callback may raise at a bad iterate: the corrector fails
CALLBACK_ERRORS = (ArithmeticError, ValueError, np.linalg.LinAlgError, RuntimeError)

#: values of :attr:`Branch.status`
BRANCH_STATUSES = ("max_steps", "bound", "stopped", "step_too_small", "start_failed")

#: values of :attr:`SpecialPoint.status`
LOCATE_STATUSES = ("located", "discontinuous", "not_located")


def max_abs(f: np.ndarray) -> float:
    """The default residual norm, max_i |F_i|."""
    return float(np.max(np.abs(f))) if f.size else 0.0


@dataclass(frozen=True)
class System:
    """The equations F(x, λ) = 0 of one branch family.

    Parameters
    ----------
    residual : ``residual(x, lam) -> F`` (shape (n,)).
    jacobian : ``jacobian(x, lam) -> (F_x, F_lam)``: F_x a scipy.sparse (n, n) matrix;
        F_lam the (n,) vector ∂F/∂λ, or None for central differences of ``residual``.
    norm : the residual norm the corrector drives below ``Settings.tol`` (default
        :func:`max_abs`).
    fd_step : relative λ step of the finite-difference F_λ, h = fd_step max(1, |λ|).
    """

    residual: Callable[[np.ndarray, float], np.ndarray]
    jacobian: Callable[[np.ndarray, float], tuple[sp.spmatrix, np.ndarray | None]]
    norm: Callable[[np.ndarray], float] = max_abs
    fd_step: float = 1e-6

    def linearise(self, x: np.ndarray, lam: float) -> tuple[sp.csc_matrix, np.ndarray]:
        """F_x (as CSC) and F_λ at (x, λ); F_λ by central differences if not supplied."""
        f_x, f_lam = self.jacobian(x, lam)
        if f_lam is None:
            h = self.fd_step * max(1.0, abs(lam))
            f_lam = (self.residual(x, lam + h) - self.residual(x, lam - h)) / (2.0 * h)
        return sp.csc_matrix(f_x), np.asarray(f_lam, dtype=float)


@dataclass(frozen=True)
class Settings:
    """Parameters of a continuation run.

    Parameters
    ----------
    mode : ``"arclength"`` (pseudo-arclength) or ``"natural"`` (λ stepped, x corrected).
    newton : ``"full"`` (a new Jacobian every corrector iteration) or ``"chord"`` (every
        iteration from a point reuses one LU: the bordered matrix at that point, whose
        F_x is already there for its tangent; full Newton only if the chord iteration
        fails).  Chord saves Jacobians where they are expensive (the vesicle's costs 36
        residuals) at the price of linear convergence: raise ``target_newton`` with it.
    ds, ds_min, ds_max : first, smallest and largest step (W-arclength; Δλ in natural mode).
    direction : sign of dλ/ds on the first step (when no start tangent is given).
    max_steps : accepted points after the start.
    lam_min, lam_max : the run ends on these bounds, with a point solved exactly there.
    targets : λ values at which a point is solved exactly whenever the branch crosses them.
    stop_at : kinds (``fold``, ``branch_point``, ``zero``, ``target``) or test-function
        names whose first special point ends the run there (status ``stopped``), e.g. the
        rod's force returning to zero.
    tol : the corrector has converged when ``System.norm(F) <= tol``.
    max_newton : corrector iterations before the step is called failed.
    target_newton : iterations the step control aims at (h ← h (t+1)/(k+1), clipped to
        [0.5, 2]).
    x_weight, lam_weight : the weights w_x (scalar or (n,)) and w_λ of the arclength norm.
    detect_folds, detect_branch_points : look for sign changes of t_λ and of the orientation.
    locate_tol : the bound on the error in λ of every located point.
    max_locate : corrector solves allowed to locate one special point.
    store_x : keep the full x of every point in :attr:`Branch.x`.
    """

    mode: str = "arclength"
    newton: str = "full"
    ds: float = 0.05
    ds_min: float = 1e-8
    ds_max: float = 0.5
    direction: int = 1
    max_steps: int = 200
    lam_min: float = -math.inf
    lam_max: float = math.inf
    targets: tuple[float, ...] = ()
    stop_at: tuple[str, ...] = ()
    tol: float = 1e-10
    max_newton: int = 8
    target_newton: int = 3
    x_weight: float | np.ndarray = 1.0
    lam_weight: float = 1.0
    detect_folds: bool = True
    detect_branch_points: bool = True
    locate_tol: float = 1e-8
    max_locate: int = 80
    store_x: bool = True

    def __post_init__(self):
        if self.mode not in ("arclength", "natural"):
            raise ValueError(f"mode must be 'arclength' or 'natural', not {self.mode!r}")
        if self.newton not in ("full", "chord"):
            raise ValueError(f"newton must be 'full' or 'chord', not {self.newton!r}")
        if not 0.0 < self.ds_min <= self.ds <= self.ds_max:
            raise ValueError("need 0 < ds_min <= ds <= ds_max")
        if self.direction not in (1, -1):
            raise ValueError("direction must be +1 or -1")
        if not self.lam_min < self.lam_max:
            raise ValueError("need lam_min < lam_max")


@dataclass
class Point:
    """A converged point of a branch, with what the engine computed there.

    ``tangent`` is dy/dσ for y = (x, λ): the predictor direction (unit in the W-norm in
    arclength mode; λ-component ±1 in natural mode); ``row`` the border of the corrector
    that starts from here (W t, or ±e_λ), with ⟨row, tangent⟩ = 1.  ``jac`` and ``f_lam``
    are F_x and F_λ at the point, for the test functions.
    """

    x: np.ndarray
    lam: float
    tangent: np.ndarray
    row: np.ndarray
    jac: sp.csc_matrix
    f_lam: np.ndarray
    orientation: int
    newton: int
    s: float
    tests: Mapping[str, float] = field(default_factory=dict)
    #: the LU of [[F_x, F_λ], [row]] here, made on the first chord step from this point
    chord_lu: ScaledLU | None = field(default=None, repr=False)
    #: the LU of [[F_x, F_λ], [e_λ]] here, made on the first fixed-λ solve from this point
    lam_lu: ScaledLU | None = field(default=None, repr=False)

    @property
    def y(self) -> np.ndarray:
        return np.append(self.x, self.lam)

    @property
    def tangent_lam(self) -> float:
        return float(self.tangent[-1])


#: a test function: a smooth scalar of a converged point whose zeros are special points
TestFunction = Callable[[Point], float]


class PointTests(Mapping):
    """The test-function values of a point, each evaluated when first read.

    A location iterate needs one of them (the one it locates); the others, e.g. growth
    rates from an eigenvalue problem, are computed only if read (a point stored on the
    branch or a located special point reads them all)."""

    def __init__(self, tests: Mapping[str, TestFunction], point: Point):
        self._tests = tests
        self._point = point
        self._values: dict[str, float] = {}

    def __getitem__(self, name: str) -> float:
        if name not in self._values:
            self._values[name] = float(self._tests[name](self._point))
        return self._values[name]

    def __iter__(self):
        return iter(self._tests)

    def __len__(self) -> int:
        return len(self._tests)


#: the check of a new point against the previous one: None to accept, else the reason
Check = Callable[[Point, Point], str | None]

#: a reduction of a point to named scalars stored along the branch
Reduce = Callable[[np.ndarray, float], Mapping[str, float]]


@dataclass
class SpecialPoint:
    """A located special point.

    ``kind`` is ``fold``, ``branch_point``, ``zero`` (of the test function ``name``),
    ``target`` or ``bound``; ``status`` one of :data:`LOCATE_STATUSES`; ``index`` the
    branch index of the regular point before it; ``point`` the solution there (with its
    tangent, Jacobian and test-function values).
    """

    kind: str
    status: str
    point: Point
    index: int
    name: str | None = None

    @property
    def lam(self) -> float:
        return self.point.lam

    @property
    def x(self) -> np.ndarray:
        return self.point.x

    @property
    def tests(self) -> Mapping[str, float]:
        return self.point.tests


@dataclass
class Branch:
    """A computed branch: one entry per accepted point (the start first).

    Attributes
    ----------
    lam, s, tangent_lam, newton, orientation : λ, arclength from the start, dλ/ds, corrector
        iterations and the orientation sign (±1) of each point.
    x : (points, n) array of the solutions, or None without ``Settings.store_x``.
    tangent : (points, n + 1) array of the unit tangents dy/dσ at the points (with ``x``),
        or None.
    reduced : arrays of the named scalars returned by the ``reduce`` callback.
    tests : arrays of the test-function values.
    special : the special points in the order met.
    status : why the run ended (:data:`BRANCH_STATUSES`); ``message`` says more.
    rejected : steps halved (corrector failures and rejections by the check).
    last : the last accepted point (restart a run from it with :func:`continue_branch`).
    """

    lam: np.ndarray
    s: np.ndarray
    tangent_lam: np.ndarray
    newton: np.ndarray
    orientation: np.ndarray
    x: np.ndarray | None
    reduced: dict[str, np.ndarray]
    tests: dict[str, np.ndarray]
    special: list[SpecialPoint]
    status: str
    message: str
    rejected: int
    last: Point | None
    tangent: np.ndarray | None = None

    def specials(self, kind: str, name: str | None = None) -> list[SpecialPoint]:
        """The special points of one kind (and test-function name)."""
        return [p for p in self.special if p.kind == kind and (name is None or p.name == name)]

    def to_xarray(self):
        """The branch as an :class:`xarray.Dataset` (dimensions ``point``, ``dof``,
        ``special``; the run's status and message as attributes)."""
        import xarray as xr

        data = {
            "lam": ("point", self.lam),
            "s": ("point", self.s),
            "tangent_lam": ("point", self.tangent_lam),
            "newton": ("point", self.newton),
            "orientation": ("point", self.orientation),
        }
        data.update({k: ("point", v) for k, v in self.reduced.items()})
        data.update({f"test_{k}": ("point", v) for k, v in self.tests.items()})
        if self.x is not None:
            data["x"] = (("point", "dof"), self.x)
        sp_ = self.special
        data["special_kind"] = ("special", np.array([p.kind for p in sp_], dtype=str))
        data["special_name"] = ("special", np.array([p.name or "" for p in sp_], dtype=str))
        data["special_status"] = ("special", np.array([p.status for p in sp_], dtype=str))
        data["special_lam"] = ("special", np.array([p.lam for p in sp_], dtype=float))
        data["special_index"] = ("special", np.array([p.index for p in sp_], dtype=int))
        return xr.Dataset(data, attrs={"status": self.status, "message": self.message})
