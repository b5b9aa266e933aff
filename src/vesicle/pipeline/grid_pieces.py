r"""The grid datasets read from branch files: one v's piece per branch file, joined over v.

:func:`grid_piece` reads one v's piece of the grid dataset from its branch file (the
family's ``grid``, :mod:`vesicle.pipeline.families`: at each rod length ℓ or ring radius r
the state each init follows, as the continuation engine solved it there, with its energy
of Eq. 1; statuses :data:`vesicle.model.datasets.STATUS_FLAGS`); :func:`assemble` joins the
pieces with xarray into one Dataset with dims ``(v, <grid>, init[, s])``, every variable
with the units and long name of :mod:`vesicle.model.variables`.  A failed branch file gives
status ``failed`` at each of its points; ring radii outside the geometric limits
:math:`[r_{\min}(v), r_{\max}(v)]` (:func:`vesicle.model.limits.ring_limits`) are not
computed and are recorded as ``infeasible``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence

import numpy as np
import xarray as xr

from vesicle.model import limits
from vesicle.model.datasets import jsonable, status_attrs, status_code
from vesicle.model.variables import VARIABLES
from vesicle.model.variables import attrs as var_attrs
from vesicle.pipeline.branch_jobs import _family_module, is_failed
from vesicle.pipeline.families import FAMILIES

__all__ = ["assemble", "grid_piece"]

#: fill values of integer variables at points that were not computed
_INT_FILL = {"morphology": -1, "branch": -1, "stable": -1, "steps": -1}


def grid_piece(
    family: str,
    branches: xr.Dataset,
    grid: Sequence[float],
    inits: Sequence[str] | None = None,
) -> xr.Dataset:
    """One v's piece of the family's grid dataset, dims ``(v, init, <grid>[, s])`` with
    ``v`` of length one, read from its branch file (module docstring); a failed branch
    file gives status ``failed`` at every point (``branch_message`` says why).  ``inits``
    default: the family's :attr:`~vesicle.pipeline.families.Family.default_inits`."""
    fam = FAMILIES[family]
    inits = tuple(inits) if inits is not None else fam.default_inits
    grid = [float(x) for x in grid]
    v = float(branches.attrs["v"])
    if is_failed(branches):
        status = np.full(len(grid), status_code("failed"), np.int8)
        if family == "ring":
            r_min, r_max = limits.ring_limits(v)
            out = (np.asarray(grid) < r_min) | (np.asarray(grid) > r_max)
            status[out] = status_code("infeasible")
        pieces = {
            init: xr.Dataset(
                {
                    "status": xr.Variable(fam.parameter, status.copy(), status_attrs()),
                    "energy": xr.Variable(fam.parameter, np.full(len(grid), np.nan)),
                },
                coords={fam.parameter: grid},
            )
            for init in inits
        }
        message = str(branches.attrs.get("message", "failed"))
    else:
        pieces = _family_module(family).grid(branches, grid, inits)
        message = "ok"
    parts = []
    for init in inits:
        p = pieces[init]
        info = json.dumps(jsonable(dict(p.attrs)), default=str)
        p = p.copy()
        p.attrs = {}
        p = p.expand_dims(init=[init], v=[v])
        p["branch_info"] = (
            ("v", "init"),
            np.array([[info]], dtype=object),
            {"units": "1", "long_name": "attributes of the branch the states are read from (JSON)"},
        )
        p["branch_message"] = (
            ("v", "init"),
            np.array([[message]], dtype=object),
            {"units": "1", "long_name": "outcome of the branch computation ('ok' or the error)"},
        )
        wall = float(branches.attrs.get("wall_time_total", math.nan))
        p["branch_wall_time"] = (
            ("v", "init"),
            np.array([[wall]]),
            {"units": "s", "long_name": "wall-clock time of the branch computation of the v"},
        )
        parts.append(p)
    return xr.concat(parts, dim="init", combine_attrs="drop_conflicts")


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


def _harmonize(pieces: list[xr.Dataset]) -> list[xr.Dataset]:
    """Give every piece the same variables (missing ones filled, as in :func:`_fill_value`)
    and the same ``s`` coordinate, so that they concatenate."""
    templates: dict[str, xr.DataArray] = {}
    for p in pieces:
        for name, da in p.data_vars.items():
            if name not in templates or ("s" in da.dims and "s" not in templates[name].dims):
                templates[name] = da
    sizes = {p.sizes["s"] for p in pieces if "s" in p.dims}
    out = []
    for p in pieces:
        p = p.copy()
        for name, da in p.data_vars.items():
            if da.dtype.kind in "US":
                # fixed-width strings of different widths would be cut to the first's width
                # when the pieces are concatenated
                p[name] = da.astype(object)
        for name, t in templates.items():
            if name in p:
                continue
            dims = t.dims
            shape = tuple(p.sizes[d] if d in p.sizes else t.sizes[d] for d in dims)
            fill = _fill_value(t, name)
            dtype = object if t.dtype == object else t.dtype
            p[name] = (dims, np.full(shape, fill, dtype=dtype), dict(t.attrs))
        if "s" in p.dims and len(sizes) > 1:
            raise ValueError(f"pieces with different N: node counts {sorted(sizes)}")
        out.append(p)
    return out


def _complete_attrs(ds: xr.Dataset, family: str) -> xr.Dataset:
    """Every variable and coordinate gets ``units`` and ``long_name`` (those of
    :mod:`vesicle.model.variables`)."""
    for name in list(ds.variables):
        attrs = ds[name].attrs
        if str(name) in VARIABLES:
            for k, val in var_attrs(str(name)).items():
                attrs.setdefault(k, val)
        attrs.setdefault("units", "1")
        attrs.setdefault("long_name", str(name).replace("_", " "))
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
    grid = fam.parameter
    order = ["v", grid, "init"] + [d for d in ds.dims if d not in ("v", grid, "init")]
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
