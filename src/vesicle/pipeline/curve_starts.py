r"""The branch files the boundary curves start from, are checked against and fall back on.

A boundary curve is started from the special point the family's branch file holds at the
start (:mod:`vesicle.filaments.rod.branches`, :mod:`vesicle.filaments.ring.branches`: every
branch of one v continued once by the engine, its special points located on it; which stored
state is which boundary is read by :func:`vesicle.filaments.special_points.rod_points` and
:func:`vesicle.filaments.special_points.ring_points`).  :class:`_BranchFiles` holds the branch
files of one family, N and tol by the second parameter (v at one c0 of Eq. 1, or c0 at one
v): those given (:func:`read_branch_files`), and those computed when first asked for
(:func:`branch_file_at`, as ``vesicle boundaries`` computes them); :func:`_stored` finds the
stored state of a special point and :func:`_x_of` gives it as the unknowns of a filament
system.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from vesicle.errors import ParameterError, check_choice
from vesicle.filaments import branch_file, special_points
from vesicle.model.dynamics import CENTRE
from vesicle.model.units import FORCE_UNIT
from vesicle.pipeline.branch_jobs import is_failed
from vesicle.pipeline.second_parameter import SECOND_PARAMETERS

__all__ = ["branch_file_at", "read_branch_files"]


def branch_file_at(
    family: str, v: float, n: int, tol: float, max_wall: float = 1800.0, c0: float = 0.0
) -> xr.Dataset:
    """The family's branch file at v (and spontaneous curvature c0) as ``vesicle
    boundaries`` computes it
    (:func:`vesicle.filaments.phase_boundaries.rod_boundaries`,
    :func:`vesicle.filaments.phase_boundaries.ring_boundaries`:
    the rod's one-tube branch followed
    :data:`vesicle.filaments.phase_boundaries.ROD_ONE_TUBE_REACH` past
    its branch point, no seeded branch; both ring branches through their folds)."""
    from vesicle.filaments.phase_boundaries import ROD_ONE_TUBE_REACH
    from vesicle.filaments.ring import branches as ring_branches
    from vesicle.filaments.rod import branches as rod_branches

    if family == "rod":
        return rod_branches.compute(
            v,
            n=n,
            tol=tol,
            one_tube_reach=ROD_ONE_TUBE_REACH,
            seeded=False,
            max_wall=max_wall,
            c0=c0,
        )
    return ring_branches.compute(v, n=n, tol=tol, max_wall=max_wall, c0=c0)


def read_branch_files(paths: Sequence, by: str = "v") -> dict[float, xr.Dataset]:
    """Branch files (netCDF) by their v (``by="v"``, for :func:`traced_boundaries`'s
    ``branches``) or by their c0 (``by="c0"``, for :func:`traced_in_c0`)."""
    by = check_choice("by", by, SECOND_PARAMETERS)
    out = {}
    for path in paths:
        ds = branch_file.open_branch_file(path)
        if ds.attrs.get("v") is None:
            raise ParameterError("branches", str(path), "must be a branch file of one v")
        key = _key(ds.attrs["v"]) if by == "v" else _key(float(ds.attrs.get("c0", 0.0)))
        if key in out:
            raise ParameterError("branches", str(path), f"repeats {by} = {key:g}")
        out[key] = ds
    return out


def _key(v: float) -> float:
    return round(float(v), 10)


class _BranchFiles:
    """The branch files of one family, N and tol by the second parameter μ (``second``):
    by v at one spontaneous curvature ``c0`` (None: that of the given files, which must
    share one, else 0), or by c0 at one reduced volume ``v``; those given, and those
    computed here (:func:`branch_file_at`) when a μ is first asked for."""

    def __init__(
        self,
        family,
        n,
        tol,
        max_wall,
        given: Mapping | None,
        *,
        second: str = "v",
        c0: float | None = None,
        v: float | None = None,
    ):
        self.family, self.n, self.tol, self.max_wall = family, int(n), float(tol), max_wall
        self.second = check_choice("second", second, SECOND_PARAMETERS)
        self.files: dict[float, xr.Dataset] = {}
        self.oblate_only: dict[float, xr.Dataset] = {}
        self._points: dict[float, dict] = {}
        self.computed: list[float] = []
        self.wall_time = 0.0
        given = dict(given or {})
        if self.second == "v" and c0 is None:
            found = {_key(float(ds.attrs.get("c0", 0.0))) for ds in given.values()}
            if len(found) > 1:
                raise ParameterError(
                    "branches", sorted(found), "must be branch files of one c0 (traced in v)"
                )
            c0 = found.pop() if found else 0.0
        if self.second == "c0" and v is None:
            raise ParameterError("v", v, "must be given: the volume of the curves in c0")
        self.c0 = None if self.second == "c0" else float(c0)
        self.v = None if self.second == "v" else _key(v)
        for key, ds in given.items():
            self._check(key, ds)
            self.files[_key(key)] = ds

    def at(self, key: float) -> tuple[float, float]:
        """(v, c0) of the branch file at μ = ``key``."""
        return (_key(key), self.c0) if self.second == "v" else (self.v, _key(key))

    def _check(self, key, ds: xr.Dataset) -> None:
        a = ds.attrs
        v, c0 = self.at(key)
        what = f"{self.second}={key:g}"
        want = (
            f"{self.family} branch files at N = {self.n}, tol = {self.tol:g}, v = {v:g} and "
            f"c0 = {c0:g}"
        )
        n = int(a.get("N", a.get("n", -1)))  # (a failed file keeps the job's options)
        if str(a.get("family")) != self.family or n != self.n:
            raise ParameterError("branches", what, f"must be {want}")
        if _key(float(a.get("c0", 0.0))) != _key(c0) or _key(a.get("v", math.nan)) != v:
            raise ParameterError("branches", what, f"must be {want}")
        failed = int(a.get("failed", 0))
        if not failed and float(a.get("tol", math.nan)) != self.tol:
            raise ParameterError("branches", what, f"must be {want}")

    def get(self, v: float) -> xr.Dataset:
        k = _key(v)
        if k not in self.files:
            t0 = time.perf_counter()
            at_v, c0 = self.at(k)
            self.files[k] = branch_file_at(
                self.family, at_v, self.n, self.tol, self.max_wall, c0=c0
            )
            self.wall_time += time.perf_counter() - t0
            self.computed.append(k)
        return self.files[k]

    def oblate(self, v: float) -> xr.Dataset:
        """The ring's branch file at v if at hand, else one of the oblate branch alone
        (kept apart: it holds no prolate boundaries)."""
        k = _key(v)
        if k in self.files:
            return self.files[k]
        if k not in self.oblate_only:
            from vesicle.filaments.ring import branches as ring_branches

            t0 = time.perf_counter()
            at_v, c0 = self.at(k)
            self.oblate_only[k] = ring_branches.compute(
                at_v, n=self.n, tol=self.tol, inits=("oblate",), max_wall=self.max_wall, c0=c0
            )
            self.wall_time += time.perf_counter() - t0
            self.computed.append(k)
        return self.oblate_only[k]

    def points(self, v: float) -> dict:
        """The special points of the branch file at v (:mod:`vesicle.filaments.special_points`);
        ``{"error": ...}`` where it failed."""
        k = _key(v)
        if k not in self._points:
            try:
                ds = self.get(k)
            except (ArithmeticError, ParameterError, ValueError) as exc:
                self._points[k] = {"error": f"{type(exc).__name__}: {exc}"}
                return self._points[k]
            if is_failed(ds):
                self._points[k] = {"error": str(ds.attrs.get("message", "failed"))}
            elif self.family == "rod":
                self._points[k] = special_points.rod_points(ds)
            else:
                self._points[k] = special_points.ring_points(ds)
        return self._points[k]


def _stored(ds: xr.Dataset, source: str, kind, value: float | None, names=()) -> int | None:
    """The stored state of ``source`` and ``kind`` (a test of ``names``, if given) whose
    parameter is ``value`` exactly: the state :mod:`vesicle.filaments.special_points` read that
    value from."""
    if value is None:
        return None
    par = ds.attrs["parameter"]
    for i in branch_file.select(ds, source, kind):
        if names and str(ds["name"].values[i]) not in names:
            continue
        if float(ds[par].values[i]) == float(value):
            return int(i)
    return None


def _x_of(fs, ds: xr.Dataset, i: int) -> np.ndarray:
    """The unknowns of the system ``fs`` for the stored state i (:func:`branch_file.state`;
    the ring stores its force multiplier as ``force``)."""
    rho, z, lam = branch_file.state(ds, i)
    if "force" not in lam and "force" in ds:
        lam["force"] = FORCE_UNIT * float(ds["force"].values[i])
    names = {"force": fs.load}
    centre = [k for k in CENTRE if k in fs.lay.names]
    out = {}
    for k, val in lam.items():
        if k == "centre":
            for c in centre:
                out[c] = val if math.isfinite(val) else 0.0
        else:
            out[names.get(k, k)] = val
    return fs.pack(rho, z, out)


def _usable(ds: xr.Dataset, v: float, family: str) -> xr.Dataset:
    if is_failed(ds):
        raise ArithmeticError(
            f"the {family} branch file at v={v:g} failed: {ds.attrs.get('message', '')}"
        )
    return ds
