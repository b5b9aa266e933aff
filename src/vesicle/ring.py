r"""The ring filament of Sec. 4: a ring of radius :math:`r` holding the equator.

Model
-----
The equator node :math:`N/2` (mid-arclength: the gauge keeps the chords equal) is held at
:math:`\rho = r` by a Lagrange multiplier, the total radial force :math:`F` of the ring,
which enters the normal velocity as :math:`F\,n_\rho/(2\pi r\,\Delta s)` at that node
(:func:`vesicle.dynamics.ring_load`, the grid form of the force balance
:math:`\eta v_n + F\,\delta(z)/(2\pi r) = 0` of Sec. 4).  Area and volume are fixed
(:math:`v`), so σ and p are multipliers as well.  In the paper's units the force is
:math:`f = F R_0/(4\pi\kappa)`, i.e. ``F/(4π)`` of the code's κ = R0 = 1.

Three measures of the force
---------------------------
``force``
    The multiplier, :math:`f = F/(4\pi)`.
``force_energy``
    The derivative of the energy along the branch.  The multiplier of the constraint
    :math:`\rho_{N/2} = r` is :math:`F = dE_{\rm phys}/dr_{\rm phys}` (A and V being held,
    the σ and p terms do not change); with :math:`E` in :math:`8\pi\kappa` and :math:`r`
    in :math:`R_0`, :math:`F = (8\pi\kappa/R_0)\,dE/dr`, so

    .. math::  f = \frac{F R_0}{4\pi\kappa} = 2\,\frac{dE}{dr}.

``force_ring2``
    Eq. (ring2) as printed, :math:`F = 2\pi r\kappa\,(H_0 - H(z_1))/z_1`, converted to
    :math:`f`.  :math:`H(z_1)` is the mean curvature ``k`` nodes from the ring
    (:data:`RING2_OFFSET`, default 3, so :math:`z_1 = |z_{N/2\pm k} - z_{N/2}| \approx
    3\Delta s`, returned as ``z1``), averaged over the two sides.  :math:`H_0`, the
    curvature at the ring, is extrapolated to the ring from the nodes 3..8 of each side
    (quartic in s), because the node value itself is polluted by the discrete point load
    (the fourth-order stencil turns the δ into a kink plus a parasitic mode decaying as
    :math:`(7-4\sqrt3)^{|i|} \approx 0.07^{|i|}`), an error that does not vanish with N.
    The difference quotient carries an O(z1) bias from the curvature of H(z), so the
    estimate converges only at first order in 1/N.

    Integrating the force balance across the ring gives
    :math:`2\pi r\kappa\,[\partial_s H]^{0^+}_{0^-} = -F`: *both* sides of the ring carry
    the kink of Eq. (ring1), so for a mirror-symmetric shape the slope on one side is
    :math:`-F/(4\pi r\kappa)`, half of what Eq. (ring1) states.  Eq. (ring2) as printed
    therefore estimates :math:`F/2`, i.e. :math:`f_{\rm ring2} \approx f/2 = dE/dr` — the
    quantity the paper compares with :math:`dE/dr` in Fig. 3b.
``force_kink``
    The total force from the same curvature data done accurately:
    :math:`F = -2\pi r\kappa\,(\partial_s H(0^+) - \partial_s H(0^-))`, the one-sided
    slopes taken from the quartic fits above.  It agrees with the multiplier to
    ~0.1 % at N ≥ 120 (before the force extremum), which checks the factor 2.  Neither
    this nor Eq. (ring2) has a spontaneous-curvature term (:func:`ring2_force`).

Branches and their labels
-------------------------
A shape is labelled ``prolate`` if the principal curvature at its poles exceeds that of
the unit sphere of the same area, :math:`C_{\rm pole} = (H_0 + H_N)/4 > 1` (sharper poles),
and ``oblate`` otherwise (flattened or dimpled poles).  A branch is followed from the
force-free shape of its init (a relaxed spheroid) in both directions of :math:`r` by
pseudo-arclength continuation (:mod:`vesicle.continuation`): the unknowns are those of
:class:`vesicle.solvers.FastSystem` at inv_dt = 0 (the steady problem: nodes, σ, p, the
ring force), restricted to mirror-symmetric states (:class:`_RingSystem`), and the
parameter is r.  The arclength is :math:`\sqrt{\Delta r^2 + \overline{|\Delta\vec r_i|^2}}`
(weight 1/√N on the node coordinates, 0 on the multipliers), in steps of at most
:data:`STEP_MAX`; a point is accepted if the corrector meets the criterion of
:func:`vesicle.solvers.fast`, the shape is sound (no crossing of the axis, no
self-intersection, poles apart) and no node lies farther than :data:`JUMP_TOL` from the
predicted position; a refused step is halved, down to :data:`STEP_MIN`, below which the
branch has ended.  Because the corrector is bordered by the arclength condition, the
branch goes through its folds (where dr/ds = 0 and the Jacobian at fixed r is singular);
each fold is located to :data:`LOCATE_TOL` in r.

:func:`ring_branch` reports, on a grid of r, the first pass of the branch: each grid
radius is solved exactly where the continuation first crosses it, and each side stops at
its first fold.  The first grid radius past the end gets status ``branch_lost`` if a
solve there from the end of the branch converged (to another shape: the state stored is
that one, labelled by its own shape) or the solver's status (``not_converged`` /
``diverged``) otherwise, and the radii beyond it are not attempted (``branch_lost``, no
state).  The other branch is never stored in place of the followed one without that
status.  :func:`ring_branch_full` follows each side through :data:`FULL_FOLDS` fold (onto
the part that turns back, unstable to a mirror-symmetric mode) to the next fold, a bound
or the end of the shape, along its arclength, with the linear stability at every point and
the zeros of the test functions :data:`TESTS` located (the largest growth rate of each
mirror sector: a symmetric zero is a fold, an antisymmetric one a symmetry-breaking
branch point; the ring force: the force-free states).  :mod:`vesicle.boundaries` reads
the phase boundaries off these.

Linear stability
----------------
:func:`linear_stability` (:mod:`vesicle.mirror`) linearises the constrained dynamics at
a converged point and splits it into its mirror sectors at a symmetric state.  A fold of
the branch (in r) is where a symmetric eigenvalue reaches zero.

The ring sits at mid-arclength.  A ring that could slide along the membrane has one more
degree of freedom; at a symmetric state the tie's multiplier vanishes (the tangent is
vertical at the ring), so a mode unstable here is unstable for a sliding ring as well.
Asymmetric *equilibria* of the tied ring, on the other hand, have the ring off the
equator of the shape and are not those of a sliding ring; they are not followed here.

A ring that can only push (or only pull)
----------------------------------------
The multiplier takes either sign.  A ring that can only push outward (an expanding
filament, like the rod of Sec. 3) cannot hold a state with f < 0: on such a ring a branch
ends where f returns to zero past its force-free shape, a force-free state of maximal
energy along the branch (``branch_limit(..., criterion="force_zero")``).  On the
prolate at v = 0.7 this is r = 1.137, the paper's jump at r ≈ 1.14.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import xarray as xr

from .continuation import (
    Point,
    Settings,
    SpecialPoint,
    continue_branch,
)
from .dynamics import (
    Problem,
)
from .errors import ParameterError, check_choice, check_range
from .gauge import RING as RING_GAUGE
from .gauge import Gauge
from .geometry import Contour, Geometry
from .io import provenance, status_attrs, status_code, var
from .limits import check_ring_radius, ring_limits
from .mirror import (
    FilamentSystem,
    Stability,
    linear_stability,
    stability_attrs,
)
from .shapes import check_n, spheroid
from .solvers import (
    DEFAULT_TOL,
    METHODS,
    Result,
    explicit,
    fast,
    unsolved,
)
from .units import FORCE_UNIT

__all__ = [
    "BRANCHES",
    "FULL_FOLDS",
    "JUMP_TOL",
    "LOCATE_TOL",
    "MAX_POINTS",
    "RING2_OFFSET",
    "STEP_MAX",
    "STEP_MIN",
    "Stability",
    "analyse",
    "branch_code",
    "branch_force_energy",
    "branch_limit",
    "crossing_radius",
    "energy_force",
    "free_shape",
    "linear_stability",
    "oblate_lower_end",
    "pole_curvature",
    "prolate_upper_end",
    "relax_ring",
    "ring2_force",
    "ring_branch",
    "ring_branch_full",
    "shape_class",
    "solve_on_branch",
]

#: shape branches and their integer codes in datasets
BRANCHES = ("prolate", "oblate")

#: nodes between the ring and the point z1 of Eq. (ring2)
RING2_OFFSET = 3

#: largest step of the continuation, in its arclength sqrt(dr² + mean node displacement²)
#: (0.02 and 0.05 locate r_c, the folds and the force zero at v = 0.7, N = 120 to the
#: same 1e-8; 0.05 takes half the time)
STEP_MAX = 0.05

#: smallest step of the continuation before a branch is declared ended (a refused step
#: is halved)
STEP_MIN = 1e-6

#: largest distance (R0) a node may land from its predicted position in one step
JUMP_TOL = 0.05

#: bound on the error in r of every located point (fold, test-function zero, grid radius)
LOCATE_TOL = 1e-8

#: continuation points per side of a branch, at most
MAX_POINTS = 1500

#: corrector iterations before a step is refused
_MAX_NEWTON = 8

#: Newton start of the record solve past the end of a branch: a large pseudo-time step,
#: so that the solve does not follow the dynamics away from the branch
_DT0 = 1e3

#: Newton iterations of that solve
_MAX_STEPS = 60


# ----------------------------------------------------------------------------------------
# shape labels and force estimates
# ----------------------------------------------------------------------------------------
def pole_curvature(geo: Geometry) -> float:
    """Mean principal curvature at the two poles, (H_0 + H_N)/4 (1 for the unit sphere)."""
    return 0.25 * float(geo.h[0] + geo.h[-1])


def shape_class(geo: Geometry) -> str:
    """``"prolate"`` if the poles are more curved than the unit sphere's (C_pole > 1),
    ``"oblate"`` otherwise (flattened or dimpled poles)."""
    return "prolate" if pole_curvature(geo) > 1.0 else "oblate"


def branch_code(name: str) -> int:
    """Integer code of a branch label (0 prolate, 1 oblate)."""
    return BRANCHES.index(check_choice("branch", name, BRANCHES))


def _branch_attrs() -> dict:
    return {
        "flag_values": np.array([-1, 0, 1], dtype=np.int8),
        "flag_meanings": "unknown prolate oblate",
        "units": "1",
        "long_name": "shape class: prolate if the pole curvature (H_0+H_N)/4 exceeds 1",
    }


def ring2_force(geo: Geometry, r: float, k: int = RING2_OFFSET) -> tuple[float, float, float]:
    r"""Ring forces from the curvature next to the ring (module docstring).

    Parameters
    ----------
    geo : geometry of a ring state (the ring at node N/2), N ≥ 24.
    r : ring radius.
    k : nodes between the ring and the point :math:`z_1` of Eq. (ring2), 1..3.

    Returns
    -------
    f_ring2 : Eq. (ring2) as printed, :math:`2\pi r (H_0 - H(z_1))/z_1` in units of
        4πκ/R0, averaged over the two sides; it estimates f/2 = dE/dr.
    f_kink : :math:`-2\pi r\,[\partial_s H]^{0^+}_{0^-}` in units of 4πκ/R0, the
        estimate of the total ring force f.
    z1 : the mean of :math:`|z_{N/2\pm k} - z_{N/2}|` used.

    Spontaneous curvature: neither estimate has a c0 term, at any c0.  The jump
    :math:`[\partial_s H] = -F n_\rho/(2\pi r\kappa)` comes from integrating the shape
    equation across the ring, where only :math:`\tilde\Delta H` holds the δ; the c0
    terms of :math:`v_n` (:math:`2c_0C_1C_2 - \tfrac12 c_0^2 H`, and the σ of Eq. 1) are
    bounded there and drop out of the jump, which Eq. (ring1) integrates.  c0 enters
    only the O(z1) bias of Eq. (ring2) and the remainders of the quartic fits, through
    the curvature of H(s) beside the ring, which the shape equation sets
    (``docs/ring.md``, spontaneous curvature).
    """
    n = geo.n
    m = n // 2
    if n < 24:
        raise ParameterError("N", n, "the curvature estimates of the ring force need N >= 24")
    k = int(k)
    if not 1 <= k <= 3:
        raise ParameterError("k", k, "must be 1, 2 or 3 (nodes from the ring)")
    h, z = geo.h, geo.z
    s = geo.arclength - geo.arclength[m]
    ring2 = []
    slopes = []
    z1s = []
    for sgn in (+1, -1):
        idx = m + sgn * np.arange(3, 9)
        c = np.polyfit(np.abs(s[idx]), h[idx], 4)
        h0, slope = float(c[-1]), float(c[-2])  # H and dH/d|s| at the ring, this side
        z1 = float(abs(z[m + sgn * k] - z[m]))
        ring2.append(2.0 * math.pi * r * (h0 - h[m + sgn * k]) / z1 / FORCE_UNIT)
        slopes.append(slope)
        z1s.append(z1)
    # [H_s] across the ring = slope above + slope below (|s| grows downward there)
    f_kink = -2.0 * math.pi * r * (slopes[0] + slopes[1]) / FORCE_UNIT
    return 0.5 * (ring2[0] + ring2[1]), f_kink, 0.5 * (z1s[0] + z1s[1])


# ----------------------------------------------------------------------------------------
# continuation
# ----------------------------------------------------------------------------------------
def _check_init(init: str) -> str:
    return check_choice("init", init, BRANCHES)


def free_shape(
    v: float,
    init: str = "prolate",
    n: int = 120,
    *,
    init_v: float | None = None,
    tol: float = DEFAULT_TOL,
    max_wall: float = 600.0,
    gauge: Gauge = RING_GAUGE,
    c0: float = 0.0,
) -> Result:
    """The force-free shape of a branch: a spheroid of ``init`` (reduced volume ``init_v``,
    default ``v``) relaxed at fixed area and volume ``v`` and spontaneous curvature ``c0``
    by the fast solver."""
    init = _check_init(init)
    n = check_n(n)
    start = spheroid(n, v if init_v is None else init_v, init)
    problem = Problem(mode="area_volume", v=v, c0=c0, gauge=gauge)
    return fast(problem, start, tol=tol, max_wall=max_wall)


# ----------------------------------------------------------------------------------------
# the continuation system: the steady ring problem on mirror-symmetric states
# ----------------------------------------------------------------------------------------
#: the names of the test functions of a full branch: the largest growth rate of each
#: mirror sector, and the ring force
TESTS = ("growth_symmetric", "growth_antisymmetric", "force")


class _RingSystem(FilamentSystem):
    r"""The steady ring problem at reduced volume v and N intervals as a
    :class:`vesicle.continuation.System` in λ = r, on mirror-symmetric states
    (:class:`vesicle.mirror.FilamentSystem`; the ring row is ρ_{N/2} − r), at
    spontaneous curvature ``c0``."""

    def __init__(self, v: float, n: int, tol: float, gauge: Gauge, c0: float = 0.0):
        self.v = float(v)
        problem = Problem(mode="area_volume", v=self.v, ring=1.0, gauge=gauge, c0=c0)
        super().__init__(problem, n, tol, param="ring", load="ring_force", jump_tol=JUMP_TOL)

    def tests(self) -> dict:
        """The test functions of :data:`TESTS` (their zeros: stability changes, the
        force-free states)."""

        def force(p: Point) -> float:
            return float(self.unpack(p.x)[2]["ring_force"]) / FORCE_UNIT

        return {
            "growth_symmetric": self.rate_test("growth_rate_symmetric"),
            "growth_antisymmetric": self.rate_test("growth_rate_antisymmetric"),
            "force": force,
        }

    def scalars(self, geo: Geometry, lam: dict) -> dict[str, float]:
        """The ring force and the pole curvature of a continuation point."""
        return {
            "force": float(lam["ring_force"]) / FORCE_UNIT,
            "pole_curvature": pole_curvature(geo),
        }

    def settings(self, **kw) -> Settings:
        """The continuation settings of the ring (module docstring), updated by ``kw``."""
        return self.stepped_settings(STEP_MAX, STEP_MIN, LOCATE_TOL, MAX_POINTS, _MAX_NEWTON, **kw)


# ----------------------------------------------------------------------------------------
# following one side of a branch
# ----------------------------------------------------------------------------------------
@dataclass
class _Side:
    """One direction of a branch from its force-free shape, through ``folds`` folds.

    Points are in the order met, the force-free shape first; ``folds`` per point counts
    the folds passed to reach it.  ``special`` holds (SpecialPoint, index of the point
    before it, folds passed).  ``end_r``/``end_reason``: where and why it ended.
    """

    direction: int
    r: np.ndarray
    s: np.ndarray
    tangent_r: np.ndarray
    newton: np.ndarray
    x: np.ndarray
    folds: np.ndarray
    reduced: dict[str, np.ndarray]
    special: list[tuple[SpecialPoint, int, int]]
    status: str
    end_r: float
    end_reason: str


def _follow(
    sysr: _RingSystem,
    x0: np.ndarray,
    r0: float,
    direction: int,
    *,
    folds: int = 0,
    targets: Sequence[float] = (),
    lam_min: float = -math.inf,
    lam_max: float = math.inf,
    tests: dict | None = None,
    max_points: int | None = None,
) -> _Side:
    """Follow the branch through (x0, r0) in the ``direction`` of r, through ``folds``
    folds; the run stops at the next fold, at a bound, or where it cannot go on.

    Each fold is located (and the run stopped there) by the engine; the run is then
    restarted from the fold with its tangent, one step without fold detection (the fold
    itself is not found twice) and on from there.
    """
    base = sysr.settings(
        direction=direction,
        targets=tuple(float(t) for t in targets),
        lam_min=lam_min,
        lam_max=lam_max,
        stop_at=("fold",),
        max_steps=MAX_POINTS if max_points is None else int(max_points),
    )
    kw = {"tests": tests, "check": sysr.check, "reduce": sysr.reduce}
    runs = []
    passed = 0
    b = continue_branch(sysr.system, x0, r0, base, **kw)
    runs.append((b, passed))
    left = base.max_steps - max(b.lam.size - 1, 0)
    while b.status == "stopped" and b.special and b.special[-1].kind == "fold" and passed < folds:
        if left <= 1:
            break
        fold = b.last
        passed += 1
        bridge = continue_branch(
            sysr.system,
            fold.x,
            fold.lam,
            replace(base, detect_folds=False, max_steps=1, stop_at=()),
            tangent=fold.tangent,
            **kw,
        )
        _zeros_at_fold(b, bridge)
        runs.append((bridge, passed))
        if bridge.status != "max_steps" or bridge.last is None:
            b = bridge
            break
        b = continue_branch(
            sysr.system,
            bridge.last.x,
            bridge.last.lam,
            replace(base, max_steps=left - 1),
            tangent=bridge.last.tangent,
            **kw,
        )
        runs.append((b, passed))
        left -= max(b.lam.size - 1, 0) + 1
    return _merge_runs(sysr, runs, direction, b)


def _zeros_at_fold(run, bridge) -> None:
    """A test function that changes sign across a fold without a zero recorded there: its
    zero was located past the fold point, in the step the run stopped in, and dropped.
    It is added at the fold (``located`` if the value there is small against the two
    sides: the symmetric growth rate, which vanishes at the fold itself)."""
    if run.lam.size < 2 or bridge.lam.size < 2:
        return
    fold = run.special[-1]
    for name, values in run.tests.items():
        before, after = values[-2], bridge.tests[name][1]
        last_step = run.lam.size - 2  # the regular point before the fold
        zeros = [q for q in run.special if q.index >= last_step] + bridge.special
        zeros = [q for q in zeros if q.kind == "zero" and q.name == name]
        if not (before * after < 0.0) or len(zeros) % 2:
            continue
        small = abs(fold.tests[name]) <= 1e-3 * max(abs(before), abs(after))
        bridge.special.insert(
            0,
            SpecialPoint("zero", "located" if small else "not_located", fold.point, 0, name),
        )


def _merge_runs(sysr: _RingSystem, runs, direction: int, last) -> _Side:
    """One :class:`_Side` from consecutive runs, each starting where the previous ended
    (its first point, a repeat, is dropped)."""
    cols = {k: [] for k in ("r", "s", "tangent_r", "newton", "folds")}
    xs, reduced, special = [], {}, []
    offset = 0.0
    count = 0
    for b, passed in runs:
        if b.lam.size == 0:
            continue
        first = 0 if count == 0 else 1
        idx0 = count - first  # merged index of this run's point 0
        cols["r"].append(b.lam[first:])
        cols["s"].append(offset + b.s[first:])
        cols["tangent_r"].append(b.tangent_lam[first:])
        cols["newton"].append(b.newton[first:])
        cols["folds"].append(np.full(b.lam.size - first, passed, dtype=int))
        xs.append(b.x[first:])
        for key, val in b.reduced.items():
            reduced.setdefault(key, []).append(val[first:])
        special += [(q, idx0 + q.index, passed) for q in b.special]
        offset += float(b.s[-1])
        count += b.lam.size - first
    if count == 0:
        empty = np.zeros(0)
        return _Side(
            direction=direction,
            r=empty,
            s=empty,
            tangent_r=empty,
            newton=np.zeros(0, dtype=int),
            x=np.zeros((0, sysr.qy.shape[1])),
            folds=np.zeros(0, dtype=int),
            reduced={},
            special=[],
            status="start_failed",
            end_r=math.nan,
            end_reason=last.message,
        )
    r = np.concatenate(cols["r"])
    return _Side(
        direction=direction,
        r=r,
        s=np.concatenate(cols["s"]),
        tangent_r=np.concatenate(cols["tangent_r"]),
        newton=np.concatenate(cols["newton"]),
        x=np.concatenate(xs),
        folds=np.concatenate(cols["folds"]),
        reduced={k: np.concatenate(v) for k, v in reduced.items()},
        special=special,
        status=last.status,
        end_r=float(r[-1]),
        end_reason=_end_reason(sysr, last),
    )


def _end_reason(sysr: _RingSystem, b) -> str:
    """Why a run ended, in words."""
    if sysr.expired:
        return "wall-time budget reached"
    if b.status == "stopped":
        q = b.special[-1]
        what = "fold (the branch turns back)" if q.kind == "fold" else q.kind
        return f"{what} at r={q.lam:.10g}"
    if b.status == "bound":
        return "grid end reached"
    if b.status == "step_too_small":
        why = b.message.split(": ", 1)[-1]
        return f"branch ends near r={b.lam[-1]:.10g}: {why}"
    return b.message


def _solve(
    v: float, r: float, rho, z, lam, tol: float, max_wall: float, gauge: Gauge, c0: float = 0.0
) -> Result:
    """One Newton-like solve at ring radius r from the given state; an arithmetic
    failure inside the solver is returned as a ``diverged`` result, never raised."""
    problem = Problem(mode="area_volume", v=v, ring=float(r), gauge=gauge, c0=c0)
    t0 = time.perf_counter()
    try:
        return fast(
            problem,
            Contour(rho, z),
            tol=tol,
            multipliers=lam,
            dt0=_DT0,
            max_steps=_MAX_STEPS,
            max_wall=max(max_wall, 0.1),
        )
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        return unsolved(
            problem,
            Contour(rho, z),
            "diverged",
            f"{type(exc).__name__}: {exc}",
            multipliers=lam,
            residual=math.inf,
            tol=tol,
            wall_time=time.perf_counter() - t0,
        )


def _deviation(res: Result, rho: np.ndarray, z: np.ndarray) -> float:
    c = res.contour
    return float(np.max(np.hypot(c.rho - rho, c.z - z)))


def _past_the_end(sysr: _RingSystem, side: _Side, r: float, max_wall: float) -> Result:
    """The record of a radius the branch did not reach: one solve there from the end of
    the branch; status ``branch_lost`` if it converged (to another shape: the branch does
    not reach r), else the solver's."""
    rho, z, lam = sysr.unpack(side.x[-1])
    final = _solve(sysr.v, r, rho, z, lam, sysr.tol, max_wall, sysr.gauge, sysr.problem.c0)
    where = f"branch ends near r={side.end_r:.6g} ({side.end_reason})"
    if final.status == "converged":
        final.status = "branch_lost"
        final.message = (
            f"{where}: past it the solve converged only to another shape "
            f"({shape_class(final.geometry)}, node jump {_deviation(final, rho, z):.3g} R0)"
        )
    else:
        final.status = final.status if final.status != "failed" else "not_converged"
        final.message = f"{where}: no converged continuation ({final.message})"
    return final


def _at_radius(sysr: _RingSystem, x: np.ndarray, lam: float, r: float) -> np.ndarray | None:
    """x, or the state at exactly r from it if λ differs from r."""
    return x if abs(lam - r) <= 1e-12 else sysr.solve_at(x, r)


def relax_ring(
    problem: Problem,
    init: str = "prolate",
    n: int = 120,
    method: str = "fast",
    init_v: float | None = None,
    tol: float = 1e-8,
    max_wall: float = 600.0,
) -> Result:
    """One ring state: the branch of ``init`` followed from its force-free shape to
    ``problem.ring`` by pseudo-arclength continuation (module docstring).

    Parameters
    ----------
    problem : ``area_volume`` problem with ``ring`` set; r must lie within the geometric
        limits :func:`vesicle.limits.ring_limits` (two spherical caps, Sec. 4).  Its
        ``c0`` acts on the force-free shape and on the whole path to r.
    init : ``"prolate"`` or ``"oblate"``: the branch.
    n : grid intervals.
    method : ``"fast"``; or ``"explicit"``: the path is followed by continuation and the
        final point relaxed by the paper's explicit scheme (which cannot follow a branch
        in reasonable time), whose result is returned.
    init_v : reduced volume of the start spheroid (default ``problem.v``).
    tol : steady-state tolerance on max |v_n|.
    max_wall : wall-time budget in seconds.

    Returns
    -------
    Result
        status ``converged``, ``branch_lost`` (the branch folds, or ends, before r; the
        state stored is where a solve at r went, labelled by :func:`analyse`),
        ``not_converged`` or ``diverged``.  ``history`` holds the path (``ring_path_r``,
        ``ring_path_energy``, ``ring_path_force``).

    Raises
    ------
    ParameterError
        For a missing ring, a mode other than ``area_volume``, an unknown init or method,
        or r outside the geometric limits (the message gives them).
    """
    t0 = time.perf_counter()
    if problem.ring is None:
        raise ParameterError("ring", None, "relax_ring needs a ring radius r")
    if problem.mode != "area_volume":
        raise ParameterError("mode", problem.mode, "the ring is solved at fixed area and volume")
    init = _check_init(init)
    check_choice("method", method, METHODS)
    check_range("tol", tol, 0.0, 1.0, lo_open=True)
    n = check_n(n)
    v = float(problem.v)
    r = check_ring_radius(v, problem.ring)
    free = free_shape(
        v, init, n, init_v=init_v, tol=tol, max_wall=max_wall, gauge=problem.gauge, c0=problem.c0
    )
    if free.status != "converged" or shape_class(free.geometry) != init:
        free.problem = problem
        free.status = "branch_lost" if free.status == "converged" else free.status
        free.message = (
            f"no force-free {init} at v={v:g} (the start relaxed to a "
            f"{shape_class(free.geometry)}, status {free.status})"
        )
        return free
    sysr = _RingSystem(v, n, tol, problem.gauge, problem.c0)
    sysr.deadline = t0 + max_wall
    r0 = free.geometry.equator_radius
    x0 = sysr.x_of(free)
    up = r > r0
    side = _follow(
        sysr,
        x0,
        r0,
        1 if up else -1,
        lam_max=r if up else math.inf,
        lam_min=-math.inf if up else r,
    )
    x = None
    if side.status == "bound" or abs(r - r0) <= 1e-12:
        x = _at_radius(sysr, side.x[-1], float(side.r[-1]), r) if side.r.size else None
    if x is not None:
        res = sysr.result(x, r, steps=int(side.newton[-1]))
    elif side.r.size:
        res = _past_the_end(sysr, side, r, max(t0 + max_wall - time.perf_counter(), 1.0))
    else:
        res = free
        res.problem = problem
        res.status = "not_converged"
        res.message = f"the continuation could not start: {side.end_reason}"
    if method == "explicit" and res.status == "converged":
        res = explicit(
            problem,
            res.contour,
            tol=tol,
            max_wall=max(t0 + max_wall - time.perf_counter(), 1.0),
        )
    res.history = {
        **res.history,
        "ring_path_r": side.r,
        "ring_path_energy": side.reduced.get("energy", np.zeros(0)),
        "ring_path_force": side.reduced.get("force", np.zeros(0)),
    }
    res.wall_time = time.perf_counter() - t0
    return res


def analyse(result: Result, k: int = RING2_OFFSET, stability: bool = True) -> dict:
    """Ring quantities of a state: the three force measures but dE/dr, the branch label
    and, for a converged state, the linear stability.

    Returns
    -------
    dict with ``force`` (multiplier f), ``force_ring2`` (Eq. (ring2) as printed, ≈ f/2),
    ``force_kink`` (jump of ∂_sH across the ring, ≈ f), ``z1``, ``branch``, ``equator_radius``,
    ``pole_curvature``, ``c2_equator`` and, if ``stability``, ``stable``,
    ``stable_symmetric``, ``growth_rate``, ``growth_rate_symmetric`` (NaN/−1 for a state
    that did not converge).
    """
    geo = result.geometry
    n = geo.n
    r = result.problem.ring if result.problem.ring is not None else geo.rho[n // 2]
    if n >= 24:
        f2, f_kink, z1 = ring2_force(geo, float(r), k)
    else:  # too few nodes beside the ring for the curvature estimates
        f2 = f_kink = z1 = math.nan
    out = {
        "ring": float(r),
        "force": result.multipliers.get("ring_force", 0.0) / (4.0 * math.pi),
        "force_ring2": float(f2),
        "force_kink": float(f_kink),
        "z1": float(z1),
        "ring2_offset": int(k),
        "branch": shape_class(geo),
        "equator_radius": geo.equator_radius,
        "pole_curvature": pole_curvature(geo),
        "c2_equator": float(geo.c2[n // 2]),
    }
    if stability:
        if result.status == "converged":
            st = linear_stability(result)
            out.update(
                stable=st.stable,
                stable_symmetric=st.stable_symmetric,
                growth_rate=st.growth_rate,
                growth_rate_symmetric=st.growth_rate_symmetric,
            )
        else:
            out.update(stable=-1, stable_symmetric=-1, growth_rate=math.nan)
            out["growth_rate_symmetric"] = math.nan
    return out


#: half-width (in r) of the central difference of E along the branch tangent for the
#: 2 dE/dr of one state (:func:`branch_force_energy`)
TANGENT_DELTA = 1e-4


def branch_force_energy(result: Result) -> float:
    """f = 2 dE/dr (module docstring) along the branch through one converged,
    mirror-symmetric ring state: the branch tangent of the steady system at the state
    (:meth:`vesicle.mirror.FilamentSystem.branch_derivative`, one solve with its Jacobian)
    and the central difference of E (Eq. 1, at the state's c0) over ± :data:`TANGENT_DELTA`
    along it, without solving the neighbouring states.  NaN for a state that did not
    converge or has no ring."""
    problem = result.problem
    if problem.ring is None or not result.converged or problem.v is None:
        return math.nan
    sysr = _system_for(float(problem.v), result.contour.n, result.tol, problem.gauge, problem.c0)
    x = sysr.x_of(result)
    c0 = problem.c0
    return 2.0 * sysr.branch_derivative(
        x, float(problem.ring), lambda geo: geo.energy(c0), h=TANGENT_DELTA
    )


# ----------------------------------------------------------------------------------------
# a branch over a grid of radii
# ----------------------------------------------------------------------------------------
def energy_force(r: np.ndarray, energy: np.ndarray, segment: np.ndarray) -> np.ndarray:
    r"""f = 2 dE/dr along a branch (module docstring), by three-point (second-order)
    differences on the non-uniform grid, centred inside and one-sided at the ends; only
    points of the same ``segment`` (a run of consecutive converged points) are combined;
    NaN for a lone point, first order for a pair.
    """
    r = np.asarray(r, float)
    e = np.asarray(energy, float)
    out = np.full(r.shape, np.nan)
    for seg in np.unique(segment[segment >= 0]):
        idx = np.flatnonzero(segment == seg)
        idx = idx[np.argsort(r[idx])]
        if idx.size < 2:
            continue
        x, y = r[idx], e[idx]
        d = np.empty(idx.size)
        if idx.size == 2:
            d[:] = (y[1] - y[0]) / (x[1] - x[0])
            out[idx] = 2.0 * d
            continue
        # second-order one-sided differences at the two ends
        a, b = x[1] - x[0], x[2] - x[1]
        d[0] = (
            -(2 * a + b) / (a * (a + b)) * y[0]
            + (a + b) / (a * b) * y[1]
            - a / (b * (a + b)) * y[2]
        )
        a, b = x[-1] - x[-2], x[-2] - x[-3]
        d[-1] = (
            (2 * a + b) / (a * (a + b)) * y[-1]
            - (a + b) / (a * b) * y[-2]
            + a / (b * (a + b)) * y[-3]
        )
        h1 = x[1:-1] - x[:-2]
        h2 = x[2:] - x[1:-1]
        d[1:-1] = (
            -h2 / (h1 * (h1 + h2)) * y[:-2]
            + (h2 - h1) / (h1 * h2) * y[1:-1]
            + h1 / (h2 * (h1 + h2)) * y[2:]
        )
        out[idx] = 2.0 * d
    return out


#: how the branches are followed, for the provenance attributes
_CONTINUATION_NOTE = (
    "pseudo-arclength continuation in r (vesicle.continuation) of the steady equations of "
    "FastSystem at inv_dt = 0 restricted to mirror-symmetric states; arclength weight "
    "1/sqrt(N) on the node coordinates, 0 on the multipliers, 1 on r; folds located where "
    "dr/ds = 0, test-function zeros by the Illinois method, grid radii solved exactly"
)


def _branch_side(
    sysr,
    x0,
    r0,
    direction,
    rs,
    idx,
    max_wall_per_point,
    results,
    status,
    substeps,
    walls,
    segment,
    messages,
) -> tuple[float, str]:
    """One side of :func:`ring_branch`: the grid radii ``idx`` (in the order met) solved
    where the branch first passes them; fills the per-point arrays, returns the end."""
    targets = rs[idx]
    todo = [i for i in idx if abs(rs[i] - r0) > 1e-12]
    at_start = [i for i in idx if abs(rs[i] - r0) <= 1e-12]
    for i in at_start:  # the force-free shape itself
        results[i] = sysr.result(x0, float(rs[i]))
        status[i] = "converged"
        segment[i] = 0
    if not todo:
        return r0, "grid end reached"
    bound = float(rs[todo[-1]])
    t0 = time.perf_counter()
    sysr.deadline = t0 + max_wall_per_point * (len(todo) + 1)
    sysr.expired = False
    side = _follow(
        sysr,
        x0,
        r0,
        direction,
        targets=targets,
        lam_min=bound if direction < 0 else -math.inf,
        lam_max=bound if direction > 0 else math.inf,
    )
    if side.r.size == 0:  # the continuation could not start from the force-free shape
        status[todo[0]] = "not_converged"
        messages[f"{rs[todo[0]]:.10g}"] = f"the continuation could not start: {side.end_reason}"
        return r0, side.end_reason
    hits: dict[int, tuple[SpecialPoint, int]] = {}
    for q, index, _ in side.special:
        if q.kind not in ("target", "bound") or q.status != "located":
            continue
        j = int(np.argmin(np.abs(rs[todo] - q.lam)))
        if abs(rs[todo[j]] - q.lam) <= 1e-9 and todo[j] not in hits:
            hits[todo[j]] = (q, index)
    times = side.reduced.get("time", np.zeros(0))
    t_prev, i_prev = t0, 0
    lost = False
    for i in todo:
        if i in hits and not lost:
            q, index = hits[i]
            x = _at_radius(sysr, q.x, q.lam, float(rs[i]))
            if x is not None:
                k = min(index + 1, times.size - 1)
                t_here = float(times[k]) if times.size else time.perf_counter()
                results[i] = sysr.result(x, float(rs[i]), steps=q.point.newton)
                status[i] = "converged"
                segment[i] = 0
                substeps[i] = max(index + 1 - i_prev, 1)
                walls[i] = t_here - t_prev
                t_prev, i_prev = t_here, index + 1
                continue
        if lost:
            continue
        # the first radius the branch does not reach: one solve there, for the record
        lost = True
        t1 = time.perf_counter()
        res = _past_the_end(sysr, side, float(rs[i]), max(sysr.deadline - t1, 1.0))
        results[i] = res
        status[i] = res.status
        walls[i] = time.perf_counter() - t1
        messages[f"{rs[i]:.10g}"] = res.message
    return side.end_r, side.end_reason


def ring_branch(
    v: float,
    rs: Sequence[float] | np.ndarray,
    init: str = "prolate",
    n: int = 120,
    tol: float = 1e-8,
    max_wall_per_point: float = 60.0,
    gauge: Gauge = RING_GAUGE,
    c0: float = 0.0,
) -> xr.Dataset:
    """The branch of ``init`` at reduced volume ``v`` and spontaneous curvature ``c0``
    over the ring radii ``rs``, its nodes
    placed by ``gauge`` (equal chords by default: the ring is tied to node N/2, which they
    keep at mid-arclength for every shape, the mirror-asymmetric perturbations of the
    stability analysis included).

    The branch is followed up and down in r from its force-free shape by pseudo-arclength
    continuation (module docstring), each radius of the grid solved exactly where the
    branch first passes it; a side stops at its first fold, and the radii beyond it are
    those of no state of this branch's first pass (the part of the branch past the fold
    is :func:`ring_branch_full`'s).  Radii outside the geometric limits get status
    ``infeasible``, a point that fails keeps its status and its last state, and no point
    raises.

    Returns
    -------
    xarray.Dataset
        dims ``r`` and ``s`` (s = node index / N, the relative arclength held fixed by
        the gauge): ``energy``, ``force`` (multiplier), ``force_ring2`` (Eq. (ring2) as
        printed, ≈ f/2), ``force_kink`` (≈ f), ``z1``, ``force_energy`` (2 dE/dr along
        the branch), ``branch`` (0 prolate, 1 oblate), ``stable``, ``stable_symmetric``,
        ``growth_rate``, ``growth_rate_symmetric``, ``status``, ``pole_distance``,
        ``equator_radius``, ``pole_curvature``, ``c2_equator``, ``residual``, ``steps``,
        ``substeps``, ``wall_time``, ``sigma``, ``pressure``, ``rho(r, s)``, ``z(r, s)``;
        attrs: provenance, the force-free shape, the ends of the branch (``upper_end_r``,
        ``lower_end_r``: the fold, located, or where the side stopped; ``*_end_reason``).
    """
    t_start = time.perf_counter()
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    init = _check_init(init)
    n = check_n(n)
    rs = np.unique(np.asarray(rs, dtype=float))
    if rs.size == 0 or not np.all(np.isfinite(rs)):
        raise ParameterError("rs", rs.tolist(), "must be a non-empty list of finite radii")
    r_min, r_max = ring_limits(v)
    npt = rs.size
    status = np.full(npt, "branch_lost", dtype=object)
    results: list[Result | None] = [None] * npt
    substeps = np.zeros(npt, dtype=int)
    walls = np.full(npt, np.nan)
    segment = np.full(npt, -1)
    feasible = (rs > 0.0) & (rs >= r_min) & (rs <= r_max)
    status[~feasible] = "infeasible"
    messages: dict[str, str] = {}

    free = free_shape(v, init, n, tol=tol, max_wall=max_wall_per_point, gauge=gauge, c0=c0)
    free_ok = free.status == "converged" and shape_class(free.geometry) == init
    r0 = free.geometry.equator_radius if free_ok else math.nan
    ends = {"upper": (math.nan, "not followed"), "lower": (math.nan, "not followed")}
    if free_ok:
        sysr = _RingSystem(v, n, tol, gauge, c0)
        x0 = sysr.x_of(free)
        for side_name, direction in (("upper", 1), ("lower", -1)):
            idx = [
                int(i)
                for i in np.flatnonzero(feasible)
                if (rs[i] > r0 if direction > 0 else rs[i] <= r0)
            ]
            idx.sort(key=lambda i: direction * rs[i])
            if not idx:
                ends[side_name] = (r0, "grid end reached")
                continue
            ends[side_name] = _branch_side(
                sysr,
                x0,
                r0,
                direction,
                rs,
                idx,
                max_wall_per_point,
                results,
                status,
                substeps,
                walls,
                segment,
                messages,
            )
    else:
        messages["free"] = (
            f"no force-free {init} at v={v:g}: the start relaxed to a "
            f"{shape_class(free.geometry)} (status {free.status})"
        )

    # per-point quantities
    nn = n + 1
    names = [
        "energy",
        "force",
        "force_ring2",
        "force_kink",
        "z1",
        "pole_distance",
        "equator_radius",
        "pole_curvature",
        "c2_equator",
        "residual",
        "sigma",
        "pressure",
        "growth_rate",
        "growth_rate_symmetric",
        "sim_time",
    ]
    num = {k: np.full(npt, np.nan) for k in names}
    ints = {k: np.full(npt, -1, dtype=np.int8) for k in ("branch", "stable", "stable_symmetric")}
    steps = np.full(npt, -1, dtype=np.int32)
    rho = np.full((npt, nn), np.nan)
    zz = np.full((npt, nn), np.nan)
    for i, res in enumerate(results):
        if res is None:
            continue
        rho[i] = res.contour.rho
        zz[i] = res.contour.z
        num["residual"][i] = res.residual
        num["sim_time"][i] = res.sim_time
        steps[i] = res.steps
        try:
            geo = res.geometry
            info = analyse(res, stability=status[i] == "converged")
            num["energy"][i] = res.energy
            num["pole_distance"][i] = geo.pole_distance
            num["sigma"][i] = res.sigma
            num["pressure"][i] = res.pressure
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            # a garbage state of a failed solve: keep it, without derived quantities
            messages[f"{rs[i]:.10g} analysis"] = f"{type(exc).__name__}: {exc}"
            continue
        for key in (
            "force",
            "force_ring2",
            "force_kink",
            "z1",
            "equator_radius",
            "pole_curvature",
            "c2_equator",
            "growth_rate",
            "growth_rate_symmetric",
        ):
            num[key][i] = info.get(key, math.nan)
        ints["branch"][i] = branch_code(info["branch"])
        ints["stable"][i] = info.get("stable", -1)
        ints["stable_symmetric"][i] = info.get("stable_symmetric", -1)
    # 2 dE/dr along the branch, the force-free point included
    good = segment >= 0
    r_all = np.concatenate((rs[good], [r0])) if free_ok else rs[good]
    e_all = np.concatenate((num["energy"][good], [free.energy])) if free_ok else num["energy"][good]
    # one segment: the converged points are consecutive through the force-free shape (a
    # side is not attempted past its first failure)
    fe = energy_force(r_all, e_all, np.zeros(r_all.size, dtype=int))
    force_energy = np.full(npt, np.nan)
    force_energy[good] = fe[: int(good.sum())]

    codes = np.array([status_code(s) for s in status], dtype=np.int8)
    dims = ("r",)
    ds = xr.Dataset(
        {
            "energy": var(num["energy"], dims, "energy", "bending energy (Eq. 1)"),
            "force": var(
                num["force"], dims, "force", "ring force f = F R0/(4 pi kappa), multiplier"
            ),
            "force_ring2": var(
                num["force_ring2"],
                dims,
                "force",
                "ring force of Eq. (ring2) as printed (one side; estimates f/2 = dE/dr)",
                ring2_offset=RING2_OFFSET,
            ),
            "force_kink": var(
                num["force_kink"],
                dims,
                "force",
                "ring force from the jump of dH/ds across the ring (estimates f)",
            ),
            "z1": var(num["z1"], dims, "length", "z1 of Eq. (ring2): |z| of the node k away"),
            "force_energy": var(
                force_energy, dims, "force", "ring force from the energy, f = 2 dE/dr"
            ),
            "branch": xr.Variable(dims, ints["branch"], _branch_attrs()),
            "stable": xr.Variable(
                dims,
                ints["stable"],
                stability_attrs("linear stability, every mode (1 stable, 0 unstable, -1 unknown)"),
            ),
            "stable_symmetric": xr.Variable(
                dims,
                ints["stable_symmetric"],
                stability_attrs("linear stability, mirror-symmetric modes only"),
            ),
            "growth_rate": var(
                num["growth_rate"], dims, "1/time", "largest growth rate of all modes"
            ),
            "growth_rate_symmetric": var(
                num["growth_rate_symmetric"],
                dims,
                "1/time",
                "largest growth rate of the mirror-symmetric modes",
            ),
            "status": xr.Variable(dims, codes, status_attrs()),
            "pole_distance": var(num["pole_distance"], dims, "length", "z_N - z_0"),
            "equator_radius": var(
                num["equator_radius"], dims, "length", "radius at mid-height (the ring)"
            ),
            "pole_curvature": var(
                num["pole_curvature"], dims, "curvature", "(H_0 + H_N)/4 at the poles"
            ),
            "c2_equator": var(
                num["c2_equator"], dims, "curvature", "meridional curvature C2 at the ring"
            ),
            "residual": var(num["residual"], dims, "R0 kappa/(eta R0^4)", "final max |v_n|"),
            "steps": var(steps, dims, "1", "Newton iterations of the last solve"),
            "substeps": var(
                substeps, dims, "1", "continuation points from the previous grid point to this one"
            ),
            "wall_time": var(walls, dims, "seconds", "wall-clock time of the point"),
            "sim_time": var(
                num["sim_time"], dims, "time", "pseudo-time of the last solve (0: Newton)"
            ),
            "sigma": var(num["sigma"], dims, "tension", "surface tension (multiplier)"),
            "pressure": var(num["pressure"], dims, "pressure", "pressure (multiplier)"),
            "rho": var(rho, ("r", "s"), "length", "distance from the symmetry axis"),
            "z": var(zz, ("r", "s"), "length", "height along the symmetry axis"),
        },
        coords={
            "r": var(rs, "r", "length", "ring radius (equator radius imposed by the ring)"),
            "s": var(np.arange(nn) / n, "s", "1", "relative arclength s/L (node index / N)"),
        },
    )
    ds["growth_rate"].attrs["units"] = "kappa/(eta R0^4)"
    ds["growth_rate_symmetric"].attrs["units"] = "kappa/(eta R0^4)"
    ds.attrs.update(
        provenance(
            N=n,
            tol=tol,
            v=v,
            c0=float(c0),
            init=init,
            method="fast",
            max_wall_per_point=max_wall_per_point,
            free_status=free.status,
            free_branch=shape_class(free.geometry),
            free_energy=free.energy,
            free_equator_radius=free.geometry.equator_radius,
            free_pole_distance=free.geometry.pole_distance,
            r_min_geom=r_min,
            r_max_geom=r_max,
            upper_end_r=ends["upper"][0],
            upper_end_reason=ends["upper"][1],
            lower_end_r=ends["lower"][0],
            lower_end_reason=ends["lower"][1],
            branch_criterion="prolate if (H_0 + H_N)/4 > 1 (poles sharper than the unit sphere)",
            continuation=_CONTINUATION_NOTE,
            jump_criterion=(
                f"a continuation point is accepted if the corrector converged, the shape "
                f"is sound and no node lies farther than {JUMP_TOL} R0 from the predictor; "
                f"a refused step is halved, down to {STEP_MIN} (largest step {STEP_MAX})"
            ),
            stability_method=(
                "finite eigenvalues of -J x = mu B x, J the central-difference Jacobian of "
                "the steady residual (normal velocity, gauge, constraints), B the normal "
                "rows; stable if every mu < 0"
            ),
            ring2_offset=RING2_OFFSET,
            point_messages=messages or None,
            wall_time_total=time.perf_counter() - t_start,
        )
    )
    return ds


# ----------------------------------------------------------------------------------------
# the whole branch, through its folds
# ----------------------------------------------------------------------------------------
#: folds a full branch passes on each side of its force-free shape before it stops at the
#: next one
FULL_FOLDS = 1

#: smallest ring radius a full branch is followed to (the ring closes as r → 0)
R_SMALLEST = 0.02

#: two located zeros of one test function closer than this in r are one
_SAME_R = 1e-6


def _special_table(sysr: _RingSystem, sides: list[_Side], r0: float, n_lower: int):
    """The special points of the two sides, on the merged point index, without repeats:
    the force zero of the force-free start and a zero found again right after a restart
    at a fold are dropped."""
    rows = []
    for side in sides:
        lower = side.direction < 0
        for q, index, passed in side.special:
            if q.kind == "zero" and q.name == "force" and index == 0 and abs(q.lam - r0) < _SAME_R:
                continue
            if any(
                q.kind == o["kind"] and q.name == o["name"] and abs(q.lam - o["r"]) < _SAME_R
                for o in rows
            ):
                continue
            point = (n_lower - 1 - index) if lower else (n_lower - 1 + index)
            red = sysr.reduce(q.x, q.lam)
            rows.append(
                {
                    "kind": q.kind,
                    "name": q.name or "",
                    "status": q.status,
                    "r": float(q.lam),
                    "segment": -passed if lower else passed,
                    "point": int(point),
                    "arclength": -float(side.s[index]) if lower else float(side.s[index]),
                    "energy": red.get("energy", math.nan),
                    "force": red.get("force", math.nan),
                    "growth_rate_symmetric": q.tests.get("growth_symmetric", math.nan),
                    "growth_rate_antisymmetric": q.tests.get("growth_antisymmetric", math.nan),
                }
            )
    return rows


def ring_branch_full(
    v: float,
    init: str = "prolate",
    n: int = 120,
    *,
    folds: int = FULL_FOLDS,
    r_lo: float | None = None,
    r_hi: float | None = None,
    tol: float = 1e-8,
    max_points: int | None = None,
    max_wall: float = 1800.0,
    gauge: Gauge = RING_GAUGE,
    c0: float = 0.0,
) -> xr.Dataset:
    r"""The whole mirror-symmetric branch of ``init`` at reduced volume ``v`` and
    spontaneous curvature ``c0`` (attribute ``c0``, read by :func:`solve_on_branch`): both
    directions of r from its force-free shape, each through ``folds`` folds (past the
    first, the part of the branch that turns back, unstable to a mirror-symmetric mode),
    stopping at the next fold, at the bounds ``r_lo`` (default max(r_min(v), 0.02)) and
    ``r_hi`` (default r_max(v)), or where the shape fails (poles in contact, a
    self-intersection: the reason is in the attributes).

    Along the way the engine locates the folds (dr/ds = 0) and the zeros of the test
    functions :data:`TESTS`: the largest growth rate of each mirror sector
    (:func:`linear_stability`; a zero of the symmetric one is a fold, of the
    antisymmetric one a symmetry-breaking branch point) and the ring force (the
    force-free states).

    Returns
    -------
    xarray.Dataset
        dim ``point`` in the order of the arclength (from the far end of the lower side,
        through the force-free shape, to the far end of the upper side) and ``s`` (node
        index / N): ``r``, ``arclength`` (negative on the lower side), ``segment`` (0 the
        first pass through the force-free shape, ±k past k folds on the upper/lower side:
        r is monotone within a segment), ``tangent_r`` (dr/ds), ``energy``, ``force``,
        ``sigma``, ``pressure``, ``pole_distance``, ``pole_curvature``, ``branch``
        (label), ``growth_rate``, ``growth_rate_symmetric``,
        ``growth_rate_antisymmetric``, ``stable``, ``stable_symmetric``, ``newton``,
        ``rho(point, s)``, ``z(point, s)``; dim ``special``: ``special_kind`` (``fold``,
        ``zero``, ``bound``, ``branch_point``), ``special_name`` (the test function of a
        zero), ``special_status``, ``special_r``, ``special_segment``,
        ``special_point``, ``special_arclength``, ``special_energy``,
        ``special_force``, ``special_growth_rate_symmetric``,
        ``special_growth_rate_antisymmetric``; attrs: provenance, the force-free shape,
        ``lower_end_r``/``upper_end_r`` and their reasons.
    """
    t_start = time.perf_counter()
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    init = _check_init(init)
    n = check_n(n)
    folds = int(folds)
    if folds < 0:
        raise ParameterError("folds", folds, "must be >= 0")
    r_min, r_max = ring_limits(v)
    lo = max(r_min, R_SMALLEST) if r_lo is None else float(r_lo)
    hi = r_max if r_hi is None else float(r_hi)
    if not 0.0 < lo < hi:
        raise ParameterError("r_lo", lo, f"need 0 < r_lo < r_hi = {hi:g}")
    free = free_shape(v, init, n, tol=tol, max_wall=max_wall, gauge=gauge, c0=c0)
    if free.status != "converged" or shape_class(free.geometry) != init:
        raise ParameterError(
            "init",
            init,
            f"no force-free {init} at v={v:g} (the start relaxed to a "
            f"{shape_class(free.geometry)}, status {free.status})",
        )
    r0 = free.geometry.equator_radius
    sysr = _RingSystem(v, n, tol, gauge, c0)
    sysr.stability_on = True
    sysr.deadline = t_start + max_wall
    x0 = sysr.x_of(free)
    sides = []
    for direction in (-1, 1):
        sides.append(
            _follow(
                sysr,
                x0,
                r0,
                direction,
                folds=folds,
                lam_min=lo,
                lam_max=hi,
                tests=sysr.tests(),
                max_points=max_points,
            )
        )
    lower, upper = sides
    if lower.r.size == 0 or upper.r.size == 0:
        raise ParameterError("init", init, f"the continuation could not start at r={r0:.6g}")
    for side, bound, geom in ((lower, lo, r_min), (upper, hi, r_max)):
        if side.status == "bound":
            side.end_reason = (
                f"geometric limit r={geom:.10g} reached (two spherical caps)"
                if bound == geom
                else f"bound of the run r={bound:.10g} reached"
            )
    n_lower = lower.r.size

    def joined(a_low, a_up):
        return np.concatenate((a_low[::-1], a_up[1:]))

    r = joined(lower.r, upper.r)
    arclength = joined(-lower.s, upper.s)
    segment = joined(-lower.folds, upper.folds).astype(np.int8)
    tangent_r = joined(-lower.tangent_r, upper.tangent_r)
    newton = joined(lower.newton, upper.newton).astype(np.int32)
    xs = np.concatenate((lower.x[::-1], upper.x[1:]))
    npt = r.size
    keys = (
        "energy",
        "force",
        "sigma",
        "pressure",
        "pole_distance",
        "pole_curvature",
        "growth_rate",
        "growth_rate_symmetric",
        "growth_rate_antisymmetric",
        "stable",
        "stable_symmetric",
    )
    num = {}
    for k in keys:
        a = lower.reduced.get(k, np.full(lower.r.size, np.nan))
        b = upper.reduced.get(k, np.full(upper.r.size, np.nan))
        num[k] = joined(a, b)
    rho = np.empty((npt, n + 1))
    zz = np.empty((npt, n + 1))
    for i in range(npt):
        rho[i], zz[i], _ = sysr.unpack(xs[i])
    label = np.where(num["pole_curvature"] > 1.0, 0, 1).astype(np.int8)
    label[~np.isfinite(num["pole_curvature"])] = -1
    flags = {
        k: np.where(np.isfinite(num[k]), num[k], -1).astype(np.int8)
        for k in ("stable", "stable_symmetric")
    }
    rows = _special_table(sysr, sides, r0, n_lower)
    rows.sort(key=lambda o: o["arclength"])

    def col(key, dtype=float):
        return np.array([o[key] for o in rows], dtype=dtype)

    dims = ("point",)
    sdim = ("special",)
    ds = xr.Dataset(
        {
            "r": var(r, dims, "length", "ring radius (equator radius imposed by the ring)"),
            "arclength": var(
                arclength,
                dims,
                "1",
                "continuation arclength from the force-free shape (negative: lower side), "
                "sqrt(dr^2 + mean node displacement^2)",
            ),
            "segment": var(
                segment,
                dims,
                "1",
                "folds passed from the force-free shape (negative on the lower side)",
            ),
            "tangent_r": var(tangent_r, dims, "1", "dr/d(arclength)"),
            "energy": var(num["energy"], dims, "energy", "bending energy (Eq. 1)"),
            "force": var(
                num["force"], dims, "force", "ring force f = F R0/(4 pi kappa), multiplier"
            ),
            "sigma": var(num["sigma"], dims, "tension", "surface tension (multiplier)"),
            "pressure": var(num["pressure"], dims, "pressure", "pressure (multiplier)"),
            "pole_distance": var(num["pole_distance"], dims, "length", "z_N - z_0"),
            "pole_curvature": var(
                num["pole_curvature"], dims, "curvature", "(H_0 + H_N)/4 at the poles"
            ),
            "branch": xr.Variable(dims, label, _branch_attrs()),
            "growth_rate": var(
                num["growth_rate"], dims, "kappa/(eta R0^4)", "largest growth rate of all modes"
            ),
            "growth_rate_symmetric": var(
                num["growth_rate_symmetric"],
                dims,
                "kappa/(eta R0^4)",
                "largest growth rate of the mirror-symmetric modes",
            ),
            "growth_rate_antisymmetric": var(
                num["growth_rate_antisymmetric"],
                dims,
                "kappa/(eta R0^4)",
                "largest growth rate of the mirror-antisymmetric modes",
            ),
            "stable": xr.Variable(
                dims,
                flags["stable"],
                stability_attrs("linear stability, every mode (1 stable, 0 unstable, -1 unknown)"),
            ),
            "stable_symmetric": xr.Variable(
                dims,
                flags["stable_symmetric"],
                stability_attrs("linear stability, mirror-symmetric modes only"),
            ),
            "newton": var(newton, dims, "1", "corrector iterations of the point"),
            "rho": var(rho, ("point", "s"), "length", "distance from the symmetry axis"),
            "z": var(zz, ("point", "s"), "length", "height along the symmetry axis"),
            "special_kind": var(
                col("kind", object), sdim, "1", "fold, zero (of a test function), bound, ..."
            ),
            "special_name": var(
                col("name", object), sdim, "1", "test function of a zero: " + ", ".join(TESTS)
            ),
            "special_status": var(
                col("status", object), sdim, "1", "located, discontinuous or not_located"
            ),
            "special_r": var(col("r"), sdim, "length", "ring radius of the special point"),
            "special_segment": var(
                col("segment", np.int8), sdim, "1", "segment of the branch it lies on"
            ),
            "special_point": var(
                col("point", np.int32), sdim, "1", "index of the branch point next to it"
            ),
            "special_arclength": var(col("arclength"), sdim, "1", "arclength of the point"),
            "special_energy": var(col("energy"), sdim, "energy", "bending energy there"),
            "special_force": var(col("force"), sdim, "force", "ring force f there"),
            "special_growth_rate_symmetric": var(
                col("growth_rate_symmetric"),
                sdim,
                "kappa/(eta R0^4)",
                "largest mirror-symmetric growth rate there",
            ),
            "special_growth_rate_antisymmetric": var(
                col("growth_rate_antisymmetric"),
                sdim,
                "kappa/(eta R0^4)",
                "largest mirror-antisymmetric growth rate there",
            ),
        },
        coords={
            "point": var(np.arange(npt), "point", "1", "index along the branch"),
            "s": var(np.arange(n + 1) / n, "s", "1", "relative arclength s/L (node index / N)"),
            "special": var(np.arange(len(rows)), "special", "1", "index of the special point"),
        },
    )
    ds.attrs.update(
        provenance(
            N=n,
            tol=tol,
            v=v,
            c0=float(c0),
            init=init,
            method="continuation",
            folds=folds,
            gauge=gauge.label(),
            r_lo=lo,
            r_hi=hi,
            free_energy=free.energy,
            free_equator_radius=r0,
            free_pole_distance=free.geometry.pole_distance,
            r_min_geom=r_min,
            r_max_geom=r_max,
            lower_end_r=lower.end_r,
            lower_end_reason=lower.end_reason,
            lower_status=lower.status,
            upper_end_r=upper.end_r,
            upper_end_reason=upper.end_reason,
            upper_status=upper.status,
            continuation=_CONTINUATION_NOTE,
            locate_tol=LOCATE_TOL,
            wall_time_total=time.perf_counter() - t_start,
        )
    )
    return ds


@functools.lru_cache(maxsize=8)
def _system_for(v: float, n: int, tol: float, gauge: Gauge, c0: float = 0.0) -> _RingSystem:
    """A continuation system for the fixed-r solves of :func:`solve_on_branch`."""
    return _RingSystem(v, n, tol, gauge, c0)


def solve_on_branch(
    ds: xr.Dataset, r: float, segment: int = 0, gauge: Gauge = RING_GAUGE
) -> Result:
    """The state at exactly ring radius ``r`` on one segment of a :func:`ring_branch_full`
    branch: Newton's method at fixed r from the state interpolated linearly between the
    two points of the segment around r, at the branch's spontaneous curvature (attribute
    ``c0``, 0 if absent).  ``status`` is ``converged`` or ``not_converged``; ``gauge``
    must be the branch's."""
    sel = np.flatnonzero(ds["segment"].values == int(segment))
    if sel.size == 0:
        raise ParameterError("segment", segment, "no point of the branch on this segment")
    rr = ds["r"].values[sel]
    if not rr.min() <= r <= rr.max():
        raise ParameterError(
            "r", r, f"must lie in [{rr.min():.10g}, {rr.max():.10g}] on segment {segment}"
        )
    order = sel[np.argsort(rr)]
    rs_sorted = ds["r"].values[order]
    k = int(np.clip(np.searchsorted(rs_sorted, r), 1, order.size - 1)) if order.size > 1 else 0
    a, b = order[max(k - 1, 0)], order[k]
    ra, rb = ds["r"].values[a], ds["r"].values[b]
    theta = 0.0 if rb == ra else (r - ra) / (rb - ra)

    def mix(name):
        val = ds[name].values
        return (1 - theta) * val[a] + theta * val[b]

    v, n, tol = float(ds.attrs["v"]), int(ds.attrs["N"]), float(ds.attrs["tol"])
    c0 = float(ds.attrs.get("c0", 0.0))
    sysr = _system_for(v, n, tol, gauge, c0)
    lam = {
        "sigma": mix("sigma"),
        "pressure": mix("pressure"),
        "ring_force": FORCE_UNIT * mix("force"),
        "drift": 0.0,
    }
    rho, z = mix("rho"), mix("z")
    x = sysr.solve_at(sysr.pack(rho, z, lam), float(r))
    if x is not None:
        return sysr.result(x, float(r))
    return unsolved(
        Problem(mode="area_volume", v=v, ring=float(r), gauge=gauge, c0=c0),
        Contour(rho, z),
        "not_converged",
        f"no converged state at r={r:.10g} on segment {segment}",
        multipliers=lam,
        residual=math.inf,
        tol=tol,
    )


# ----------------------------------------------------------------------------------------
# reading branches
# ----------------------------------------------------------------------------------------
def _good(ds: xr.Dataset, code: int | None = None) -> np.ndarray:
    ok = ds["status"].values == status_code("converged")
    if code is not None:
        ok &= ds["branch"].values == code
    return ok


def crossing_radius(ds_prolate: xr.Dataset, ds_oblate: xr.Dataset) -> float:
    """Ring radius r_c where the prolate and oblate energies cross (first-order transition).

    E_prolate − E_oblate is interpolated linearly on the union of the two grids, using the
    converged points of each branch that carry its own label; r_c is the first sign change
    from negative (prolate lower) to positive.  NaN if the curves do not cross where both
    exist.
    """
    rp = ds_prolate["r"].values[_good(ds_prolate, 0)]
    ep = ds_prolate["energy"].values[_good(ds_prolate, 0)]
    ro = ds_oblate["r"].values[_good(ds_oblate, 1)]
    eo = ds_oblate["energy"].values[_good(ds_oblate, 1)]
    if rp.size < 2 or ro.size < 2:
        return math.nan
    lo, hi = max(rp.min(), ro.min()), min(rp.max(), ro.max())
    x = np.unique(np.concatenate((rp, ro)))
    x = x[(x >= lo) & (x <= hi)]
    if x.size < 2:
        return math.nan
    d = np.interp(x, rp, ep) - np.interp(x, ro, eo)
    for i in range(x.size - 1):
        if d[i] < 0.0 <= d[i + 1]:
            return float(x[i] - d[i] * (x[i + 1] - x[i]) / (d[i + 1] - d[i]))
    return math.nan


def _zero_crossing(x: np.ndarray, y: np.ndarray, rising: bool) -> float:
    for i in range(x.size - 1):
        a, b = y[i], y[i + 1]
        if not (np.isfinite(a) and np.isfinite(b)):
            continue
        if (rising and a < 0.0 <= b) or (not rising and a > 0.0 >= b):
            return float(x[i] - a * (x[i + 1] - x[i]) / (b - a))
    return math.nan


#: criteria of :func:`branch_limit`
LIMIT_CRITERIA = ("exists", "stable", "stable_symmetric", "force_zero")


def branch_limit(ds: xr.Dataset, side: str = "upper", criterion: str = "exists") -> float:
    """Where a branch ends on one side of its force-free shape.

    Parameters
    ----------
    ds : a dataset of :func:`ring_branch`.
    side : ``"upper"`` (growing r) or ``"lower"``.
    criterion :
        ``"exists"``: the last radius the continuation reached on its own branch (attr
        ``upper_end_r``/``lower_end_r``, accurate to the smallest substep);
        ``"stable"`` / ``"stable_symmetric"``: where the largest growth rate (of every
        mode / of the mirror-symmetric modes) first becomes positive, interpolated
        linearly between grid points (the last radius reached if it never does);
        ``"force_zero"``: where the ring force f changes sign past the force-free shape
        (the unstable force-free shape: for a ring that can only push, or only pull, the
        branch ends there).
    """
    side = check_choice("side", side, ("upper", "lower"))
    criterion = check_choice("criterion", criterion, LIMIT_CRITERIA)
    end = float(ds.attrs.get(f"{side}_end_r", math.nan))
    r0 = float(ds.attrs.get("free_equator_radius", math.nan))
    ok = _good(ds)
    r = ds["r"].values
    sel = ok & ((r > r0) if side == "upper" else (r <= r0))
    x = r[sel]
    if criterion == "exists":
        return end
    order = np.argsort(x) if side == "upper" else np.argsort(-x)
    x = x[order]
    if criterion in ("stable", "stable_symmetric"):
        key = "growth_rate" if criterion == "stable" else "growth_rate_symmetric"
        y = ds[key].values[sel][order]
        # start from the force-free shape, stable by assumption of the branch's label
        r_cross = _zero_crossing(x, y, rising=True)
        if math.isfinite(r_cross):
            return r_cross
        if y.size and y[0] > 0.0:
            return r0
        return end
    y = ds["force"].values[sel][order]
    # past the force-free shape the force has the sign of the step; find its return to 0
    sgn = 1.0 if side == "upper" else -1.0
    return _zero_crossing(x, sgn * y, rising=False)


def prolate_upper_end(ds_prolate: xr.Dataset, criterion: str = "exists") -> float:
    """The largest r of the prolate branch (where it jumps): :func:`branch_limit` on the
    upper side; ``"exists"`` gives the fold of the mirror-symmetric branch,
    ``"stable"`` the onset of the antisymmetric instability, ``"force_zero"`` the
    force-free (energy-maximum) prolate."""
    return branch_limit(ds_prolate, "upper", criterion)


def oblate_lower_end(ds_oblate: xr.Dataset, criterion: str = "exists") -> float:
    """The smallest r of the oblate branch: :func:`branch_limit` on the lower side."""
    return branch_limit(ds_oblate, "lower", criterion)
