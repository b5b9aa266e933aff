r"""The rod's branch file of one v (or one pressure), and the grids read from it (Sec. 3).

:func:`compute` makes every branch of the rod at a reduced volume once, by the
continuation engine, over the whole range of rod lengths asked for:

``free``
    the free prolate (the answer for every rod shorter than it, f = 0);
``symmetric``
    the mirror-symmetric branch from just below the free pole distance
    (:func:`vesicle.filaments.rod.symmetric_run`), with the growth rates of both mirror sectors at
    every step and the zeros of the test functions located (the force, the protrusion
    measure, the two growth rates; at fixed pressure also the force's slope);
``one_tube``
    the branch switched onto at the first branch point of the symmetric one, along the
    antisymmetric null vector (:func:`vesicle.filaments.rod.one_tube_run`), with its growth rates,
    folds and zeros;
``one_tube_seeded``
    where the switched branch does not reach a requested rod length above the branch
    point (or there is no branch point), the one-tube branch continued from a seeded
    one-tube start (:func:`vesicle.filaments.rod.one_tube_seed`), if one is found;

each with a state solved at every requested rod length (``targets``: the grid of the
phase diagram and of the figures at that v) the branch crosses, and the energy crossing of
the symmetric and one-tube branches (:func:`vesicle.filaments.special_points.rod_energy_crossing`).
The states and their measures (:func:`vesicle.filaments.rod.analysis.analyse`: the rod force
by Eq. 15, by the axial first integral of the shape equation of Eq. 1 and as 2 dG/dℓ, the
morphology, the growth rates) are stored as a branch file (:mod:`vesicle.filaments.branch_file`).

:func:`grid` reads the rod's grid datasets (the pieces of ``results/rod_phase.nc`` and the
data of Figs. 2a and 2c) from a branch file: at each rod length the state of the branch
each init follows, as the engine solved it there.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import xarray as xr

from vesicle.errors import ParameterError, check_choice
from vesicle.filaments.branch_file import (
    Row,
    grid_shapes,
    rows_to_dataset,
    select,
    share_wall_times,
    state,
)
from vesicle.filaments.rod.analysis import (
    TANGENT_DELTA,
    analyse,
    resolution,
    stability_record,
    tangent_force_energy,
)
from vesicle.filaments.rod.continuation import (
    BRANCH_INITS,
    ELL_MAX,
    ELL_REACH,
    LOCATE_TOL,
    STEP_MAX,
    SWITCH_AMPLITUDE,
    _RodSystem,
    first_branch_point,
    one_tube_run,
    rod_problem,
    symmetric_run,
)
from vesicle.filaments.rod.measures import (
    ASYMMETRY_THRESHOLD,
    EQ15_NODES,
    PROTRUSION_CRITERION,
    morphology_attrs,
    protrusion_measure,
)
from vesicle.filaments.rod.relaxation import ONE_TUBE_SOURCES, _check_tol, _check_wall
from vesicle.filaments.rod.starts import _as_rod_result, _check_ell, _free_state, one_tube_seed
from vesicle.filaments.special_points import rod_energy_crossing, rod_points
from vesicle.model.datasets import provenance, status_attrs, status_code
from vesicle.model.gauge import POINT_LOAD, Gauge
from vesicle.model.shapes import check_n
from vesicle.model.variables import attrs as variable_attrs
from vesicle.numerics.continuation import CALLBACK_ERRORS, continue_branch
from vesicle.numerics.threads import limited
from vesicle.solvers.integrators import DEFAULT_TOL

__all__ = ["BRANCHES", "SCALARS", "compute", "grid"]

#: the branches a rod branch file holds (its ``source`` values)
BRANCHES = ("free", "symmetric", "one_tube", "one_tube_seeded")

#: the float measures stored for every state (names of :mod:`vesicle.model.variables`)
SCALARS = (
    "energy",
    "free_energy",
    "force",
    "force_multiplier",
    "force_energy",
    "force_eq15",
    "rho1",
    "rho2",
    "force_axial",
    "force_axial_spread",
    "pole_distance",
    "asymmetry",
    "centroid_offset",
    "protrusion",
    "reduced_volume",
    "sigma",
    "pressure",
    "centre_multiplier",
    "bulb_radius",
    "tube_radius",
    "tube_length",
    "tube_radius_sec3",
    "residual",
    "wall_time",
    "growth_rate",
    "growth_rate_symmetric",
    "growth_rate_antisymmetric",
)

#: the variables of a grid dataset (:func:`grid`), in their order: name, the value where
#: no state was reached, dtype and attributes; ``one_tube_source`` and ``one_tube_branch``
#: say which branch the state was taken from, every other one is the stored state's
GRID_VARIABLES = (
    *((name, math.nan, np.float64, variable_attrs(name)) for name in SCALARS),
    (
        "morphology",
        -1,
        np.int8,
        {**variable_attrs("morphology"), **morphology_attrs(), "_FillValue": np.int8(-1)},
    ),
    ("n_protrusions", -1, np.int8, variable_attrs("n_protrusions")),
    ("stable", -1, np.int8, variable_attrs("stable")),
    ("status", status_code("not_converged"), np.int8, status_attrs()),
    ("steps", -1, np.int32, variable_attrs("steps")),
    (
        "one_tube_source",
        0,
        np.int8,
        variable_attrs(
            "one_tube_source",
            flag_values=np.arange(len(ONE_TUBE_SOURCES), dtype=np.int8),
            flag_meanings=" ".join(ONE_TUBE_SOURCES),
            comment="0 the symmetric state (init symmetric; below the branch point; no "
            "one-tube state there), 1 the one-tube branch switched onto at the symmetric "
            "branch point, 2 the one-tube branch from a seeded start",
        ),
    ),
    (
        "one_tube_branch",
        0,
        np.int8,
        variable_attrs(
            "one_tube_branch",
            flag_values=np.array([0, 1], np.int8),
            flag_meanings="symmetric_continuation one_tube_continuation",
        ),
    ),
)

#: how far past the branch point the one-tube branch is followed when no target lies
#: beyond (enough for its fold and the energy crossing at every v of the paper's grid)
ONE_TUBE_REACH = 0.6

#: two rod lengths closer than this are the same grid value
_SAME = 1e-9


# --------------------------------------------------------------------------- the states


def _row(source, kind, sysr, x, lam, tangent, newton, tests, reduced, **extra) -> Row:
    """The stored state x at ℓ = lam of the system ``sysr`` with its measures."""
    res = sysr.result(x, lam, steps=newton)
    fe = tangent_force_energy(sysr, x, tangent) if tangent is not None else math.nan
    return _record(source, kind, res, fe, tests, reduced, newton=newton, **extra)


def _record(source, kind, res, force_energy, tests, reduced, newton=0, **extra) -> Row:
    geo = res.geometry
    a = analyse(res, force_energy=force_energy)
    lam = res.multipliers
    centre = next((lam[k] for k in ("pole_imbalance", "drift") if k in lam), math.nan)
    scalars = {k: a[k] for k in SCALARS if k in a}
    scalars.update(
        pole_distance=a["pole_separation"],
        protrusion=protrusion_measure(geo),
        reduced_volume=geo.reduced_volume,
        sigma=res.sigma,
        pressure=res.pressure,
        centre_multiplier=centre,
        residual=res.residual,
    )
    for k in ("growth_rate", "growth_rate_symmetric", "growth_rate_antisymmetric"):
        scalars[k] = float(reduced.get(k, math.nan))
    ints = {
        "morphology": int(a["morphology_code"]),
        "n_protrusions": int(a["n_protrusions"]),
        "stable": _flag(reduced.get("stable")),
        "stable_symmetric": _flag(reduced.get("stable_symmetric")),
    }
    status, message = "converged", ""
    why = resolution(a["force_multiplier"], a["force_axial"], a["force_axial_spread"], force_energy)
    if why:
        status, message = "unresolved", f"unresolved at N = {geo.n}: {why}"
    return Row(
        source=source,
        kind=kind,
        lam=float(res.problem.rod) if res.problem.rod is not None else geo.pole_distance,
        rho=geo.rho.copy(),
        z=geo.z.copy(),
        steps=int(newton),
        status=status,
        message=message,
        scalars=scalars,
        ints=ints,
        tests={k: float(v) for k, v in tests.items()},
        **extra,
    )


def _flag(value) -> int:
    if value is None or not math.isfinite(float(value)):
        return -1
    return int(value)


def _branch_rows(source: str, sysr, branch, t0: float) -> list[Row]:
    """The rows of one engine run: its steps, then its targets and special points."""
    rows = []
    times = branch.reduced.get("time", np.full(branch.lam.size, math.nan))
    last = t0
    for i in range(branch.lam.size):
        tests = {k: v[i] for k, v in branch.tests.items()}
        reduced = {k: v[i] for k, v in branch.reduced.items()}
        row = _row(
            source,
            "step",
            sysr,
            branch.x[i],
            float(branch.lam[i]),
            branch.tangent[i],
            int(branch.newton[i]),
            tests,
            reduced,
            arclength=float(branch.s[i]),
            tangent_lam=float(branch.tangent_lam[i]),
        )
        row.scalars["wall_time"] = float(times[i]) - last if math.isfinite(times[i]) else math.nan
        last = float(times[i]) if math.isfinite(times[i]) else last
        rows.append(row)
    last_step = len(rows) - 1
    first_special = len(rows)
    for q in branch.special:
        if q.kind == "bound":
            rows[last_step].kind = "bound"
            continue
        p = q.point
        rows.append(
            _row(
                source,
                q.kind,
                sysr,
                p.x,
                float(p.lam),
                p.tangent,
                int(p.newton),
                dict(p.tests),
                sysr.reduce(p.x, p.lam),
                name=q.name or "",
                locate_status=q.status,
                arclength=float(p.s),
                tangent_lam=float(p.tangent_lam),
            )
        )
    share_wall_times(rows[:first_special], rows[first_special:])
    return rows


def _free_row(free, problem, sysr) -> Row:
    """The free shape as the state of every rod shorter than it (f = 0)."""
    pd = free.geometry.pole_distance
    res = _as_rod_result(free, replace(problem, rod=pd))
    st = stability_record(res)
    reduced = {**st, "stable_symmetric": math.nan}
    return _record("free", "free", res, 0.0, {}, reduced, arclength=math.nan)


# --------------------------------------------------------------------------- the branches


@limited
def compute(
    v: float | None = None,
    *,
    pressure: float | None = None,
    n: int = 120,
    tol: float = DEFAULT_TOL,
    c0: float = 0.0,
    gauge: Gauge = POINT_LOAD,
    targets: Sequence[float] = (),
    ell_max: float | None = None,
    one_tube: bool = True,
    one_tube_reach: float | None = None,
    seeded: bool = True,
    stability: bool = True,
    max_wall: float = 1800.0,
) -> xr.Dataset:
    """The rod's branch file at reduced volume ``v`` (area and volume fixed) or at
    ``pressure`` (area and pressure fixed, Fig. 1): every branch of the module docstring
    once, with a state at every rod length of ``targets``.

    Parameters
    ----------
    v, pressure : the ensemble (exactly one of them).
    n, tol, c0, gauge : grid intervals, steady-state tolerance, spontaneous curvature and
        node placement.
    targets : rod lengths at which states are solved on every branch that crosses them.
    ell_max : the longest rod followed (default the longest target, or
        :data:`vesicle.filaments.rod.ELL_MAX`, or the free pole distance +
        :data:`vesicle.filaments.rod.ELL_REACH`,
        whichever is longest).
    one_tube : follow the one-tube branch from the branch point; ``one_tube_reach``: only
        this far past the branch point (default: to ``ell_max``).
    seeded : where the switched branch misses targets above the branch point (without
        ``one_tube``: every target above the free pole distance), follow a seeded
        one-tube branch through them (``one_tube_seeded``).
    stability : growth rates at every state.
    max_wall : wall-time budget of the whole computation, seconds.

    Returns
    -------
    xarray.Dataset: the branch file (:mod:`vesicle.filaments.branch_file`), parameter ``ell``.
    """
    t0 = time.perf_counter()
    n = check_n(n)
    tol = _check_tol(tol)
    max_wall = _check_wall("max_wall", max_wall)
    problem = rod_problem(v, pressure, c0=c0, gauge=gauge)
    wanted = sorted({round(float(t), 10) for t in targets})
    for t in wanted:
        _check_ell(t)
    hi = max([*wanted, ELL_MAX]) if ell_max is None else float(ell_max)
    free = _free_state(problem, "prolate", n, None, tol, max_wall)
    if not free.converged:
        raise ArithmeticError(f"free shape not found: {free.message}")
    free_len = free.geometry.pole_distance
    hi = max(hi, free_len + ELL_REACH) if ell_max is None else hi

    def left() -> float:
        return max(max_wall - (time.perf_counter() - t0), 1e-3)

    sysr, sym, rows, info = _symmetric_rows(
        problem, free, n, tol, hi, wanted, stability, pressure is not None, left, t0
    )
    bp = first_branch_point(sym)
    reached: set[float] = set()
    if bp is not None and one_tube:
        top = hi if one_tube_reach is None else min(hi, bp.lam + one_tube_reach)
        one_rows, reached, one_info = _one_tube_rows(
            sysr, sym, bp, wanted, free_len, top, stability, left
        )
        rows += one_rows
        info.update(one_info)
    if seeded:
        floor = bp.lam if (bp is not None and one_tube) else free_len
        missing = [t for t in wanted if t > floor and round(t, 10) not in reached]
        if missing and v is not None:
            rows += _seeded_rows(problem, n, float(v), missing, tol, left())
    info["wall_time_total"] = time.perf_counter() - t0
    attrs = provenance(
        family="rod",
        v=v,
        pressure=pressure,
        N=n,
        tol=tol,
        c0=c0,
        mode=problem.mode,
        gauge=gauge.label(),
        ell_max=hi,
        targets=wanted,
        free_pole_distance=free_len,
        free_energy=free.energy,
        stability=int(stability),
        locate_tol=LOCATE_TOL,
        tangent_delta=TANGENT_DELTA,
        max_step=STEP_MAX,
        eq15_nodes=f"{EQ15_NODES[0]},{EQ15_NODES[1]}",
        protrusion_criterion=PROTRUSION_CRITERION,
        **info,
    )
    return rows_to_dataset(rows, "ell", n, attrs)


def _symmetric_rows(problem, free, n, tol, hi, wanted, stability, force_maximum, left, t0):
    """The free shape's row and the rows of the symmetric run from it to ``hi``
    (:func:`vesicle.filaments.rod.continuation.symmetric_run`), with the run's system and
    branch and the branch file's attributes of its end."""
    sysr, _, sym = symmetric_run(
        problem=problem,
        n=n,
        tol=tol,
        ell_max=hi,
        max_wall=left(),
        stability=stability,
        targets=wanted,
        force_maximum=force_maximum,
        free=free,
    )
    rows = [_free_row(free, problem, sysr)]
    rows[0].scalars["wall_time"] = free.wall_time
    rows += _branch_rows("symmetric", sysr, sym, t0)
    info = {
        "symmetric_end": float(sym.lam[-1]) if sym.lam.size else math.nan,
        "symmetric_end_reason": sym.message,
        "symmetric_status": sym.status,
    }
    return sysr, sym, rows, info


def _one_tube_rows(sysr, sym, bp, wanted, free_len, top, stability, left):
    """The rows of the one-tube branch switched onto at the branch point ``bp`` of the
    symmetric run ``sym`` and followed to ``top``, then those of the energy crossing of the
    two branches; with the requested rod lengths it reached with a pushing rod and the
    branch file's attributes of the run."""
    t1 = time.perf_counter()
    above = [t for t in wanted if bp.lam < t <= top]
    full, one = one_tube_run(
        sysr,
        bp,
        amplitude=SWITCH_AMPLITUDE,
        ell_min=free_len,
        ell_max=top,
        max_wall=left(),
        stability=stability,
        targets=above,
    )
    rows = _branch_rows("one_tube", full, one, t1)
    reached = {
        round(r.lam, 10)
        for r in rows
        if r.kind in ("target", "bound") and r.scalars["force_multiplier"] > 0
    }
    info = {
        "one_tube_end": float(one.lam[-1]) if one.lam.size else math.nan,
        "one_tube_end_reason": one.message,
        "one_tube_status": one.status,
    }
    crossing_rows, crossing_info = _crossing_rows(sysr, sym, full, one, float(bp.lam))
    info.update(crossing_info)
    return rows + crossing_rows, reached, info


def _crossing_rows(sysr, sym, full, one, ell_bp: float) -> tuple[list[Row], dict]:
    """The states of the symmetric and one-tube branches at their energy crossing
    (:func:`vesicle.filaments.special_points.rod_energy_crossing`) as rows, and the
    attributes that say how it was found (at a supercritical branch point: the branch
    point itself, ``energy_crossing_at``)."""
    crossing = rod_energy_crossing(sysr, sym, full, one, ell_bp)
    info = {"energy_crossing_method": crossing["method"] or ""}
    rows = []
    for source, system, x in (
        ("symmetric", sysr, crossing["x_symmetric"]),
        ("one_tube", full, crossing["x_one_tube"]),
    ):
        if x is not None:
            rows.append(
                _row(
                    source,
                    "crossing",
                    system,
                    x,
                    crossing["ell"],
                    None,
                    0,
                    {},
                    system.reduce(x, crossing["ell"]),
                    locate_status="located",
                )
            )
    if crossing["ell"] is not None and crossing["x_symmetric"] is None:
        # a supercritical branch point: the crossing is the branch point itself
        info["energy_crossing_at"] = float(crossing["ell"])
    return rows, info


def _seeded_rows(problem, n, v, missing, tol, max_wall) -> list[Row]:
    """The one-tube branch from a seeded start (:func:`vesicle.filaments.rod.one_tube_seed`) at the
    longest missing rod length for which one is found, continued down and up through the
    missing lengths on all states (targets solved where it crosses them, until it merges
    with the symmetric branch or ends)."""
    t0 = time.perf_counter()
    seed = None
    for ell in sorted(missing, reverse=True):
        left = max_wall - (time.perf_counter() - t0)
        if left <= 0:
            return []
        seed = one_tube_seed(problem, n, v, ell, tol, left)
        if seed is not None:
            break
    if seed is None:
        return []
    start = float(seed.problem.rod)
    full = _RodSystem(problem, n, tol, problem.gauge, sector="full")
    full.stability_on = True
    rows = []
    for direction, bound in ((-1, min(missing)), (1, max(missing))):
        if (direction < 0 and bound >= start) or (direction > 0 and bound <= start):
            continue
        full.deadline = time.perf_counter() + max(max_wall - (time.perf_counter() - t0), 1e-3)
        settings = full.settings(
            direction=direction,
            lam_min=bound if direction < 0 else -math.inf,
            lam_max=bound if direction > 0 else math.inf,
            targets=tuple(missing),
            detect_branch_points=False,
        )
        branch = continue_branch(
            full.system, full.x_of(seed), start, settings, check=full.check, reduce=full.reduce
        )
        run = _branch_rows("one_tube_seeded", full, branch, t0)
        for r in run:  # the runs leave the seed both ways: arclength signed by direction
            r.arclength *= direction
            r.tangent_lam *= direction
        if run and rows:
            run = run[1:]  # the seed, stored by the first run
        elif run and any(abs(start - t) <= _SAME * max(1.0, t) for t in missing):
            run[0].kind = "target"  # the seed is the state at a requested rod length
        rows += run
    return [r for r in rows if r.kind != "step" or r.scalars["asymmetry"] > ASYMMETRY_THRESHOLD]


# --------------------------------------------------------------------------- grids


def _mirror(row: xr.Dataset) -> xr.Dataset:
    """A stored state turned upside down (the bulb of a one-tube state at the bottom)."""
    out = row.copy()
    out["rho"] = ("s", row["rho"].values[::-1].copy())
    out["z"] = ("s", -row["z"].values[::-1])
    out["centroid_offset"] = -row["centroid_offset"]
    return out


def _first_at(ds: xr.Dataset, source: str, ell: float) -> int | None:
    """The state of ``source`` solved at ℓ (a target, or the bound of the run there) that
    comes first along the run, or None."""
    idx = select(ds, source, ("target", "bound", "crossing"))
    hits = [i for i in idx if abs(float(ds["ell"].values[i]) - ell) <= _SAME * max(1.0, ell)]
    return hits[0] if hits else None


def _held(ds: xr.Dataset, i: int | None) -> bool:
    return (
        i is not None
        and float(ds["force_multiplier"].values[i]) > 0.0
        and int(ds["status"].values[i]) in (status_code("converged"), status_code("unresolved"))
    )


def grid(
    ds: xr.Dataset, ells: Sequence[float], inits: Sequence[str] = BRANCH_INITS
) -> dict[str, xr.Dataset]:
    """The grid datasets of a rod branch file: for each init, dims ``ell`` and ``s``, the
    state at each rod length of ``ells`` (module docstring), with the variables of
    :data:`SCALARS`, ``morphology``, ``n_protrusions``, ``stable``, ``status``, ``steps``,
    ``one_tube_source`` and ``one_tube_branch``.

    ``symmetric``: the free shape below the free pole distance, else the symmetric
    branch's state.  ``asymmetric``: above the branch point the state where the one-tube
    branch first crosses ℓ, the bulb at the bottom (else the seeded one-tube branch's,
    else the symmetric state).  A rod length no run reached gets status ``not_converged``
    and the reason; one the symmetric run passed without a stored state there is solved
    from its nearest stored state (:func:`solve_missing`)."""
    ells = [round(float(e), 10) for e in ells]
    for init in inits:
        check_choice("init", init, BRANCH_INITS)
    free_len = float(ds.attrs["free_pole_distance"])
    free = ds.isel(point=int(select(ds, "free")[0]))
    bp = _branch_point(ds)
    sym_end = float(ds.attrs.get("symmetric_end", math.nan))
    solved: dict[float, xr.Dataset | None] = {}

    def symmetric_state(ell: float):
        if ell <= free_len:
            return free, ""
        i = _first_at(ds, "symmetric", ell)
        if i is not None:
            return ds.isel(point=i), ""
        if ell <= sym_end:
            if ell not in solved:
                solved[ell] = solve_missing(ds, "symmetric", ell)
            if solved[ell] is not None:
                return solved[ell], ""
            return None, "no converged state: the target and a solve from the nearest state failed"
        reason = ds.attrs.get("symmetric_end_reason", "")
        return None, f"the symmetric branch ended at ell={sym_end:.10g} ({reason})"

    out = {}
    for init in inits:
        states, sources, messages = [], [], []
        for ell in ells:
            state, msg = symmetric_state(ell)
            source = 0
            if init == "asymmetric" and (bp is None or ell > bp):
                for code, branch in ((1, "one_tube"), (2, "one_tube_seeded")):
                    j = _first_at(ds, branch, ell)
                    if _held(ds, j) and ds["asymmetry"].values[j] > ASYMMETRY_THRESHOLD:
                        state, source, msg = ds.isel(point=j), code, ""
                        if float(state["centroid_offset"]) > 0.0:
                            state = _mirror(state)
                        break
            states.append(state)
            sources.append(source)
            messages.append(msg)
        out[init] = _grid_dataset(ds, ells, states, sources, messages, init)
    return out


def _branch_point(ds: xr.Dataset) -> float | None:
    return rod_points(ds)["ell_branch_point"]


def _system_for(ds: xr.Dataset, sector: str):
    """The rod system of a branch file (its v or pressure, N, tol, c0 and gauge)."""
    if ds.attrs.get("gauge") != POINT_LOAD.label():
        raise ParameterError(
            "gauge",
            ds.attrs.get("gauge"),
            "states can be solved again only on the POINT_LOAD gauge",
        )
    v = ds.attrs.get("v")
    pressure = ds.attrs.get("pressure")
    problem = rod_problem(
        None if v is None else float(v),
        None if pressure is None else float(pressure),
        c0=float(ds.attrs.get("c0", 0.0)),
        gauge=POINT_LOAD,
    )
    sysr = _RodSystem(problem, int(ds.attrs["N"]), float(ds.attrs["tol"]), POINT_LOAD, sector)
    sysr.stability_on = bool(int(ds.attrs.get("stability", 1)))
    return sysr


def solve_missing(ds: xr.Dataset, source: str, ell: float) -> xr.Dataset | None:
    """A state at ℓ on the branch ``source`` that ``ds`` does not store: one corrector
    solve at fixed ℓ from the nearest stored state of that branch, with its measures, as a
    one-point row of a branch file; None if it does not converge."""
    idx = select(ds, source, ("step", "target", "bound"))
    if idx.size == 0:
        return None
    near = int(idx[np.argmin(np.abs(ds["ell"].values[idx] - ell))])
    sysr = _system_for(ds, "symmetric" if source == "symmetric" else "full")
    rho, z, lam = state(ds, near)
    names = {"force": "rod_force", "centre": "pole_imbalance"}
    x0 = sysr.pack(rho, z, {names.get(k, k): val for k, val in lam.items()})
    try:
        b = continue_branch(sysr.system, x0, float(ell), sysr.settings(max_steps=0))
    except CALLBACK_ERRORS:
        return None
    p = b.last
    if p is None:
        return None
    row = _row(
        source, "target", sysr, p.x, float(ell), p.tangent, p.newton, {}, sysr.reduce(p.x, ell)
    )
    one = rows_to_dataset([row], "ell", int(ds.attrs["N"]), {})
    return one.isel(point=0)


def _grid_dataset(ds, ells, states, sources, messages, init) -> xr.Dataset:
    """The grid dataset of one init from the state at each rod length (None: not reached),
    the branch each was taken from (:data:`ONE_TUBE_SOURCES`) and the reason for each
    missing one: the variables of :data:`GRID_VARIABLES`, then the shapes."""
    n = ds.sizes["s"] - 1
    sources = np.asarray(sources)
    from_sources = {"one_tube_source": sources, "one_tube_branch": sources > 0}

    def column(name, fill, dtype):
        if name in from_sources:
            return from_sources[name].astype(dtype)
        return np.array(
            [fill if st is None or name not in st else st[name].values for st in states],
            dtype=dtype,
        )

    data = {
        name: xr.Variable("ell", column(name, fill, dtype), dict(attrs))
        for name, fill, dtype, attrs in GRID_VARIABLES
    }
    shapes, coords = grid_shapes(states, "ell", ells, n)
    data.update(shapes)
    out = xr.Dataset(data, coords=coords)
    keep = ("v", "pressure", "N", "tol", "c0", "mode", "gauge", "free_pole_distance", "free_energy")
    out.attrs.update(provenance(**{k: ds.attrs[k] for k in keep if k in ds.attrs}))
    out.attrs["init"] = init
    notes = {f"{e:.10g}": msg for e, msg in zip(ells, messages) if msg}
    if notes:
        out.attrs["point_messages"] = json.dumps(notes)
    return out


@limited
def on_grid(
    v: float | None,
    ells: Sequence[float],
    init: str = "symmetric",
    *,
    pressure: float | None = None,
    n: int = 120,
    tol: float = DEFAULT_TOL,
    gauge: Gauge = POINT_LOAD,
    max_wall: float = 1800.0,
) -> xr.Dataset:
    """The states of one init at the rod lengths ``ells``: the branch file of ``v`` (or
    ``pressure``) computed with those targets (:func:`compute`), read by :func:`grid`;
    its attributes those of the grid and ``ell_branch_point``."""
    check_choice("init", init, BRANCH_INITS)
    ells = [_check_ell(e) for e in np.atleast_1d(np.asarray(ells, dtype=object)).tolist()]
    if not ells:
        raise ParameterError("ells", ells, "must hold at least one rod length")
    ds = compute(
        v,
        pressure=pressure,
        n=n,
        tol=tol,
        gauge=gauge,
        targets=ells,
        one_tube=init == "asymmetric",
        seeded=init == "asymmetric",
        max_wall=max_wall,
    )
    out = grid(ds, ells, [init])[init]
    bp = _branch_point(ds)
    out.attrs["ell_branch_point"] = math.nan if bp is None else bp
    return out
