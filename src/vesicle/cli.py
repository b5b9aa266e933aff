"""The ``vesicle`` command line.

Subcommands
-----------
relax      relax one vesicle (free, with a rod or with a ring) and print or store the result
limits     geometric limits at a reduced volume: ring radii and the capped cylinder
stability  linear stability of the sphere with curvature-coupled impurities (Eqs. 24-26)
impurity   simulate curvature-coupled impurities from a noisy sphere (Sec. 5)

Bad input prints one line naming the parameter and its valid range and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from .errors import ParameterError


def _float(name):
    def conv(text):
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        return x

    return conv


def _int(name):
    def conv(text):
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None

    return conv


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from .shapes import INIT_NAMES
    from .solvers import DEFAULT_TOL, METHODS

    p = _Parser(
        prog="vesicle",
        description=(
            "Shapes of axisymmetric lipid vesicles that hold filaments or carry impurities, "
            "by the dissipative dynamics of Shibuya, Saito and Hyuga (2000). Units: lengths "
            "in R0 (area 4 pi R0^2), energy in 8 pi kappa, pressure P R0^3/kappa, force "
            "F R0/(4 pi kappa)."
        ),
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser(
        "relax",
        help="relax one vesicle to equilibrium",
        description=(
            "Relax a vesicle at fixed area and volume (--v) or fixed area and pressure "
            "(--pressure), optionally holding a rod (--rod) or a ring (--ring)."
        ),
    )
    g = r.add_mutually_exclusive_group(required=True)
    g.add_argument(
        "--v",
        type=_float("--v"),
        metavar="V",
        help="reduced volume in (0, 1]: fixed area 4 pi and volume 4 pi V/3",
    )
    g.add_argument(
        "--pressure",
        type=_float("--pressure"),
        metavar="P",
        help="pressure p = P R0^3/kappa at fixed area 4 pi (tension a multiplier)",
    )
    r.add_argument(
        "--tension",
        type=_float("--tension"),
        metavar="SIGMA",
        default=None,
        help="with --pressure: also fix the tension sigma R0^2/kappa (area free)",
    )
    r.add_argument(
        "--c0",
        type=_float("--c0"),
        default=0.0,
        metavar="C0",
        help="spontaneous curvature C0 R0 (default 0)",
    )
    r.add_argument(
        "--init",
        choices=INIT_NAMES,
        default=None,
        help="start: sphere, prolate or oblate spheroid of the target v, or a "
        "mirror-asymmetric pear (default: prolate for --v, sphere for --pressure)",
    )
    r.add_argument(
        "--init-v",
        type=_float("--init-v"),
        default=None,
        metavar="V0",
        help="reduced volume of the start shape (default: --v, or 0.9 with --pressure)",
    )
    r.add_argument(
        "--n",
        type=_int("--n"),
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
        type=_float("--tol"),
        default=DEFAULT_TOL,
        help=f"steady-state tolerance on max |v_n| (default {DEFAULT_TOL:g})",
    )
    r.add_argument(
        "--max-wall",
        type=_float("--max-wall"),
        default=600.0,
        metavar="SECONDS",
        help="wall-time budget of the solve (default 600 s)",
    )
    f = r.add_mutually_exclusive_group()
    f.add_argument(
        "--rod",
        type=_float("--rod"),
        metavar="ELL",
        default=None,
        help="rod length ell: the poles are pushed apart until they are ell apart",
    )
    f.add_argument(
        "--ring",
        type=_float("--ring"),
        metavar="R",
        default=None,
        help="ring radius r held at the equator",
    )
    r.add_argument(
        "--out",
        metavar="FILE.nc",
        default=None,
        help="write the result (contour and scalars) as netCDF",
    )
    r.add_argument("--json", action="store_true", help="print one JSON object")

    lim = sub.add_parser(
        "limits",
        help="geometric limits at a reduced volume",
        description=(
            "Ring radii allowed by area and volume (two spherical caps, Sec. 4) and the "
            "length of the cylinder with hemispherical caps (Sec. 3) at reduced volume V."
        ),
    )
    lim.add_argument(
        "--v", type=_float("--v"), required=True, metavar="V", help="reduced volume in (0, 1]"
    )
    lim.add_argument("--json", action="store_true", help="print one JSON object")

    st = sub.add_parser(
        "stability",
        help="linear stability of the sphere with impurities (Eqs. 24-26)",
        description="Growth rates beta+-(l) of Eq. 26, the most unstable mode and the "
        "critical coupling, for the dimensionless parameters of Eq. 23.",
    )
    st.add_argument("--b", type=_float("--b"), required=True, help="gradient coefficient b > 0")
    st.add_argument("--a2", type=_float("--a2"), required=True, help="quadratic coefficient a2")
    st.add_argument(
        "--a4",
        type=_float("--a4"),
        default=1.0,
        help="quartic coefficient a4 (no effect at linear order; default 1)",
    )
    st.add_argument("--lam", type=_float("--lam"), required=True, help="curvature coupling lambda")
    st.add_argument("--d", type=_float("--d"), default=1.0, help="mobility d > 0 (default 1)")
    st.add_argument(
        "--c0", type=_float("--c0"), default=0.0, help="spontaneous curvature (default 0)"
    )
    st.add_argument("--p", type=_float("--p"), default=0.0, help="pressure (default 0)")
    st.add_argument(
        "--l-max", type=_int("--l-max"), default=32, help="largest l in the table (default 32)"
    )
    st.add_argument("--json", action="store_true", help="print one JSON object")

    im = sub.add_parser(
        "impurity",
        help="simulate curvature-coupled impurities (Sec. 5)",
        description="Evolve a sphere with random Legendre amplitudes of phi (Eqs. 19, 22) at "
        "fixed area and pressure, and store the run with time as a dimension.",
    )
    im.add_argument("--b", type=_float("--b"), default=0.1, help="b > 0 (default 0.1)")
    im.add_argument("--a2", type=_float("--a2"), default=1.0, help="a2 (default 1)")
    im.add_argument("--a4", type=_float("--a4"), default=1.0, help="a4 >= 0 (default 1)")
    im.add_argument("--lam", type=_float("--lam"), default=3.0, help="lambda (default 3)")
    im.add_argument("--d", type=_float("--d"), default=1.0, help="d > 0 (default 1)")
    im.add_argument("--c0", type=_float("--c0"), default=0.0, help="c0 (default 0)")
    im.add_argument("--p", type=_float("--p"), default=0.0, help="pressure (default 0)")
    im.add_argument("--n", type=_int("--n"), default=120, help="grid intervals (default 120)")
    im.add_argument("--t-end", type=_float("--t-end"), default=0.05, help="simulated time")
    im.add_argument("--seed", type=_int("--seed"), default=0, help="random seed (default 0)")
    im.add_argument(
        "--l-noise",
        type=_int("--l-noise"),
        default=32,
        help="largest Legendre mode of the initial noise (default 32)",
    )
    im.add_argument(
        "--amplitude",
        type=_float("--amplitude"),
        default=1e-3,
        help="noise amplitudes uniform in [-A, A] (default 1e-3)",
    )
    im.add_argument(
        "--n-frames", type=_int("--n-frames"), default=201, help="stored frames (default 201)"
    )
    im.add_argument(
        "--rtol",
        type=_float("--rtol"),
        default=1e-3,
        help="relative error per step of the adaptive integrator (default 1e-3)",
    )
    im.add_argument("--out", metavar="FILE.nc", default=None, help="write the run as netCDF")
    im.add_argument("--json", action="store_true", help="print one JSON summary")
    return p


def _relax(args) -> dict:
    from .dynamics import Problem
    from .io import result_to_dataset, write_netcdf
    from .shapes import check_n, initial_shape
    from .solvers import relax

    n = check_n(args.n)
    if args.v is not None:
        if args.tension is not None:
            raise ParameterError("--tension", args.tension, "may only be given with --pressure")
        problem = Problem(mode="area_volume", v=args.v, c0=args.c0, rod=args.rod, ring=args.ring)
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
        )
        init = args.init or "sphere"
        v0 = args.init_v if args.init_v is not None else 0.9
    kw = {"tol": args.tol, "max_wall": args.max_wall}
    extra = {}
    if args.rod is not None:
        from . import rod

        result = rod.relax_rod(problem, init=init, n=n, method=args.method, init_v=v0, **kw)
        extra = rod.analyse(result)
    elif args.ring is not None:
        from . import ring

        result = ring.relax_ring(problem, init=init, n=n, method=args.method, init_v=v0, **kw)
        extra = ring.analyse(result)
    else:
        start = initial_shape(init, n, v0)
        result = relax(problem, start, method=args.method, **kw)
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
        "status": result.status,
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


def _limits(args) -> dict:
    from .limits import capped_cylinder_ell, ring_limits

    r_min, r_max = ring_limits(args.v)
    return {
        "v": args.v,
        "ring_r_min": r_min,
        "ring_r_max": r_max,
        "capped_cylinder_ell": capped_cylinder_ell(args.v),
    }


def _stability(args):
    from .stability import stability_table

    return stability_table(
        b=args.b,
        a2=args.a2,
        lam=args.lam,
        d=args.d,
        c0=args.c0,
        p=args.p,
        a4=args.a4,
        l_max=args.l_max,
    )


def _impurity(args) -> dict:
    from .impurities import ImpurityParams, run_from_noise

    params = ImpurityParams(
        b=args.b, a2=args.a2, a4=args.a4, lam=args.lam, d=args.d, c0=args.c0, p=args.p
    )
    run = run_from_noise(
        params,
        n=args.n,
        t_end=args.t_end,
        seed=args.seed,
        l_noise=args.l_noise,
        amplitude=args.amplitude,
        n_frames=args.n_frames,
        rtol=args.rtol,
    )
    if args.out:
        from .io import write_netcdf

        write_netcdf(run.to_dataset(), args.out)
    return run.summary()


def _print_human(command: str, out) -> None:
    if command == "stability":
        from .stability import format_table

        print(format_table(out))
        return
    for k, v in out.items():
        if isinstance(v, float):
            print(f"{k:>20s}  {v:.10g}")
        else:
            print(f"{k:>20s}  {v}")


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.bool_ | bool):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating | float):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handlers = {"relax": _relax, "limits": _limits, "stability": _stability, "impurity": _impurity}
    try:
        out = handlers[args.command](args)
    except ParameterError as exc:
        print(f"vesicle {args.command}: error: {exc}", file=sys.stderr)
        return 2
    if getattr(args, "json", False):
        print(json.dumps(_jsonable(out)))
    else:
        _print_human(args.command, out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
