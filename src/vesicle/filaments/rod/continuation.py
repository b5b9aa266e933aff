"""The rod's continuation in its length ℓ (Sec. 3): the steady rod problem as a system of
the engine, and the two branches followed on it.

:class:`_RodSystem` is the steady problem with the poles held ℓ apart by the multiplier of
the point loads of Eq. 12 (the rod row z_N − z_0 − ℓ; λ = ℓ), a
:class:`vesicle.filaments.system.FilamentSystem` on the mirror-symmetric states or on all
states.  :func:`symmetric_run` follows the symmetric branch by pseudo-arclength continuation
(:mod:`vesicle.numerics.continuation`, the only code that steps a parameter) from just below
the free pole distance (:data:`PULL_START`) to the longest rod asked for, with the test
functions :data:`TESTS` located: the growth rate of each mirror sector, the rod force (its
zero the free shape) and the protrusion measure (its zero ℓ_c).  :func:`one_tube_run` switches
onto the one-tube branch at the branch point (:func:`first_branch_point`, the zero of the
antisymmetric growth rate) along the antisymmetric null vector.  ``docs/rod.md`` (Whole
branches) gives the method and the located points.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from vesicle.errors import ParameterError, check_finite, check_range
from vesicle.filaments.rod.measures import asymmetry, protrusion_measure
from vesicle.filaments.rod.starts import _free_state
from vesicle.filaments.system import FilamentSystem
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import POINT_LOAD as POINT_LOAD_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.numerics.continuation import (
    Point,
    Settings,
    SpecialPoint,
    continue_branch,
    null_vector,
    switch_branch,
)
from vesicle.solvers.integrators import DEFAULT_TOL, Result, fast

#: the branches of the rod's grid datasets (``init``)
BRANCH_INITS = ("symmetric", "asymmetric")

#: the switch onto the one-tube branch: the W-distance of its first point from the branch
#: point along the antisymmetric null vector
SWITCH_AMPLITUDE = 0.02

#: the names of the test functions along a rod branch: the largest growth rate of each
#: mirror sector, the rod force (its zero: the free shape's pole distance, where the rod
#: starts to push) and :func:`protrusion_measure` (its zero: :data:`PROTRUSION_CRITERION`)
TESTS = ("growth_symmetric", "growth_antisymmetric", "force", "protrusion")

#: steps of the rod continuation in its arclength (ℓ and the rms node displacement); the
#: located points do not depend on the largest step (0.05 and 0.1 give them within the
#: location tolerance at v = 0.7, N = 120), the cost does (a third less with 0.1)
STEP_MAX = 0.1
STEP_MIN = 1e-6
#: bound on the error in ℓ of every located point
LOCATE_TOL = 1e-7
#: continuation points per run, at most
MAX_POINTS = 600
#: corrector iterations before a step is refused
_MAX_NEWTON = 8
#: tolerance of the gauge rows of a continuation point: the graded placement of the
#: adaptive gauge holds its rows only to round-off (a row's error moves nodes along the
#: contour, not the shape), which passes this on the shortest pole chords, from N ≈ 300
#: on, where :meth:`vesicle.model.gauge.Gauge.roundoff` takes over
GAUGE_ROW_TOL = 1e-8
#: the longest rod followed by the whole-branch runs
ELL_MAX = 6.0
#: ... or this far past the free pole distance, whichever is longer (small v: long
#: vesicles)
ELL_REACH = 2.2


class _RodSystem(FilamentSystem):
    r"""The steady rod problem at reduced volume v and N intervals as a
    :class:`vesicle.numerics.continuation.System` in λ = ℓ
    (:class:`vesicle.filaments.system.FilamentSystem`;
    the rod row is z_N − z_0 − ℓ), on mirror-symmetric states (``sector="symmetric"``)
    or on all states (``"full"``, the one-tube branch).  The multiplier takes either sign:
    a rod that only pushes is released where it turns negative (the free shape below the
    force zero, :mod:`vesicle.filaments.rod.branches`)."""

    def __init__(
        self, problem: Problem, n: int, tol: float, gauge: Gauge, sector: str = "symmetric"
    ):
        problem = replace(problem, rod=2.0, gauge=gauge)
        super().__init__(
            problem,
            n,
            tol,
            param="rod",
            load="rod_force",
            sector=sector,
            gauge_tol=GAUGE_ROW_TOL,
        )

    def force(self, x: np.ndarray) -> float:
        return float(self.unpack(x)[2]["rod_force"]) / FORCE_UNIT

    def force_slope(self, p: Point) -> float:
        """A test function: d f/dσ along the run at the point p (the multiplier's
        component of the unit tangent, in force units); its zero on a run with dℓ/dσ > 0
        is a maximum or minimum of the force in ℓ."""
        if not hasattr(self, "_load_col"):
            row = self.qy.tocsr()[self.i_load]
            self._load_col = (int(row.indices[0]), float(row.data[0])) if row.nnz else None
        if self._load_col is None:
            return math.nan
        k, c = self._load_col
        return c * float(p.tangent[k]) / FORCE_UNIT

    def tests(self, stability: bool = True) -> dict:
        """The test functions of :data:`TESTS` (without the growth rates if not
        ``stability``; on all states ``growth``, the largest growth rate of every mode,
        instead of the two sectors')."""
        out = {
            "force": lambda p: self.force(p.x),
            "protrusion": lambda p: protrusion_measure(Geometry(*self.unpack(p.x)[:2])),
        }
        if stability and self.sector == "full":
            # an asymmetric state's modes have no parity: the largest growth rate of all
            out["growth"] = self.rate_test("growth_rate")
        elif stability:
            out["growth_symmetric"] = self.rate_test("growth_rate_symmetric")
            out["growth_antisymmetric"] = self.rate_test("growth_rate_antisymmetric")
        return out

    def scalars(self, geo: Geometry, lam: dict) -> dict[str, float]:
        """The rod's multiplier, the protrusion measure and the asymmetry of a point."""
        return {
            "force_multiplier": float(lam["rod_force"]) / FORCE_UNIT,
            "protrusion": protrusion_measure(geo),
            "asymmetry": asymmetry(geo),
        }

    def settings(self, **kw) -> Settings:
        """The continuation settings of the rod (:data:`STEP_MAX`, :data:`STEP_MIN`,
        :data:`LOCATE_TOL`, :data:`MAX_POINTS`), updated by ``kw``."""
        return self.stepped_settings(STEP_MAX, STEP_MIN, LOCATE_TOL, MAX_POINTS, _MAX_NEWTON, **kw)


#: the pulling start of the symmetric run: this far below the free pole distance, so that
#: the force zero (the free shape) is located on the branch, not assumed
PULL_START = 0.05


def rod_problem(
    v: float | None = None,
    pressure: float | None = None,
    *,
    c0: float = 0.0,
    gauge: Gauge = POINT_LOAD_GAUGE,
) -> Problem:
    """The rod's problem without its length: fixed area and volume (``v``) or fixed area
    and pressure (``pressure``, v None)."""
    if v is None:
        if pressure is None:
            raise ParameterError("v", v, "give v in (0, 1] or a pressure")
        return Problem(
            mode="area_pressure", pressure=check_finite("pressure", pressure), c0=c0, gauge=gauge
        )
    if pressure is not None:
        raise ParameterError("pressure", pressure, "only with v=None (area and pressure)")
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    return Problem(mode="area_volume", v=v, c0=c0, gauge=gauge)


def symmetric_run(
    v: float | None = None,
    n: int = 120,
    *,
    pressure: float | None = None,
    c0: float = 0.0,
    problem: Problem | None = None,
    tol: float = DEFAULT_TOL,
    gauge: Gauge = POINT_LOAD_GAUGE,
    ell_max: float | None = None,
    max_wall: float = 1800.0,
    stability: bool = True,
    targets: Sequence[float] = (),
    force_maximum: bool = False,
    free: Result | None = None,
):
    """The symmetric branch in ℓ by pseudo-arclength continuation (through its folds) from
    just below the free pole distance (the rod pulling, :data:`PULL_START`) to ``ell_max``
    (default the longer of :data:`ELL_MAX` and the free pole distance + :data:`ELL_REACH`),
    with the test functions :data:`TESTS` located (and ``force_slope``, whose zero is the
    maximum of the force, with ``force_maximum``) and a state solved at every rod length
    of ``targets`` the branch crosses.

    The problem is ``problem`` (its rod length ignored), or the one of
    :func:`rod_problem` (``v`` or ``pressure``, ``c0``, ``gauge``); ``free``, if given, is
    its relaxed free shape.  Returns (system, free Result,
    :class:`vesicle.numerics.continuation.Branch`)."""
    t0 = time.perf_counter()
    if problem is None:
        problem = rod_problem(v, pressure, c0=c0, gauge=gauge)
    problem = replace(problem, rod=None)
    if free is None:
        free = _free_state(problem, "prolate", n, None, tol, max_wall)
    if not free.converged:
        raise ArithmeticError(f"free shape not found: {free.message}")
    sysr = _RodSystem(problem, n, tol, problem.gauge)
    sysr.stability_on = stability
    sysr.deadline = t0 + max_wall
    ell0 = free.geometry.pole_distance - PULL_START
    if ell_max is None:
        ell_max = max(ELL_MAX, free.geometry.pole_distance + ELL_REACH)
    # the pulling start by the pseudo-transient solver (the free shape's nodes are placed
    # for free poles; Newton alone may not reach the graded placement of a loaded pole)
    lam0 = {**free.multipliers, "rod_force": 0.0}
    start = fast(replace(sysr.problem, rod=ell0), free.contour, tol=tol, multipliers=lam0)
    if not start.converged:
        raise ArithmeticError(f"no converged start at ell={ell0:.10g}: {start.message}")
    tests = sysr.tests(stability)
    if force_maximum:
        tests["force_slope"] = sysr.force_slope
    #: the settings of the run, for a continuation of it (:func:`_continued_run`)
    sysr.run_settings = sysr.settings(
        direction=1,
        lam_min=ell0 - 1e-9,
        lam_max=float(ell_max),
        targets=tuple(float(t) for t in targets if ell0 < t < ell_max),
    )
    branch = continue_branch(
        sysr.system,
        sysr.x_of(start),
        ell0,
        sysr.run_settings,
        tests=tests,
        check=sysr.check,
        reduce=sysr.reduce,
    )
    return sysr, free, branch


def first_branch_point(sym) -> SpecialPoint | None:
    """The first located zero of the antisymmetric growth rate along a symmetric run past
    which the rate is positive (where the symmetric shape loses stability to a one-tube
    mode), or None."""
    rate = sym.tests.get("growth_antisymmetric")
    if rate is None:
        return None
    for q in sym.specials("zero", "growth_antisymmetric"):
        if q.status == "located" and q.index + 1 < rate.size and rate[q.index + 1] > 0:
            return q
    return None


def one_tube_run(
    sym: _RodSystem,
    at: SpecialPoint,
    *,
    amplitude: float = 0.05,
    ell_min: float = 0.0,
    ell_max: float = ELL_MAX,
    max_wall: float = 1800.0,
    stability: bool = True,
    targets: Sequence[float] = (),
    specials: bool = True,
):
    """The one-tube branch from the symmetric branch point ``at`` (a zero of the
    antisymmetric growth rate): :func:`vesicle.numerics.continuation.switch_branch` along the null
    vector of F_x in the mirror-antisymmetric sector, on the whole space, through its
    folds to ``ell_min`` or ``ell_max``, a point solved at every rod length of
    ``targets`` the branch crosses.  With ``specials`` the folds, the branch points and
    the zeros of the test functions (:meth:`_RodSystem.tests`) are located on the way;
    without, only the targets are solved (and the stored scalars are the times of the
    points).  The spontaneous curvature is that of ``sym`` (:func:`symmetric_run`'s
    ``c0``).  Returns (full system, Branch)."""
    full = _RodSystem(sym.problem, sym.n, sym.tol, sym.gauge, sector="full")
    full.stability_on = stability and specials
    full.deadline = time.perf_counter() + max_wall
    p = full.lift_point(sym, at.point)
    phi = null_vector(p.jac, full.qy_anti, full.qe_anti)
    settings = full.settings(
        lam_min=float(ell_min),
        lam_max=float(ell_max),
        targets=tuple(float(t) for t in targets),
        detect_folds=specials,
        detect_branch_points=specials,
    )
    branch = switch_branch(
        full.system,
        p,
        settings,
        amplitude=amplitude,
        phi=phi,
        tests=full.tests(stability) if specials else None,
        check=full.check,
        reduce=full.reduce if specials else _clock,
    )
    return full, branch


def _clock(x: np.ndarray, ell: float) -> dict[str, float]:
    """The reduction of a run that stores only when each point was accepted."""
    return {"time": time.perf_counter()}
