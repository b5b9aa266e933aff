"""One rod equilibrium at a given length ℓ (Sec. 3): :func:`relax_rod` and its paths.

The paper's protocol: the rod pushes the two poles outward with equal point forces F δ0
(Eq. 12) until their separation reaches ℓ; a vesicle longer than the rod feels no force
(f ≥ 0) and is returned as the free shape.  The fast path follows the symmetric branch from
the free shape to ℓ (:func:`vesicle.filaments.rod.continuation.symmetric_run`, continued
where it runs out of steps); where that fails, the state at N/2 is resampled at N and solved
(grid sequencing).  For the asymmetric start the one-tube state at ℓ comes from the branch
switched onto at the branch point below ℓ or, where there is none, from a one-tube seed
(:func:`vesicle.filaments.rod.starts.one_tube_seed`) continued to ℓ (:data:`ONE_TUBE_SOURCES`).
``method="explicit"`` runs the paper's explicit scheme instead: the poles pushed out in
steps of :data:`EXPLICIT_RAMP` in ℓ, for the asymmetric start with pole forces
(1 ± :data:`EXPLICIT_KICK`) F during the push (``docs/rod.md``, Asymmetric start).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

from vesicle.errors import ParameterError, check_choice, check_range
from vesicle.filaments.rod.continuation import (
    SWITCH_AMPLITUDE,
    _RodSystem,
    first_branch_point,
    one_tube_run,
    symmetric_run,
)
from vesicle.filaments.rod.measures import ASYMMETRY_THRESHOLD, asymmetry, centroid_offset
from vesicle.filaments.rod.starts import (
    _as_rod_result,
    _check_ell,
    _fast,
    _free_problem,
    _free_state,
    _held,
    one_tube_seed,
    refine,
)
from vesicle.model.dynamics import CENTRE, Problem
from vesicle.model.geometry import Contour
from vesicle.model.limits import check_rod_length
from vesicle.model.shapes import INIT_NAMES, check_n, initial_shape
from vesicle.numerics.continuation import continue_branch
from vesicle.numerics.threads import limited
from vesicle.solvers.integrators import DEFAULT_TOL, Result, explicit, unsolved

#: explicit scheme: ℓ increment per push stage, simulated time per stage, pole-force kick
EXPLICIT_RAMP = 0.05
EXPLICIT_STAGE_TIME = 2e-3
EXPLICIT_KICK = 0.1

#: where a one-tube seed is tried, relative to the requested rod length
_ONE_TUBE_SEED_OFFSETS = (0.0, -0.5, -1.0, 0.5)

#: where the state of an asymmetric point comes from (the values of ``one_tube_source``)
ONE_TUBE_SOURCES = ("symmetric_state", "switched_branch", "seeded_start")


def _check_tol(tol: object) -> float:
    return check_range("tol", tol, 0.0, 1.0, lo_open=True)


def _check_wall(name: str, value: object) -> float:
    return check_range(name, value, 0.0, None, lo_open=True)


def _symmetrised(contour: Contour) -> Contour:
    """The mirror-symmetric part of a contour (node i paired with node N − i), centred."""
    rho = 0.5 * (contour.rho + contour.rho[::-1])
    z = 0.5 * (contour.z - contour.z[::-1])
    return Contour(rho, z)


@limited
def relax_rod(
    problem: Problem,
    init: str = "prolate",
    n: int = 120,
    method: str = "fast",
    init_v: float | None = None,
    tol: float = DEFAULT_TOL,
    max_wall: float = 600.0,
) -> Result:
    """One equilibrium with the rod ``problem.rod`` (the paper's protocol, Sec. 3).

    Parameters
    ----------
    problem : a :class:`~vesicle.model.dynamics.Problem` with ``rod`` = ℓ (modes ``area_volume``
        or ``area_pressure``).
    init : start, one of ``sphere``, ``prolate``, ``oblate`` (the symmetric branch from
        that free shape) or ``asymmetric`` (the one-tube branch where it exists, else the
        symmetric state).
    n : number of grid intervals N.
    method : ``fast`` (continuation in ℓ from the relaxed free shape) or ``explicit`` (the
        paper's explicit scheme: the poles pushed out stage by stage, with unequal pole
        forces during the push for ``asymmetric``; slow, meant for small N).
    init_v : reduced volume of the start shape (default: the problem's v, or 0.9).
    tol : steady-state tolerance on max |v_n|.
    max_wall : wall-time budget in seconds.

    Returns
    -------
    :class:`vesicle.solvers.integrators.Result`; a rod shorter than the free vesicle gives the free
    shape with ``rod_force`` 0.

    Raises
    ------
    ParameterError
        Before any solve, for a bad argument or, at fixed area and volume, a rod no
        vesicle of that v can hold (:func:`vesicle.model.limits.rod_feasibility`: longer than 2
        at v = 1).
    """
    if problem.rod is None:
        raise ParameterError("rod", None, "relax_rod needs a problem with a rod length ell")
    ell = _check_ell(problem.rod)
    if problem.mode == "area_volume":  # a length no vesicle of this v holds, before solving
        check_rod_length(ell, v=problem.v)
    check_choice("init", init, INIT_NAMES)
    check_choice("method", method, ("fast", "explicit"))
    n = check_n(n)
    tol = _check_tol(tol)
    max_wall = _check_wall("max_wall", max_wall)
    if init_v is not None:
        check_range("init_v", init_v, 0.0, 1.0, lo_open=True)
    if problem.ring is not None:
        raise ParameterError("ring", problem.ring, "a rod and a ring cannot be combined")
    t0 = time.perf_counter()
    if method == "explicit":
        return _relax_explicit(problem, init, n, init_v, tol, max_wall)

    def left() -> float:
        return max_wall - (time.perf_counter() - t0)

    # the pear of ``asymmetric`` relaxes to whichever free shape is nearest (at v = 0.95
    # an oblate one the rod cannot push); the symmetric branch starts from the prolate, as
    # the branch files' do, and the one-tube state is switched onto or seeded below
    free_init = "prolate" if init == "asymmetric" else init
    free = _free_state(problem, free_init, n, init_v, tol, max_wall)
    if not free.converged:
        return replace(free, problem=problem, message=f"free shape: {free.message}")
    free_len = free.geometry.pole_distance
    if ell <= free_len:
        return _as_rod_result(free, problem)
    asym = init == "asymmetric"
    out, sysr, sym = None, None, None
    try:
        sysr, _, sym = symmetric_run(
            problem=problem, n=n, tol=tol, ell_max=ell, max_wall=left(), stability=asym, free=free
        )
        sym = _continued_run(sysr, sym, asym, left())
        end = sym.last
        if sym.status == "bound" and end is not None and abs(end.lam - ell) <= 1e-12 * ell:
            out = sysr.result(end.x, ell, steps=end.newton)
    except ArithmeticError as exc:
        out = None
        failure = str(exc)
    else:
        failure = sym.message
    if out is None and left() > 0:
        out = _sequenced(problem, init, n, init_v, tol, left())
    if out is None:
        out = unsolved(
            problem, free.contour, "not_converged", f"symmetric branch: {failure}", tol=tol
        )
    if asym and left() > 0:
        v = problem.v if problem.v is not None else out.geometry.reduced_volume
        one = _switched_one_tube(sysr, sym, free_len, ell, left()) if sym is not None else None
        if one is None and math.isfinite(v) and 0.0 < v < 1.0:
            one = _seeded_one_tube(problem, n, v, ell, free_len, tol, left())
        if one is not None:
            out = one
    out.wall_time = time.perf_counter() - t0
    return out


#: runs of the engine a symmetric run out of steps is continued in, at most
RESTARTS = 4


def _continued_run(sysr, run, stability: bool, max_wall: float):
    """A run that ended on its step budget (``max_steps``) continued from its last point
    with its tangent, in at most :data:`RESTARTS` more runs of the same settings; the run
    that ended otherwise (its test functions and special points are those of the last
    run, which is all :func:`relax_rod` reads: its end and its branch point).  A branch
    point found in an earlier run is kept by returning that run instead."""
    t0 = time.perf_counter()
    for _ in range(RESTARTS):
        if run.status != "max_steps" or run.last is None or first_branch_point(run) is not None:
            return run
        last = run.last
        sysr.deadline = time.perf_counter() + max(max_wall - (time.perf_counter() - t0), 1e-3)
        run = continue_branch(
            sysr.system,
            last.x,
            last.lam,
            replace(sysr.run_settings, lam_min=last.lam - 1e-9),
            tangent=last.tangent,
            tests=sysr.tests(stability),
            check=sysr.check,
            reduce=sysr.reduce,
        )
    return run


#: the coarsest grid :func:`_sequenced` starts from
SEQUENCE_MIN_N = 60


def _sequenced(problem, init, n, init_v, tol, max_wall) -> Result | None:
    """The state at ℓ on N from the one on N/2 (grid sequencing, the nested iteration of
    multigrid): :func:`relax_rod` at N/2, its contour resampled at N on the problem's
    gauge (:func:`refine`) and solved at ℓ; None if N/2 is below :data:`SEQUENCE_MIN_N` or
    odd, or a solve fails.  The fallback where the continuation from the free shape cannot
    go on at large N: at v = 0.95, N = 480 its predictor residuals just past the free
    length are 1e9 times the tolerance at steps of 1e-6 (pole chords of 1e-4); from
    N = 240 one solve converges."""
    half = n // 2
    if half < SEQUENCE_MIN_N or half % 2:
        return None
    t0 = time.perf_counter()
    coarse = relax_rod(problem, init=init, n=half, init_v=init_v, tol=tol, max_wall=max_wall)
    remaining = max_wall - (time.perf_counter() - t0)
    ell = float(problem.rod)
    if not _held(coarse, ell) or remaining <= 0:
        return None
    contour = refine(coarse.contour, n, problem.gauge)
    if asymmetry(coarse.geometry) <= ASYMMETRY_THRESHOLD:
        contour = _symmetrised(contour)
    res = _fast(
        replace(problem, rod=ell),
        contour,
        tol=tol,
        multipliers=dict(coarse.multipliers),
        max_wall=remaining,
        max_steps=150,
    )
    if not _held(res, ell):
        return None
    return replace(res, message=f"{res.message}; from N = {half} (grid sequencing)".lstrip("; "))


def _switched_one_tube(sysr, sym, free_len: float, ell: float, max_wall: float):
    """The one-tube state at ℓ on the branch switched onto at the first branch point of
    the symmetric run ``sym`` below ℓ (the bulb put at the bottom), or None."""
    bp = first_branch_point(sym)
    if bp is None or bp.lam >= ell:
        return None
    full, one = one_tube_run(
        sysr,
        bp,
        amplitude=SWITCH_AMPLITUDE,
        ell_min=free_len,
        ell_max=ell,
        max_wall=max_wall,
        stability=False,
        targets=(ell,),
        specials=False,
    )
    for q in one.special:
        if q.kind in ("target", "bound") and q.status == "located" and abs(q.lam - ell) <= 1e-9:
            res = full.result(q.x, ell, q.point.newton)
            if _held(res, ell) and asymmetry(res.geometry) > ASYMMETRY_THRESHOLD:
                return _mirrored(res) if centroid_offset(res.geometry) > 0.0 else res
            return None
    return None


def _seeded_one_tube(problem, n, v, ell, free_len, tol, max_wall) -> Result | None:
    """The one-tube state at ℓ from a seed (:func:`one_tube_seed`) at ℓ or, failing that,
    at ℓ − 0.5, ℓ − 1, ℓ + 0.5 (seeds closer than 0.3 to the free length are skipped),
    continued to ℓ on all states; None if no seed leads to a one-tube state at ℓ."""
    t0 = time.perf_counter()
    for offset in _ONE_TUBE_SEED_OFFSETS:
        seed_ell = ell + offset
        remaining = max_wall - (time.perf_counter() - t0)
        if seed_ell < free_len + 0.3 or remaining <= 0:
            continue
        res = one_tube_seed(problem, n, v, seed_ell, tol, remaining)
        if res is None:
            continue
        if offset != 0.0:
            res = _continued(res, ell, tol, max_wall - (time.perf_counter() - t0))
        if res is not None and _held(res, ell) and asymmetry(res.geometry) > ASYMMETRY_THRESHOLD:
            return res
    return None


def _continued(result: Result, ell: float, tol: float, max_wall: float) -> Result | None:
    """A held state continued in ℓ on all states to ℓ (the engine, a point solved there
    exactly); None if the run does not reach it."""
    problem = result.problem
    full = _RodSystem(problem, result.contour.n, tol, problem.gauge, sector="full")
    full.deadline = time.perf_counter() + max(max_wall, 1e-3)
    start = float(problem.rod)
    up = ell > start
    settings = full.settings(
        direction=1 if up else -1,
        lam_min=-math.inf if up else ell,
        lam_max=ell if up else math.inf,
        detect_branch_points=False,
    )
    branch = continue_branch(full.system, full.x_of(result), start, settings, check=full.check)
    end = branch.last
    if branch.status != "bound" or end is None:
        return None
    return full.result(end.x, ell, steps=end.newton)


def _relax_explicit(problem, init, n, init_v, tol, max_wall) -> Result:
    """The explicit scheme: push the poles out from the start shape to ℓ in stages of
    EXPLICIT_RAMP (each EXPLICIT_STAGE_TIME of simulated time, unequal pole forces
    1 ± EXPLICIT_KICK for the asymmetric start), then relax at ℓ to ``tol``."""
    t0 = time.perf_counter()
    ell = float(problem.rod)
    if init_v is None:
        init_v = problem.v if problem.v is not None else 0.9
    contour = initial_shape(init, n, init_v)
    kick = EXPLICIT_KICK if init == "asymmetric" else 0.0
    current = contour.geometry().pole_distance
    steps, sim_time = 0, 0.0
    if current >= ell:
        # longer than the rod: the poles are free (relaxed without the rod constraint, whose
        # violation would otherwise keep the scheme from declaring convergence)
        res = explicit(_free_problem(problem), contour, tol=tol, max_wall=max_wall)
        if res.status == "diverged" or res.geometry.pole_distance >= ell:
            out = _as_rod_result(res, problem) if res.converged else replace(res, problem=problem)
            out.wall_time = time.perf_counter() - t0
            return out
        steps, sim_time = res.steps, res.sim_time
        contour = res.contour
        current = res.geometry.pole_distance
    while current + EXPLICIT_RAMP < ell:
        current += EXPLICIT_RAMP
        remaining = max_wall - (time.perf_counter() - t0)
        res = explicit(
            replace(problem, rod=current),
            contour,
            tol=tol,
            max_time=EXPLICIT_STAGE_TIME,
            max_wall=remaining,
            asymmetric_kick=kick,
            kick_time=EXPLICIT_STAGE_TIME,
            stop_at_tol=False,
        )
        steps += res.steps
        sim_time += res.sim_time
        if res.status == "diverged" or time.perf_counter() - t0 > max_wall:
            res.steps, res.sim_time = steps, sim_time
            res.problem = problem
            res.wall_time = time.perf_counter() - t0
            return res
        contour = res.contour
    remaining = max(max_wall - (time.perf_counter() - t0), 1e-3)
    res = explicit(problem, contour, tol=tol, max_wall=remaining)
    res.steps += steps
    res.sim_time += sim_time
    res.wall_time = time.perf_counter() - t0
    if res.multipliers.get("rod_force", 0.0) <= 0.0:
        res.multipliers["rod_force"] = 0.0
    return res


def _mirrored(result: Result) -> Result:
    """The mirror image of a state about its mid-plane (node i ↔ N − i, z → −z)."""
    c = result.contour
    contour = Contour(c.rho[::-1].copy(), -c.z[::-1])
    lam = dict(result.multipliers)
    for k in CENTRE:
        if k in lam:
            lam[k] = -lam[k]
    return replace(result, contour=contour, multipliers=lam)
