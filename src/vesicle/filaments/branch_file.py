"""The branch file: every state a family's continuation computed at one v, as one Dataset.

A *branch file* holds, along one dimension ``point``, the states of the runs of the
continuation engine (:mod:`vesicle.numerics.continuation`) of one family at one reduced volume (or
pressure): the engine's own steps, the states it solved at requested parameter values
(targets: the grid of a phase diagram, the rod lengths of a figure) and the special
points it located (folds, zeros of test functions, branch points), plus the states a
family adds (the free shape, the located energy crossing).  Each state carries

``source``
    the branch it lies on (``symmetric``, ``one_tube``, ``prolate``, ...), ``kind``
    (:data:`KINDS`), ``name`` (the test function of a zero), ``locate_status``,
    ``segment`` (folds passed), ``arclength`` and ``tangent_lam`` (its place on the run),
    the parameter (``ell`` or ``r``), the shape ``rho(point, s)``, ``z(point, s)``, its
    multipliers, its energy, its forces, its growth rates and stability flags, the values
    of the test functions (``test_<name>``) and the family's measures, each variable named
    and united as in :mod:`vesicle.model.variables`.

Everything downstream (the grid datasets, the boundary datasets, the figures, the command
line) reads the states from here; a parameter value not stored is one corrector solve at
fixed parameter from the nearest stored state of its branch
(:meth:`vesicle.filaments.system.FilamentSystem.solve_at`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from vesicle.model.datasets import read_netcdf, status_attrs, status_code
from vesicle.model.variables import attrs as var_attrs
from vesicle.model.variables import var

__all__ = ["KINDS", "Row", "open_branch_file", "rows_to_dataset", "select", "state"]

#: what a stored state is
KINDS = ("free", "step", "target", "fold", "zero", "branch_point", "bound", "crossing")

#: per-state labels stored as strings
_STRINGS = ("source", "kind", "name", "locate_status", "message")


@dataclass
class Row:
    """One state of a branch file (module docstring): its labels, its place on its run,
    its float scalars (names of :mod:`vesicle.model.variables`), its integer labels and its
    shape."""

    source: str
    kind: str
    lam: float
    rho: np.ndarray
    z: np.ndarray
    name: str = ""
    locate_status: str = ""
    arclength: float = math.nan
    segment: int = 0
    tangent_lam: float = math.nan
    steps: int = 0
    status: str = "converged"
    message: str = ""
    scalars: dict[str, float] = field(default_factory=dict)
    ints: dict[str, int] = field(default_factory=dict)
    tests: dict[str, float] = field(default_factory=dict)


def open_branch_file(path) -> xr.Dataset:
    """The branch file at ``path``, loaded: the one place the workflow reads branch files
    (the grid and boundary datasets, the traced boundaries, the figures).  A truncated
    file, one that is not netCDF or one without the ``family`` attribute of a branch file
    raises :class:`vesicle.errors.DamagedFileError` naming the file and what is wrong
    (:func:`vesicle.model.datasets.read_netcdf`)."""
    return read_netcdf(path, "branch file", require=("family",))


def rows_to_dataset(rows: list[Row], parameter: str, n: int, attrs: dict) -> xr.Dataset:
    """The branch file of ``rows`` (dims ``point`` and ``s``; the parameter variable named
    ``parameter``), ``attrs`` its global attributes."""
    m = len(rows)
    data: dict[str, xr.Variable] = {}
    for key in _STRINGS:
        vals = np.array([str(getattr(r, key)) for r in rows], dtype=object)
        data[key] = xr.Variable("point", vals, var_attrs(key))
    data[parameter] = xr.Variable(
        "point", np.array([r.lam for r in rows], float), var_attrs(parameter)
    )
    for key in ("arclength", "tangent_lam"):
        data[key] = xr.Variable(
            "point", np.array([getattr(r, key) for r in rows], float), var_attrs(key)
        )
    data["segment"] = xr.Variable(
        "point", np.array([r.segment for r in rows], np.int32), var_attrs("segment")
    )
    data["steps"] = xr.Variable(
        "point", np.array([r.steps for r in rows], np.int32), var_attrs("steps")
    )
    data["status"] = xr.Variable(
        "point", np.array([status_code(r.status) for r in rows], np.int8), status_attrs()
    )
    floats = sorted({k for r in rows for k in r.scalars})
    for key in floats:
        vals = np.array([float(r.scalars.get(key, math.nan)) for r in rows])
        data[key] = xr.Variable("point", vals, var_attrs(key))
    ints = sorted({k for r in rows for k in r.ints})
    for key in ints:
        vals = np.array([int(r.ints.get(key, -1)) for r in rows], np.int8)
        data[key] = xr.Variable("point", vals, var_attrs(key))
    tests = sorted({k for r in rows for k in r.tests})
    for key in tests:
        vals = np.array([float(r.tests.get(key, math.nan)) for r in rows])
        data[f"test_{key}"] = xr.Variable(
            "point",
            vals,
            {
                "units": "1",
                "long_name": f"value of the test function {key} (its zeros are located)",
            },
        )
    rho = np.full((m, n + 1), np.nan)
    z = np.full((m, n + 1), np.nan)
    for i, r in enumerate(rows):
        rho[i], z[i] = r.rho, r.z
    data["rho"] = xr.Variable(("point", "s"), rho, var_attrs("rho"))
    data["z"] = xr.Variable(("point", "s"), z, var_attrs("z"))
    coords = {
        "point": xr.Variable("point", np.arange(m), var_attrs("point")),
        "s": xr.Variable("s", np.arange(n + 1), var_attrs("s")),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs)
    ds.attrs["parameter"] = parameter
    return ds


def select(ds: xr.Dataset, source: str | None = None, kind=None, name: str | None = None):
    """Indices of the stored states of ``source`` (a branch), of ``kind`` (one or several)
    and of the test ``name``, in the order of their arclength."""
    mask = np.ones(ds.sizes["point"], bool)
    if source is not None:
        mask &= ds["source"].values.astype(str) == source
    if kind is not None:
        kinds = (kind,) if isinstance(kind, str) else tuple(kind)
        mask &= np.isin(ds["kind"].values.astype(str), kinds)
    if name is not None:
        mask &= ds["name"].values.astype(str) == name
    idx = np.flatnonzero(mask)
    s = ds["arclength"].values[idx]
    return idx[np.argsort(np.where(np.isfinite(s), s, -np.inf), kind="stable")]


def state(ds: xr.Dataset, i: int) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """(ρ, z, multipliers in code units) of the stored state ``i``: the multipliers of
    :meth:`vesicle.model.dynamics.Problem.multipliers` that the file stores (σ, p, the
    filament's force, the centring multiplier)."""
    from vesicle.model.units import FORCE_UNIT

    row = ds.isel(point=int(i))
    lam = {}
    for key, name in (("sigma", "sigma"), ("pressure", "pressure")):
        if key in row:
            lam[name] = float(row[key])
    if "force_multiplier" in row:
        lam["force"] = FORCE_UNIT * float(row["force_multiplier"])
    if "centre_multiplier" in row:
        lam["centre"] = float(row["centre_multiplier"])
    return np.asarray(row["rho"].values, float), np.asarray(row["z"].values, float), lam


def grid_shapes(states, grid: str, grid_values, n: int) -> tuple[dict, dict]:
    """The contours of a grid read from a branch file: the variables ``rho`` and ``z``
    (dims ``(grid, s)``, NaN where a grid point has no state; ``states`` holds per grid
    point a dataset with ``rho`` and ``z`` or None) and the coordinates ``grid`` and
    ``s``."""
    m = len(states)
    rho = np.full((m, n + 1), np.nan)
    z = np.full((m, n + 1), np.nan)
    for k, st in enumerate(states):
        if st is not None:
            rho[k], z[k] = st["rho"].values, st["z"].values
    data = {"rho": var("rho", rho, (grid, "s")), "z": var("z", z, (grid, "s"))}
    coords = {
        grid: xr.Variable(grid, np.asarray(grid_values, float), var_attrs(grid)),
        "s": xr.Variable("s", np.arange(n + 1), var_attrs("s")),
    }
    return data, coords


def share_wall_times(steps: list[Row], specials: list[Row]) -> None:
    """The wall time of a state solved between two steps of a run (a target, a special
    point): its share of the wall time of the step it was solved in, the one that ends
    after it (steps ordered by |arclength|; NaN if the run has no step)."""
    s = np.array([abs(r.arclength) for r in steps])
    walls = np.array([r.scalars.get("wall_time", math.nan) for r in steps])
    where = [int(np.searchsorted(s, abs(r.arclength))) for r in specials]
    for r, k in zip(specials, where):
        k = min(k, len(steps) - 1)
        r.scalars["wall_time"] = float(walls[k]) / max(where.count(k), 1) if steps else math.nan
