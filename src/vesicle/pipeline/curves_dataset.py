r"""The Dataset of the traced boundary curves, and its JSON.

The Dataset has dims (boundary, point): ``v``, ``location`` (r or ℓ), ``energy`` (Eq. 1),
``force`` (the filament's multiplier, Eq. 15 of the rod, Eq. (ring2) of the ring),
``pole_distance``, ``on_grid`` (1 where the point was solved at exactly a grid volume, the
targets of the continuation), ``piece``, ``pitchfork_coefficient``; per boundary
``method``, ``start_v``, ``start_location`` (the per-v located value the curve was started
from), ``start_traced`` (the curve's value there), the ends and their reasons, and
``fallback`` (docs/pipeline.md lists them with their units).  The variables are built from
one table (name, values, dims, comment) with the units and long names of
:mod:`vesicle.model.variables`.  Traced in c0 (:func:`_as_c0_curves`) the variables named
after v are named after c0.  :func:`to_json` is the JSON of ``vesicle curves --json``.
"""

from __future__ import annotations

import logging
import math
import re

import numpy as np
import xarray as xr

from vesicle.model.datasets import provenance
from vesicle.model.variables import var
from vesicle.pipeline.curve_tracing import _Piece
from vesicle.pipeline.families import FAMILIES

__all__ = ["to_json", "write_curves_file"]

log = logging.getLogger(__name__)


def _scalars(states) -> tuple[float, float, float]:
    if not states:
        return math.nan, math.nan, math.nan
    fam, x = states[0]
    geo = fam.geometry(x)
    return geo.energy(fam.fs.problem.c0), fam.force(x), geo.pole_distance


def _own(pieces: dict, name: str) -> list[_Piece]:
    """The pieces of a boundary traced for it (not shared with one listed before it)."""
    seen = set()
    for other, ps in pieces.items():
        if other == name:
            break
        seen.update(id(p) for p in ps)
    return [p for p in pieces.get(name, []) if id(p) not in seen]


#: the per-point variables of a curves Dataset, dims (boundary, point), in the order of the
#: columns of a curve: name -> (the fill past a curve's last point, dtype, comment)
_POINT_VARIABLES = {
    "v": (np.nan, float, None),
    "location": (np.nan, float, None),
    "energy": (np.nan, float, None),
    "force": (np.nan, float, "the filament's multiplier"),
    "pole_distance": (np.nan, float, None),
    "on_grid": (0, np.int8, None),
    "piece": (-1, np.int8, None),
    "pitchfork_coefficient": (
        np.nan,
        float,
        "at the grid points of the branch-point curve, NaN elsewhere",
    ),
    "pitchfork_error": (np.nan, float, None),
    "per_v_location": (np.nan, float, None),
}

#: the per-point columns of a curve
_COLUMNS = tuple(_POINT_VARIABLES)


def _columns(name: str, pieces: list[_Piece]) -> dict[str, list]:
    """The per-point columns (:data:`_COLUMNS`) of the curve of boundary ``name``: the points
    of its pieces in order, with the scalars of each point's first state."""
    cols = {k: [] for k in _COLUMNS}
    for k, p in enumerate(pieces):
        nan = np.full(p.v.size, np.nan)
        cs = p.meta.get("pitchfork", nan) if name == "ell_branch_point" else nan
        es = p.meta.get("pitchfork_error", nan) if name == "ell_branch_point" else nan
        ref = p.meta.get("per_v", nan)
        for v, loc, st, g, c, ce, r in zip(p.v, p.location, p.states, p.on_grid, cs, es, ref):
            e, f, pd = _scalars(st)
            for key, val in zip(cols, (v, loc, e, f, pd, g, k, c, ce, r)):
                cols[key].append(val)
    return cols


def _padded(rows: list[dict], key: str, npt: int, fill, dtype) -> np.ndarray:
    """The column ``key`` of every boundary's curve, as (boundary, point) with ``fill``."""
    out = np.full((len(rows), npt), fill, dtype=dtype)
    for i, r in enumerate(rows):
        out[i, : len(r[key])] = r[key]
    return out


def _boundary_values(family, names, rows, pieces, info, v0) -> dict[str, tuple]:
    """The per-boundary variables of a curves Dataset, dims (boundary,), in their order:
    name -> (values, comment)."""
    long_names = dict(FAMILIES[family].boundaries)

    def per(key, default=""):
        return np.array([str(info.get(nm, {}).get(key, default)) for nm in names], dtype=object)

    def ends(which):
        out = []
        for nm in names:
            ps = pieces.get(nm, [])
            if not ps:
                out.append(info.get(nm, {}).get("note", "not traced"))
                continue
            p = ps[0] if which == "lower" else ps[-1]
            out.append(p.lower_end if which == "lower" else p.upper_end)
        return np.array(out, dtype=object)

    def end_v(which):
        out = []
        for r in rows:
            v = np.asarray(r["v"])
            out.append(float(v.min() if which == "lower" else v.max()) if v.size else np.nan)
        return np.array(out)

    start_loc = np.array([float(info.get(nm, {}).get("start_location") or np.nan) for nm in names])
    traced_at_start = np.full(len(names), np.nan)
    for i, r in enumerate(rows):
        v = np.asarray(r["v"])
        hit = np.flatnonzero(np.abs(v - v0) < 1e-13)
        if hit.size:
            traced_at_start[i] = r["location"][hit[0]]
    labels = np.array(
        ["; ".join(f"{k}: {p.label}" for k, p in enumerate(pieces.get(nm, []))) for nm in names],
        dtype=object,
    )
    walls = [sum(p.meta.get("wall_time", 0.0) for p in _own(pieces, nm)) for nm in names]
    return {
        "curve_points": (np.array([len(r["v"]) for r in rows], np.int32), None),
        "wall_time": (
            np.array(walls),
            "of tracing the boundary's curve (its own pieces; the start's branch file not "
            "included)",
        ),
        "boundary_long_name": (np.array([long_names[nm] for nm in names], dtype=object), None),
        "curve_method": (per("method"), None),
        "curve_pieces": (labels, None),
        "start_v": (np.full(len(names), v0), None),
        "start_location": (start_loc, None),
        "start_traced": (traced_at_start, None),
        "lower_end_v": (end_v("lower"), None),
        "upper_end_v": (end_v("upper"), None),
        "lower_end_reason": (ends("lower"), None),
        "upper_end_reason": (ends("upper"), None),
        "curve_fallback": (per("fallback", "none"), None),
    }


def _variable(name: str, values, dims, comment: str | None) -> xr.Variable:
    """The variable ``name`` (:func:`vesicle.model.variables.var`), with ``comment`` if given."""
    return var(name, values, dims) if comment is None else var(name, values, dims, comment=comment)


def _dataset(family, pieces, info, grid, n, tol, v_range, wall, files) -> xr.Dataset:
    """The curves Dataset (module docstring) of the ``pieces`` traced for each boundary of
    ``family``, built from one table of its variables (name -> values, dims, comment)."""
    names = [b for b, _ in FAMILIES[family].boundaries]
    rows = [_columns(name, pieces.get(name, [])) for name in names]
    npt = max([len(r["v"]) for r in rows] + [1])
    v0 = float(info["start"]["v"])
    table = {
        key: (_padded(rows, key, npt, fill, dtype), ("boundary", "point"), comment)
        for key, (fill, dtype, comment) in _POINT_VARIABLES.items()
    }
    for key, (values, comment) in _boundary_values(family, names, rows, pieces, info, v0).items():
        table[key] = (values, ("boundary",), comment)
    figure = FAMILIES[family].figure
    ds = xr.Dataset(
        {key: _variable(key, *row) for key, row in table.items()},
        coords={
            "boundary": var(
                "boundary", np.array(names, dtype=object), ("boundary",), comment=f"Fig. {figure}"
            ),
            "point": var(
                "point", np.arange(npt), ("point",), comment="index along a boundary's curve"
            ),
        },
    )
    extra = {k: v for k, v in info.items() if not isinstance(v, dict) and k != "c0"}
    ds.attrs.update(
        provenance(
            family=family,
            kind="boundary_curves",
            method="two-parameter continuation in v (vesicle.pipeline.traced_boundaries)",
            N=int(n),
            tol=float(tol),
            c0=float(info.get("c0", 0.0)),
            v_min=float(v_range[0]),
            v_max=float(v_range[1]),
            v_start=v0,
            grid=[float(g) for g in grid],
            start_wall_time=float(
                info["start"]["wall_time"] + info.get("start_contact", {}).get("wall_time", 0.0)
            ),
            branch_files_computed=[float(v) for v in files.computed],
            branch_files_wall_time=float(files.wall_time),
            wall_time_total=float(wall),
            **extra,
        )
    )
    return ds


#: the variables of a curves Dataset named after v, and their names traced in c0
_C0_NAMES = {
    "v": "c0",
    "start_v": "start_c0",
    "lower_end_v": "lower_end_c0",
    "upper_end_v": "upper_end_c0",
    "per_v_location": "per_c0_location",
}


def _as_c0_curves(ds: xr.Dataset, v: float, c0_range, c0_start) -> xr.Dataset:
    """A curves Dataset of :func:`_dataset` traced in c0: its v-named variables renamed
    (:data:`_C0_NAMES`, with their units and long names) and its attributes said in c0."""
    ds = ds.rename({k: name for k, name in _C0_NAMES.items() if k in ds})

    # the reasons and notes the tracing writes name its second parameter as v
    def in_c0(text: str) -> str:
        for pattern, new in (
            (r"\bv( ?)=", r"c0\1="),
            (r"\bin v\b", "in c0"),
            (r"per-v\b", "per-c0"),
        ):
            text = re.sub(pattern, new, text)
        return text

    for name in (
        "lower_end_reason",
        "upper_end_reason",
        "curve_fallback",
        "curve_method",
        "curve_pieces",
    ):
        text = [in_c0(str(x)) for x in ds[name].values]
        ds[name] = ds[name].copy(data=np.array(text, dtype=object))
    for name in _C0_NAMES.values():
        if name in ds:
            ds[name].attrs.update(var(name, ds[name].values, ds[name].dims).attrs)
    a = ds.attrs
    for key in ("v_min", "v_max", "v_start", "c0"):
        a.pop(key, None)
    a.update(
        parameter="c0",
        v=float(v),
        c0_min=float(c0_range[0]),
        c0_max=float(c0_range[1]),
        c0_start=float(c0_start),
        method="two-parameter continuation in c0 at one v (vesicle.pipeline.traced_boundaries)",
    )
    return ds


def to_json(ds: xr.Dataset) -> dict:
    """``{boundary: {"v": [...], "location": [...], ...}, ..., "metadata": {...}}`` of a
    :func:`traced_boundaries` Dataset (``vesicle curves --json``)."""
    out = {}
    for i, name in enumerate(ds["boundary"].values):
        k = int(ds["curve_points"].values[i])
        row = {
            "v": [float(a) for a in ds["v"].values[i, :k]],
            "location": [float(a) for a in ds["location"].values[i, :k]],
            "on_grid": [int(a) for a in ds["on_grid"].values[i, :k]],
            "piece": [int(a) for a in ds["piece"].values[i, :k]],
        }
        c = ds["pitchfork_coefficient"].values[i, :k]
        if np.any(np.isfinite(c)):
            row["pitchfork_coefficient"] = [float(a) if math.isfinite(a) else None for a in c]
        for key, src in (
            ("method", "curve_method"),
            ("pieces", "curve_pieces"),
            ("lower_end_reason", "lower_end_reason"),
            ("upper_end_reason", "upper_end_reason"),
            ("fallback", "curve_fallback"),
        ):
            row[key] = str(ds[src].values[i])
        for key in ("start_v", "start_location", "start_traced", "lower_end_v", "upper_end_v"):
            val = float(ds[key].values[i])
            row[key] = val if math.isfinite(val) else None
        out[str(name)] = row
    out["metadata"] = dict(ds.attrs.items())
    return out


def write_curves_file(ds: xr.Dataset, path, job: dict, branch_files) -> None:
    """Write the curves Dataset of one ``curves`` or ``c0_curves`` job to ``path``, with the
    job and its branch files as attributes, and log one line per boundary (its points,
    time, ends and fallback) and the job's wall time."""
    import json

    from vesicle.model.datasets import write_netcdf

    ds.attrs["job"] = json.dumps(job)
    ds.attrs["branch_files"] = json.dumps([str(p) for p in branch_files])
    write_netcdf(ds, path)
    for i, name in enumerate(ds["boundary"].values):
        log.info(
            "%s: %d points, %.2f s; ends: %s | %s; fallback: %s",
            name,
            int(ds["curve_points"].values[i]),
            float(ds["wall_time"].values[i]),
            ds["lower_end_reason"].values[i],
            ds["upper_end_reason"].values[i],
            ds["curve_fallback"].values[i],
        )
    log.info("wall time %.1f s", float(ds.attrs["wall_time_total"]))
