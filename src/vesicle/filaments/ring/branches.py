r"""The ring's branch file of one v, and the grids read from it (Sec. 4).

:func:`compute` follows each of the ring's mirror-symmetric branches at a reduced volume
once, by the continuation engine: the ``prolate`` and the ``oblate`` branch, each from its
force-free shape in both directions of r through :data:`vesicle.filaments.ring.FULL_FOLDS` fold on
each side (past the first, the part that turns back, unstable to a mirror-symmetric mode)
to the next fold, the geometric limits of r or the end of the shape, with the growth
rates of both mirror sectors at every step, the folds and the zeros of the test functions
(:data:`vesicle.filaments.ring.TESTS`) located, and a state solved at every ring radius of
``targets`` (the grid of the phase diagram and of Figs. 3a-b) wherever the branch
crosses it; then the crossing of the two first passes, r_c
(:func:`vesicle.filaments.special_points.ring_energy_crossing`).  The states and their measures
are stored as a branch file (:mod:`vesicle.filaments.branch_file`).  With ``asymmetric=True``
it adds the mirror-asymmetric branches that leave each symmetric branch at its
antisymmetric branch points (:mod:`vesicle.filaments.ring.asymmetric`), as the source
``asymmetric``; :func:`asymmetric_branches` gives those of one symmetric branch as a branch
file of their own.

:func:`grid` reads the ring's grid datasets (the pieces of ``results/ring_phase.nc`` and
the grid of Figs. 3a-b) from a branch file: at each radius the state of each branch's
first pass (segment 0) there; a radius the first pass does not reach is ``branch_lost``.
Its third init, ``asymmetric``, is at each radius the lowest-energy state of the
mirror-asymmetric branches (the source ``asymmetric`` of a file computed with
``asymmetric=True``) solved there; a radius no asymmetric branch crosses is
``branch_lost``.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence

import numpy as np
import xarray as xr

from vesicle.errors import ParameterError, check_choice, check_range
from vesicle.filaments.branch_file import (
    Row,
    grid_shapes,
    rows_to_dataset,
    select,
    share_wall_times,
)
from vesicle.filaments.ring.asymmetric import asymmetric_rows, branch_attrs
from vesicle.filaments.ring.branch_runs import _CONTINUATION_NOTE, FULL_FOLDS, R_SMALLEST, _follow
from vesicle.filaments.ring.relaxation import free_shape
from vesicle.filaments.ring.state_measures import (
    BRANCHES,
    analyse,
    branch_code,
    pole_curvature,
    shape_class,
)
from vesicle.filaments.ring.system import LOCATE_TOL, _RingSystem
from vesicle.filaments.special_points import ring_energy_crossing
from vesicle.model import ring_models
from vesicle.model.datasets import provenance, status_attrs, status_code
from vesicle.model.gauge import RING as RING_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Geometry
from vesicle.model.limits import ring_limits
from vesicle.model.shapes import check_n
from vesicle.model.units import FORCE_UNIT
from vesicle.model.variables import var
from vesicle.numerics.threads import limited
from vesicle.solvers.integrators import DEFAULT_TOL

__all__ = ["FLAGS", "GRID_INITS", "SCALARS", "asymmetric_branches", "compute", "grid", "on_grid"]


#: the inits of the ring's grid datasets: the two symmetric branches and the lowest of the
#: asymmetric branches (:mod:`vesicle.filaments.ring.asymmetric`)
GRID_INITS = (*BRANCHES, "asymmetric")

#: the float measures stored for every state (names of :mod:`vesicle.model.variables`)
SCALARS = (
    "energy",
    "force",
    "force_energy",
    "force_ring2",
    "force_kink",
    "z1",
    "pole_distance",
    "equator_radius",
    "pole_curvature",
    "c2_equator",
    "sigma",
    "pressure",
    "centre_multiplier",
    "residual",
    "wall_time",
    "growth_rate",
    "growth_rate_symmetric",
    "growth_rate_antisymmetric",
)

#: the comments a grid dataset gives those measures that a family computes its own way
COMMENTS = {
    "force": "the ring's Lagrange multiplier (f = 2 dE/dr exactly)",
    "force_energy": "2 dE/dr along the branch, from its tangent",
}

#: the integer flags stored for every state (-1 unknown) and the meanings of -1, 0, 1
FLAGS = {
    "branch": "unknown prolate oblate",
    "stable": "unknown unstable stable",
    "stable_symmetric": "unknown unstable stable",
}

#: the arclength half-width of the difference of E along the tangent for 2 dE/dr
TANGENT_DELTA = 1e-4
#: |dr/dσ| below which 2 dE/dr is not taken from the tangent (at a fold)
TANGENT_MIN = 1e-3

_SAME = 1e-9

#: two located special points of one kind (and test) closer than this in r are one
_SAME_R = 1e-6


def tangent_force_energy(sysr, x: np.ndarray, tangent: np.ndarray) -> float:
    """f = 2 dE/dr at the state x of a run from its unit tangent (E in 8πκ): the central
    difference of E along the tangent, [E(x + δ t_x) − E(x − δ t_x)]/(δ t_r); NaN at a
    fold (|t_r| < :data:`TANGENT_MIN`)."""
    t_r = float(tangent[-1])
    if not abs(t_r) >= TANGENT_MIN:
        return math.nan
    dx = TANGENT_DELTA * np.asarray(tangent[:-1])
    c0 = sysr.problem.c0
    e = [Geometry(*sysr.unpack(x + sgn * dx)[:2]).energy(c0) for sgn in (1.0, -1.0)]
    return (e[0] - e[1]) / (TANGENT_DELTA * t_r)


def _row(source, kind, sysr, x, r, tangent, newton, reduced, **extra) -> Row:
    res = sysr.result(x, r, steps=newton)
    geo = res.geometry
    a = analyse(res, stability=False)
    lam = res.multipliers
    scalars = {k: float(a[k]) for k in ("force_ring2", "force_kink", "z1", "c2_equator")}
    scalars.update(
        energy=geo.energy(sysr.problem.c0),
        force=lam.get("ring_force", 0.0) / FORCE_UNIT,
        force_energy=(tangent_force_energy(sysr, x, tangent) if tangent is not None else math.nan),
        pole_distance=geo.pole_distance,
        equator_radius=geo.equator_radius,
        pole_curvature=pole_curvature(geo),
        sigma=res.sigma,
        pressure=res.pressure,
        centre_multiplier=lam.get("drift", math.nan),
        residual=res.residual,
    )
    for k in ("growth_rate", "growth_rate_symmetric", "growth_rate_antisymmetric"):
        scalars[k] = float(reduced.get(k, math.nan))
    ints = {
        "branch": branch_code(a["branch"]),
        "stable": _flag(reduced.get("stable")),
        "stable_symmetric": _flag(reduced.get("stable_symmetric")),
    }
    return Row(
        source=source,
        kind=kind,
        lam=float(r),
        rho=geo.rho.copy(),
        z=geo.z.copy(),
        steps=int(newton),
        scalars=scalars,
        ints=ints,
        **extra,
    )


def _flag(value) -> int:
    if value is None or not math.isfinite(float(value)):
        return -1
    return int(value)


def _side_rows(source: str, sysr, side, t0: float) -> list[Row]:
    """The rows of one side of a branch (:func:`vesicle.filaments.ring.branch_runs._follow`):
    its steps but the first (the force-free shape, stored once), its targets and special
    points."""
    lower = side.direction < 0
    sign = -1.0 if lower else 1.0
    rows = []
    times = side.reduced.get("time", np.full(side.r.size, math.nan))
    last = t0
    for i in range(side.r.size):
        reduced = {k: v[i] for k, v in side.reduced.items()}
        tests = {k: float(v[i]) for k, v in (side.tests or {}).items()}
        wall = float(times[i]) - last if math.isfinite(times[i]) else math.nan
        last = float(times[i]) if math.isfinite(times[i]) else last
        if i == 0:
            continue
        row = _row(
            source,
            "step",
            sysr,
            side.x[i],
            float(side.r[i]),
            side.tangent[i],
            int(side.newton[i]),
            reduced,
            arclength=sign * float(side.s[i]),
            segment=int(-side.folds[i] if lower else side.folds[i]),
            tangent_lam=sign * float(side.tangent_r[i]),
            tests=tests,
        )
        row.scalars["wall_time"] = wall
        rows.append(row)
    seen: list[tuple[str, str, float]] = []
    first_special = len(rows)
    for (q, _index, passed), s_q in zip(side.special, side.special_s):
        if q.kind == "zero" and q.name == "force" and _index == 0 and abs(q.lam - side.r[0]) < 1e-6:
            continue  # the force-free start itself
        if q.kind == "bound":
            continue  # the run's last step
        if q.kind != "target" and any(
            (k, n) == (q.kind, q.name or "") and abs(r - q.lam) < _SAME_R for k, n, r in seen
        ):
            continue  # found again at a restart from a fold
        seen.append((q.kind, q.name or "", float(q.lam)))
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
                sysr.reduce(p.x, p.lam),
                name=q.name or "",
                locate_status=q.status,
                arclength=sign * s_q,
                segment=int(-passed if lower else passed),
                tangent_lam=sign * float(p.tangent_lam),
                tests={k: float(v) for k, v in dict(p.tests).items()},
            )
        )
    share_wall_times(rows[:first_special], rows[first_special:])
    return rows


@limited
def compute(
    v: float,
    *,
    n: int = 120,
    tol: float = DEFAULT_TOL,
    gauge: Gauge = RING_GAUGE,
    c0: float = 0.0,
    targets: Sequence[float] = (),
    folds: int = FULL_FOLDS,
    inits: Sequence[str] = BRANCHES,
    max_wall: float = 1800.0,
    model: str = ring_models.DEFAULT,
    asymmetric: bool = False,
) -> xr.Dataset:
    """The ring's branch file at reduced volume ``v`` (module docstring).

    Parameters
    ----------
    v : reduced volume (area and volume fixed).
    n, tol, gauge, c0 : grid intervals, steady-state tolerance, node placement and
        spontaneous curvature.
    targets : ring radii at which states are solved wherever a branch crosses them
        (those outside the geometric limits are left out).
    folds : folds passed on each side before a side stops at the next one.
    inits : the branches followed.
    max_wall : wall-time budget of each branch, seconds.
    model : the ring's model (:mod:`vesicle.model.ring_models`: pinned, area, sliding), stored
        as the attribute ``ring_model``: the symmetric states are every model's, the
        antisymmetric growth rates and their zeros the model's.
    asymmetric : also the mirror-asymmetric branches that leave each symmetric branch at
        its located antisymmetric branch points, as the source ``asymmetric``
        (:func:`vesicle.filaments.ring.asymmetric.asymmetric_rows`: per state ``parent_branch``,
        ``asymmetric_branch``, ``branch_point_r`` and the measures of where the ring
        sits; the attribute ``asymmetric_branches`` describes each branch).
    """
    t0 = time.perf_counter()
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    n = check_n(n)
    ring_model = ring_models.check_model(model, "model")
    for init in inits:
        check_choice("init", init, BRANCHES)
    r_min, r_max = ring_limits(v)
    lo, hi = max(r_min, R_SMALLEST), r_max
    wanted = sorted({round(float(t), 10) for t in targets if lo <= t <= hi})
    rows: list[Row] = []
    info: dict[str, object] = {}
    systems, runs = {}, {}
    case = {"v": v, "n": n, "tol": tol, "gauge": gauge, "c0": c0, "ring_model": ring_model}
    for init in inits:
        run = _followed(init, case, folds, wanted, (lo, hi), (r_min, r_max), max_wall, rows, info)
        if run is not None:
            systems[init], runs[init] = run
    if {"prolate", "oblate"} <= set(runs):
        rows += _crossing_rows(systems, runs, info)
    attrs = provenance(
        family="ring",
        v=v,
        N=n,
        tol=tol,
        c0=float(c0),
        ring_model=ring_model,
        mode="area_volume",
        gauge=gauge.label(),
        folds=folds,
        targets=wanted,
        r_lo=lo,
        r_hi=hi,
        r_min_geom=r_min,
        r_max_geom=r_max,
        locate_tol=LOCATE_TOL,
        branch_criterion="prolate if (H_0 + H_N)/4 > 1 (poles sharper than the unit sphere)",
        continuation=_CONTINUATION_NOTE,
        **info,
    )
    if asymmetric:
        symmetric = rows_to_dataset(rows, "r", n, attrs)
        described: list[dict] = []
        for init in runs:
            left = max(max_wall - (time.perf_counter() - t0), 1.0)
            more, desc = asymmetric_rows(
                symmetric, init, first=len(described), max_wall=left, gauge=gauge
            )
            rows += more
            described += desc
        attrs.update(branch_attrs(described))
    attrs["wall_time_total"] = time.perf_counter() - t0
    return rows_to_dataset(rows, "r", n, attrs)


def _followed(init, case, folds, wanted, bounds, geometric, max_wall, rows, info):
    """Follow the branch ``init`` of :func:`compute` (``case``: its v, n, tol, gauge, c0
    and ring model) from its force-free shape both ways in r (within ``bounds``) into
    ``rows``, with where and why each side ended (``geometric``: the geometric limits of
    r) in ``info``; its continuation system and two sides, or None (the reason in
    ``info``) if there is no force-free shape of ``init``."""
    t1 = time.perf_counter()
    v, n, tol, gauge, c0 = (case[key] for key in ("v", "n", "tol", "gauge", "c0"))
    free = free_shape(v, init, n, tol=tol, max_wall=max_wall, gauge=gauge, c0=c0)
    if free.status != "converged" or shape_class(free.geometry) != init:
        info[f"{init}_message"] = (
            f"no force-free {init} at v={v:g} (the start relaxed to a "
            f"{shape_class(free.geometry)}, status {free.status})"
        )
        return None
    r0 = free.geometry.equator_radius
    sysr = _RingSystem(v, n, tol, gauge, c0, ring_model=case["ring_model"])
    sysr.stability_on = True
    sysr.deadline = t1 + max_wall
    x0 = sysr.x_of(free)
    lo, hi = bounds
    sides = [
        _follow(
            sysr,
            x0,
            r0,
            direction,
            folds=folds,
            targets=wanted,
            lam_min=lo,
            lam_max=hi,
            tests=sysr.tests(),
        )
        for direction in (-1, 1)
    ]
    start = _row(init, "free", sysr, x0, r0, None, 0, sysr.reduce(x0, r0), arclength=0.0)
    start.scalars["wall_time"] = free.wall_time
    rows.append(start)
    for side in sides:
        if side.r.size:
            rows += _side_rows(init, sysr, side, t1)
    for side, name, bound, geom in zip(sides, ("lower", "upper"), bounds, geometric):
        end_reason = side.end_reason
        if side.status == "bound":
            end_reason = (
                f"geometric limit r={geom:.10g} reached (two spherical caps)"
                if bound == geom
                else f"bound of the run r={bound:.10g} reached"
            )
        info[f"{init}_{name}_end_r"] = side.end_r
        info[f"{init}_{name}_end_reason"] = end_reason
        info[f"{init}_{name}_status"] = side.status
    info[f"{init}_free_energy"] = free.energy
    info[f"{init}_free_equator_radius"] = r0
    info[f"{init}_free_pole_distance"] = free.geometry.pole_distance
    info[f"{init}_wall_time"] = time.perf_counter() - t1
    return sysr, sides


def _crossing_rows(systems: dict, runs: dict, info: dict) -> list[Row]:
    """The states at r_c, where the energies of the first passes of the prolate and the
    oblate cross (:func:`vesicle.filaments.special_points.ring_energy_crossing`), one per
    branch, with how it was located in ``info``."""
    cross = ring_energy_crossing(
        systems["prolate"], runs["prolate"], systems["oblate"], runs["oblate"]
    )
    info["r_c_note"] = cross.get("note", "")
    info["r_c_evaluations"] = cross["evaluations"]
    if cross["r_c"] is None:
        return []
    rows = []
    for init in ("prolate", "oblate"):
        sysr, x = systems[init], cross[f"x_{init}"]
        rows.append(
            _row(
                init,
                "crossing",
                sysr,
                x,
                cross["r_c"],
                None,
                0,
                sysr.reduce(x, cross["r_c"]),
                locate_status="located",
            )
        )
    return rows


def asymmetric_branches(
    v: float,
    init: str = "prolate",
    n: int = 120,
    *,
    ring_model: str = ring_models.DEFAULT,
    c0: float = 0.0,
    branches: xr.Dataset | None = None,
    tol: float = 1e-8,
    max_points: int | None = None,
    max_wall: float = 1800.0,
    gauge: Gauge = RING_GAUGE,
) -> xr.Dataset:
    """The mirror-asymmetric branches that bifurcate from the symmetric branch of
    ``init`` at reduced volume ``v`` (:mod:`vesicle.filaments.ring.asymmetric`), one per
    located antisymmetric branch point, each followed in r (between max(r_min, 0.02) and
    r_max) through its folds with its stability, as a ring branch file
    (:mod:`vesicle.filaments.branch_file`) of the source ``asymmetric`` alone
    (:func:`vesicle.filaments.ring.asymmetric.asymmetric_rows`).

    Parameters
    ----------
    branches : the ring's branch file (:func:`vesicle.filaments.ring.branches.compute` with the same
        v, N, c0, model and gauge), computed (for ``init`` only) if not given.

    Returns
    -------
    xarray.Dataset
        dims ``point`` and ``s``: per state ``source`` (asymmetric), ``kind``
        (``branch_point``: the symmetric state it leaves; ``step``; ``fold``; ``zero`` of
        the test ``growth``, the largest growth rate, or ``force``), ``r``,
        ``arclength`` from the branch point, ``segment`` (folds passed), the scalars of
        :data:`SCALARS`, ``stable``, ``parent_branch`` (the branch code of ``init``),
        ``asymmetric_branch`` (its index) and the shape; attrs: provenance,
        ``ring_model``, ``v``, ``N``, ``c0``, ``r_lo``, ``r_hi`` and
        ``asymmetric_branches`` (JSON: per branch its index, the symmetric branch and the
        branch point it leaves from, and why it ended).
    """
    t_start = time.perf_counter()
    ring_model = ring_models.check_model(ring_model)
    init = check_choice("init", init, BRANCHES)
    if branches is None:
        branches = compute(
            v,
            n=n,
            tol=tol,
            gauge=gauge,
            c0=c0,
            inits=(init,),
            max_wall=max_wall,
            model=ring_model,
        )
    if str(branches.attrs.get("ring_model", ring_models.DEFAULT)) != ring_model:
        raise ParameterError(
            "branches", branches.attrs.get("ring_model"), f"must be a {ring_model} branch file"
        )
    rows, info = asymmetric_rows(
        branches, init, max_points=max_points, max_wall=max_wall, gauge=gauge
    )
    keep = ("v", "N", "tol", "c0", "gauge", "r_lo", "r_hi", "r_min_geom", "r_max_geom")
    attrs = provenance(
        family="ring",
        ring_model=ring_model,
        **{key: branches.attrs[key] for key in keep if key in branches.attrs},
        **branch_attrs(info),
        wall_time_total=time.perf_counter() - t_start,
    )
    return rows_to_dataset(rows, "r", int(branches.attrs["N"]), attrs)


# --------------------------------------------------------------------------- grids


def _first_pass_at(ds: xr.Dataset, source: str, r: float) -> int | None:
    """The stored state of ``source`` at radius r on its first pass (segment 0): a target,
    or the force-free shape itself."""
    idx = select(ds, source, ("target", "free", "crossing"))
    seg0 = ds["segment"].values[idx] == 0
    hits = [i for i in idx[seg0] if abs(float(ds["r"].values[i]) - r) <= _SAME * max(1.0, r)]
    return hits[0] if hits else None


def _asymmetric_at(ds: xr.Dataset, r: float) -> int | None:
    """The lowest-energy state of the asymmetric branches solved at radius r (a target),
    or None."""
    if "source" not in ds or ds.sizes.get("point", 0) == 0:
        return None
    idx = select(ds, "asymmetric", "target")
    hits = [i for i in idx if abs(float(ds["r"].values[i]) - r) <= _SAME * max(1.0, r)]
    hits = [i for i in hits if math.isfinite(float(ds["energy"].values[i]))]
    if not hits:
        return None
    return int(min(hits, key=lambda i: float(ds["energy"].values[i])))


def _asymmetric_lost(ds: xr.Dataset) -> str:
    if "asymmetric_branches" not in ds.attrs:
        return "the branch file holds no asymmetric branches (computed without asymmetric)"
    return "no asymmetric branch crosses r"


def grid(
    ds: xr.Dataset, rs: Sequence[float], inits: Sequence[str] = BRANCHES
) -> dict[str, xr.Dataset]:
    """The grid datasets of a ring branch file: for each init (branch), dims ``r`` and
    ``s``, its first pass's state at each radius of ``rs`` (status ``converged``), or
    status ``infeasible`` outside the geometric limits, or ``branch_lost`` where the first
    pass does not reach r (the reason in ``point_messages``); for the init
    ``asymmetric`` the lowest-energy state of the asymmetric branches solved at r
    (``branch_lost`` where none crosses r), its ``branch`` −1 (no mirror-symmetric
    shape) and ``stable`` from the second variation of the whole space."""
    rs = [round(float(r), 10) for r in rs]
    r_min, r_max = float(ds.attrs["r_min_geom"]), float(ds.attrs["r_max_geom"])
    out = {}
    for init in inits:
        check_choice("init", init, GRID_INITS)
        states, status, messages = [], [], {}
        for r in rs:
            if not (r > 0.0 and r_min <= r <= r_max):
                states.append(None)
                status.append("infeasible")
                continue
            if init == "asymmetric":
                i = _asymmetric_at(ds, r)
                lost = _asymmetric_lost(ds) if i is None else ""
            else:
                i = _first_pass_at(ds, init, r)
                lost = _lost_reason(ds, init, r) if i is None else ""
            if i is None:
                states.append(None)
                status.append("branch_lost")
                messages[f"{r:.10g}"] = lost
                continue
            states.append(ds.isel(point=i))
            status.append("converged")
        out[init] = _grid_dataset(ds, rs, states, status, messages, init)
    return out


def _lost_reason(ds: xr.Dataset, init: str, r: float) -> str:
    if f"{init}_message" in ds.attrs:
        return str(ds.attrs[f"{init}_message"])
    if f"{init}_free_equator_radius" not in ds.attrs:
        return f"the branch file does not follow the {init}"
    r0 = float(ds.attrs[f"{init}_free_equator_radius"])
    side = "upper" if r > r0 else "lower"
    fold = [
        float(ds["r"].values[i])
        for i in select(ds, init, "fold")
        if ds["segment"].values[i] == 0 and (ds["r"].values[i] > r0) == (side == "upper")
    ]
    if fold:
        return f"the first pass ends at its fold r={fold[0]:.10g} (the branch turns back)"
    end = float(ds.attrs.get(f"{init}_{side}_end_r", math.nan))
    return f"the branch ends near r={end:.10g} ({ds.attrs.get(f'{init}_{side}_end_reason', '')})"


def _grid_dataset(ds, rs, states, status, messages, init) -> xr.Dataset:
    n = ds.sizes["s"] - 1

    def column(name, fill, dtype=float):
        return np.array(
            [fill if st is None or name not in st else st[name].values for st in states],
            dtype=dtype,
        )

    data = {name: var(name, column(name, np.nan), "r") for name in SCALARS}
    for name, comment in COMMENTS.items():
        data[name].attrs["comment"] = comment
    for name, meanings in FLAGS.items():
        data[name] = var(
            name,
            column(name, -1, np.int8),
            "r",
            flag_values=np.array([-1, 0, 1], np.int8),
            flag_meanings=meanings,
        )
    codes = np.array([status_code(s) for s in status], np.int8)
    data["status"] = xr.Variable("r", codes, status_attrs())
    data["steps"] = var("steps", column("steps", -1, np.int32), "r")
    shapes, coords = grid_shapes(states, "r", rs, n)
    data.update(shapes)
    out = xr.Dataset(data, coords=coords)
    keep = ("v", "N", "tol", "c0", "ring_model", "gauge", "r_min_geom", "r_max_geom")
    out.attrs.update(provenance(**{k: ds.attrs[k] for k in keep if k in ds.attrs}))
    for key in ("free_energy", "free_equator_radius", "free_pole_distance", "message"):
        if f"{init}_{key}" in ds.attrs:
            out.attrs[key] = ds.attrs[f"{init}_{key}"]
    for side in ("lower", "upper"):
        for key in ("end_r", "end_reason"):
            if f"{init}_{side}_{key}" in ds.attrs:
                out.attrs[f"{side}_{key}"] = ds.attrs[f"{init}_{side}_{key}"]
    if init == "asymmetric" and "asymmetric_branches" in ds.attrs:
        out.attrs["asymmetric_branches"] = ds.attrs["asymmetric_branches"]
    out.attrs["init"] = init
    if messages:
        out.attrs["point_messages"] = json.dumps(messages)
    return out


@limited
def on_grid(
    v: float,
    rs: Sequence[float],
    init: str = "prolate",
    *,
    n: int = 120,
    tol: float = DEFAULT_TOL,
    gauge: Gauge = RING_GAUGE,
    c0: float = 0.0,
    max_wall: float = 1800.0,
    model: str = ring_models.DEFAULT,
) -> xr.Dataset:
    """The states of one branch at the ring radii ``rs``: the branch file of ``v`` with
    those targets and that branch only (:func:`compute`, the ring's ``model``), read by
    :func:`grid`."""
    check_choice("init", init, BRANCHES)
    ds = compute(
        v,
        n=n,
        tol=tol,
        gauge=gauge,
        c0=c0,
        targets=rs,
        inits=(init,),
        max_wall=max_wall,
        model=model,
    )
    return grid(ds, rs, [init])[init]
