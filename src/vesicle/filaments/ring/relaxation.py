r"""One ring state (Sec. 4): the force-free shape a branch starts from, and the state at
a ring radius r reached from it.

:func:`free_shape` relaxes a spheroid at fixed area and volume (reduced volume v) with no
ring.  :func:`relax_ring` follows the branch of that start to r by pseudo-arclength
continuation (:func:`vesicle.filaments.ring.branch_runs._follow`), so that the state
found is on the branch of its init; past the end of the branch (a fold before r) it
reports ``branch_lost``.  With ``method="explicit"`` the paper's explicit scheme (Eq. 10)
relaxes the same start with the ring radius stepped to r in stages of at most
:data:`EXPLICIT_RAMP` (docs/ring.md, "What is computed").
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from vesicle.errors import ParameterError, check_choice, check_range
from vesicle.filaments.ring.branch_runs import _follow, _Side
from vesicle.filaments.ring.state_measures import BRANCHES, shape_class
from vesicle.filaments.ring.system import _RingSystem
from vesicle.model import ring_models
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import RING as RING_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Contour
from vesicle.model.limits import check_ring_radius
from vesicle.model.shapes import check_n, spheroid
from vesicle.model.units import FORCE_UNIT
from vesicle.numerics.threads import limited
from vesicle.solvers.integrators import DEFAULT_TOL, METHODS, Result, explicit, fast, unsolved

__all__ = ["EXPLICIT_RAMP", "EXPLICIT_STAGE_TIME", "free_shape", "relax_ring"]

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
