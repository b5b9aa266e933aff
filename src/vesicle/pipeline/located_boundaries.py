r"""The phase boundaries located at each reduced volume, as curves over v.

For a family (``rod`` or ``ring``) and a list of reduced volumes, the located boundaries
of each v are read from that v's branch file (:mod:`vesicle.filaments.rod.branches`,
:mod:`vesicle.filaments.ring.branches`; the special points of
:mod:`vesicle.filaments.special_points`, located
by the continuation engine to its tolerance instead of the grid step of a sweep) and
joined into one Dataset with dims ``(v, boundary)``; the branch files of several
spontaneous curvatures (:func:`from_branch_files`) into one with dims
``(c0, v, boundary)`` (``c0`` leading, length one at one c0; :func:`vesicle.pipeline.sweep.at_c0`
takes one c0 out):

``location`` (v, boundary)
    ℓ or r (units ``R0``) at which each boundary lies; NaN where it does not exist at that
    v (no energy crossing, a branch that ends otherwise than by a fold, a failed v).
``status`` (v)
    ``located`` (0) or ``failed`` (1): the branch computation of that v failed (the other
    volumes go on).
``message`` (v)
    the error of a failed v, else the notes of the special points (why a branch ends, why
    there is no crossing); empty if none.
``details`` (v)
    every special point of that v, as JSON.
``wall_time`` (v)
    seconds spent computing the branch file of that v.

The boundary names form the ``boundary`` coordinate, with a ``long_name`` per name in the
``boundary_long_name`` variable; the family registry (:mod:`vesicle.pipeline.families`) lists them.

Command line: ``vesicle located-boundaries ring --v 0.6 0.7 --n 48 --out
ring.nc``.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Iterable, Sequence

import numpy as np
import xarray as xr

from vesicle.model.datasets import jsonable, provenance
from vesicle.model.variables import attrs
from vesicle.pipeline import sweep
from vesicle.pipeline.families import FAMILIES, FILAMENTS

__all__ = [
    "BOUNDARIES",
    "FAMILY_GRID",
    "STATUS",
    "assemble",
    "boundaries_at",
    "boundary_curves",
    "from_branch_files",
    "from_branches",
]

log = logging.getLogger(__name__)

#: the located boundaries of each family: name (key of the special points) and long name
BOUNDARIES: dict[str, tuple[tuple[str, str], ...]] = {
    name: FAMILIES[name].boundaries for name in FILAMENTS
}
#: the control parameter whose value each boundary is
FAMILY_GRID = {name: FAMILIES[name].parameter for name in FILAMENTS}
#: status of one v
STATUS = ("located", "failed")
#: keys of the special points that explain, copied into ``message``
_NOTES = ("r_c_note", "oblate_end_reason", "note", "notes")


def _location(value) -> float:
    if value is None:
        return math.nan
    x = float(value)
    return x if math.isfinite(x) else math.nan


def _dataset(family, vs, locations, status, messages, details, walls, model=None) -> xr.Dataset:
    names = [name for name, _ in BOUNDARIES[family]]
    long_names = [text for _, text in BOUNDARIES[family]]
    grid = FAMILY_GRID[family]
    return xr.Dataset(
        {
            "location": xr.Variable(
                ("v", "boundary"),
                np.asarray(locations, float).reshape(len(vs), len(names)),
                attrs("location", comment=f"the {family}'s control parameter is {grid}"),
            ),
            "status": xr.Variable(
                "v",
                np.asarray(status, np.int8),
                attrs(
                    "status",
                    flag_values=np.arange(len(STATUS), dtype=np.int8),
                    flag_meanings=" ".join(STATUS),
                ),
            ),
            "message": xr.Variable("v", np.array(messages, dtype=object), attrs("message")),
            "details": xr.Variable("v", np.array(details, dtype=object), attrs("details")),
            "wall_time": xr.Variable(
                "v",
                np.asarray(walls, float),
                attrs("wall_time", comment="wall time of locating the boundaries at v"),
            ),
            "boundary_long_name": xr.Variable(
                "boundary", np.array(long_names, dtype=object), attrs("boundary_long_name")
            ),
        },
        coords={
            "v": ("v", np.asarray(vs, float), attrs("v")),
            "boundary": ("boundary", np.array(names, dtype=object), attrs("boundary")),
        },
        attrs={"family": family, "grid": grid, **({"ring_model": model} if model else {})},
    )


def from_branches(family: str, branches) -> xr.Dataset:
    """The located boundaries of the v of one branch file, dims ``(v, boundary)`` with v
    of length one (module docstring); a failed branch file gives status ``failed`` with
    its message."""
    names = [name for name, _ in BOUNDARIES[family]]
    v = float(branches.attrs["v"])
    wall = float(branches.attrs.get("wall_time_total", math.nan))
    model = sweep.ring_model_of([branches]) if family == "ring" else None
    if sweep.is_failed(branches):
        message = str(branches.attrs.get("message", "failed"))
        return _dataset(family, [v], [math.nan] * len(names), [1], [message], ["{}"], [wall], model)
    answer = sweep.special_points_of(family, branches)
    locations = [_location(answer.get(name)) for name in names]
    notes = [f"{key}: {answer[key]}" for key in _NOTES if answer.get(key)]
    missing = [name for name in names if name not in answer]
    if missing:
        notes.append(f"not given by the special points: {', '.join(missing)}")
    details = json.dumps(jsonable(answer), sort_keys=True)
    log.info(
        "%s boundaries at v=%g: %s",
        family,
        v,
        ", ".join(f"{k}={x:.6g}" for k, x in zip(names, locations)),
    )
    return _dataset(family, [v], locations, [0], ["; ".join(notes)], [details], [wall], model)


def boundaries_at(
    family: str,
    v: float,
    n: int,
    *,
    tol: float = 1e-8,
    max_wall: float = 1800.0,
    ring_model: str | None = None,
) -> xr.Dataset:
    """The located boundaries of one v, from its branch file computed here
    (:func:`vesicle.pipeline.sweep.compute_branches`, which records a failure instead of raising),
    for the ring with its model ``ring_model`` (default pinned)."""
    extra = sweep.ring_options(family, ring_model)
    task = sweep.tasks_for(family, [v], n=n, tol=tol, max_wall=max_wall, **extra)[0]
    return from_branches(family, sweep.compute_branches(task))


def assemble(pieces: Sequence[xr.Dataset], family: str | None = None) -> xr.Dataset:
    """The per-v Datasets of :func:`boundaries_at` joined along v (sorted), with the
    provenance of the first piece kept; ring pieces must be of one ring model."""
    if not pieces:
        raise ValueError("no boundary pieces to assemble")
    family = family or str(pieces[0].attrs["family"])
    for piece in pieces:
        if str(piece.attrs.get("family")) != family:
            raise ValueError(f"a {piece.attrs.get('family')} piece among {family} pieces")
    model = sweep.ring_model_of(pieces) if family == "ring" else None
    ds = xr.concat(list(pieces), dim="v", data_vars="minimal", combine_attrs="drop_conflicts")
    ds = ds.sortby("v")
    if np.unique(ds["v"].values).size != ds.sizes["v"]:
        raise ValueError("repeated v among the boundary pieces")
    ds["boundary_long_name"] = pieces[0]["boundary_long_name"]
    ds.attrs["family"] = family
    if model is not None:
        ds.attrs["ring_model"] = model
    return ds


def from_branch_files(family: str, files: Sequence[xr.Dataset]) -> xr.Dataset:
    """The located boundaries of the branch files of any number of (v, c0), dims
    ``(c0, v, boundary)``: per c0 (:func:`vesicle.pipeline.sweep.branch_c0`) the pieces of
    :func:`from_branches` assembled, the c0 joined by :func:`vesicle.pipeline.sweep.stack_c0`."""
    by_c0: dict[float, list[xr.Dataset]] = {}
    for f in files:
        by_c0.setdefault(sweep.branch_c0(f), []).append(from_branches(family, f))
    return sweep.stack_c0({c0: assemble(p, family) for c0, p in by_c0.items()})


def boundary_curves(
    family: str,
    vs: Iterable[float],
    n: int = 120,
    *,
    tol: float = 1e-8,
    max_wall: float = 1800.0,
    ring_model: str | None = None,
) -> xr.Dataset:
    """The located boundaries of ``family`` at every v of ``vs``, dims ``(v, boundary)``
    (module docstring), with provenance attributes (the ring's model ``ring_model``,
    default pinned, as ``ring_model``)."""
    pieces = [
        boundaries_at(family, v, n, tol=tol, max_wall=max_wall, ring_model=ring_model) for v in vs
    ]
    ds = assemble(pieces, family)
    ds.attrs.update(
        provenance(
            family=family,
            method=f"vesicle.filaments.special_points of vesicle.{family}_branches.compute",
            N=int(n),
            tol=float(tol),
            max_wall=float(max_wall),
        )
    )
    return ds
