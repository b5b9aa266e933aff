"""The ``relax`` and ``limits`` subcommands: one vesicle relaxed to equilibrium (free, with
a rod or with a ring), and the geometric limits at a reduced volume.

``relax`` solves at fixed area and volume (``--v``) or fixed area and pressure
(``--pressure``, with ``--tension`` also the tension) by the dissipative dynamics of Sec. 2
(Eqs. 10, 11; :func:`vesicle.solvers.integrators.relax`; with ``--rod``
:func:`vesicle.filaments.rod.relax_rod`, with ``--ring`` :func:`vesicle.filaments.ring.relax_ring`,
from the asymmetric start :func:`vesicle.filaments.ring.asymmetric_relaxation.relax_asymmetric`).
``limits`` gives the ring radii of the two-spherical-caps limit (Sec. 4), the longest rod
and the capped cylinder (Sec. 3) of :mod:`vesicle.model.limits`.  Each module of
:mod:`vesicle.cli` adds its parsers (:func:`add_parsers`) and runs its commands; the flags
are checked in :mod:`vesicle.cli.checks`.
"""

from __future__ import annotations

import numpy as np

from vesicle.cli.checks import integer, number

__all__ = ["add_parsers", "limits", "relax"]


def add_parsers(sub) -> None:
    """The ``relax`` and ``limits`` subparsers of ``sub``."""
    _add_relax_parser(sub)
    _add_limits_parser(sub)


def _add_relax_parser(sub) -> None:
    r = sub.add_parser(
        "relax",
        help="relax one vesicle to equilibrium",
        description=(
            "Relax a vesicle at fixed area and volume (--v) or fixed area and pressure "
            "(--pressure), optionally holding a rod (--rod) or a ring (--ring)."
        ),
    )
    _add_problem_flags(r)
    _add_solver_flags(r)
    _add_filament_flags(r)
    r.add_argument(
        "--out",
        metavar="FILE.nc",
        default=None,
        help="write the result (contour and scalars) as netCDF",
    )
    r.add_argument("--json", action="store_true", help="print one JSON object")


def _add_problem_flags(r) -> None:
    """--v or --pressure, --tension, --c0, --init, --init-v: the problem and its start."""
    from vesicle.model.shapes import INIT_NAMES

    g = r.add_mutually_exclusive_group(required=True)
    g.add_argument(
        "--v",
        type=number("--v"),
        metavar="V",
        help="reduced volume in (0, 1]: fixed area 4 pi and volume 4 pi V/3",
    )
    g.add_argument(
        "--pressure",
        type=number("--pressure"),
        metavar="P",
        help="pressure p = P R0^3/kappa at fixed area 4 pi (tension a multiplier)",
    )
    r.add_argument(
        "--tension",
        type=number("--tension"),
        metavar="SIGMA",
        default=None,
        help="with --pressure: also fix the tension sigma R0^2/kappa (area free)",
    )
    r.add_argument(
        "--c0",
        type=number("--c0"),
        default=0.0,
        metavar="C0",
        help="spontaneous curvature C0 R0 (default 0)",
    )
    r.add_argument(
        "--init",
        choices=INIT_NAMES,
        default=None,
        help="start: sphere, prolate or oblate spheroid of the target v, or a "
        "mirror-asymmetric pear (default: prolate for --v, sphere for --pressure); with "
        "--ring: the prolate or oblate branch, or asymmetric: the lowest state reached "
        "off the mirror symmetry from both, each kicked along its least stable "
        "antisymmetric mode",
    )
    r.add_argument(
        "--init-v",
        type=number("--init-v"),
        default=None,
        metavar="V0",
        help="reduced volume of the start shape (default: --v, or 0.9 with --pressure)",
    )


def _add_solver_flags(r) -> None:
    """--n, --method, --tol, --max-wall: the grid and the integrator."""
    from vesicle.solvers.integrators import DEFAULT_TOL, METHODS

    r.add_argument(
        "--n",
        type=integer("--n"),
        default=120,
        metavar="N",
        help="number of grid intervals from pole to pole (even, >= 16; default 120)",
    )
    r.add_argument(
        "--method",
        choices=METHODS,
        default="fast",
        help="integrator: the paper's explicit scheme or the fast implicit/Newton "
        "one (default fast)",
    )
    r.add_argument(
        "--tol",
        type=number("--tol"),
        default=DEFAULT_TOL,
        help=f"steady-state tolerance on max |v_n| (default {DEFAULT_TOL:g})",
    )
    r.add_argument(
        "--max-wall",
        type=number("--max-wall"),
        default=600.0,
        metavar="SECONDS",
        help="wall-time budget of the solve (default 600 s)",
    )


def _add_filament_flags(r) -> None:
    """--rod or --ring, --ring-model: the filament held."""
    f = r.add_mutually_exclusive_group()
    f.add_argument(
        "--rod",
        type=number("--rod"),
        metavar="ELL",
        default=None,
        help="rod length ell in (0, 100]: the poles are pushed apart until they are ell apart",
    )
    f.add_argument(
        "--ring",
        type=number("--ring"),
        metavar="R",
        default=None,
        help="ring radius r held at the equator, with --v: between r_min(v) and r_max(v) "
        "(vesicle limits --v V)",
    )
    r.add_argument(
        "--ring-model",
        default=None,
        metavar="MODEL",
        help="with --ring: how the ring holds the membrane: pinned (at mid-arclength, the "
        "default), area (on the parallel that halves the area) or sliding (on the parallel "
        "the energy prefers)",
    )


def _add_limits_parser(sub) -> None:
    lim = sub.add_parser(
        "limits",
        help="geometric limits at a reduced volume",
        description=(
            "Ring radii allowed by area and volume (two spherical caps, Sec. 4), the longest "
            "rod a vesicle can hold (2 at V = 1, no limit below: rod_ell_max) and the "
            "length of the cylinder with hemispherical caps (Sec. 3) at reduced volume V."
        ),
    )
    lim.add_argument(
        "--v", type=number("--v"), required=True, metavar="V", help="reduced volume in (0, 1]"
    )
    lim.add_argument("--json", action="store_true", help="print one JSON object")


def relax(args) -> dict:
    """``vesicle relax``: one vesicle relaxed (free, with a rod or a ring); the printed
    scalars."""
    from vesicle.model.datasets import result_to_dataset, write_netcdf
    from vesicle.model.dynamics import Problem
    from vesicle.model.shapes import check_n, initial_shape
    from vesicle.solvers.integrators import relax as relax_problem

    n = check_n(args.n)
    model = {"ring_model": args.ring_model} if args.ring_model is not None else {}
    if args.v is not None:
        problem = Problem(
            mode="area_volume", v=args.v, c0=args.c0, rod=args.rod, ring=args.ring, **model
        )
        init = args.init or "prolate"
        v0 = args.init_v if args.init_v is not None else args.v
    else:
        mode = "area_pressure" if args.tension is None else "tension_pressure"
        problem = Problem(
            mode=mode,
            pressure=args.pressure,
            tension=args.tension or 0.0,
            c0=args.c0,
            rod=args.rod,
            ring=args.ring,
            **model,
        )
        init = args.init or "sphere"
        v0 = args.init_v if args.init_v is not None else 0.9
    kw = {"tol": args.tol, "max_wall": args.max_wall}
    extra = {}
    if args.rod is not None:
        from vesicle.filaments import rod

        result = rod.relax_rod(problem, init=init, n=n, method=args.method, init_v=v0, **kw)
        f_energy = rod.branch_force_energy(result, tol=args.tol) if result.converged else None
        extra = rod.analyse(result, force_energy=f_energy)
        if result.converged:
            extra["resolution"] = rod.resolution(
                extra["force_multiplier"],
                extra["force_axial"],
                extra["force_axial_spread"],
                extra["force_energy"],
            )
    elif args.ring is not None and init == "asymmetric":
        from vesicle.filaments import ring

        result, starts = ring.relax_asymmetric(problem, n, **kw)
        extra = ring.analyse(result)
        extra.update(ring.measures(result.geometry))
        extra["reached_from"] = result.message.rsplit(" ", 1)[-1] if result.converged else None
        extra["starts"] = starts
    elif args.ring is not None:
        from vesicle.filaments import ring

        result = ring.relax_ring(problem, init=init, n=n, method=args.method, init_v=v0, **kw)
        extra = ring.analyse(result)
    else:
        start = initial_shape(init, n, v0)
        result = relax_problem(problem, start, method=args.method, **kw)
    geo = result.geometry
    out = {
        "energy": result.energy,
        "reduced_volume": geo.reduced_volume,
        "area": geo.area,
        "pole_distance": geo.pole_distance,
        "equator_radius": geo.equator_radius,
        "sigma": result.sigma,
        "pressure": result.pressure,
        "converged": result.converged,
        "status": "unresolved" if extra.get("resolution") else result.status,
        "residual": result.residual,
        "steps": result.steps,
        "sim_time": result.sim_time,
        "wall_time": result.wall_time,
        "method": result.method,
        "init": init,
        "N": n,
        **extra,
    }
    if args.out:
        ds = result_to_dataset(result, init=init)
        for k, v in extra.items():
            if isinstance(v, int | float | np.floating | np.integer):
                ds.attrs[f"filament_{k}"] = float(v)
            elif isinstance(v, str):
                ds.attrs[f"filament_{k}"] = v
        write_netcdf(ds, args.out)
        out["out"] = args.out
    return out


def limits(args) -> dict:
    """``vesicle limits``: the geometric limits at --v."""
    from vesicle.model.limits import capped_cylinder_ell, ring_limits, rod_length_max

    r_min, r_max = ring_limits(args.v)
    ell_max = rod_length_max(args.v)
    return {
        "v": args.v,
        "ring_r_min": r_min,
        "ring_r_max": r_max,
        "capped_cylinder_ell": capped_cylinder_ell(args.v),
        # the longest rod the vesicle can hold (null in JSON: no limit below v = 1)
        "rod_ell_max": ell_max,
    }
