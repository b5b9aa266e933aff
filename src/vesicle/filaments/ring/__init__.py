r"""The ring filament of Sec. 4: a ring of radius :math:`r` holding the equator.

Model
-----
The ring's node :math:`N/2` is held at :math:`\rho = r` by a Lagrange multiplier, the
total radial force :math:`F` of the ring, which enters the normal velocity as
:math:`F\,n_\rho/(2\pi r\,\Delta s)` at that node
(:func:`vesicle.model.dynamics.ring_load`, the grid form of the force balance
:math:`\eta v_n + F\,\delta(z)/(2\pi r) = 0` of Sec. 4).  Which parallel of the
membrane that node is on is the ring's *model* (``Problem.ring_model``,
:mod:`vesicle.model.ring_models`): mid-arclength (``pinned``, the default: the paper's scheme),
the parallel that halves the area (``area``) or the one the energy prefers
(``sliding``); the gauge carries the node there, and the tie's multiplier carries the
tangential part of the radial ring force where the meridian is tilted at the ring.  On
mirror-symmetric states the three coincide (the equator).  Area and volume are fixed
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
pseudo-arclength continuation (:mod:`vesicle.numerics.continuation`): the unknowns are those of
:class:`vesicle.solvers.integrators.FastSystem` at inv_dt = 0 (the steady problem: nodes, σ, p, the
ring force), restricted to mirror-symmetric states (:class:`_RingSystem`), and the
parameter is r.  The arclength is :math:`\sqrt{\Delta r^2 + \overline{|\Delta\vec r_i|^2}}`
(weight 1/√N on the node coordinates, 0 on the multipliers), in steps of at most
:data:`STEP_MAX`; a point is accepted if the corrector meets the criterion of
:func:`vesicle.solvers.integrators.fast`, the shape is sound (no crossing of the axis, no
self-intersection, poles apart) and no node lies farther than :data:`JUMP_TOL` from the
predicted position; a refused step is halved, down to :data:`STEP_MIN`, below which the
branch has ended.  Because the corrector is bordered by the arclength condition, the
branch goes through its folds (where dr/ds = 0 and the Jacobian at fixed r is singular);
each fold is located to :data:`LOCATE_TOL` in r.

:mod:`vesicle.filaments.ring.branches` follows each branch once into the ring's branch file of a v:
each side through :data:`FULL_FOLDS` fold (onto the part that turns back, unstable to a
mirror-symmetric mode) to the next fold, a bound or the end of the shape, along its
arclength, with the linear stability at every point and the zeros of the test functions
:data:`TESTS` located (the largest growth rate of each mirror sector: a symmetric zero is
a fold, an antisymmetric one a symmetry-breaking branch point; the ring force: the
force-free states); :mod:`vesicle.filaments.special_points` reads the phase boundaries off it.

Linear stability
----------------
:func:`linear_stability` (:mod:`vesicle.solvers.sectors`) linearises the constrained dynamics at
a converged point and splits it into its mirror sectors at a symmetric state.  A fold of
the branch (in r) is where a symmetric eigenvalue reaches zero.

The mirror-antisymmetric growth rates are the ring model's (:mod:`vesicle.model.ring_models`):
the models share the symmetric states and their symmetric rates, and differ in how the
ring's position follows an antisymmetric perturbation.  They are the signs of the second
variation of the energy on the model's constraint manifold
(:mod:`vesicle.solvers.second_variation`).

A ring that can only push (or only pull)
----------------------------------------
The multiplier takes either sign.  A ring that can only push outward (an expanding
filament, like the rod of Sec. 3) cannot hold a state with f < 0: on such a ring a branch
ends where f returns to zero past its force-free shape, a force-free state of maximal
energy along the branch (``prolate_force_zero`` of
:func:`vesicle.filaments.special_points.ring_points`).
On the prolate at v = 0.7 this is r = 1.137, the paper's jump at r ≈ 1.14.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from vesicle.errors import ParameterError, check_choice, check_range
from vesicle.filaments.system import FilamentSystem
from vesicle.model import ring_models
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import RING as RING_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.limits import check_ring_radius
from vesicle.model.shapes import check_n, spheroid
from vesicle.model.units import FORCE_UNIT
from vesicle.numerics.continuation import Point, Settings, SpecialPoint, continue_branch
from vesicle.numerics.threads import limited
from vesicle.solvers.integrators import DEFAULT_TOL, METHODS, Result, explicit, fast, unsolved
from vesicle.solvers.sectors import Stability, linear_stability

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
    "free_shape",
    "linear_stability",
    "pole_curvature",
    "relax_ring",
    "ring2_force",
    "shape_class",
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

#: ``method="explicit"``: the ring radius is stepped from the force-free shape's equator
#: radius to r in stages of at most this (R0), each relaxed for EXPLICIT_STAGE_TIME of
#: simulated time by the paper's explicit scheme, as :mod:`vesicle.filaments.rod` pushes its rod out
EXPLICIT_RAMP = 0.05
EXPLICIT_STAGE_TIME = 2e-3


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
    ring_model: str | None = None,
) -> Result:
    """The force-free shape of a branch: a spheroid of ``init`` (reduced volume ``init_v``,
    default ``v``) relaxed at fixed area and volume ``v`` and spontaneous curvature ``c0``
    by the fast solver.  With ``ring_model`` (:data:`vesicle.model.ring_models.MODELS`) the
    result is that shape held by a force-free ring of that model on its equator
    (``problem.ring`` the equator radius, the ring's multipliers zero), so that its
    stability is the ring state's."""
    init = _check_init(init)
    n = check_n(n)
    if ring_model is not None:
        ring_models.check_model(ring_model)
    start = spheroid(n, v if init_v is None else init_v, init)
    problem = Problem(mode="area_volume", v=v, c0=c0, gauge=gauge)
    res = fast(problem, start, tol=tol, max_wall=max_wall)
    if ring_model is not None and res.converged:
        held = replace(problem, ring=res.geometry.equator_radius, ring_model=ring_model)
        res.problem = held
        res.multipliers = {k: res.multipliers.get(k, 0.0) for k in held.multipliers()}
    return res


# ----------------------------------------------------------------------------------------
# the continuation system: the steady ring problem on mirror-symmetric states
# ----------------------------------------------------------------------------------------
#: the names of the test functions of a full branch: the largest growth rate of each
#: mirror sector, and the ring force
TESTS = ("growth_symmetric", "growth_antisymmetric", "force")


class _RingSystem(FilamentSystem):
    r"""The steady ring problem at reduced volume v and N intervals as a
    :class:`vesicle.numerics.continuation.System` in λ = r, on mirror-symmetric states
    (:class:`vesicle.filaments.system.FilamentSystem`; the ring row is ρ_{N/2} − r), at
    spontaneous curvature ``c0``."""

    def __init__(
        self,
        v: float,
        n: int,
        tol: float,
        gauge: Gauge,
        c0: float = 0.0,
        *,
        ring_model: str = ring_models.DEFAULT,
        sector: str = "symmetric",
    ):
        self.v = float(v)
        self.ring_model = ring_models.check_model(ring_model)
        problem = Problem(
            mode="area_volume",
            v=self.v,
            ring=1.0,
            gauge=gauge,
            c0=c0,
            ring_model=self.ring_model,
        )
        super().__init__(
            problem,
            n,
            tol,
            param="ring",
            load="ring_force",
            sector=sector,
            jump_tol=JUMP_TOL,
        )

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
    the folds passed to reach it; ``tangent`` holds the unit tangents and ``tests`` the
    test-function values of the points.  ``special`` holds (SpecialPoint, index of the
    point before it, folds passed).  ``end_r``/``end_reason``: where and why it ended.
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
    tangent: np.ndarray | None = None
    tests: dict[str, np.ndarray] | None = None
    special_s: list[float] | None = None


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
    xs, ts, reduced, tests, special, special_s = [], [], {}, {}, [], []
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
        ts.append(b.tangent[first:])
        for key, val in b.reduced.items():
            reduced.setdefault(key, []).append(val[first:])
        for key, val in b.tests.items():
            tests.setdefault(key, []).append(val[first:])
        special += [(q, idx0 + q.index, passed) for q in b.special]
        special_s += [offset + float(q.point.s) for q in b.special]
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
        tangent=np.concatenate(ts),
        tests={k: np.concatenate(v) for k, v in tests.items()},
        special_s=special_s,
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
    v: float,
    r: float,
    rho,
    z,
    lam,
    tol: float,
    max_wall: float,
    gauge: Gauge,
    c0: float = 0.0,
    ring_model: str = ring_models.DEFAULT,
) -> Result:
    """One Newton-like solve at ring radius r from the given state; an arithmetic
    failure inside the solver is returned as a ``diverged`` result, never raised."""
    problem = Problem(
        mode="area_volume", v=v, ring=float(r), gauge=gauge, c0=c0, ring_model=ring_model
    )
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
    final = _solve(
        sysr.v, r, rho, z, lam, sysr.tol, max_wall, sysr.gauge, sysr.problem.c0, sysr.ring_model
    )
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


@limited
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
        limits :func:`vesicle.model.limits.ring_limits` (two spherical caps, Sec. 4).  Its
        ``c0`` acts on the force-free shape and on the whole path to r.
    init : ``"prolate"`` or ``"oblate"``: the branch.
    n : grid intervals.
    method : ``"fast"``; or ``"explicit"``: the paper's explicit scheme from the same start,
        the force-free shape, with the ring radius stepped to r in stages of at most
        :data:`EXPLICIT_RAMP` (each relaxed for :data:`EXPLICIT_STAGE_TIME`) and the state
        relaxed at r to ``tol``; its steps and simulated time are those of the explicit
        scheme (slow: meant for small N).
    init_v : reduced volume of the start spheroid (default ``problem.v``).
    tol : steady-state tolerance on max |v_n|.
    max_wall : wall-time budget in seconds.

    Returns
    -------
    Result
        status ``converged``, ``branch_lost`` (the branch folds, or ends, before r; the
        state stored is where a solve at r went, labelled by :func:`analyse`),
        ``not_converged`` or ``diverged``.  ``history`` holds the path (``ring_path_r``,
        ``ring_path_energy``, ``ring_path_force``: the continuation's points, or the
        explicit scheme's stages).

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
    if method == "explicit":
        res = _relax_explicit(problem, free, r, tol, t0 + max_wall)
        res.wall_time = time.perf_counter() - t0
        return res
    sysr = _RingSystem(v, n, tol, problem.gauge, problem.c0, ring_model=problem.ring_model)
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
    res.history = {
        **res.history,
        "ring_path_r": side.r,
        "ring_path_energy": side.reduced.get("energy", np.zeros(0)),
        "ring_path_force": side.reduced.get("force", np.zeros(0)),
    }
    res.wall_time = time.perf_counter() - t0
    return res


def _relax_explicit(problem: Problem, free: Result, r: float, tol: float, deadline: float):
    """The paper's explicit scheme from the start of ``fast``, the force-free shape ``free``:
    the ring radius stepped from its equator radius r0 to r in equal stages of at most
    :data:`EXPLICIT_RAMP`, each relaxed for :data:`EXPLICIT_STAGE_TIME` of simulated time
    (the constraint's restoring term pulls the equator node to the stage's radius), then
    relaxed at r to ``tol``.  ``steps`` and ``sim_time`` sum those of every stage; the
    stages are in ``history`` (``ring_path_*``); a stage that diverges or runs out of wall
    time is returned as it is."""
    contour = free.contour
    r0 = float(contour.rho[contour.n // 2])
    count = max(math.ceil(abs(r - r0) / EXPLICIT_RAMP - 1e-9), 1)
    path = {"r": [r0], "energy": [free.energy], "force": [0.0]}
    steps, sim_time = 0, 0.0
    for k in range(1, count + 1):
        last = k == count
        stage = replace(problem, ring=float(r if last else r0 + (r - r0) * k / count))
        left = max(deadline - time.perf_counter(), 1e-3)
        if last:
            res = explicit(stage, contour, tol=tol, max_wall=left)
        else:
            res = explicit(
                stage,
                contour,
                tol=tol,
                max_time=EXPLICIT_STAGE_TIME,
                max_wall=left,
                stop_at_tol=False,
            )
        steps += res.steps
        sim_time += res.sim_time
        path["r"].append(float(stage.ring))
        path["energy"].append(res.energy)
        path["force"].append(res.multipliers.get("ring_force", 0.0) / FORCE_UNIT)
        contour = res.contour
        if res.status == "diverged" or (not last and time.perf_counter() > deadline):
            res.status = res.status if res.status == "diverged" else "not_converged"
            res.message = f"explicit stage {k} of {count} (r = {stage.ring:.6g}): {res.message}"
            break
    res.problem = problem
    res.steps, res.sim_time = steps, sim_time
    res.history = {**res.history, **{f"ring_path_{key}": np.array(x) for key, x in path.items()}}
    if res.converged:
        res.message = f"explicit scheme from the force-free shape (r0 = {r0:.6g}) in {count} stages"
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
        "ring_model": result.problem.ring_model,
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
    (:meth:`vesicle.filaments.system.FilamentSystem.branch_derivative`, one solve with its Jacobian)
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
# the whole branches (vesicle.filaments.ring.branches follows them into the branch file)
# ----------------------------------------------------------------------------------------
#: how the branches are followed, for the provenance attributes
_CONTINUATION_NOTE = (
    "pseudo-arclength continuation in r (vesicle.numerics.continuation) of the steady equations of "
    "FastSystem at inv_dt = 0 restricted to mirror-symmetric states; arclength weight "
    "1/sqrt(N) on the node coordinates, 0 on the multipliers, 1 on r; folds located where "
    "dr/ds = 0, test-function zeros by the Illinois method, grid radii solved exactly"
)


#: folds a full branch passes on each side of its force-free shape before it stops at the
#: next one
FULL_FOLDS = 1

#: smallest ring radius a full branch is followed to (the ring closes as r → 0)
R_SMALLEST = 0.02


@functools.lru_cache(maxsize=8)
def _system_for(v: float, n: int, tol: float, gauge: Gauge, c0: float = 0.0) -> _RingSystem:
    """A continuation system of one (v, N, tol, gauge, c0), built once
    (:func:`branch_force_energy`)."""
    return _RingSystem(v, n, tol, gauge, c0)
