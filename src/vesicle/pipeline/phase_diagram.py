r"""The phase dataset of a sweep: the derived phase-diagram quantities and the c0 axis.

:func:`derive` adds to an assembled grid dataset (:mod:`vesicle.pipeline.grid_pieces`) the
phase-diagram quantities: the lowest-energy state of Eq. 1 at each point (Fig. 2b of the rod
in (v, ℓ), Fig. 3c of the ring in (v, r)), and per v the special points of
:mod:`vesicle.filaments.special_points` read from the branch files (:func:`special_points_of`);
:func:`phase_dataset` builds the whole phase dataset from branch files.

The spontaneous curvature c0 (Eq. 1) is a third axis: the pieces of one c0 are assembled
and derived as above, and the datasets of the c0 joined by :func:`stack_c0` along a leading
dimension ``c0`` (length one for a sweep at one c0; c0 of a branch file: :func:`branch_c0`):
dims ``(c0, v, <grid>, init[, s])``, the per-v quantities ``(c0, v)``; :func:`at_c0` takes
one c0 back out (the dataset of a sweep at one c0, without the dimension, also of a file
written before c0 was an axis).  A c0 at which a branch computation fails is recorded as
its failed branch file, as a failed v.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from vesicle.errors import ParameterError
from vesicle.model import limits
from vesicle.model.datasets import status_code
from vesicle.model.variables import VARIABLES
from vesicle.model.variables import attrs as var_attrs
from vesicle.pipeline.branch_jobs import is_failed
from vesicle.pipeline.families import FAMILIES
from vesicle.pipeline.grid_pieces import _INT_FILL, _fill_value, assemble, grid_piece

__all__ = [
    "C0_INDEPENDENT",
    "at_c0",
    "branch_c0",
    "derive",
    "phase_dataset",
    "special_points_of",
    "stack_c0",
]

#: statuses counted as a usable equilibrium
_GOOD = status_code("converged")

#: variables of a phase or boundary dataset that depend on v alone (not on c0): the
#: geometric limits, which :func:`stack_c0` keeps without the c0 dimension
C0_INDEPENDENT = ("ell_capped_cylinder", "r_min_geom", "r_max_geom", "boundary_long_name")


def branch_c0(ds: xr.Dataset) -> float:
    """The spontaneous curvature of a branch file (its attribute ``c0``; 0 if absent, as in
    a failed branch file of a c0 = 0 task)."""
    return float(ds.attrs.get("c0", 0.0)) + 0.0


def stack_c0(parts: Mapping[float, xr.Dataset]) -> xr.Dataset:
    """The datasets of one family at each c0 (c0 → dataset, all on the same v and grid)
    joined along a leading dimension ``c0`` (sorted; its coordinate with the units and
    long name of :mod:`vesicle.model.variables`); the variables of :data:`C0_INDEPENDENT` keep
    their dims; the attributes are those of the c0 = 0 dataset (else the first)."""
    if not parts:
        raise ValueError("no datasets to stack along c0")
    c0s = sorted(parts)
    first = parts[0.0] if 0.0 in parts else parts[c0s[0]]
    shared = [k for k in C0_INDEPENDENT if k in first.variables]
    datasets = [parts[c].drop_vars(shared).expand_dims(c0=[c]) for c in c0s]
    ds = xr.concat(datasets, dim="c0", join="outer", combine_attrs="drop_conflicts")
    for name in shared:
        ds[name] = first[name]
    ds["c0"].attrs.update(var_attrs("c0"))
    ds.attrs = dict(first.attrs)
    order = ["c0", *first.dims]
    ds = ds.transpose(*[d for d in order if d in ds.dims], ...)
    for name in ("status", *_INT_FILL):
        if name in ds and ds[name].dtype.kind == "f":  # outer join of differing grids
            ds[name] = ds[name].fillna(_fill_value(first[name], name)).astype(first[name].dtype)
    return ds


def at_c0(ds: xr.Dataset, c0: float | None = None) -> xr.Dataset:
    """The dataset of one c0 of a phase or boundary dataset, without the c0 dimension.

    ``c0`` None: the dataset's only c0 (a ParameterError if it has several); a dataset
    without the dimension (one c0, or written before c0 was an axis) is returned as it is,
    and only c0 = its attribute ``c0`` (default 0) is valid for it.  The value must be one
    of the dataset's c0 (to 1e-9)."""

    if "c0" not in ds.dims:
        have = [float(ds.attrs.get("c0", 0.0))]
        if c0 is not None and abs(float(c0) - have[0]) > 1e-9:
            raise ParameterError("c0", c0, f"must be one of the file's c0: {have}")
        return ds
    values = [float(x) for x in ds["c0"].values]
    if c0 is None:
        if len(values) > 1:
            raise ParameterError("c0", None, f"must be given: the file holds c0 = {values}")
        return ds.isel(c0=0, drop=False).drop_vars("c0").assign_attrs(c0=values[0])
    hit = [i for i, x in enumerate(values) if abs(x - float(c0)) <= 1e-9]
    if not hit:
        raise ParameterError("c0", c0, f"must be one of the file's c0: {values}")
    return ds.isel(c0=hit[0]).drop_vars("c0").assign_attrs(c0=values[hit[0]])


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


def _per_v(values: Sequence, name: str, long_name: str, **extra) -> tuple:
    return (
        "v",
        np.array([math.nan if x is None else float(x) for x in values]),
        {"units": "R0", "long_name": long_name, **extra},
    )


def derive(ds: xr.Dataset, family: str, points: Mapping[float, dict]) -> xr.Dataset:
    """Add the phase-diagram quantities of a sweep: the lowest-energy state at each point
    and, per v, the special points ``points`` (v → the dict of
    :func:`vesicle.filaments.special_points.rod_points` or ``ring_points`` of that v's branch file;
    an empty dict for a failed v)."""
    if family == "rod":
        return _derive_rod(ds, points)
    if family == "ring":
        return _derive_ring(ds, points)
    raise ValueError(f"unknown family {family!r}")


def _derive_rod(ds: xr.Dataset, points: Mapping[float, dict]) -> xr.Dataset:
    r"""Rod phase diagram (Fig. 2b).

    ``state_init`` / ``morphology_min``: the init and morphology of the lowest-energy
    converged state at each (v, ell) (−1 where none converged or one is unresolved);
    ``ell_free``, ``ell_protrusion``, ``ell_branch_point``, ``ell_energy_crossing``,
    ``ell_metastable_end``: the special points of each v (:mod:`vesicle.filaments.special_points`);
    ``free_pole_distance``: the pole distance of the free shape; ``ell_capped_cylinder``:
    :math:`v = 3/\ell - 4/\ell^3` inverted; ``energy_difference``: asymmetric minus
    symmetric energy where both converged (Fig. 2a).
    """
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
        m.attrs.update(units="1", long_name="morphology of the lowest-energy converged state")
        ds["morphology_min"] = m
    vs = [float(v) for v in ds["v"].values]
    rows = [points.get(v, {}) for v in vs]
    for name, long_name in FAMILIES["rod"].boundaries:
        ds[name] = _per_v([r.get(name) for r in rows], name, long_name)
    ds["ell_protrusion"].attrs["criterion"] = next(
        (r["ell_protrusion_criterion"] for r in rows if r.get("ell_protrusion_criterion")), ""
    )
    ds["free_pole_distance"] = _per_v(
        [r.get("free_pole_distance") for r in rows],
        "free_pole_distance",
        "pole distance of the free (force-free) vesicle",
    )
    ds["ell_capped_cylinder"] = _per_v(
        [limits.capped_cylinder_ell(v) for v in vs],
        "ell_capped_cylinder",
        "length of the capped cylinder, v = 3/ell - 4/ell^3",
    )
    inits = list(ds["init"].values)
    if {"symmetric", "asymmetric"} <= set(inits):
        good = (ds["status"] == _GOOD).all("init")
        g = ds["free_energy"] if "free_energy" in ds else ds["energy"]
        de = g.sel(init="asymmetric") - g.sel(init="symmetric")
        ds["energy_difference"] = de.where(good).assign_attrs(var_attrs("energy_difference"))
    return ds


def _stable_range(changes: list[dict], r0, lo, hi) -> tuple:
    """The interval of r around the force-free radius r0 bounded by the nearest
    stability changes of either sector on the first pass (else the ends lo, hi)."""
    if r0 is None:
        return None, None
    cuts = [c["r"] for c in changes if c.get("segment", 0) == 0 and c.get("r") is not None]
    below = [c for c in cuts if c < r0]
    above = [c for c in cuts if c > r0]
    return (max(below) if below else lo), (min(above) if above else hi)


def _derive_ring(ds: xr.Dataset, points: Mapping[float, dict]) -> xr.Dataset:
    r"""Ring phase diagram (Fig. 3c).

    ``state_init`` / ``branch_min``: the init and the shape (prolate/oblate) of the
    lowest-energy converged mirror-symmetric state at each (v, r) (the init
    ``asymmetric`` left out: Fig. 3c as the paper drew it); ``energy_prolate`` and
    ``energy_oblate``: the lowest converged energy of each shape (by the ``branch`` label,
    whatever the init); ``energy_asymmetric``: that of the asymmetric states (init
    ``asymmetric``, if the sweep has it); ``state_stable_min``: the lowest-energy
    converged state that is linearly stable (``stable`` = 1) among the prolate, oblate
    and asymmetric states (−1 where none is, or where a state is unresolved);
    per v, from the special points (:mod:`vesicle.filaments.special_points`): ``r_c`` (the crossing,
    also as ``r_cross``), the folds and force zeros, ``r_<init>_start`` and
    ``r_<init>_end`` (the ends of each branch's first pass: past them it is lost),
    ``r_<init>_stable_start``/``_end`` (the range around its force-free shape bounded by
    its nearest stability changes of either mirror sector), ``r_free_<init>`` (the
    force-free radius), and the geometric limits ``r_min_geom``, ``r_max_geom``.
    """
    inits = [str(i) for i in ds["init"].values]
    symmetric = [i for i in inits if i != "asymmetric"]
    # the symmetric inits come first (the family's order): an index among them is one
    # along the whole init dimension
    idx = _lowest(ds.sel(init=symmetric))
    ds["state_init"] = idx.assign_attrs(
        units="1",
        long_name="index along init of the lowest-energy converged state (-1: none)",
        comment="among the mirror-symmetric inits (prolate, oblate), as Fig. 3c",
    )
    good = ds["status"] == _GOOD
    if "branch" in ds:
        shape = ds["branch"]
    else:  # the init's own shape
        shape = (ds["init"] == "oblate").astype(np.int8).broadcast_like(ds["status"])
    shape = shape.where(ds["init"] != "asymmetric", -1)
    ds["branch_min"] = (
        _pick(shape.sel(init=symmetric), idx, -1)
        .astype(np.int8)
        .assign_attrs(
            units="1",
            long_name="shape branch of the lowest-energy converged mirror-symmetric state",
            flag_values=np.array([-1, 0, 1], np.int8),
            flag_meanings="none prolate oblate",
        )
    )
    for code, name in ((0, "prolate"), (1, "oblate")):
        sel = good & (shape == code)
        ds[f"energy_{name}"] = (
            ds["energy"]
            .where(sel)
            .min("init")
            .assign_attrs(
                units="8 pi kappa", long_name=f"lowest converged energy of the {name} shapes"
            )
        )
    if "asymmetric" in inits:
        ds["energy_asymmetric"] = (
            ds["energy"]
            .sel(init="asymmetric")
            .where(good.sel(init="asymmetric"))
            .assign_attrs(var_attrs("energy_asymmetric"))
        )
    ds["state_stable_min"] = _stable_min(ds, shape).assign_attrs(
        var_attrs(
            "state_stable_min",
            flag_values=np.array([-1, 0, 1, 2], np.int8),
            flag_meanings="none prolate oblate asymmetric",
            comment="among the converged states with stable = 1 (the second variation's "
            "growth rates all <= 0: of both mirror sectors for a symmetric state, of the "
            "whole space for an asymmetric one) the lowest in energy; prolate/oblate by "
            "the branch label",
        )
    )
    vs = [float(v) for v in ds["v"].values]
    rows = [points.get(v, {}) for v in vs]
    for name, long_name in FAMILIES["ring"].boundaries:
        ds[name] = _per_v([r.get(name) for r in rows], name, long_name)
    ds["r_cross"] = _per_v([r.get("r_c") for r in rows], "r_cross", VARIABLES["r_cross"][1])
    lims = np.array([limits.ring_limits(v) for v in vs])
    for init in ("prolate", "oblate"):
        lo = [r.get(f"{init}_lower_end") for r in rows]
        hi = [r.get(f"{init}_upper_end") for r in rows]
        if init == "oblate":
            lo = [r.get("oblate_end") for r in rows]
        stable = [
            _stable_range(
                r.get("stability_changes", {}).get(init, []), r.get(f"{init}_free_r"), a, b
            )
            for r, a, b in zip(rows, lo, hi)
        ]
        ds[f"r_{init}_start"] = _per_v(lo, "", f"smallest r of the first pass of the {init}")
        ds[f"r_{init}_end"] = _per_v(hi, "", f"largest r of the first pass of the {init}")
        ds[f"r_{init}_stable_start"] = _per_v(
            [s[0] for s in stable], "", f"smallest r of the linearly stable {init} states"
        )
        ds[f"r_{init}_stable_end"] = _per_v(
            [s[1] for s in stable], "", f"largest r of the linearly stable {init} states"
        )
        ds[f"r_free_{init}"] = _per_v(
            [r.get(f"{init}_free_r") for r in rows], "", f"ring radius of the force-free {init}"
        )
    ds["r_min_geom"] = ("v", lims[:, 0], var_attrs("r_min_geom"))
    ds["r_max_geom"] = ("v", lims[:, 1], var_attrs("r_max_geom"))
    return ds


def _stable_min(ds: xr.Dataset, shape: xr.DataArray) -> xr.DataArray:
    """At each (v, r) the code (0 prolate, 1 oblate, 2 asymmetric) of the lowest-energy
    converged state with ``stable`` = 1; −1 where there is none or a state is
    ``unresolved``."""
    good = ds["status"] == _GOOD
    stable = (ds["stable"] == 1) if "stable" in ds else xr.zeros_like(good)
    ok = good & stable & np.isfinite(ds["energy"])
    energy = ds["energy"].where(ok)
    has = ok.any("init") & ~(ds["status"] == status_code("unresolved")).any("init")
    idx = energy.fillna(np.inf).argmin("init")
    code = shape.where(ds["init"] != "asymmetric", 2)
    return _pick(code, idx.where(has, -1), -1).astype(np.int8)


def phase_dataset(
    family: str,
    files: Sequence[xr.Dataset],
    grid: Sequence[float],
    inits: Sequence[str] | None = None,
) -> xr.Dataset:
    """The phase dataset of a family from its branch files (any number of v and c0): per
    c0 (:func:`branch_c0`) the grid pieces assembled and derived (:func:`grid_piece`,
    :func:`assemble`, :func:`derive`), the c0 joined by :func:`stack_c0`."""
    by_c0: dict[float, list[xr.Dataset]] = {}
    for f in files:
        by_c0.setdefault(branch_c0(f), []).append(f)
    parts = {}
    for c0, group in by_c0.items():
        pieces = [grid_piece(family, f, grid, inits) for f in group]
        ds = assemble(pieces, family)
        points = {float(f.attrs["v"]): special_points_of(family, f) for f in group}
        parts[c0] = derive(ds, family, points)
    vs = {tuple(float(v) for v in p["v"].values) for p in parts.values()}
    if len(vs) > 1:
        raise ValueError(f"the c0 of a {family} sweep have different v: {sorted(vs)}")
    return stack_c0(parts)


def special_points_of(family: str, branches: xr.Dataset) -> dict:
    """The special points of a branch file ({} for a failed one)."""
    from vesicle.filaments import special_points

    if is_failed(branches):
        return {}
    return (
        special_points.rod_points(branches)
        if family == "rod"
        else special_points.ring_points(branches)
    )
