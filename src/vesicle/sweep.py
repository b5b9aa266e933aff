r"""Parameter sweeps: a branch solver mapped with Dask over (v, init) branches.

A *branch* is one call of a family's branch solver: one reduced volume :math:`v`, one
initial shape, and the whole grid of the control parameter (the rod length :math:`\ell` or
the ring radius :math:`r`), which the solver follows by continuation, point after point.
Branches are independent of each other, so they are the unit of parallel work; a *point*
is one (v, init, grid value) and carries its own status
(:data:`vesicle.io.STATUS_FLAGS`).

==========  =========================  ===========  =========================================
family      solver                     grid dim     inits
==========  =========================  ===========  =========================================
``rod``     :func:`vesicle.rod.rod_branch`    ``ell``  ``symmetric``, ``asymmetric``
``ring``    :func:`vesicle.ring.ring_branch`  ``r``    ``prolate``, ``oblate``
==========  =========================  ===========  =========================================

:func:`run_branches` maps :func:`solve_branch` over a list of :class:`Branch` with the local
Dask scheduler (threads, processes or synchronous; one worker by default, so that a
``snakemake -j N`` run does not nest parallelism) or, given a scheduler address, on a
``dask.distributed`` cluster, with a progress bar and one log line per finished branch.  An
exception inside a branch is caught: the branch is recorded with status ``failed`` at every
point and the sweep goes on.  :func:`assemble` joins the pieces with xarray into one Dataset
with dims ``(v, <grid>, init[, s])``; :func:`derive` adds the phase-diagram quantities
(boundaries, the lowest-energy state) and :func:`summarize` counts the points and gives the
median wall time per point.

Ring radii outside the geometric limits :math:`[r_{\min}(v), r_{\max}(v)]`
(:func:`vesicle.limits.ring_limits`) are not passed to the solver and are recorded as
``infeasible``.

Command line (for scripts; the Snakemake workflow calls the same functions)::

    python -m vesicle.sweep rod --v 0.7 0.8 --grid 2:6:0.25 --n 48 --out rod.nc
"""

from __future__ import annotations

import argparse
import importlib
import itertools
import json
import logging
import math
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from . import limits
from .io import STATUS_FLAGS, provenance, status_attrs, status_code

__all__ = [
    "FAMILIES",
    "Branch",
    "Family",
    "assemble",
    "branches_for",
    "derive",
    "grid_from_spec",
    "main",
    "run_branches",
    "solve_branch",
    "summarize",
    "sweep",
]

log = logging.getLogger("vesicle.sweep")

#: statuses counted as a usable equilibrium
_GOOD = status_code("converged")


@dataclass(frozen=True)
class Family:
    """A kind of sweep: its branch solver (``module:function``), grid dimension and inits."""

    name: str
    solver: str
    grid: str
    inits: tuple[str, ...]
    grid_attrs: Mapping[str, str] = field(default_factory=dict)


FAMILIES: dict[str, Family] = {
    "rod": Family(
        "rod",
        "vesicle.rod:rod_branch",
        "ell",
        ("symmetric", "asymmetric"),
        {"units": "R0", "long_name": "rod length (pole separation imposed by the rod)"},
    ),
    "ring": Family(
        "ring",
        "vesicle.ring:ring_branch",
        "r",
        ("prolate", "oblate"),
        {"units": "R0", "long_name": "ring radius (equator radius imposed by the ring)"},
    ),
}

#: units and long names of the variables the branch solvers return, used where a solver
#: leaves one out, so that every variable of a sweep file explains itself
DEFAULT_ATTRS: dict[str, tuple[str, str]] = {
    "energy": ("8 pi kappa", "bending energy (Eq. 1)"),
    "force": ("4 pi kappa/R0", "filament force f = F R0/(4 pi kappa)"),
    "force_eq15": ("4 pi kappa/R0", "rod force from the pole curvature, Eq. 15"),
    "force_ring2": ("4 pi kappa/R0", "ring force from the equator curvature, Eq. (ring2)"),
    "force_energy": ("4 pi kappa/R0", "force from the energy along the branch, 2 dE/dx"),
    "pole_distance": ("R0", "distance between the poles"),
    "asymmetry": ("R0", "up-down asymmetry of the shape"),
    "morphology": ("1", "morphology of the shape"),
    "branch": ("1", "shape branch (0 prolate, 1 oblate)"),
    "stable": ("1", "linear stability (1 stable, 0 unstable, -1 unknown)"),
    "residual": ("R0 kappa/(eta R0^4)", "final max |v_n|, the steady-state residual"),
    "steps": ("1", "steps (or Newton iterations) taken"),
    "wall_time": ("s", "wall-clock time of the point"),
    "sigma": ("kappa/R0^2", "surface tension sigma R0^2/kappa (Lagrange multiplier)"),
    "pressure": ("kappa/R0^3", "pressure p = P R0^3/kappa (Lagrange multiplier or imposed)"),
    "rho": ("R0", "distance from the symmetry axis"),
    "z": ("R0", "height along the symmetry axis"),
    "s": ("1", "position along the meridian"),
}

#: keyword of the grid argument of each family's branch solver
_GRID_KW = {"rod": "ells", "ring": "rs"}

#: fill values of integer variables at points that were not computed
_INT_FILL = {"morphology": -1, "branch": -1, "stable": -1, "steps": -1}

_V_ATTRS = {"units": "1", "long_name": "reduced volume v = V/(4 pi R0^3/3)"}
_INIT_ATTRS = {"units": "1", "long_name": "initial shape the branch was started from"}


@dataclass(frozen=True)
class Branch:
    """One branch: a family, a reduced volume, an initial shape and the grid to follow.

    ``options`` holds the solver's keyword arguments (``n``, ``tol``,
    ``max_wall_per_point``) as sorted ``(key, value)`` pairs; the volume is fixed at ``v``.
    """

    family: str
    v: float
    init: str
    grid: tuple[float, ...]
    options: tuple[tuple[str, object], ...] = ()

    @property
    def label(self) -> str:
        return f"{self.family} v={self.v:g} init={self.init}"


def grid_from_spec(spec: Sequence[float] | Mapping[str, float]) -> np.ndarray:
    """Grid values from a list or from ``{start, stop, step}`` (``stop`` included when it
    falls on the grid), rounded to 10 decimals so that paths and coordinates are clean."""
    if isinstance(spec, Mapping):
        start, stop, step = (float(spec[k]) for k in ("start", "stop", "step"))
        if step <= 0 or stop < start:
            raise ValueError(f"grid needs step > 0 and stop >= start, got {dict(spec)}")
        count = math.floor((stop - start) / step + 1e-9) + 1
        values = start + step * np.arange(count)
    else:
        values = np.asarray(list(spec), dtype=float)
    values = np.round(values, 10)
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise ValueError(f"grid must hold finite values, got {spec!r}")
    if np.any(np.diff(values) <= 0):
        raise ValueError(f"grid values must increase strictly, got {values.tolist()}")
    return values


def branches_for(
    family: str,
    vs: Iterable[float],
    grid: Sequence[float] | Mapping[str, float],
    inits: Iterable[str] | None = None,
    **options,
) -> list[Branch]:
    """The branches of a sweep: every ``v`` with every init, options passed to the solver
    (``None`` values are left out)."""
    fam = FAMILIES[family]
    values = tuple(float(x) for x in grid_from_spec(grid))
    inits = tuple(inits) if inits is not None else fam.inits
    for init in inits:
        if init not in fam.inits:
            raise ValueError(f"init {init!r} is not one of {fam.inits} for the {family} family")
    opts = tuple(sorted((k, v) for k, v in options.items() if v is not None))
    return [Branch(family, float(v), init, values, opts) for v in vs for init in inits]


# --------------------------------------------------------------------------- one branch


def _resolve(solver: str | Callable | None, family: str) -> Callable:
    if callable(solver):
        return solver
    target = solver or FAMILIES[family].solver
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


def _feasible(branch: Branch) -> np.ndarray:
    """Mask of the grid values the solver is asked for (ring: inside the geometric limits)."""
    grid = np.asarray(branch.grid)
    if branch.family != "ring":
        return np.ones(grid.shape, bool)
    r_min, r_max = limits.ring_limits(branch.v)
    return (grid >= r_min) & (grid <= r_max)


def _fill_value(da: xr.DataArray, name: str):
    if name == "status":
        return status_code("failed")
    if np.issubdtype(da.dtype, np.integer):
        return _INT_FILL.get(name, -1)
    if np.issubdtype(da.dtype, np.floating):
        return np.nan
    if np.issubdtype(da.dtype, np.bool_):
        return False
    return ""


def _point_frame(branch: Branch, status: int) -> xr.Dataset:
    """A piece without solver output: ``status`` at every point, nothing else computed."""
    fam = FAMILIES[branch.family]
    n = len(branch.grid)
    return xr.Dataset(
        {
            "status": ((fam.grid,), np.full(n, status, np.int8), status_attrs()),
            "energy": ((fam.grid,), np.full(n, np.nan), {}),
            "wall_time": ((fam.grid,), np.full(n, np.nan), {}),
        },
        coords={fam.grid: (fam.grid, np.asarray(branch.grid), dict(fam.grid_attrs))},
    )


def _conform(ds: xr.Dataset, branch: Branch, feasible: np.ndarray) -> xr.Dataset:
    """Put the solver's result on the requested grid; points it did not return (and ring
    radii outside the geometric limits) get status ``failed`` (``infeasible``)."""
    fam = FAMILIES[branch.family]
    grid = np.asarray(branch.grid)
    if fam.grid not in ds.dims:
        raise ValueError(f"the {branch.family} solver returned no {fam.grid!r} dimension")
    ds = ds.sortby(fam.grid)
    fills = {name: _fill_value(ds[name], name) for name in ds.data_vars}
    ds = ds.reindex({fam.grid: grid}, method="nearest", tolerance=1e-9, fill_value=fills)
    ds = ds.assign_coords({fam.grid: grid})
    if "status" not in ds:
        raise ValueError(f"the {branch.family} solver returned no 'status' variable")
    if not feasible.all():
        status = ds["status"].values.copy()
        status[~feasible] = status_code("infeasible")
        ds["status"] = (ds["status"].dims, status.astype(np.int8), ds["status"].attrs)
    return ds


def _finish(ds: xr.Dataset, branch: Branch, message: str, wall: float) -> xr.Dataset:
    """Add the ``v`` and ``init`` dims and the branch outcome to a branch's result; the
    solver's global attributes (method, criteria, the ends of the branch, ...) move to
    the variable ``branch_info`` (JSON), one per branch."""
    info = json.dumps(ds.attrs, default=_jsonable)
    ds.attrs = {}
    ds = ds.expand_dims(init=[branch.init], v=[branch.v])
    ds["branch_info"] = (
        ("v", "init"),
        np.array([[info]], dtype=object),
        {"units": "1", "long_name": "global attributes of the branch solver's result (JSON)"},
    )
    ds["branch_message"] = (
        ("v", "init"),
        np.array([[message]], dtype=object),
        {"units": "1", "long_name": "outcome of the branch solver ('ok' or the error)"},
    )
    ds["branch_wall_time"] = (
        ("v", "init"),
        np.array([[wall]]),
        {"units": "s", "long_name": "wall-clock time of the whole branch"},
    )
    return ds


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def failed_piece(branch: Branch, message: str, wall: float = math.nan) -> xr.Dataset:
    """The piece of a branch that produced nothing: status ``failed`` at every point."""
    return _finish(_point_frame(branch, status_code("failed")), branch, message, wall)


def solve_branch(branch: Branch, solver: str | Callable | None = None) -> xr.Dataset:
    """Run the family's branch solver on ``branch`` and return its piece of the sweep.

    The piece has dims ``(v, init, <grid>[, s])`` with ``v`` and ``init`` of length one, on
    exactly the requested grid.  Never raises for a failure of the solver: the exception is
    logged and the branch is returned with status ``failed`` at every point and the error
    in ``branch_message``.
    """
    t0 = time.perf_counter()
    try:
        feasible = _feasible(branch)
        if not feasible.any():
            ds = _point_frame(branch, status_code("infeasible"))
            return _finish(ds, branch, "no feasible grid value", time.perf_counter() - t0)
        fn = _resolve(solver, branch.family)
        kwargs = dict(branch.options)
        kwargs[_GRID_KW[branch.family]] = np.asarray(branch.grid)[feasible]
        ds = fn(branch.v, init=branch.init, **kwargs)
        ds = _conform(ds.load(), branch, feasible)
        return _finish(ds, branch, "ok", time.perf_counter() - t0)
    except Exception as exc:
        message = f"{type(exc).__name__}: {exc}"
        log.error("%s failed: %s\n%s", branch.label, message, traceback.format_exc())
        return failed_piece(branch, message, time.perf_counter() - t0)


def _describe(ds: xr.Dataset) -> str:
    codes = np.asarray(ds["status"].values).ravel()
    counts = ", ".join(
        f"{int((codes == i).sum())} {name}"
        for i, name in enumerate(STATUS_FLAGS)
        if (codes == i).any()
    )
    wall = float(np.asarray(ds["branch_wall_time"].values).ravel()[0])
    return f"{codes.size} points ({counts}) in {wall:.1f} s"


# --------------------------------------------------------------------------- many branches


def run_branches(
    branches: Sequence[Branch],
    *,
    solver: str | Callable | None = None,
    scheduler_address: str | None = None,
    scheduler: str = "threads",
    workers: int = 1,
    progress: bool | None = None,
) -> list[xr.Dataset]:
    """Map :func:`solve_branch` over ``branches`` with Dask; pieces in the input order.

    With ``scheduler_address`` (``"tcp://host:8786"``) the branches are submitted to that
    ``dask.distributed`` scheduler (its workers must be able to import :mod:`vesicle`);
    otherwise the local scheduler ``scheduler`` (``threads``, ``processes`` or
    ``synchronous``) runs them on ``workers`` workers.  One log line per finished branch
    (``[k/n] <branch>: <points by status> in <s>``), and with ``progress`` (default: when
    stderr is a terminal) a progress bar; a branch whose task itself is lost (a killed
    worker) is recorded as ``failed``.
    """
    n = len(branches)
    if n == 0:
        return []
    log.info(
        "sweep: %d branches on %s",
        n,
        scheduler_address or f"the local {scheduler} scheduler ({workers} worker(s))",
    )
    if progress is None:
        progress = sys.stderr.isatty()
    if scheduler_address:
        return _run_distributed(branches, solver, scheduler_address, progress)
    return _run_local(branches, solver, scheduler, workers, progress)


def _run_local(branches, solver, scheduler, workers, progress):
    import dask
    from dask.callbacks import Callback
    from dask.diagnostics import ProgressBar

    tasks = [
        dask.delayed(solve_branch, pure=False)(b, solver, dask_key_name=f"branch-{i}")
        for i, b in enumerate(branches)
    ]
    index = {t.key: i for i, t in enumerate(tasks)}
    done = [0]

    class _BranchLog(Callback):
        def _posttask(self, key, result, dsk, state, id):
            if key in index:
                done[0] += 1
                log.info(
                    "[%d/%d] %s: %s",
                    done[0],
                    len(tasks),
                    branches[index[key]].label,
                    _describe(result),
                )

    callbacks = [_BranchLog()]
    if progress:
        callbacks.append(ProgressBar(out=sys.stderr, dt=1.0))
    kwargs = {"scheduler": scheduler}
    if scheduler != "synchronous":
        kwargs["num_workers"] = max(int(workers), 1)
    for cb in callbacks:
        cb.register()
    try:
        return list(dask.compute(*tasks, **kwargs))
    finally:
        for cb in callbacks:
            cb.unregister()


def _run_distributed(branches, solver, address, progress):
    from distributed import Client, as_completed
    from distributed import progress as progress_bar

    with Client(address) as client:
        log.info("dask.distributed client: %s (dashboard %s)", address, client.dashboard_link)
        futures = client.map(solve_branch, branches, solver=solver, pure=False)
        if progress:
            progress_bar(futures, notebook=False)  # blocks until all are done
        position = {f.key: i for i, f in enumerate(futures)}
        pieces: list[xr.Dataset | None] = [None] * len(futures)
        for k, fut in enumerate(as_completed(futures), start=1):
            i = position[fut.key]
            try:
                piece = fut.result()
            except Exception as exc:
                message = f"{type(exc).__name__}: {exc}"
                log.error("%s lost: %s", branches[i].label, message)
                piece = failed_piece(branches[i], message)
            pieces[i] = piece
            log.info("[%d/%d] %s: %s", k, len(futures), branches[i].label, _describe(piece))
    return pieces


# --------------------------------------------------------------------------- assembly


def _harmonize(pieces: list[xr.Dataset]) -> list[xr.Dataset]:
    """Give every piece the same variables (missing ones filled, as in :func:`_fill_value`)
    and the same ``s`` coordinate, so that they concatenate."""
    templates: dict[str, xr.DataArray] = {}
    for p in pieces:
        for name, da in p.data_vars.items():
            templates.setdefault(name, da)
    s_values = [p["s"].values for p in pieces if "s" in p.coords]
    same_s = all(
        len(s) == len(s_values[0]) and np.allclose(s, s_values[0], equal_nan=True) for s in s_values
    )
    s_ref = next((p["s"] for p in pieces if "s" in p.coords), None)
    out = []
    for p in pieces:
        p = p.copy()
        for name, da in p.data_vars.items():
            if da.dtype.kind in "US":
                # fixed-width strings of different widths would be cut to the first's width
                # when the pieces are concatenated
                p[name] = da.astype(object)
        if "s" in p.coords and not same_s:
            p = p.drop_vars("s")
        for name, t in templates.items():
            if name in p:
                continue
            dims = t.dims
            shape = tuple(p.sizes[d] if d in p.sizes else t.sizes[d] for d in dims)
            fill = _fill_value(t, name)
            dtype = object if t.dtype == object else t.dtype
            p[name] = (dims, np.full(shape, fill, dtype=dtype), dict(t.attrs))
        if "s" in p.dims and s_ref is not None:
            if same_s:
                p = p.assign_coords(s=s_ref)
            else:
                p = p.assign_coords(
                    s=(
                        "s",
                        np.arange(p.sizes["s"]),
                        {"units": "1", "long_name": "node index along the meridian"},
                    )
                )
        out.append(p)
    return out


def _complete_attrs(ds: xr.Dataset, family: str) -> xr.Dataset:
    """Every variable and coordinate gets ``units`` and ``long_name``."""
    fam = FAMILIES[family]
    for name, attrs in (("v", _V_ATTRS), ("init", _INIT_ATTRS), (fam.grid, fam.grid_attrs)):
        if name in ds.coords:
            for k, val in attrs.items():
                ds[name].attrs.setdefault(k, val)
    for name in list(ds.variables):
        attrs = ds[name].attrs
        units, long_name = DEFAULT_ATTRS.get(str(name), ("1", str(name).replace("_", " ")))
        attrs.setdefault("units", units)
        attrs.setdefault("long_name", long_name)
    if "status" in ds:
        ds["status"].attrs.update(status_attrs())
    for name in ("morphology", "branch", "stable", "steps"):
        if name in ds and np.issubdtype(ds[name].dtype, np.integer):
            ds[name].attrs.setdefault("comment", "-1 where the point was not computed")
    return ds


def assemble(pieces: Sequence[xr.Dataset], family: str) -> xr.Dataset:
    """Join pieces (each any number of v and inits on the same grid) into one Dataset with
    dims ``(v, <grid>, init[, s])``, sorted in ``v``; inits keep their family's order."""
    fam = FAMILIES[family]
    pieces = _harmonize([p.load() for p in pieces])
    inits = [i for i in fam.inits if any(i in p["init"].values for p in pieces)]
    by_v: dict[float, list[xr.Dataset]] = {}
    for p in pieces:
        for v in p["v"].values:
            by_v.setdefault(float(v), []).append(p.sel(v=[v]))
    rows = []
    for v in sorted(by_v):
        parts = by_v[v]
        row = (
            xr.concat(parts, dim="init", combine_attrs="drop_conflicts")
            if len(parts) > 1
            else parts[0]
        )
        present = [i for i in inits if i in row["init"].values]
        rows.append(row.sel(init=present))
    ds = xr.concat(rows, dim="v", combine_attrs="drop_conflicts", join="outer")
    if len({tuple(r["init"].values) for r in rows}) > 1:
        ds = _harmonize_status(ds)
    ds = ds.sortby("v")
    order = ["v", fam.grid, "init"] + [d for d in ds.dims if d not in ("v", fam.grid, "init")]
    ds = ds.transpose(*[d for d in order if d in ds.dims])
    return _complete_attrs(ds, family)


def _harmonize_status(ds: xr.Dataset) -> xr.Dataset:
    """Points of (v, init) pairs that were never run: status ``failed``, ints -1."""
    for name in ds.data_vars:
        da = ds[name]
        if name == "status":
            ds[name] = da.fillna(status_code("failed")).astype(np.int8)
        elif name in _INT_FILL:
            ds[name] = da.fillna(_INT_FILL[name]).astype(np.int8 if name != "steps" else np.int64)
    return ds


# --------------------------------------------------------------------------- phase diagram


def _first_true(mask: np.ndarray, values: np.ndarray) -> float:
    idx = np.flatnonzero(mask)
    return float(values[idx[0]]) if idx.size else math.nan


def _lowest(ds: xr.Dataset) -> xr.DataArray:
    """Index along ``init`` of the lowest-energy converged state at each (v, grid), -1 if
    none converged or if a state there is ``unresolved`` (it converged on a grid too
    coarse for it: which state is lower is then not known)."""
    good = ds["status"] == _GOOD
    energy = ds["energy"].where(good & np.isfinite(ds["energy"]))
    has = good.any("init") & ~(ds["status"] == status_code("unresolved")).any("init")
    idx = energy.fillna(np.inf).argmin("init")
    return idx.where(has, -1).astype(np.int8)


def _pick(ds: xr.DataArray, idx: xr.DataArray, fill) -> xr.DataArray:
    picked = ds.isel(init=idx.clip(min=0))
    return picked.where(idx >= 0, fill)


def derive(ds: xr.Dataset, family: str, force_zero_tol: float = 1e-4) -> xr.Dataset:
    """Add the phase-diagram quantities of a sweep (:func:`_derive_rod`, :func:`_derive_ring`)."""
    if family == "rod":
        return _derive_rod(ds, force_zero_tol)
    if family == "ring":
        return _derive_ring(ds, force_zero_tol)
    raise ValueError(f"unknown family {family!r}")


def _derive_rod(ds: xr.Dataset, force_zero_tol: float) -> xr.Dataset:
    r"""Rod phase diagram (Fig. 2b).

    ``state_init`` / ``morphology_min``: the init and morphology of the lowest-energy
    converged state at each (v, ell) (−1 where none converged or one is unresolved);
    ``ell_free``: the first grid ell at which the force exceeds ``force_zero_tol`` (the
    f = 0 boundary, read from the sweep, on the symmetric
    branch when it is there); ``free_pole_distance``: the pole distance of the free shapes
    (force within the tolerance), the free prolate length; ``ell_protrusion``: the first
    ell with a protruded morphology on each branch; ``ell_capped_cylinder``:
    :math:`v = 3/\ell - 4/\ell^3` inverted; ``energy_difference``: asymmetric minus
    symmetric energy where both converged (Fig. 2a).
    """
    ell = ds["ell"].values
    idx = _lowest(ds)
    ds["state_init"] = idx.assign_attrs(
        units="1",
        long_name="index along init of the lowest-energy converged state (-1: none)",
    )
    if "morphology" in ds:
        m = _pick(ds["morphology"], idx, -1).astype(np.int8)
        m.attrs = {
            k: ds["morphology"].attrs[k]
            for k in ("flag_values", "flag_meanings")
            if k in ds["morphology"].attrs
        }
        m.attrs.update(
            units="1",
            long_name="morphology of the lowest-energy converged state (-1: none)",
        )
        ds["morphology_min"] = m
    inits = list(ds["init"].values)
    ref = ds.sel(init="symmetric") if "symmetric" in inits else ds.isel(init=0)
    ell_free, free_pd = [], []
    for v in ds["v"].values:
        row = ref.sel(v=v)
        good = (row["status"] == _GOOD).values
        f = row["force"].values if "force" in row else np.full(ell.shape, np.nan)
        pushed = good & np.isfinite(f) & (f > force_zero_tol)
        ell_free.append(_first_true(pushed, ell))
        free = good & np.isfinite(f) & (np.abs(f) <= force_zero_tol)
        if "pole_distance" in row and free.any():
            free_pd.append(float(np.nanmedian(row["pole_distance"].values[free])))
        else:
            free_pd.append(math.nan)
    ds["ell_free"] = (
        "v",
        np.array(ell_free),
        {
            "units": "R0",
            "long_name": "f = 0 boundary: first rod length of the sweep with force > tolerance",
            "force_zero_tol": force_zero_tol,
            "branch": str(ref["init"].values) if "init" in ref.coords else "",
        },
    )
    ds["free_pole_distance"] = (
        "v",
        np.array(free_pd),
        {"units": "R0", "long_name": "pole distance of the free (force-free) vesicle"},
    )
    ds["ell_capped_cylinder"] = (
        "v",
        np.array([limits.capped_cylinder_ell(v) for v in ds["v"].values]),
        {"units": "R0", "long_name": "length of the capped cylinder, v = 3/ell - 4/ell^3"},
    )
    if "morphology" in ds:
        meanings = str(ds["morphology"].attrs.get("flag_meanings", "")).split()
        codes = [i for i, m in enumerate(meanings) if "protrusion" in m]
        prot = ds["morphology"].isin(codes) & (ds["status"] == _GOOD)
        first = xr.apply_ufunc(
            lambda m: _first_true(m, ell),
            prot,
            input_core_dims=[["ell"]],
            vectorize=True,
        )
        ds["ell_protrusion"] = first.assign_attrs(
            units="R0", long_name="first rod length with a protruded shape on the branch"
        )
    if {"symmetric", "asymmetric"} <= set(inits):
        good = (ds["status"] == _GOOD).all("init")
        de = ds["energy"].sel(init="asymmetric") - ds["energy"].sel(init="symmetric")
        ds["energy_difference"] = de.where(good).assign_attrs(
            units="8 pi kappa",
            long_name="energy of the asymmetric minus the symmetric branch (Fig. 2a)",
        )
    return ds


def _crossing(x: np.ndarray, d: np.ndarray) -> float:
    """First x where d changes sign from negative to positive (linear interpolation)."""
    ok = np.isfinite(d)
    for i in range(len(x) - 1):
        if ok[i] and ok[i + 1] and d[i] < 0 <= d[i + 1]:
            return float(x[i] - d[i] * (x[i + 1] - x[i]) / (d[i + 1] - d[i]))
    return math.nan


def _derive_ring(ds: xr.Dataset, force_zero_tol: float) -> xr.Dataset:
    r"""Ring phase diagram (Fig. 3c).

    ``state_init`` / ``branch_min``: the init and the shape branch (prolate/oblate) of the
    lowest-energy converged state at each (v, r); ``energy_prolate`` and ``energy_oblate``:
    the lowest converged energy on each shape branch (by the ``branch`` variable, whatever
    the init); ``r_cross``: where they cross (prolate lower below); ``r_<shape>_start`` and
    ``r_<shape>_end``: the extent in r of the converged shapes of each kind (beyond it the
    branch is lost: the prolate end is the jump to the oblate), ``r_<shape>_stable_start``
    and ``r_<shape>_stable_end`` the same for the linearly stable ones (``stable == 1``);
    ``r_free_<shape>``: the force-free radius (f rising through 0, an energy minimum);
    ``r_min_geom``,
    ``r_max_geom``: the geometric limits (two spherical caps).
    """
    r = ds["r"].values
    idx = _lowest(ds)
    ds["state_init"] = idx.assign_attrs(
        units="1",
        long_name="index along init of the lowest-energy converged state (-1: none)",
    )
    good = ds["status"] == _GOOD
    if "branch" in ds:
        shape = ds["branch"]
    else:  # the init's own shape
        shape = (ds["init"] == "oblate").astype(np.int8).broadcast_like(ds["status"])
    ds["branch_min"] = (
        _pick(shape, idx, -1)
        .astype(np.int8)
        .assign_attrs(
            units="1",
            long_name="shape branch of the lowest-energy converged state",
            flag_values=np.array([-1, 0, 1], np.int8),
            flag_meanings="none prolate oblate",
        )
    )
    stable = (ds["stable"] == 1) if "stable" in ds else xr.zeros_like(good)
    energies = {}
    for code, name in ((0, "prolate"), (1, "oblate")):
        sel = good & (shape == code)
        energies[name] = ds["energy"].where(sel).min("init")
        ds[f"energy_{name}"] = energies[name].assign_attrs(
            units="8 pi kappa", long_name=f"lowest converged energy of the {name} shapes"
        )
        for suffix, mask, what in (
            ("", sel, "converged"),
            ("_stable", sel & stable, "converged and linearly stable"),
        ):
            exists = mask.any("init").transpose("v", "r").values
            lo = [float(r[row].min()) if row.any() else math.nan for row in exists]
            hi = [float(r[row].max()) if row.any() else math.nan for row in exists]
            ds[f"r_{name}{suffix}_start"] = (
                "v",
                np.array(lo),
                {"units": "R0", "long_name": f"smallest r of a {what} {name}"},
            )
            ds[f"r_{name}{suffix}_end"] = (
                "v",
                np.array(hi),
                {"units": "R0", "long_name": f"largest r of a {what} {name}"},
            )
        if "force" in ds:
            f = ds["force"].where(sel).mean("init").transpose("v", "r").values
            ds[f"r_free_{name}"] = (
                "v",
                np.array([_zero(r, row) for row in f]),
                {
                    "units": "R0",
                    "long_name": f"ring radius of the force-free {name} (f rises through 0)",
                },
            )
    diff = (energies["prolate"] - energies["oblate"]).transpose("v", "r").values
    ds["r_cross"] = (
        "v",
        np.array([_crossing(r, row) for row in diff]),
        {"units": "R0", "long_name": "ring radius where the prolate and oblate energies cross"},
    )
    lims = np.array([limits.ring_limits(v) for v in ds["v"].values])
    ds["r_min_geom"] = ("v", lims[:, 0], {"units": "R0", "long_name": "geometric lower limit of r"})
    ds["r_max_geom"] = ("v", lims[:, 1], {"units": "R0", "long_name": "geometric upper limit of r"})
    return ds


def _zero(x: np.ndarray, f: np.ndarray) -> float:
    """First zero of f(x) where f rises through 0 (an energy minimum, f = 2 dE/dx), by linear
    interpolation between consecutive finite values."""
    ok = np.flatnonzero(np.isfinite(f))
    for a, b in itertools.pairwise(ok):
        if f[a] < 0 <= f[b]:
            return float(x[a] - f[a] * (x[b] - x[a]) / (f[b] - f[a]))
    return math.nan


def sweep_attrs(
    family: str, n: int, tol: float, max_wall_per_point: float, solver=None, **extra
) -> dict:
    """Global attributes of a sweep file: :func:`vesicle.io.provenance` with the family, its
    solver (``FAMILIES[family].solver`` unless given), N and the tolerances, and ``extra``."""
    if solver is None:
        solver = FAMILIES[family].solver
    return provenance(
        family=family,
        solver=solver if isinstance(solver, str) else repr(solver),
        N=n,
        tol=tol,
        max_wall_per_point=max_wall_per_point,
        **extra,
    )


# --------------------------------------------------------------------------- summary


def summarize(ds: xr.Dataset) -> dict:
    """Point count, count per status and the median wall time per computed point."""
    codes = np.asarray(ds["status"].values).ravel()
    counts = {name: int((codes == i).sum()) for i, name in enumerate(STATUS_FLAGS)}
    wall = np.asarray(ds["wall_time"].values, dtype=float).ravel() if "wall_time" in ds else []
    wall = wall[np.isfinite(wall)] if len(wall) else np.array([])
    branches = int(ds.sizes.get("v", 1) * ds.sizes.get("init", 1))
    bw = (
        np.asarray(ds["branch_wall_time"].values, float).ravel() if "branch_wall_time" in ds else []
    )
    return {
        "branches": branches,
        "points": int(codes.size),
        "status": counts,
        "median_wall_per_point": float(np.median(wall)) if wall.size else math.nan,
        "total_branch_wall": float(np.nansum(bw)) if len(bw) else math.nan,
    }


def format_summary(summary: Mapping, label: str = "sweep") -> str:
    status = ", ".join(f"{n} {k}" for k, n in summary["status"].items() if n)
    return (
        f"{label}: {summary['branches']} branches, {summary['points']} points ({status}); "
        f"median wall time per point {summary['median_wall_per_point']:.3g} s; "
        f"branch wall time total {summary['total_branch_wall']:.1f} s"
    )


# --------------------------------------------------------------------------- convenience


def sweep(
    family: str,
    vs: Iterable[float],
    grid: Sequence[float] | Mapping[str, float],
    inits: Iterable[str] | None = None,
    *,
    n: int = 120,
    tol: float = 1e-8,
    max_wall_per_point: float = 60.0,
    solver: str | Callable | None = None,
    scheduler_address: str | None = None,
    scheduler: str = "threads",
    workers: int = 1,
    progress: bool | None = None,
    force_zero_tol: float | None = 1e-4,
) -> xr.Dataset:
    """Run a whole sweep and return the assembled (and, unless ``force_zero_tol`` is None,
    derived) Dataset; logs the point count and the median wall time per point."""
    options = {"n": n, "tol": tol, "max_wall_per_point": max_wall_per_point}
    branches = branches_for(family, vs, grid, inits, **options)
    pieces = run_branches(
        branches,
        solver=solver,
        scheduler_address=scheduler_address,
        scheduler=scheduler,
        workers=workers,
        progress=progress,
    )
    ds = assemble(pieces, family)
    if force_zero_tol is not None:
        ds = derive(ds, family, force_zero_tol)
    ds.attrs.update(
        sweep_attrs(family, n, tol, max_wall_per_point, solver if callable(solver) else None)
    )
    log.info(format_summary(summarize(ds), f"sweep {family}"))
    return ds


def _grid_arg(text: str):
    if ":" in text:
        start, stop, step = (float(x) for x in text.split(":"))
        return {"start": start, "stop": stop, "step": step}
    return [float(x) for x in text.split(",")]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m vesicle.sweep {rod,ring} --v ... --grid start:stop:step --out file.nc``."""
    from .io import write_netcdf

    p = argparse.ArgumentParser(prog="python -m vesicle.sweep", description=__doc__.split("\n")[0])
    p.add_argument("family", choices=sorted(FAMILIES))
    p.add_argument("--v", type=float, nargs="+", required=True, help="reduced volumes")
    p.add_argument(
        "--grid",
        type=_grid_arg,
        required=True,
        help="rod lengths / ring radii: start:stop:step or a comma-separated list",
    )
    p.add_argument("--inits", nargs="+", default=None, help="initial shapes (default: all)")
    p.add_argument("--n", type=int, default=120, help="grid intervals N")
    p.add_argument("--tol", type=float, default=1e-8)
    p.add_argument("--max-wall-per-point", type=float, default=60.0)
    p.add_argument("--scheduler-address", default=None, help="dask.distributed scheduler")
    p.add_argument(
        "--scheduler", default="threads", choices=("threads", "processes", "synchronous")
    )
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", required=True, help="netCDF file to write")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    ds = sweep(
        args.family,
        args.v,
        args.grid,
        args.inits,
        n=args.n,
        tol=args.tol,
        max_wall_per_point=args.max_wall_per_point,
        scheduler_address=args.scheduler_address,
        scheduler=args.scheduler,
        workers=args.workers,
    )
    ds.attrs["command"] = json.dumps(list(sys.argv))
    write_netcdf(ds, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
