r"""The phase boundaries located at each reduced volume, as curves over v.

For a family (``rod`` or ``ring``) and a list of reduced volumes, :func:`boundary_curves`
calls the located-boundary function of the family at every v —
:func:`vesicle.boundaries.rod_boundaries` (ℓ of the boundaries of Fig. 2b) or
:func:`vesicle.boundaries.ring_boundaries` (r of those of Fig. 3c), both found by the
continuation engine on whole branches, to the engine's tolerance instead of the grid step
of a sweep — and joins the answers into one Dataset with dims ``(v, boundary)``:

``location`` (v, boundary)
    ℓ or r (units ``R0``) at which each boundary lies; NaN where it does not exist at that
    v (no energy crossing, a branch that ends otherwise than by a fold, a failed v).
``status`` (v)
    ``located`` (0) or ``failed`` (1): the locating function raised; the other volumes go on.
``message`` (v)
    the exception of a failed v, else the notes of the locating function (why a branch
    ends, why there is no crossing); empty if none.
``details`` (v)
    the whole answer of the locating function at that v, as JSON.
``wall_time`` (v)
    seconds spent locating the boundaries of that v.

The boundary names form the ``boundary`` coordinate, with a ``long_name`` per name in the
``boundary_long_name`` variable; :data:`BOUNDARIES` lists them per family.  The function
of a family is looked up by name on :mod:`vesicle.boundaries` at call time, so that it can
be replaced (tests) or added later without changing this module.

Command line: ``python -m vesicle.boundary_curves ring --v 0.6 0.7 --n 48 --out ring.nc``.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import time
import traceback
from collections.abc import Iterable, Sequence

import numpy as np
import xarray as xr

from . import boundaries
from .io import jsonable, provenance
from .units import UNITS

__all__ = [
    "BOUNDARIES",
    "FAMILY_GRID",
    "STATUS",
    "assemble",
    "boundaries_at",
    "boundary_curves",
    "locate",
]

log = logging.getLogger(__name__)

#: the located boundaries of each family: name (key of the locating function's dict) and
#: long name
BOUNDARIES: dict[str, tuple[tuple[str, str], ...]] = {
    "rod": (
        ("ell_free", "free prolate length: the rod starts to push (f = 0)"),
        ("ell_protrusion", "critical length l_c: the poles protrude (symmetric shape)"),
        ("ell_branch_point", "symmetry-breaking branch point of the symmetric shape"),
        ("ell_energy_crossing", "asymmetric and symmetric energies equal"),
        ("ell_metastable_end", "end of the metastable symmetric shape"),
    ),
    "ring": (
        ("r_c", "prolate and oblate energies equal (first-order transition r_c)"),
        ("prolate_fold", "fold of the prolate branch (largest r of a prolate)"),
        ("prolate_force_zero", "zero of the ring force on the prolate past its free shape"),
        ("oblate_end", "smallest r of the oblate branch (its fold or pole contact)"),
        ("oblate_fold", "fold of the oblate branch toward small r"),
        ("oblate_force_zero", "zero of the ring force on the oblate below its free shape"),
    ),
}
#: the control parameter whose value each boundary is
FAMILY_GRID = {"rod": "ell", "ring": "r"}
#: status of one v
STATUS = ("located", "failed")
#: keys of a locating function's answer that explain, copied into ``message``
_NOTES = ("r_c_note", "oblate_end_reason", "note", "notes")


def locate(family: str, v: float, n: int, tol: float, max_wall: float) -> dict:
    """The answer of the family's locating function at one v
    (``vesicle.boundaries.<family>_boundaries(v, n, tol=tol, max_wall=max_wall)``)."""
    if family not in BOUNDARIES:
        raise ValueError(f"unknown family {family!r}: must be one of {', '.join(BOUNDARIES)}")
    name = f"{family}_boundaries"
    fn = getattr(boundaries, name, None)
    if fn is None:
        raise NotImplementedError(f"vesicle.boundaries has no {name}")
    return fn(float(v), int(n), tol=float(tol), max_wall=float(max_wall))


def _location(value) -> float:
    if value is None:
        return math.nan
    x = float(value)
    return x if math.isfinite(x) else math.nan


def _dataset(family, vs, locations, status, messages, details, walls) -> xr.Dataset:
    names = [name for name, _ in BOUNDARIES[family]]
    long_names = [text for _, text in BOUNDARIES[family]]
    grid = FAMILY_GRID[family]
    what = "rod length" if family == "rod" else "ring radius"
    return xr.Dataset(
        {
            "location": xr.Variable(
                ("v", "boundary"),
                np.asarray(locations, float).reshape(len(vs), len(names)),
                {
                    "units": UNITS["length"],
                    "long_name": f"{what} {grid} at which the boundary lies (NaN: none at v)",
                },
            ),
            "status": xr.Variable(
                "v",
                np.asarray(status, np.int8),
                {
                    "units": UNITS["dimensionless"],
                    "long_name": "outcome of locating the boundaries at v",
                    "flag_values": np.arange(len(STATUS), dtype=np.int8),
                    "flag_meanings": " ".join(STATUS),
                },
            ),
            "message": xr.Variable(
                "v",
                np.array(messages, dtype=object),
                {
                    "units": UNITS["dimensionless"],
                    "long_name": "error of a failed v, or the notes of the locating function",
                },
            ),
            "details": xr.Variable(
                "v",
                np.array(details, dtype=object),
                {
                    "units": UNITS["dimensionless"],
                    "long_name": "answer of the locating function at v (JSON)",
                },
            ),
            "wall_time": xr.Variable(
                "v",
                np.asarray(walls, float),
                {"units": UNITS["seconds"], "long_name": "wall time of locating the boundaries"},
            ),
            "boundary_long_name": xr.Variable(
                "boundary",
                np.array(long_names, dtype=object),
                {"units": UNITS["dimensionless"], "long_name": "what each boundary is"},
            ),
        },
        coords={
            "v": (
                "v",
                np.asarray(vs, float),
                {
                    "units": UNITS["reduced_volume"],
                    "long_name": "reduced volume v = V/(4 pi R0^3/3)",
                },
            ),
            "boundary": (
                "boundary",
                np.array(names, dtype=object),
                {
                    "units": UNITS["dimensionless"],
                    "long_name": f"boundary of the {family} phase diagram (Fig. "
                    f"{'2b' if family == 'rod' else '3c'})",
                },
            ),
        },
        attrs={"family": family, "grid": grid},
    )


def boundaries_at(
    family: str,
    v: float,
    n: int,
    *,
    tol: float = 1e-8,
    max_wall: float = 1800.0,
) -> xr.Dataset:
    """The located boundaries of one v as a Dataset with dims ``(v, boundary)``, v of
    length one (module docstring).  An exception of the locating function is recorded as
    status ``failed`` with its message (and logged with its traceback), not raised."""
    start = time.perf_counter()
    names = [name for name, _ in BOUNDARIES[family]]
    try:
        answer = locate(family, v, n, tol, max_wall)
    except Exception as exc:  # recorded: the other volumes go on
        log.error("%s boundaries at v=%g failed:\n%s", family, v, traceback.format_exc())
        wall = time.perf_counter() - start
        message = f"{type(exc).__name__}: {exc}"
        return _dataset(family, [v], [math.nan] * len(names), [1], [message], ["{}"], [wall])
    wall = time.perf_counter() - start
    locations = [_location(answer.get(name)) for name in names]
    notes = [f"{key}: {answer[key]}" for key in _NOTES if answer.get(key)]
    missing = [name for name in names if name not in answer]
    if missing:
        notes.append(f"not given by the locating function: {', '.join(missing)}")
    details = json.dumps(jsonable(answer), sort_keys=True)
    log.info(
        "%s boundaries at v=%g in %.1f s: %s",
        family,
        v,
        wall,
        ", ".join(f"{k}={x:.6g}" for k, x in zip(names, locations)),
    )
    return _dataset(family, [v], locations, [0], ["; ".join(notes)], [details], [wall])


def assemble(pieces: Sequence[xr.Dataset], family: str | None = None) -> xr.Dataset:
    """The per-v Datasets of :func:`boundaries_at` joined along v (sorted), with the
    provenance of the first piece kept."""
    if not pieces:
        raise ValueError("no boundary pieces to assemble")
    family = family or str(pieces[0].attrs["family"])
    for piece in pieces:
        if str(piece.attrs.get("family")) != family:
            raise ValueError(f"a {piece.attrs.get('family')} piece among {family} pieces")
    ds = xr.concat(list(pieces), dim="v", data_vars="minimal", combine_attrs="drop_conflicts")
    ds = ds.sortby("v")
    if np.unique(ds["v"].values).size != ds.sizes["v"]:
        raise ValueError("repeated v among the boundary pieces")
    ds["boundary_long_name"] = pieces[0]["boundary_long_name"]
    ds.attrs["family"] = family
    return ds


def boundary_curves(
    family: str,
    vs: Iterable[float],
    n: int = 120,
    *,
    tol: float = 1e-8,
    max_wall: float = 1800.0,
) -> xr.Dataset:
    """The located boundaries of ``family`` at every v of ``vs``, dims ``(v, boundary)``
    (module docstring), with provenance attributes."""
    pieces = [boundaries_at(family, v, n, tol=tol, max_wall=max_wall) for v in vs]
    ds = assemble(pieces, family)
    ds.attrs.update(
        provenance(
            family=family,
            method=f"vesicle.boundaries.{family}_boundaries",
            N=int(n),
            tol=float(tol),
            max_wall=float(max_wall),
        )
    )
    return ds


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("family", choices=sorted(BOUNDARIES))
    p.add_argument("--v", type=float, nargs="+", required=True)
    p.add_argument("--n", type=int, default=120)
    p.add_argument("--tol", type=float, default=1e-8)
    p.add_argument("--max-wall", type=float, default=1800.0)
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO)
    from .io import write_netcdf

    ds = boundary_curves(args.family, args.v, args.n, tol=args.tol, max_wall=args.max_wall)
    write_netcdf(ds, args.out)
    return int((ds["status"].values != 0).any())


if __name__ == "__main__":
    raise SystemExit(main())
