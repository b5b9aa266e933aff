"""The states the rod's runs start from (Sec. 3): the relaxed free vesicle, the one-tube
start and seed, and the resampling of a contour onto a gauge.

:func:`bulb_tube_start` builds the one-tube shape of the Sec. 3 long-rod limit: a bulb holding
the volume joined smoothly to a capped tube of radius 2(1 − v^{2/3})/ℓ′, ℓ′ = ℓ − 2 v^{1/3},
with area 4π, pole distance ℓ and reduced volume v.  :func:`one_tube_seed` solves it at ℓ with
the rod's point loads (Eq. 12), coarse first and refined to N (:func:`refine`), and keeps it
only if the axial first integral (:func:`vesicle.filaments.rod.measures.axial_force`) agrees
with the multiplier.  :func:`_free_state` is the free vesicle (f = 0) that every run begins
from, the answer for a rod shorter than it (:func:`_as_rod_result`).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from vesicle.errors import check_range
from vesicle.filaments.rod.measures import ASYMMETRY_THRESHOLD, _axial_summary, asymmetry
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import DEFAULT as DEFAULT_GAUGE
from vesicle.model.gauge import EQUAL as EQUAL_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.limits import check_rod_length
from vesicle.model.shapes import check_n, initial_shape, resample
from vesicle.model.units import AREA_SPHERE, FORCE_UNIT
from vesicle.solvers.integrators import Result, fast, unsolved

#: Newton iterations of a one-tube seed
SEED_MAX_STEPS = 400


def _check_ell(ell: object) -> float:
    """ℓ > 0 and finite (:func:`vesicle.model.limits.check_rod_length`), and ≤ 100 as in Problem."""
    return check_range("ell", check_rod_length(ell), 0.0, 100.0, lo_open=True)


def _one_tube_curve(bulb: float, tube: float, ell: float, blend: float = 6.0):
    """Sphere of radius ``bulb`` centred at z = 0 united smoothly with a capped tube of
    radius ``tube`` reaching z = ell − bulb (the top pole); t ∈ [0, 1] bottom to top."""
    z_top = ell - bulb
    z_cap = z_top - tube

    def curve(t):
        z = -bulb + ell * 0.5 * (1.0 - np.cos(np.pi * t))
        r_bulb = np.sqrt(np.maximum(bulb * bulb - z * z, 0.0))
        r_tube = np.where(z <= z_cap, tube, np.sqrt(np.maximum(tube**2 - (z - z_cap) ** 2, 0.0)))
        r_tube = np.where(z < 0.0, tube * np.clip(1.0 + z / bulb, 0.0, 1.0) ** 4, r_tube)
        return (r_bulb**blend + r_tube**blend) ** (1.0 / blend), z

    return curve


def bulb_tube_start(n: int, v: float, ell: float, gauge: Gauge = DEFAULT_GAUGE) -> Contour:
    r"""A one-tube start of area 4π, pole distance ℓ and reduced volume v (Sec. 3): a bulb
    with a tube of radius 2(1 − v^{2/3})/ℓ′, ℓ′ = ℓ − 2v^{1/3}, on top, its nodes placed by
    ``gauge`` on a dense sampling of the curve (so that the thin tube is resolved).

    The bulb radius (about v^{1/3}) is adjusted so that the sampled contour has the reduced
    volume v; where that is impossible the closest one is returned.
    """
    from scipy.optimize import brentq

    n = check_n(n)
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    ell = _check_ell(ell)
    r0 = v ** (1.0 / 3.0)
    tube = min(2.0 * (1.0 - v ** (2.0 / 3.0)) / max(ell - 2.0 * r0, 0.2), 0.5 * r0)

    def sample(curve) -> Contour:
        if not gauge.adaptive:
            return resample(curve, n)
        return refine(resample(curve, _PLACE_DENSE), n, gauge)

    def length(bulb: float, place) -> float:
        # the sampling scales to area 4π: the unscaled length giving pole distance ℓ
        def miss(x):
            return place(_one_tube_curve(bulb, tube, x)).geometry().pole_distance - ell

        lo, hi = 2.0 * bulb + tube, 3.0 * max(ell, 2.0 * bulb + tube)
        try:
            return brentq(miss, lo, hi, xtol=1e-12 * ell, rtol=1e-12, maxiter=100)
        except ValueError:
            return max(ell, lo)

    def v_miss(bulb: float) -> float:
        curve = _one_tube_curve(bulb, tube, length(bulb, lambda c: resample(c, n)))
        shape = resample(curve, n)
        return shape.geometry().reduced_volume - v

    lo, hi = 0.6 * r0, 1.3 * r0
    try:
        bulb = brentq(v_miss, lo, hi, xtol=1e-6, maxiter=50)
    except ValueError:
        bulb = min((lo, r0, hi), key=lambda b: abs(v_miss(b)))
    return sample(_one_tube_curve(bulb, tube, length(bulb, sample)))


#: nodes of the dense sampling on which an adaptive gauge places a one-tube start
_PLACE_DENSE = 2000


def _fast(problem: Problem, contour: Contour, **kw) -> Result:
    """:func:`vesicle.solvers.integrators.fast`, an exception turned into a ``failed`` Result."""
    try:
        return fast(problem, contour, **kw)
    except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
        return unsolved(problem, contour, "failed", f"{type(exc).__name__}: {exc}")


def _held(result: Result, ell: float) -> bool:
    """A converged state held at ℓ by a rod that pushes (f > 0)."""
    if not result.converged or result.multipliers.get("rod_force", 0.0) <= 0.0:
        return False
    return abs(result.geometry.pole_distance - ell) <= 1e-8 * max(1.0, ell)


def _free_problem(problem: Problem) -> Problem:
    return replace(problem, rod=None)


def _free_state(problem: Problem, init: str, n: int, init_v, tol: float, max_wall: float):
    """The relaxed free vesicle from the named start (Result with rod = None).  A start
    the problem's gauge cannot relax directly (the pear of ``asymmetric`` at large N, whose
    placed nodes Newton folds) is relaxed with equal chords first and then placed."""
    if init_v is None:
        init_v = problem.v if problem.v is not None else 0.9
    start = initial_shape(init, n, init_v)
    free = _free_problem(problem)
    res = _fast(free, start, tol=tol, max_wall=max_wall)
    if res.converged or free.gauge == EQUAL_GAUGE:
        return res
    seed = _fast(replace(free, gauge=EQUAL_GAUGE), start, tol=tol, max_wall=max_wall)
    if not seed.converged:
        return res
    placed = refine(seed.contour, n, free.gauge)
    return _fast(free, placed, tol=tol, multipliers=dict(seed.multipliers), max_wall=max_wall)


def _as_rod_result(free: Result, problem: Problem) -> Result:
    """The free vesicle as the answer to a rod shorter than it: f = 0."""
    lam = dict(free.multipliers)
    lam["rod_force"] = 0.0
    msg = "rod shorter than the free vesicle: no force"
    return replace(free, problem=problem, multipliers=lam, message=msg)


def refine(contour: Contour, n: int, gauge: Gauge = DEFAULT_GAUGE) -> Contour:
    """The contour resampled at ``n`` intervals on the cubic spline through its nodes,
    the nodes placed by ``gauge`` (:meth:`vesicle.model.gauge.Gauge.place`), scaled to area 4π
    and centred."""
    n = check_n(n)
    rho, z = gauge.place(contour.rho, contour.z, n)
    scale = math.sqrt(AREA_SPHERE / Geometry(rho, z).area)
    rho, z = rho * scale, z * scale
    return Contour(rho, z - 0.5 * (z[0] + z[-1]))


#: the one-tube seed is first relaxed at this resolution, then refined to N
_SEED_N = 60
#: a seeded one-tube state is kept only if its axial force (first integral) and its
#: multiplier agree to this fraction (an unresolved tube violates the first integral)
SEED_FORCE_MISMATCH = 0.35


def one_tube_seed(
    problem: Problem, n: int, v: float, ell: float, tol: float, max_wall: float
) -> Result | None:
    """A one-tube state at ℓ solved from :func:`bulb_tube_start` (Newton at N = _SEED_N
    with equal chords, whose iteration tolerates the rough start, then refined to N with
    the problem's gauge, Newton again at each doubling); the state if it is held by the
    rod, mirror-asymmetric and resolved (its axial force matches the multiplier to
    :data:`SEED_FORCE_MISMATCH`), else None."""
    t0 = time.perf_counter()
    n_seed = min(n, _SEED_N)
    start = bulb_tube_start(n_seed, min(max(v, 0.05), 0.999), ell, EQUAL_GAUGE)
    res = _fast(
        replace(problem, rod=ell, gauge=EQUAL_GAUGE),
        start,
        tol=max(tol, 1e-8),
        max_wall=max_wall,
        max_steps=SEED_MAX_STEPS,
    )
    while res.converged and (res.contour.n < n or res.problem.gauge != problem.gauge):
        n_next = min(n, 2 * res.contour.n)
        remaining = max_wall - (time.perf_counter() - t0)
        res = _fast(
            replace(problem, rod=ell),
            refine(res.contour, n_next, problem.gauge),
            tol=tol,
            multipliers=dict(res.multipliers),
            max_wall=max(remaining, 1e-3),
            max_steps=SEED_MAX_STEPS,
        )
    if res.contour.n == n and _held(res, ell) and asymmetry(res.geometry) > ASYMMETRY_THRESHOLD:
        f = res.multipliers.get("rod_force", 0.0) / FORCE_UNIT
        ax, _ = _axial_summary(res)
        if math.isfinite(ax) and abs(ax - f) <= SEED_FORCE_MISMATCH * max(f, 0.1):
            return res
    return None
