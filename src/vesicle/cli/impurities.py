"""The ``stability`` and ``impurity`` subcommands: curvature-coupled impurities (Sec. 5).

``stability`` prints the growth rates β±(l) of the sphere's linear theory (Eqs. 24-26, for
the dimensionless parameters of Eq. 23; :func:`vesicle.impurities.linear_theory.stability_table`),
``impurity`` evolves a sphere with random Legendre amplitudes of φ (Eqs. 19, 22) at fixed
area and pressure (:func:`vesicle.impurities.run_from_noise`) and stores the run.  The flags
are checked in :mod:`vesicle.cli.checks`.
"""

from __future__ import annotations

from vesicle.cli.checks import integer, number

__all__ = ["add_parsers", "impurity", "stability"]


def add_parsers(sub) -> None:
    """The ``stability`` and ``impurity`` subparsers of ``sub``."""
    _add_stability_parser(sub)
    _add_impurity_parser(sub)


def _add_stability_parser(sub) -> None:
    st = sub.add_parser(
        "stability",
        help="linear stability of the sphere with impurities (Eqs. 24-26)",
        description="Growth rates beta+-(l) of Eq. 26, the most unstable mode and the "
        "critical coupling, for the dimensionless parameters of Eq. 23.",
    )
    st.add_argument("--b", type=number("--b"), required=True, help="gradient coefficient b > 0")
    st.add_argument("--a2", type=number("--a2"), required=True, help="quadratic coefficient a2")
    st.add_argument(
        "--a4",
        type=number("--a4"),
        default=1.0,
        help="quartic coefficient a4 (no effect at linear order; default 1)",
    )
    st.add_argument("--lam", type=number("--lam"), required=True, help="curvature coupling lambda")
    st.add_argument("--d", type=number("--d"), default=1.0, help="mobility d > 0 (default 1)")
    st.add_argument(
        "--c0", type=number("--c0"), default=0.0, help="spontaneous curvature (default 0)"
    )
    st.add_argument("--p", type=number("--p"), default=0.0, help="pressure (default 0)")
    st.add_argument(
        "--l-max", type=integer("--l-max"), default=32, help="largest l in the table (default 32)"
    )
    st.add_argument("--json", action="store_true", help="print one JSON object")


def _add_impurity_parser(sub) -> None:
    im = sub.add_parser(
        "impurity",
        help="simulate curvature-coupled impurities (Sec. 5)",
        description="Evolve a sphere with random Legendre amplitudes of phi (Eqs. 19, 22) at "
        "fixed area and pressure, and store the run with time as a dimension.",
    )
    im.add_argument("--b", type=number("--b"), default=0.1, help="b > 0 (default 0.1)")
    im.add_argument("--a2", type=number("--a2"), default=1.0, help="a2 (default 1)")
    im.add_argument("--a4", type=number("--a4"), default=1.0, help="a4 >= 0 (default 1)")
    im.add_argument("--lam", type=number("--lam"), default=3.0, help="lambda (default 3)")
    im.add_argument("--d", type=number("--d"), default=1.0, help="d > 0 (default 1)")
    im.add_argument("--c0", type=number("--c0"), default=0.0, help="c0 (default 0)")
    im.add_argument("--p", type=number("--p"), default=0.0, help="pressure (default 0)")
    im.add_argument("--n", type=integer("--n"), default=120, help="grid intervals (default 120)")
    im.add_argument("--t-end", type=number("--t-end"), default=0.05, help="simulated time")
    im.add_argument("--seed", type=integer("--seed"), default=0, help="random seed (default 0)")
    im.add_argument(
        "--l-noise",
        type=integer("--l-noise"),
        default=32,
        help="largest Legendre mode of the initial noise (default 32)",
    )
    im.add_argument(
        "--amplitude",
        type=number("--amplitude"),
        default=1e-3,
        help="noise amplitudes uniform in [-A, A] (default 1e-3)",
    )
    im.add_argument(
        "--n-frames", type=integer("--n-frames"), default=201, help="stored frames (default 201)"
    )
    im.add_argument(
        "--rtol",
        type=number("--rtol"),
        default=1e-3,
        help="relative error per step of the adaptive integrator (default 1e-3)",
    )
    im.add_argument("--out", metavar="FILE.nc", default=None, help="write the run as netCDF")
    im.add_argument("--json", action="store_true", help="print one JSON summary")


def stability(args):
    """``vesicle stability``: the growth rates of Eq. 26 for l = 1 ... --l-max."""
    from vesicle.impurities.linear_theory import stability_table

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


def impurity(args) -> dict:
    """``vesicle impurity``: a run from a noisy sphere (Sec. 5); its summary."""
    from vesicle.impurities import ImpurityParams, run_from_noise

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
        from vesicle.model.datasets import write_netcdf

        write_netcdf(run.to_dataset(), args.out)
    return run.summary()
