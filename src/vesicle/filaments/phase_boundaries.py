r"""The phase boundaries of one reduced volume, located on the branches computed once.

``vesicle boundaries rod|ring`` and ``vesicle branch rod|ring`` call these: each computes
the family's branch file at one v (:mod:`vesicle.filaments.rod.branches`,
:mod:`vesicle.filaments.ring.branches`: every branch once, by the continuation engine, with its
stability and its special points located) and reads the special points off it
(:mod:`vesicle.filaments.special_points`, where each is defined).  The answers are plain dicts
(floats, strings, lists, None), ready for JSON.
"""

from __future__ import annotations

import xarray as xr

from vesicle.filaments import branch_file, special_points
from vesicle.filaments.ring import branches as ring_branches
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.gauge import POINT_LOAD, Gauge
from vesicle.model.gauge import RING as RING_GAUGE

__all__ = [
    "ROD_ONE_TUBE_REACH",
    "branch_report",
    "ring_boundaries",
    "rod_boundaries",
    "rod_branch_report",
]

#: how far past the branch point the one-tube branch is followed to locate the rod's
#: boundaries (its fold and the energy crossing lie within it at every v of the paper's
#: grid)
ROD_ONE_TUBE_REACH = rod_branches.ONE_TUBE_REACH


def rod_boundaries(
    v: float | None = 0.7,
    n: int = 120,
    *,
    pressure: float | None = None,
    tol: float = 1e-8,
    max_wall: float = 1800.0,
    gauge: Gauge | None = None,
    c0: float = 0.0,
) -> dict:
    """The rod's boundaries at reduced volume ``v`` (or at fixed ``pressure``, v None) and
    N intervals: :func:`vesicle.filaments.special_points.rod_points` of the branch file, the
    one-tube branch followed :data:`ROD_ONE_TUBE_REACH` past the branch point."""
    ds = rod_branches.compute(
        v,
        pressure=pressure,
        n=n,
        tol=tol,
        c0=c0,
        gauge=POINT_LOAD if gauge is None else gauge,
        one_tube_reach=ROD_ONE_TUBE_REACH,
        seeded=False,
        max_wall=max_wall,
    )
    return special_points.rod_points(ds)


def ring_boundaries(
    v: float = 0.7,
    n: int = 120,
    *,
    tol: float = 1e-8,
    gauge: Gauge = RING_GAUGE,
    max_wall: float = 1800.0,
    branches: xr.Dataset | None = None,
    c0: float = 0.0,
    ring_model: str = "pinned",
    asymmetric: bool = False,
) -> dict:
    """The ring's boundaries at reduced volume ``v``, spontaneous curvature ``c0`` and N
    intervals: :func:`vesicle.filaments.special_points.ring_points` of the ring's branch file
    (``branches``, if already computed: its ``c0`` and ``ring_model`` must be the ones
    asked for), with the ring's model (:mod:`vesicle.model.ring_models`: the stability changes
    are that model's); with ``asymmetric`` also, under ``asymmetric``, the special points
    of the mirror-asymmetric branches switched onto at each antisymmetric branch point
    of each branch (:func:`vesicle.filaments.ring.asymmetric_points`)."""
    ds = branches
    if ds is None:
        ds = ring_branches.compute(
            v,
            n=n,
            tol=tol,
            gauge=gauge,
            c0=c0,
            max_wall=max_wall,
            model=ring_model,
            asymmetric=asymmetric,
        )
    elif special_points.ring_model_of(ds) != ring_model:
        from vesicle.errors import ParameterError

        raise ParameterError(
            "ring_model", ring_model, f"must be the branches' model, {ds.attrs.get('ring_model')}"
        )
    elif float(ds.attrs.get("c0", 0.0)) != float(c0):
        from vesicle.errors import ParameterError

        have = float(ds.attrs.get("c0", 0.0))
        raise ParameterError(
            "c0", c0, f"must be the spontaneous curvature of the branches, {have:g}"
        )
    out = special_points.ring_points(ds)
    if asymmetric and "asymmetric" not in out:
        from vesicle.filaments import ring as ring_asymmetric

        out["asymmetric"] = {}
        for init in ("prolate", "oblate"):
            if f"{init}_free_equator_radius" not in ds.attrs:
                continue
            branch = ring_asymmetric.asymmetric_branches(
                float(ds.attrs["v"]),
                init,
                int(ds.attrs["N"]),
                ring_model=ring_model,
                branches=ds,
                tol=tol,
                gauge=gauge,
                max_wall=max_wall,
            )
            out["asymmetric"][init] = ring_asymmetric.asymmetric_points(branch, init)
    return out


def branch_report(
    v: float,
    init: str = "prolate",
    n: int = 120,
    *,
    tol: float = 1e-8,
    gauge: Gauge = RING_GAUGE,
    max_wall: float = 1800.0,
    c0: float = 0.0,
    ring_model: str = "pinned",
) -> tuple[dict, xr.Dataset]:
    """The special points along one whole ring branch (``vesicle branch ring``) at
    spontaneous curvature ``c0`` for the ring model ``ring_model``, and the branch file
    holding it (that branch only)."""
    ds = ring_branches.compute(
        v,
        n=n,
        tol=tol,
        gauge=gauge,
        c0=c0,
        inits=(init,),
        max_wall=max_wall,
        model=ring_model,
    )
    return special_points.ring_branch_points(ds, init), ds


def rod_branch_report(
    v: float,
    init: str = "symmetric",
    n: int = 120,
    *,
    tol: float = 1e-8,
    gauge: Gauge | None = None,
    max_wall: float = 1800.0,
    c0: float = 0.0,
) -> tuple[dict, xr.Dataset]:
    """The special points along one whole rod branch (``vesicle branch rod``):
    ``symmetric`` (from just below the free shape) or ``asymmetric`` (the one-tube branch
    switched onto at the symmetric branch point); and that branch's states of the branch
    file."""
    from vesicle.errors import check_choice
    from vesicle.filaments.rod import BRANCH_INITS

    check_choice("init", init, BRANCH_INITS)
    ds = rod_branches.compute(
        v,
        n=n,
        tol=tol,
        gauge=POINT_LOAD if gauge is None else gauge,
        c0=c0,
        one_tube=init == "asymmetric",
        seeded=False,
        max_wall=max_wall,
    )
    source = "symmetric" if init == "symmetric" else "one_tube"
    if init == "asymmetric" and not branch_file.select(ds, source).size:
        raise ArithmeticError("no branch point on the symmetric branch: no one-tube branch")
    report = special_points.rod_branch_points(ds, source, init)
    return report, ds.isel(point=branch_file.select(ds, source))
